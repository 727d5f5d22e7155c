"""The coarse grid of the time-offset search (:func:`.estimates.offset`) on a decimated set.

The cost of a shift τ is the robust mean square of the normalised residuals of the stream's
increments, its stamps taken τ late, against the pose's (its bias, and its scale when
profiled, fitted); the search takes the grid point of least cost, then Gauss-Newton steps
from it (docs/checks.md, "6. measured").  On a long log the grid's ~100 costs over every
interval are most of the check's time; here they are first taken on a set of
:data:`COARSE_INTERVALS` intervals evenly spread (decimated), and the full cost only at the
grid points whose decimated cost is within the decimation's error of the least.  The cost is
a mean square, its sampling error relative (~ √(2 n_c / (3 K_c)), n_c the residual's
correlation length: 1.2 % for 5,000 white intervals); a second, disjoint set of as many
intervals, taken near the least (within 2x) and at every tenth grid point, measures it: the
two sets' largest relative disagreement.  A cost with a clear minimum has one grid point that
close (no full cost at all); the grid point is the one the full grid picks unless the
decimated cost errs by more than :data:`BOUND` / 2 times the two sets' largest disagreement
(at least :data:`FLOOR` of the least cost); where more than :data:`CANDIDATES` points are
that close (a flat cost), every grid point's full cost is taken.  The costs of a set are taken
for all its shifts at once (``cost`` is called with an array of shifts): the shifts' interval
ends located and evaluated together, their fits and robust mean squares stacked.  A search
that widens its range (:func:`.estimates.offset`: the least cost at its end) passes the same
``memo`` to each of its grids: a wider grid's step is a power of two times the first's, so
half its shifts lie on the last grid, and their costs (on the same sets) are not taken again.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rotframes.kinematics import Array

from .compare import Design

#: a coarse search on more than twice this many intervals is first run on this many, twice
COARSE_INTERVALS = 5_000
#: grid points within this many times the two decimated sets' largest relative disagreement
#: of the least decimated cost get the full cost (the difference of two errors of one set,
#: each bounded by about that disagreement: a factor 2 of margin)
BOUND = 4.0
#: ... and at least this fraction of it
FLOOR = 1e-3
#: beyond this many such points the full cost of every grid point is taken (a flat cost)
CANDIDATES = 12


def coarse_argmin(d: Design, grid: Array, cost: Callable[[Design, Array | None, Array], Array],
                  memo: dict | None = None) -> int | None:
    """The grid point of least cost, that of ``cost`` over every interval at every shift.

    Parameters
    ----------
    d : Design
        The stream's intervals.
    grid : (G,) float64
        The shifts, s.
    cost : callable
        ``cost(design, sel, taus)``: the costs (n,) at the shifts ``taus`` (n,) on
        ``design``, the intervals ``sel`` of ``d`` (None: all of them), every shift at once.
    memo : dict, optional
        The costs taken so far (by set and shift) and the decimated sets, from an earlier
        grid of the same search on the same ``d`` and ``cost``: filled in.

    Returns
    -------
    int or None
        The index into ``grid`` (the first of equal costs), None when no cost is finite.
    """
    memo = {} if memo is None else memo
    K = d.K
    if K > 2 * COARSE_INTERVALS:
        if "sets" not in memo:
            stride = K // COARSE_INTERVALS
            memo["sets"] = [(d.subset(sel), sel) for sel in
                            (np.arange(o, K, stride) for o in (0, stride // 2))]
        (d0, s0), (d1, s1) = memo["sets"]
        c0 = _costs(memo, 0, cost, d0, s0, grid)
        if np.isfinite(c0).all():
            least = float(c0.min())
            # the second set where the first is within 2x its least, and at every 10th point
            pick = np.flatnonzero((c0 <= 2.0 * least) | (np.arange(grid.shape[0]) % 10 == 0))
            c1 = _costs(memo, 1, cost, d1, s1, grid[pick])
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.where(c0[pick] > 0, np.abs(c0[pick] - c1) / c0[pick], 0.0)
            rel = np.where(np.isfinite(rel), rel, np.inf)
            bound = least * max(BOUND * float(np.max(rel)), FLOOR)
            near = np.flatnonzero(c0 <= least + bound)
            if near.shape[0] == 1:
                return int(near[0])
            if near.shape[0] <= CANDIDATES:
                full = _costs(memo, None, cost, d, None, grid[near])
                if np.isfinite(full).any():
                    return int(near[int(np.nanargmin(full))])
    costs = _costs(memo, None, cost, d, None, grid)
    if not np.isfinite(costs).any():
        return None
    return int(np.nanargmin(costs))


def _costs(memo: dict, which: int | None, cost: Callable[[Design, Array | None, Array], Array],
           dd: Design, sel: Array | None, taus: Array) -> Array:
    """``cost(dd, sel, taus)``, the shifts whose cost on set ``which`` is in ``memo`` not
    taken again (the others' taken at once, and kept)."""
    known: dict[float, float] = memo.setdefault(which, {})
    new = [float(t) for t in taus if float(t) not in known]
    if new:
        vals = np.asarray(cost(dd, sel, np.asarray(new)), dtype=np.float64)
        known.update(zip(new, vals.tolist(), strict=True))
    return np.array([known[float(t)] for t in taus], dtype=np.float64)


__all__ = ["BOUND", "CANDIDATES", "COARSE_INTERVALS", "coarse_argmin"]
