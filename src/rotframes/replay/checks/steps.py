"""Derivative checks of a fixed-step simulator's log by its integrator's own step relation.

A log that declares how it was integrated (``meta["integration"]["step"]``, see
:func:`declared`) is judged by the discrete relation between consecutive samples that the
integrator satisfies, instead of finite differences (docs/checks.md, "Step relations").  For
semi-implicit (symplectic) Euler, MuJoCo's ``Euler``, ``implicit`` and ``implicitfast``, with
h the timestep, a sample the state before its step and the accelerations those the step used:

- a velocity-type history X (ω, ḃ_S, v, ...) with ∂S X = Z:  X_{k+1} = X_k + h Z_k   (S.1)
- a position-type history X (b, r, r') with ∂S X = Z:        X_{k+1} = X_k + h Z_{k+1} (S.2)
- the attitude: R_{k+1} = exp(−h [ω'_{k+1}]×) R_k, ω' in the body's axes          (S.3)

RK4 (MuJoCo's ``RK4``): (S.1) with Z the step's mean acceleration (the B-weighted stages), and
positions only to order, X_{k+1} − X_k = h (Z_k + Z_{k+1})/2 + h² (a₁ − a₄)/12 (S.4).
Velocity Verlet: X_{k+1} = X_k + h Z_k + h²/2 A_k for positions, (S.1) with the trapezoid
(Z_k + Z_{k+1})/2 for velocities.

A pair of an S' derivative, ∂S' X = Y, is judged as ∂S X = Y + ω × X (the Commutation Theorem
(1.11.1)), so each relation is held in S components.  The histories the log declares exact
(``"exact"``: the integrator's own state, e.g. the free root body's b, ḃ_S, ω and R) are held
to rounding; every other relation holds to the integrator's order only (a point that is a
nonlinear function of the joint coordinates, a site on a rotating body, a product such as
ḃ_S' = ḃ_S − ω × b) and is held to the remainder bound :data:`SAFETY` · h · (max |ΔZ| over the
neighbouring steps + h/2 max |A|) derived in docs/checks.md.  A failing relation names the
mistake that fits it (the acceleration without gravity, a vector one step off).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.pairs import CLS, derivative_pairs
from rotframes.replay.checks.structure import CLS as STRUCTURE
from rotframes.replay.checks.verdicts import EPS, K_ROUND, Item, Part, judge, skipped
from rotframes.replay.planes import Planes, cross3, norm3

#: the step methods a log may declare (lower case), and the name each is reported under
METHODS = {"semi-implicit euler": "semi-implicit Euler", "euler": "semi-implicit Euler",
           "implicit": "semi-implicit Euler", "implicitfast": "semi-implicit Euler",
           "symplectic euler": "semi-implicit Euler", "rk4": "RK4",
           "velocity verlet": "velocity Verlet", "none": "none"}
#: multiple of the remainder bound an order relation's residual may reach
SAFETY = 4.0
#: histories whose derivative is a velocity (position-type, (S.2)); their S accelerations
POSITIONS = {"b": "b_SS", "r": "a_SS", "rp": "ap_SS"}
#: the particle's histories (a point of a joint chain: the lever r')
POINT = ("r", "rp", "v_S", "v_Sp", "vp_S", "vp_Sp")
#: velocity-type histories whose derivative carries gravity (an absolute acceleration)
ABSOLUTE = ("b_S", "b_Sp", "v_S", "v_Sp")
#: a better-fitting alternative is named when it fits this many times better
BETTER = 10.0


@dataclass(frozen=True)
class Step:
    """A log's declared integration step.

    Attributes
    ----------
    method : "semi-implicit Euler", "RK4", "velocity Verlet" or "none".
    h : the timestep, s.
    exact : the histories (and "R") the step relation holds for to rounding.
    gravity : (3,) the gravity of S (for naming an acceleration without it), or None.
    start : the time of the first sample's state, or None.
    rate : the scalar series that bounds the turning rate of every lever (rad/s), or "".
    rate_dot : the one that bounds their angular accelerations (rad/s²), or "".
    """

    method: str
    h: float
    exact: frozenset[str]
    gravity: Array | None = None
    start: float | None = None
    rate: str = ""
    rate_dot: str = ""


def declared(meta: Mapping[str, Any]) -> Step | None:
    """The log's declared step (``meta["integration"]["step"]``), or None.

    The declaration is ``{"method": "semi-implicit Euler" | "RK4" | "velocity Verlet" | "none",
    "timestep": h, "exact": [names], "start": t0, ...}``; free text keys (``"sample"``,
    ``"accelerations"``) say what each recorded quantity is at a sample.  A declaration of
    the wrong form, or of method ``none``, reads as None (the finite-difference checks).
    """
    integ = meta.get("integration") if isinstance(meta, Mapping) else None
    st = integ.get("step") if isinstance(integ, Mapping) else None
    if not isinstance(st, Mapping):
        return None
    method = METHODS.get(str(st.get("method", "")).strip().lower())
    h = st.get("timestep")
    if method in (None, "none") or isinstance(h, bool) or not isinstance(h, (int, float)):
        return None
    if not (np.isfinite(h) and h > 0):
        return None
    exact = st.get("exact", [])
    exact = frozenset(str(x) for x in exact) if isinstance(exact, list) else frozenset()
    g = meta.get("gravity")
    grav = (np.asarray(g, dtype=np.float64) if isinstance(g, list) and len(g) == 3
            and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in g)
            else None)
    t0 = st.get("start")
    start = (float(t0) if isinstance(t0, (int, float)) and not isinstance(t0, bool)
             and np.isfinite(t0) else None)
    rate, rate_dot = st.get("rate"), st.get("rate_dot")
    return Step(method, float(h), exact, grav, start, rate if isinstance(rate, str) else "",
                rate_dot if isinstance(rate_dot, str) else "")


def _nbhd(x: Array) -> Array:
    """max of x over k−1, k, k+1 (edges padded), (n,) float64."""
    if x.size < 2:
        return x.copy()
    out = x.copy()
    np.maximum(out[1:], x[:-1], out=out[1:])
    np.maximum(out[:-1], x[1:], out=out[:-1])
    return out


def _rms(e: Array) -> float:
    return float(np.sqrt(np.mean(np.sum(e * e, axis=0)))) if e.size else 0.0


def _relation(step: Step, pos: bool, X: Array, Z: Array, A: Array | None) -> Array:
    """The residual planes (3, n−1) of the step relation between samples k and k+1."""
    h = step.h
    dX = X[:, 1:] - X[:, :-1]
    if step.method == "semi-implicit Euler":
        return dX - h * (Z[:, 1:] if pos else Z[:, :-1])
    if step.method == "RK4":
        return dX - (0.5 * h * (Z[:, :-1] + Z[:, 1:]) if pos else h * Z[:, :-1])
    # velocity Verlet
    if pos:
        e = dX - h * Z[:, :-1]
        if A is not None:
            e -= 0.5 * h * h * A[:, :-1]
        return e
    return dX - 0.5 * h * (Z[:, :-1] + Z[:, 1:])


def _alternatives(step: Step, pos: bool, name: str, X: Array, Z: Array,
                  A: Array | None) -> list[tuple[str, Array]]:
    """The residuals of the usual mistakes, (3, n−1) each, named."""
    h = step.h
    dX = X[:, 1:] - X[:, :-1]
    out: list[tuple[str, Array]] = []
    late = np.concatenate([Z[:, 2:], Z[:, -1:]], axis=1)  # Z_{k+2}
    early = np.concatenate([Z[:, :1], Z[:, :-2]], axis=1) if Z.shape[1] > 2 else Z[:, :-1]
    if pos:
        out.append(("the derivative one step behind the history (Z_k for Z_{k+1}: a velocity "
                    "of the state before the step with the position after it)",
                    dX - h * Z[:, :-1]))
        out.append(("the derivative one step ahead of the history (Z_{k+2} for Z_{k+1})",
                    dX - h * late))
    else:
        out.append(("the derivative one step ahead of the history (Z_{k+1} for Z_k: the "
                    "acceleration of the next step)", dX - h * Z[:, 1:]))
        out.append(("the derivative one step behind the history (Z_{k−1} for Z_k)",
                    dX - h * early))
        if name in ABSOLUTE and step.gravity is not None and np.any(step.gravity):
            g = step.gravity[:, None]
            out.append(("the acceleration without gravity (a − g logged for a)",
                        _relation(step, pos, X, Z + g, A)))
    return out


def _z(p: Planes, q: str, frame: str, target: str,
       mag: Callable[[str], Array]) -> tuple[Array, Array, Array]:
    """The history X and ∂S X from the logged target, S components (ω's S' pair: S'
    components, where ∂S' ω = ω̇ is exact), and the rounding scale of Z (n,)."""
    Y = p.S[target]
    if frame == "S":
        return p.S[q], Y, mag(target)
    if q == "omega":
        return p.rows_Sp(q), p.rows_Sp(target), mag(target)
    w, X = p.S["omega"], p.S[q]
    return X, Y + cross3(w, X), mag(target) + p.mag("omega") * mag(q)


def check(p: Planes, t: Array, step: Step, keep: bool,
          mag: Callable[[str], Array] | None = None) -> list[Item]:
    """Every derivative pair and the attitude by the declared step relation.

    Parameters
    ----------
    p : Planes
        One window of the log.
    t : (n_core,) float64
        Times of the core, s.
    step : Step
        The declared step.
    keep : bool
        Keep the per-sample series.
    mag : callable, optional
        The rounding magnitude of a logged vector over the window, (n,) (its own size, or
        that of the terms of the relation that computed it); default |x|.

    Returns
    -------
    list of Item
        One Part per relation (the check keys of the finite-difference checks), then the
        attitude's (S.3) and the stamps against the timestep.
    """
    core = p.core
    last = p.n - 1  # the last sample of the window has no successor within it
    ks = np.arange(core.start, min(core.stop, last))  # samples k judged (k, k+1)
    tk = p.t[ks]
    out: list[Item] = []
    if p.n < 2 or ks.size == 0:
        return [skipped("d/dt of logged histories", CLS, "fewer than 2 samples")]
    h = step.h
    mag = mag or p.mag
    for pair in derivative_pairs(p):
        if isinstance(pair, Part):
            out.append(pair)
            continue
        key, q, frame, target, _, _ = pair
        if frame == "Sp" and "omega" not in p:
            out.append(skipped(key, CLS, "omega not logged (∂S' X = ∂S X − ω × X)", target))
            continue
        pos = q.name in POSITIONS
        X, Z, zmag = _z(p, q.name, frame, target, mag)
        A = p.S[POSITIONS[q.name]] if pos and POSITIONS[q.name] in p else None
        e = _relation(step, pos, X, Z, A)
        res = norm3(e)[ks]
        xm = mag(q.name)
        rnd = K_ROUND * EPS * (xm[:-1] + xm[1:] + h * (zmag[:-1] + zmag[1:]))
        if A is not None:
            rnd = rnd + K_ROUND * EPS * h * h * mag(POSITIONS[q.name])[:-1]
        rnd = rnd[ks]
        # RK4 turns the body by its mean rate, not ω'_(k+1): ω's S components only to order
        exact = q.name in step.exact and not (step.method == "RK4" and (
            pos or (q.name == "omega" and frame == "S")))
        if exact:
            tol = rnd
            label = f"{key} (step relation of {step.method}, exact)"
        else:
            dz = norm3(Z[:, 1:] - Z[:, :-1])
            bound = _nbhd(dz)
            if A is not None:
                bound = bound + 0.5 * h * _nbhd(p.mag(POSITIONS[q.name])[:-1])
            # the discrete product rule: a history carried by a turning frame or joint chain
            # steps by the chord of the turn, h² Ω |Z| off the tangent (Ω: |ω| + |v'|/|r'|)
            Om = _rate(p, step)
            bound = bound + h * _nbhd((Om * norm3(Z))[:-1])
            if q.name in POINT and "rp" in p:
                # a joint chain: the lever L = |r'| turns at Ω ≤ Σ|θ̇|: a position steps by
                # the chord, h²/2 Ω² L off; a velocity by the change of the chain's
                # centripetal terms over the step, 2 h² Ω Ω̇ L (Ω̇ ≤ Σ|θ̈|, not the point's)
                L = p.mag("rp")
                if pos:
                    bound = bound + 0.5 * h * _nbhd((Om * Om * L)[:-1])
                elif step.rate_dot and step.rate_dot in p.scalars:
                    bound = bound + 2 * h * _nbhd((Om * np.abs(p.scalars[step.rate_dot])
                                                   * L)[:-1])
            tol = SAFETY * h * bound[ks] + rnd
            label = f"{key} (step relation of {step.method}, to its order)"
        part = judge(key, CLS, tk, res, tol, target, None, keep)
        part.note = _name_mistake(step, pos, q.name, X, Z, A, e, ks, part, label)
        out.append(part)
    out.append(_attitude(p, step, ks, tk, keep))
    out.append(_stamps(p, step, keep))
    return out


def _rate(p: Planes, step: Step) -> Array:
    """Ω, (n,): the declared bound of every lever's turning rate (``"rate"``, a scalar series:
    Σ|θ̇| of a joint chain) where the log has one, else the frame's |ω| plus the particle's
    rates about O' in S', |v'| / |r'| and √(|a'| / |r'|) (a joint turning at θ̇ gives the
    point a centripetal θ̇² |r'| even where the joints' velocities cancel in v')."""
    if step.rate and step.rate in p.scalars:
        return np.abs(p.scalars[step.rate]) + (p.mag("omega") if "omega" in p else 0.0)
    w = p.mag("omega").copy() if "omega" in p else np.zeros(p.n)
    if "vp_Sp" in p and "rp" in p and "ap_SpSp" in p:
        rp = p.mag("rp")
        with np.errstate(divide="ignore", invalid="ignore"):
            w += np.where(rp > 0, p.mag("vp_Sp") / rp, 0.0)
            w += np.where(rp > 0, np.sqrt(p.mag("ap_SpSp") / rp), 0.0)
    return w


def _name_mistake(step: Step, pos: bool, name: str, X: Array, Z: Array, A: Array | None,
                  e: Array, ks: Array, part: Part, label: str) -> str:
    """The line's detail: the relation judged, and the mistake that fits a failing one."""
    if not part.failures:
        return label
    claimed = _rms(e[:, ks])
    best = min(((why, _rms(r[:, ks])) for why, r in _alternatives(step, pos, name, X, Z, A)),
               key=lambda x: x[1], default=None)
    if best is not None and best[1] * BETTER < claimed:
        return (f"{label}: fits {best[0]} — rms {best[1]:.3g} against {claimed:.3g} as "
                "declared")
    return label


def _rotvec_Sp(p: Planes) -> Array:
    """w_k with R_{k+1} = exp(−h [w_k]×) R_k times h, (3, n−1): −vee(log(R_{k+1} R_kᵀ))."""
    R = p.R
    A, B = R[:, :, 1:], R[:, :, :-1]
    M = np.einsum("ijn,kjn->ikn", A, B)  # R_{k+1} R_kᵀ
    v = 0.5 * np.stack([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    s = norm3(v)
    c = 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)
    th = np.arctan2(s, c)
    with np.errstate(divide="ignore", invalid="ignore"):
        f = np.where(s > 1e-300, th / s, 1.0)
    return -v * f


def _attitude(p: Planes, step: Step, ks: Array, tk: Array, keep: bool) -> Part:
    key = "Ṙ Rᵀ = −[ω']× (ω from the attitude)"
    if "omega" not in p:
        return skipped(key, CLS, "omega not logged", "omega")
    h = step.h
    w = _rotvec_Sp(p) / h
    wp = p.rows_Sp("omega")
    exact = "R" in step.exact and step.method == "semi-implicit Euler"
    if step.method == "semi-implicit Euler":
        e = w - wp[:, 1:]
    else:  # RK4 and velocity Verlet: the mean body rate over the step, to order
        e = w - 0.5 * (wp[:, :-1] + wp[:, 1:])
    res = norm3(e)[ks]
    wm = p.mag("omega")
    rnd = (K_ROUND * EPS * (3.0 / h + wm[1:] + wm[:-1]))[ks]
    if exact:
        tol, label = rnd, f"{key} (R_(k+1) = exp(−h[ω'_(k+1)]×) R_k, exact)"
    else:
        bound = _nbhd(norm3(wp[:, 1:] - wp[:, :-1]))
        tol = SAFETY * bound[ks] + rnd
        label = f"{key} (exponential map over the step, to {step.method}'s order)"
    part = judge(key, CLS, tk, res, tol, "omega", None, keep)
    if part.failures:
        alt = norm3(w - wp[:, :-1])[ks]
        if exact and _rms(alt[None]) * BETTER < _rms(res[None]):
            label += ": fits ω' of the state before the step (ω'_k for ω'_(k+1))"
    part.note = label
    return part


def _stamps(p: Planes, step: Step, keep: bool) -> Part:
    """The stamps step by the declared timestep (to the nanosecond of integer stamps), and the
    first sample is at the declared start."""
    key = "stamps step by the declared timestep"
    core = p.core
    ks = np.arange(core.start, min(core.stop, p.n - 1))
    dt = np.diff(p.t)[ks] if ks.size else np.zeros(0)
    tol = 1e-9 + 4 * EPS * np.abs(p.t[ks + 1]) if ks.size else np.zeros(0)
    part = judge(key, STRUCTURE, p.t[ks], np.abs(dt - step.h), tol, "t", None, keep)
    note = f"t_(k+1) − t_k = h = {step.h:.9g} s"
    if step.start is not None and core.start == 0:
        off = float(p.t[0] - step.start)
        if abs(off) > 1e-9 + 4 * EPS * abs(step.start):
            part.failures += 1
            part.samples = max(part.samples, 1)
            steps_off = off / step.h
            part.ratio = max(part.ratio, abs(off) / 1e-9)
            part.worst, part.tol, part.t = abs(off), 1e-9, float(p.t[0])
            note = (f"the first sample is stamped {p.t[0]:.9g} s, the state at "
                    f"{step.start:.9g} s: the vectors are {steps_off:.3g} steps off their "
                    "stamps (a MuJoCo log stamped with data.time after mj_step, whose xpos, "
                    "xmat and cvel are of the state before it)")
    part.note = note
    return part


__all__ = ["METHODS", "SAFETY", "Step", "check", "declared"]
