"""The one progress bar of rotframes: a self-overwriting line on stderr.

Recordings report a fraction done, fleets (``check``/``record`` over many files) a count.
"""

from __future__ import annotations

import sys
import time


class ProgressBar:
    """A progress line: ``label [######......]  42.0%``, or ``5/8, 1 not passed, 3.2 s``.

    Use it as ``progress(done, total)`` (a recorder's callback) or call :meth:`step` once per
    finished task and :meth:`close` at the end.

    Parameters
    ----------
    label : str
        Text before the bar.
    enabled : bool
        When False the bar writes nothing.
    total : int, default 0
        Number of tasks (counting bars).
    count : bool, default False
        Count finished tasks instead of showing a fraction.
    min_interval : float, default 0.1
        Least time between redraws, s (the last redraw always comes).
    """

    def __init__(self, label: str, enabled: bool, total: int = 0, *, count: bool = False,
                 min_interval: float = 0.1) -> None:
        self.label, self.enabled, self.total, self.count = label, enabled, total, count
        self.done = self.bad = 0
        self.min_interval = min_interval
        self.start = self.last = time.perf_counter()
        self.last -= min_interval
        if count:
            self._show()

    def __call__(self, done: int, total: int) -> None:
        self.done, self.total = done, total
        now = time.perf_counter()
        if done < total and now - self.last < self.min_interval:
            return
        self.last = now
        self._show("\n" if done >= total else "")

    def step(self, bad: bool = False) -> None:
        """Count one more finished task (``bad``: it did not pass) and redraw."""
        self.done += 1
        self.bad += bool(bad)
        self._show()

    def close(self) -> None:
        """End the line of a counting bar (a fraction bar ends itself at 100%)."""
        if self.enabled and self.count:
            sys.stderr.write("\n")
            sys.stderr.flush()

    def _show(self, end: str = "") -> None:
        if not self.enabled:
            return
        if self.count:
            width = 24
            filled = int(width * self.done / self.total) if self.total else width
            text = (f"{self.label}: [{'#' * filled}{'.' * (width - filled)}] "
                    f"{self.done}/{self.total}, {self.bad} not passed, "
                    f"{time.perf_counter() - self.start:.1f} s")
        else:
            frac = self.done / max(self.total, 1)
            text = f"{self.label:<24} [{'#' * int(30 * frac):<30}] {100 * frac:5.1f}% "
        sys.stderr.write(f"\r{text}{end}")
        sys.stderr.flush()


__all__ = ["ProgressBar"]
