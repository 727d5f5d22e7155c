"""Whether two logs of the same run are equal, bit for bit (the cross-format check).

Used by ``rotframes compare`` (docs/checks.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotframes.run import Run


@dataclass(frozen=True)
class Difference:
    """The first thing two runs disagree on."""

    what: str
    sample: int | None = None
    max_abs: float | None = None

    def line(self) -> str:
        """Format the difference as one line of the report."""
        at = f" (first at sample {self.sample}" if self.sample is not None else ""
        mx = f", max |Δ| = {self.max_abs:.3g})" if self.max_abs is not None else (
            ")" if at else "")
        return f"{self.what}{at}{mx}"


def _first(a: np.ndarray, b: np.ndarray, what: str) -> Difference | None:
    if a.shape != b.shape:
        return Difference(f"{what}: shapes {a.shape} and {b.shape}")
    neq = (a != b).reshape(a.shape[0], -1).any(axis=1) if a.size else np.zeros(0, bool)
    if not neq.any():
        return None
    i = int(np.flatnonzero(neq)[0])
    return Difference(what, i, float(np.abs(a - b).max()))


def differences(a: Run, b: Run) -> list[Difference]:
    """List every quantity on which ``a`` and ``b`` differ.

    Parameters
    ----------
    a, b : Run

    Returns
    -------
    list of Difference
        The first differing sample and the largest |Δ| of each of t, R, every vector in both
        bases, the scalars and the metadata; empty when the runs are equal, bit for bit.
    """
    out: list[Difference] = []
    if a.n != b.n:
        return [Difference(f"samples: {a.n} and {b.n}")]
    for what, x, y in (("t", a.t, b.t), ("R", a.R, b.R)):
        d = _first(x, y, what)
        if d:
            out.append(d)
    na, nb = set(a.names()), set(b.names())
    for name in sorted(na ^ nb):
        out.append(Difference(f"{name}: logged in only one file"))
    for name in (n for n in a.names() if n in nb):
        for what, x, y in ((f"{name} (S)", a[name], b[name]),
                           (f"{name} (S')", a.in_Sp(name), b.in_Sp(name))):
            d = _first(x, y, what)
            if d:
                out.append(d)
    sa, sb = a.scalars, b.scalars
    for k in sorted(set(sa) ^ set(sb)):
        out.append(Difference(f"scalar {k}: logged in only one file"))
    for k in sorted(set(sa) & set(sb)):
        d = _first(sa[k], sb[k], f"scalar {k}")
        if d:
            out.append(d)
    ma, mb = a.meta, b.meta
    for k in sorted(set(ma) | set(mb)):
        if ma.get(k) != mb.get(k):
            out.append(Difference(f"meta {k}: {ma.get(k)!r} != {mb.get(k)!r}"))
    return out
