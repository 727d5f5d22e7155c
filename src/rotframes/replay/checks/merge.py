"""The merger: the windows of one log, in order, into its :class:`Report`."""

from __future__ import annotations

from typing import Any

import numpy as np

from rotframes.replay.checks import structure
from rotframes.replay.checks.dynamics import CLS, judge_conserved
from rotframes.replay.checks.verdicts import Accumulator, Conserved, Item, Report
from rotframes.run import Run


class Checker:
    """The merger of one log's windows, in order, into its report.

    A :class:`~rotframes.replay.checks.engine.Merger`.

    Parameters
    ----------
    source : str
        The log's name in the report.
    keep_residuals : bool
        Keep every check's per-sample series (for the residual plot).
    """

    def __init__(self, source: str, keep_residuals: bool = False) -> None:
        self.source = source
        self.keep = keep_residuals
        self.acc: dict[str, Accumulator] = {}
        self.n = 0
        self.meta: dict[str, Any] | None = None
        self.q0: dict[str, tuple[float, float]] = {}

    def _a(self, key: str, cls: str, quantity: str = "") -> Accumulator:
        if key not in self.acc:
            self.acc[key] = Accumulator(key, cls, quantity)
        return self.acc[key]

    def start(self, run: Run) -> None:
        """Take the log's metadata and make the checks done once per log, from its first window."""
        self.meta = run.meta
        for part in structure.whole_log(run):
            self._a(part.key, part.cls).merge(part)

    def merge(self, n: int, items: list[Item]) -> None:
        """Merge one window's items (``n`` samples judged)."""
        self.n += n
        for item in items:
            if isinstance(item, Conserved):
                self._conserved(item)
                continue
            self._a(item.key, item.cls, item.quantity if item.skip is None else "").merge(item)

    def _conserved(self, c: Conserved) -> None:
        assert self.meta is not None
        if c.quantity not in self.q0:
            self.q0[c.quantity] = (float(c.val[0]), float(c.mag[0]))
        self._a(c.key, CLS, c.quantity).merge(
            judge_conserved(c, self.q0[c.quantity], self.meta, self.n, self.keep))

    def report(self) -> Report:
        """Return every check's verdict, in the order the checks first appeared."""
        res = Report(self.source, self.n, [a.finish() for a in self.acc.values()])
        if self.keep:
            for key, a in self.acc.items():
                if a.series:
                    cols = zip(*a.series, strict=True)
                    res.residuals[key] = tuple(np.concatenate(c) for c in cols)
        return res


__all__ = ["Checker"]
