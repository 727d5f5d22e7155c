"""Bases check (class 2): ``(X)' = R (X)`` (1.1.2) for every vector logged in both bases."""

from __future__ import annotations

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.verdicts import EPS, K_ROUND, Item, judge_worst, skipped
from rotframes.replay.planes import Planes, norms


def check(p: Planes, t: Array, keep: bool) -> list[Item]:
    """All k vectors logged in both bases in one pass over (k, 3, n) blocks."""
    key = "(X)' = R (X) for every vector in both bases"
    if not p.both:
        return [skipped(key, "bases", "the log holds S components only")]
    core = p.core
    S, Sp = (b[..., core] for b in p.both_blocks())
    d = np.einsum("ijn,kjn->kin", p.R[..., core], S)
    np.subtract(Sp, d, out=d)
    res = norms(d.reshape(-1, d.shape[-1]))
    tol = np.stack([p.mag(name)[core] for name in p.both])
    tol *= 3 * K_ROUND * EPS
    return [judge_worst(key, "bases", t, res, tol, p.both, keep)]
