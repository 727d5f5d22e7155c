"""Derivative checks (class 4), independent of every formula (the Commutation Theorem (1.11.1)).

d/dt of the logged S (S') components against the logged ∂S (∂S') derivative,
``Ṙ Rᵀ = −[ω']×`` and dω/dt = ω̇, each held to :data:`SAFETY` times a local estimate of the
finite-difference truncation error plus rounding; samples the sampling does not resolve are
counted as not judged (docs/checks.md); a log that declares its derivatives smoothing-spline
fits of noisy samples is judged by :mod:`.spline` instead.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay import finite_diff as fdm
from rotframes.replay.checks import spline, steps
from rotframes.replay.checks.meta import read_meta
from rotframes.replay.checks.pairs import CLS, derivative_pairs
from rotframes.replay.checks.verdicts import (
    EPS,
    K_ROUND,
    Item,
    Part,
    integration_rtol,
    judge,
    skipped,
)
from rotframes.replay.planes import COARSE_HALF, ROLL, Planes, norm3

#: multiple of the truncation-error estimate a finite-difference residual may reach
SAFETY = 4.0
#: a frame turning more than this per sample step is not resolved by the sampling: the
#: derivative checks do not judge such samples (they say so) rather than guess
MAX_TURN_PER_STEP = 1.0
#: a derivative is not judged where its truncation estimate |D7 − D5| exceeds this fraction
#: of the derivative over most of a neighbourhood: the sampling does not resolve the motion
#: there (for a sinusoid 2% is about 6 samples a period, where the estimate still bounds
#: the error of D7 fourfold; faster motions alias and the estimate no longer means anything)
MAX_RELATIVE_TRUNCATION = 0.02
#: what the report says of the samples left out
UNRESOLVED = (f"sampled too coarsely to differentiate there (the frame turns more than "
              f"{MAX_TURN_PER_STEP} rad per step, or |D7 − D5| exceeds "
              f"{MAX_RELATIVE_TRUNCATION:.0%} of the derivative over most of the "
              "neighbourhood)")


def _lifted(p: Planes, lift: dict[str, Array], name: str) -> Array:
    """Return the rounding magnitude of a logged vector over the whole window, (n,) float64.

    Its own size, or that of the terms of the relation that computed it (``lift``, from the
    identities) where larger.
    """
    own = p.mag(name)
    top = lift.get(name)
    if top is None:
        return own
    out = own.copy()
    np.maximum(own[p.core], top, out=out[p.core])
    return out


def check(p: Planes, t: Array, lift: dict[str, Array], keep: bool) -> list[Item]:
    """Check every logged derivative pair and ``Ṙ Rᵀ = −[ω']×`` by finite differences.

    For each pair (X, ∂S X, ∂S' X) of the catalogue: d/dt of the S components of X against the
    logged ∂S X and d/dt of its S' components against ∂S' X, 7-point stencils with a 5-point
    truncation estimate (:mod:`rotframes.replay.finite_diff`).

    Parameters
    ----------
    p : Planes
        One window of a log.
    t : (n_core,) float64
        Times of the window's core (the samples judged), s.
    lift : dict of str to (n_core,) float64
        Lifted rounding magnitudes of the logged vectors (from
        :func:`~rotframes.replay.checks.identities.residuals`).
    keep : bool
        Keep each check's per-sample series (t, residual, tolerance) for the residual plot.

    Returns
    -------
    list of Item
        One verdict of the window per check (:class:`Part` or :class:`Conserved`).
    """
    if spline.declared(p.meta):  # smoothing-spline derivatives of noisy samples
        return spline.check(p, t, keep)
    step = steps.declared(p.meta)
    if step is not None:  # a fixed-step simulator's log: its integrator's step relation
        return steps.check(p, t, step, keep, lambda name: _lifted(p, lift, name))
    core = p.core
    if p.n < 7:
        return [skipped("d/dt of logged histories", CLS, "fewer than 7 samples")]
    st = fdm.stencils(p.t)
    rtol = integration_rtol(p.meta)
    abs_t = np.abs(p.t - _time_origin(p.meta))
    judged = None
    if "omega" in p:
        h = np.diff(p.t)
        h_local = np.maximum(np.r_[h[:1], h], np.r_[h, h[-1:]])
        turn = fdm.rolling_max(h_local * p.mag("omega"), fdm.HALF)[core]
        judged = turn <= MAX_TURN_PER_STEP
        if judged.all():
            judged = None
    k_rnd = K_ROUND * (EPS + rtol)
    cache: dict[str, Array] = {}

    def lifted(name: str) -> Array:
        if name not in cache:
            cache[name] = _lifted(p, lift, name)
        return cache[name]

    # every check's residual and tolerance first: whether the sampling resolves the motion
    # is decided over all of them (the unresolved part of one vector, as the fast swing of
    # a Foucault pendulum inside the large slow r on the rotating Earth, is unresolved in
    # every vector that carries it, but stands out only in some)
    found: list[Part | tuple[str, Array, Array, str]] = []
    unresolved = np.zeros(core.stop - core.start, dtype=bool)
    for pair in derivative_pairs(p):
        if isinstance(pair, Part):
            found.append(pair)
            continue
        key, q, frame, target, hist, want = pair
        res, e, d7 = fdm.residual_norms(st, hist, want, core)
        # rounding: of each sample (|x|), of its time argument t (|t||x'|, e.g. a phase
        # ω t rounded to ε|ω t|), amplified by Σ|w| of the stencil; and of the logged x'
        want_mag = lifted(target)
        xmag = fdm.rolling_max(lifted(q.name) + abs_t * want_mag, fdm.HALF)
        trunc_all = fdm.rolling_max(e, ROLL)
        rounding = k_rnd * st.abs_sum * xmag
        _mark_unresolved(unresolved, trunc_all, d7, rounding, core)
        tol = SAFETY * trunc_all[core] + rounding[core] + k_rnd * want_mag[core]
        found.append((key, res, tol, target))
    if unresolved.any():
        judged = ~unresolved if judged is None else judged & ~unresolved
    out: list[Item] = [f if isinstance(f, Part) else
                       judge(f[0], CLS, t, f[1], f[2], f[3], judged, keep, UNRESOLVED)
                       for f in found]
    key = "Ṙ Rᵀ = −[ω']× (ω from the attitude)"
    if "omega" not in p:
        out.append(skipped(key, CLS, "omega not logged", "omega"))
        return out
    Rd, eR = fdm.derivative(st, p.R)
    Rdc, Rc = Rd[..., core], p.R[..., core]

    def W(i: int, k: int) -> Array:  # (−Ṙ Rᵀ)_ik
        return -(Rdc[i, 0] * Rc[k, 0] + Rdc[i, 1] * Rc[k, 1] + Rdc[i, 2] * Rc[k, 2])

    w_fd = 0.5 * np.stack([W(2, 1) - W(1, 2), W(0, 2) - W(2, 0), W(1, 0) - W(0, 1)])
    res = norm3(w_fd - p.rows_Sp("omega")[:, core])
    trunc = fdm.rolling_max(norm3(eR.reshape(9, -1)), ROLL)[core]
    wn = fdm.rolling_max(1.0 + abs_t * p.mag("omega"), fdm.HALF)[core]
    rnd = st.abs_sum[core] * (EPS + rtol) * 3 * K_ROUND * wn
    out.append(judge(key, CLS, t, res, SAFETY * trunc + rnd, "omega", judged, keep,
                     UNRESOLVED))
    return out


def _mark_unresolved(unresolved: Array, trunc: Array, deriv_mag: Array, rounding: Array,
                     core: slice) -> None:
    """Mark, in place, the core samples that the sampling does not resolve.

    Both inputs come from the history alone, so a faulty logged derivative cannot hide itself
    here: a history that varies where its logged derivative is zero is judged, and fails.  A
    sample is coarse where the estimate exceeds MAX_RELATIVE_TRUNCATION of |D7 x| and the
    rounding of the stencil (a history that is rounding noise, as a zero vector computed as a
    difference, is not unresolved); a stretch is unresolved where most of the ±COARSE_HALF
    samples around it are coarse.  A planted glitch on a few samples raises the estimate only
    over the stencil's footprint, well under half of that neighbourhood, so it is still judged
    (and fails).

    Parameters
    ----------
    unresolved : (n_core,) bool
        Updated in place.
    trunc : (n,) float64
        The history's truncation estimate, rolled over ±ROLL samples.
    deriv_mag : (n,) float64
        |D7 x|, the size of its derivative (used as scratch).
    rounding : (n,) float64
        The rounding of the stencil.
    core : slice
        The window's core.
    """
    floor = np.multiply(deriv_mag, MAX_RELATIVE_TRUNCATION, out=deriv_mag)  # (a scratch)
    coarse = trunc > np.maximum(floor, rounding, out=floor)
    if coarse.any():
        unresolved |= fdm.rolling_mean(coarse.astype(np.float64), COARSE_HALF)[core] > 0.5


def _time_origin(meta: dict[str, Any]) -> float:
    """Return the time at which a closed form's time argument is zero, s.

    ``meta["time_origin"]``, default 0: a phase ω (t − t0) is rounded to ε |ω (t − t0)|.
    """
    return read_meta(meta).time_origin
