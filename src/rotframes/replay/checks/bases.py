"""Bases check (class 2): ``(X)' = R (X)`` (1.1.2) for every vector logged in both bases."""

from __future__ import annotations

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.verdicts import EPS, K_ROUND, Item, judge_worst, skipped
from rotframes.replay.planes import Planes, norms

#: the class of checks: bases (docs/checks.md, section 2)
CLS = check_class("bases", 2)


def check(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Check ``(X)' = R (X)`` (1.1.2) for all k vectors logged in both bases.

    One pass over the (k, 3, n) blocks; the tolerance is ``3 K_ROUND ε |X|``.

    Parameters
    ----------
    p : Planes
        One window of a log.
    t : (n_core,) float64
        Times of the window's core (the samples judged), s.
    keep : bool
        Keep each check's per-sample series (t, residual, tolerance) for the residual plot.

    Returns
    -------
    list of Item
        One verdict, the worst of the k vectors (or skipped).
    """
    key = "(X)' = R (X) for every vector in both bases"
    if not p.both:
        return [skipped(key, CLS, "the log holds S components only")]
    core = p.core
    S, Sp = (b[..., core] for b in p.both_blocks())
    d = np.einsum("ijn,kjn->kin", p.R[..., core], S)
    np.subtract(Sp, d, out=d)
    res = norms(d.reshape(-1, d.shape[-1]))
    tol = np.stack([p.mag(name)[core] for name in p.both])
    tol *= 3 * K_ROUND * EPS
    return [judge_worst(key, CLS, t, res, tol, p.both, keep)]
