"""Consistency checks of a log (DESIGN.md "Checks", SPEC.md "Identities a log must satisfy").

Classes, each check named, each with its tolerance:

1. structure: required quantities, finite values, t strictly increasing, R orthonormal with
   det +1, schema version known;
2. bases: ``(X)' = R (X)`` for every vector logged in both bases;
3. identities: position (6.1), the G rule (2.1) on every vector with both derivatives,
   the transfer through b, the commutators, the closed forms (6.9), (7.2), (7.4), (7.6a),
   (7.6b), (7.7), (7.12), the special-case claims of the metadata (4.4), and the angular
   momenta (1.9.3), (1.9.6) or, for a rigid body, (I.2);
4. derivatives, independent of every formula: d/dt of the logged S (S') components against
   the logged ∂S (∂S') derivative, ``Ṙ Rᵀ = −[ω']×``, dω/dt = ω̇;
5. dynamics, where S is inertial and the force is logged: F = m a, m a' = F + ΣF'_fict with
   the fictitious forces of (8.1.8), and the conserved quantities the metadata declares.

Tolerances come from the data.  An identity's residual is held to ``K_ROUND · ε · Σ|terms|``
where ε is the float64 unit round-off and the sum runs over the magnitudes of every term
(|ω||r| for ω×r), so cancellation cannot hide a fault and large terms cannot raise an alarm.
A derivative's residual is held to ``SAFETY`` times the local estimate of the
finite-difference truncation error (6th- vs 4th-order stencils, see
:mod:`rotframes.replay.finite_diff`) plus the rounding of the stencil and, for integrated
motions, the accuracy the integrator was asked for (meta["integration"]["rtol"]).  Where the
sampling does not resolve the motion (the frame turns more than MAX_TURN_PER_STEP a step,
or the truncation estimate exceeds MAX_RELATIVE_TRUNCATION of the derivative over most of
a neighbourhood) the estimate means nothing: those samples are counted as not judged.

Checks stream over windows of samples (:mod:`rotframes.replay.planes`, with an overlap for
the stencils), so a log larger than memory is checked with bounded memory.  Windows are
checked ``jobs`` at a time on forked processes (on 2 cores threads reach 1.25x: the GIL
between numpy calls; processes 1.7x): an in-memory Run is inherited through the fork, a
file's windows are built by the reading process in shared-memory slots.  Where processes
cannot be forked (not Linux, a daemonic Dask worker) windows run on threads.  Either way
they are merged in order, so the report is that of one pass.
"""

from __future__ import annotations

import itertools
import math
import os
from collections import deque
from collections.abc import Iterable, Iterator, Mapping
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any

import numpy as np

from rotframes.heap import keep_freed_memory
from rotframes.kinematics import Array
from rotframes.replay import finite_diff as fdm
from rotframes.replay import identities
from rotframes.replay.expr import ExpressionError, evaluate
from rotframes.replay.identities import IDENTITIES, Terms, X
from rotframes.replay.planes import (
    COARSE_HALF,
    OVERLAP,
    ROLL,
    Layout,
    Planes,
    Window,
    fill_planes,
    layout_of,
    norm3,
    norms,
    planes_of,
    run_windows,
    windows,
)
from rotframes.replay.verdicts import (
    MAX_RELATIVE_TRUNCATION,
    MAX_TURN_PER_STEP,
    Accumulator,
    CheckResult,
    Part,
    Report,
    failed,
    judge,
    judge_worst,
    skipped,
)
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, FICTITIOUS, REQUIRED, SCHEMA_VERSION

__all__ = ["DEFAULT_WINDOW", "IDENTITIES", "OVERLAP", "CheckResult", "Report", "check_chunks",
           "check_run", "windows"]

EPS = float(np.finfo(np.float64).eps)
#: rounding operations a logged relation may accumulate (chains of ~10 flops, ×√… margin)
K_ROUND = 32.0
#: multiple of the truncation-error estimate a finite-difference residual may reach
SAFETY = 4.0
#: samples per window: 2^14 keeps the working set of a window (~40 planes) in the L2 cache
DEFAULT_WINDOW = 16_384


class Conserved:
    """A conserved quantity's value and magnitude over one window's core (judged against
    its value at the first sample of the log, so merged in order)."""

    __slots__ = ("key", "quantity", "t", "val", "mag")

    def __init__(self, key: str, quantity: str, t: Array, val: Array, mag: Array) -> None:
        self.key, self.quantity, self.t, self.val, self.mag = key, quantity, t, val, mag


Item = Part | Conserved


# -- 1. structure ----------------------------------------------------------------------------
def _structure(p: Planes, t: Array, keep: bool) -> list[Item]:
    core = p.core
    out: list[Item] = []
    key = "finite values"
    fine = np.isfinite(p.buffer[:, core].sum(axis=0)) & np.isfinite(t)
    if fine.all() and not keep:
        out.append(Part(key, "structure", samples=t.shape[0], tol=0.5, t=float(t[0])))
    else:
        bad = ~np.isfinite(t)
        first_bad = ""
        arrays = [("t", p.t[None, :]), ("R", p.buffer[0:9]), *p.S.items(),
                  *((n + " (S')", p.Sp[n]) for n in sorted(p.logged_Sp)),
                  *((k, v[None, :]) for k, v in p.scalars.items())]
        for name, rows in arrays:
            b = ~np.isfinite(rows[:, core]).all(axis=0)
            if b.any() and not first_bad:
                first_bad = name
            bad |= b
        out.append(judge(key, "structure", np.where(np.isfinite(t), t, 0.0),
                         bad.astype(float), 0.5, first_bad, keep=keep))
    lo = max(core.start - 1, 0)
    step = np.diff(p.t[lo:core.stop])
    if core.start == 0:
        step = np.r_[np.inf, step]
    out.append(judge("t strictly increasing", "structure", t, np.where(step > 0, 0.0, 1.0),
                     0.5, "t", keep=keep))
    R = p.R[..., core]
    orth = np.zeros(t.shape[0])
    for i in range(3):
        for k in range(i, 3):
            g = R[i, 0] * R[k, 0] + R[i, 1] * R[k, 1] + R[i, 2] * R[k, 2]
            if i == k:
                g -= 1.0
            np.maximum(orth, np.abs(g), out=orth)
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
           - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    out.append(judge("R orthonormal", "structure", t, orth, 64 * EPS, "R", keep=keep))
    out.append(judge("det R = +1", "structure", t, np.abs(det - 1.0), 64 * EPS, "R", keep=keep))
    return out


# -- 2. bases ----------------------------------------------------------------------------------
def _bases(p: Planes, t: Array, keep: bool) -> list[Item]:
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


# -- 3. identities -----------------------------------------------------------------------------
def _identities(p: Planes, t: Array, keep: bool) -> tuple[list[Item], dict[str, Array]]:
    """Each relation's residual against ``K_ROUND ε L``, where L is the magnitude sum of
    its terms, lifted to the largest of the relations sharing a plain term with it: a logged
    vector was computed by one of these relations and carries the rounding of *its* terms (a
    small a_S'S = a − ω×v keeps the rounding of the large a and ω×v)."""
    out: list[Item] = []
    results, lift = identities.residuals(p)
    for r in results:
        key = f"{r.equation} {r.name}"
        if r.missing:
            out.append(skipped(key, "identities", "not logged: " + ", ".join(r.missing), r.lead))
        else:
            out.append(judge(key, "identities", t, r.residual, (K_ROUND * EPS) * r.scale,
                             r.lead, keep=keep))
    return out, lift


def _special(p: Planes, t: Array, keep: bool) -> list[Item]:
    sc = str(p.meta.get("special_case") or "")
    key = "Special Case #1: ḃ_S' = b̈_S' = b̈_SS' = 0 (4.4.2), (7.13)"
    if "SC1" not in sc:
        return [skipped(key, "identities", f"the metadata claims special case {sc or 'none'}")]
    needed = ("b", "b_S", "b_Sp", "b_SS", "b_SpSp", "b_SSp", "omega", "omega_dot")
    if any(n not in p for n in needed):
        return [skipped(key, "identities", "b or its derivatives not logged")]
    q = Terms(p)
    w, wd, b, bS, bSS = q.omega, q.omega_dot, q.b, q.b_S, q.b_SS
    out: list[Item] = []
    for name, scale in (("b_Sp", bS.m + w.m * b.m),
                        ("b_SpSp", bSS.m + wd.m * b.m + 2 * w.m * bS.m + w.m * w.m * b.m),
                        ("b_SSp", bSS.m + wd.m * b.m + 3 * w.m * bS.m + 2 * w.m * w.m * b.m)):
        out.append(judge(key, "identities", t, getattr(q, name).m, K_ROUND * EPS * scale, name,
                         keep=keep))
    return out


def _momentum(p: Planes, t: Array, keep: bool) -> list[Item]:
    """The angular momenta (1.9): L' = r' × m v' about O' (1.9.6); L = r × m v about O
    (1.9.3), or for a rigid body whose body frame is S', (L)'_i = I'_i (ω)'_i in its
    principal axes (I.2), as ``meta["angular_momentum"]`` says ("r x m v", the default,
    or "I omega" with ``meta["inertia"]`` the three principal moments)."""
    kp, kL = "(1.9.6) L' = r' × m v'", "(1.9.3) L = r × m v"
    kind = str(p.meta.get("angular_momentum") or "r x m v")
    if kind == "I omega":
        kL = "(I.2) (L)'_i = I'_i (ω)'_i, principal axes of S'"
    m = p.meta.get("mass")
    if m is None:
        return [skipped(kp, "identities", "no mass in the metadata", "Lp"),
                skipped(kL, "identities", "no mass in the metadata", "L")]
    m = float(m)
    q = Terms(p)

    def r_x_mv(key: str, L: str, r: str, v: str, labels: str) -> Item:
        if not all(n in p for n in (L, r, v)):
            return skipped(key, "identities", f"{labels} not logged", L)
        rel = getattr(q, L) - m * X(getattr(q, r), getattr(q, v))
        return judge(key, "identities", t, norm3(rel.v), K_ROUND * EPS * rel.m, L, keep=keep)

    out: list[Item] = [r_x_mv(kp, "Lp", "rp", "vp_Sp", "L', r' or v'")]
    if kind == "r x m v":
        return [*out, r_x_mv(kL, "L", "r", "v_S", "L, r or v")]
    if kind != "I omega":
        return [*out, skipped(kL, "identities", f"the metadata says L is {kind!r}", "L")]
    inertia = _inertia(p.meta)
    if inertia is None or "L" not in p or "omega" not in p:
        why = "no principal moments (meta inertia)" if inertia is None else "L or ω not logged"
        return [*out, skipped(kL, "identities", why, "L")]
    core = p.core
    w = p.rows_Sp("omega")[:, core]
    res = norm3(p.rows_Sp("L")[:, core] - inertia[:, None] * w)
    scale = p.mag("L")[core] + float(np.abs(inertia).max()) * p.mag("omega")[core]
    out.append(judge(kL, "identities", t, res, 3 * K_ROUND * EPS * scale, "L", keep=keep))
    return out


def _inertia(meta: dict[str, Any]) -> Array | None:
    try:
        inertia = np.asarray(meta.get("inertia"), dtype=np.float64).reshape(3)
    except (TypeError, ValueError):
        return None
    return inertia if np.isfinite(inertia).all() else None


# -- 4. derivatives ----------------------------------------------------------------------------
def _lifted(p: Planes, lift: dict[str, Array], name: str) -> Array:
    """The rounding magnitude of a logged vector over the whole window: its own size, or
    that of the terms of the relation that computed it (from the identities)."""
    own = p.mag(name)
    top = lift.get(name)
    if top is None:
        return own
    out = own.copy()
    np.maximum(own[p.core], top, out=out[p.core])
    return out


def _derivatives(p: Planes, t: Array, lift: dict[str, Array], keep: bool) -> list[Item]:
    core = p.core
    if p.n < 7:
        return [skipped("d/dt of logged histories", "derivatives", "fewer than 7 samples")]
    st = fdm.stencils(p.t)
    rtol = _integration_rtol(p.meta)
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
    for q in CATALOGUE.values():
        if q.name not in p:
            continue
        for frame, target in (("S", q.d_S), ("Sp", q.d_Sp)):
            if target is None:
                continue
            fr = "S" if frame == "S" else "S'"
            key = f"d/dt_{fr} {CATALOGUE[q.name].label} = {CATALOGUE[target].label}"
            if target not in p:
                found.append(skipped(key, "derivatives", f"{target} not logged", target))
                continue
            hist = p.S[q.name] if frame == "S" else p.rows_Sp(q.name)
            want = p.S[target] if frame == "S" else p.rows_Sp(target)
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
                       judge(f[0], "derivatives", t, f[1], f[2], f[3], judged, keep)
                       for f in found]
    key = "Ṙ Rᵀ = −[ω']× (ω from the attitude)"
    if "omega" not in p:
        out.append(skipped(key, "derivatives", "omega not logged", "omega"))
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
    out.append(judge(key, "derivatives", t, res, SAFETY * trunc + rnd, "omega", judged, keep))
    return out


def _mark_unresolved(unresolved: Array, trunc: Array, deriv_mag: Array, rounding: Array,
                     core: slice) -> None:
    """Mark the core samples (``unresolved`` (n_core,) bool, in place) that the sampling
    does not resolve, given one history's truncation estimate and the size of its
    derivative, both from the history alone (a faulty logged derivative cannot hide itself
    here: a history that varies where its logged derivative is zero is judged, and fails).

    A sample is coarse where the estimate exceeds MAX_RELATIVE_TRUNCATION of |D7 x| and the
    rounding of the stencil (a history that is rounding noise, as a zero vector computed as
    a difference, is not unresolved); a stretch is unresolved where most of the
    ±COARSE_HALF samples around it are coarse.  A planted glitch on a few samples raises the
    estimate only over the stencil's footprint, well under half of that neighbourhood, so
    it is still judged (and fails)."""
    floor = np.multiply(deriv_mag, MAX_RELATIVE_TRUNCATION, out=deriv_mag)  # (a scratch)
    coarse = trunc > np.maximum(floor, rounding, out=floor)
    if coarse.any():
        unresolved |= fdm.rolling_mean(coarse.astype(np.float64), COARSE_HALF)[core] > 0.5


# -- 5. dynamics -------------------------------------------------------------------------------
def _dynamics(p: Planes, t: Array, keep: bool) -> list[Item]:
    meta = p.meta
    m = meta.get("mass")
    inertial = bool(meta.get("inertial"))
    rtol = _integration_rtol(meta)
    k = K_ROUND * (EPS + rtol)
    k1 = "F = m a (S inertial)"
    k2 = "m a' = F + F_frame + F_centrifugal + F_coriolis + F_euler (8.1.8)"
    k3 = "fictitious forces (8.1.8) from the frame motion"
    out: list[Item] = []
    if not inertial or "F" not in p or m is None:
        why = ("the metadata does not say S is inertial" if not inertial
               else "no real force F logged" if "F" not in p else "no mass")
        out += [skipped(k1, "dynamics", why, "F"), skipped(k2, "dynamics", why, "ap_SpSp"),
                skipped(k3, "dynamics", why)]
    else:
        m = float(m)
        q = Terms(p)
        # a's rounding is that of the terms it is made of (7.6a), not of its own size
        a_mag = (q.ap_SpSp + X(q.omega_dot, q.rp) + 2.0 * X(q.omega, q.vp_Sp)
                 + X(q.omega, X(q.omega, q.rp)) + q.b_SS).m
        r = q.F - m * q.a_SS
        out.append(judge(k1, "dynamics", t, norm3(r.v), k * (r.m + m * a_mag), "F", keep=keep))
        if all(n in p for n in FICTITIOUS):
            tot = q.F + q.F_frame + q.F_centrifugal + q.F_coriolis + q.F_euler
            r = m * q.ap_SpSp - tot
            out.append(judge(k2, "dynamics", t, norm3(r.v), k * r.m, "ap_SpSp", keep=keep))
            for name, rel in (
                    ("F_frame", q.F_frame + m * q.b_SS),
                    ("F_centrifugal", q.F_centrifugal + m * X(q.omega, X(q.omega, q.rp))),
                    ("F_coriolis", q.F_coriolis + 2.0 * m * X(q.omega, q.vp_Sp)),
                    ("F_euler", q.F_euler + m * X(q.omega_dot, q.rp))):
                out.append(judge(k3, "dynamics", t, norm3(rel.v), K_ROUND * EPS * rel.m, name,
                                 keep=keep))
        else:
            out += [skipped(k2, "dynamics", "fictitious forces not logged", "ap_SpSp"),
                    skipped(k3, "dynamics", "fictitious forces not logged")]
    conserved = meta.get("conserved") or {}
    if not conserved:
        out.append(skipped("conserved quantities", "dynamics", "none declared in the metadata"))
        return out
    names = _ExprNames(p)
    for qname, expr in conserved.items():
        try:
            val, mag = evaluate(str(expr), names)
        except ExpressionError as exc:  # the metadata promises what the log cannot show
            out.append(failed(f"conserved {qname} = {expr}", "dynamics", str(exc), qname))
            continue
        key = f"conserved {qname} = {expr}"
        try:
            val = np.broadcast_to(np.asarray(val, dtype=float), t.shape)
            mag = np.broadcast_to(np.asarray(mag, dtype=float), t.shape)
        except (ValueError, TypeError):
            out.append(failed(key, "dynamics", f"gives shape {np.shape(val)}, not one value "
                              "per sample", qname))
            continue
        if not (np.isfinite(val).all() and np.isfinite(mag).all()):
            i = int(np.flatnonzero(~(np.isfinite(val) & np.isfinite(mag)))[0])
            out.append(failed(key, "dynamics", f"not finite at t = {t[i]:.6g} s", qname))
            continue
        out.append(Conserved(key, qname, t, val, mag))
    return out


class _ExprNames(Mapping[str, Any]):
    """The names an expression may use, built on demand from a window's core (a name the
    expression does not use costs nothing)."""

    def __init__(self, p: Planes) -> None:
        self._p = p
        self._fixed: dict[str, Any] = {"pi": math.pi}
        for key, v in (p.meta.get("params") or {}).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                self._fixed[key] = float(v)
        if p.meta.get("mass") is not None:
            self._fixed["m"] = float(p.meta["mass"])

    def _value(self, key: str) -> Any:
        p = self._p
        if key in self._fixed:
            return self._fixed[key]
        if key == "R":
            return p.R_samples()
        if key in p.S:
            return p.as_samples(key)
        if key.startswith("Sp_") and key[3:] in p.S:
            return p.as_samples(key[3:], "Sp")
        if key in p.scalars:
            return p.scalars[key][p.core]
        raise KeyError(key)

    def __getitem__(self, key: str) -> Any:
        return self._value(key)

    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str):
            return False
        return (key in self._fixed or key == "R" or key in self._p.S
                or (key.startswith("Sp_") and key[3:] in self._p.S) or key in self._p.scalars)

    def __iter__(self) -> Iterator[str]:
        p = self._p
        yield from self._fixed
        yield "R"
        yield from p.S
        yield from ("Sp_" + n for n in p.S)
        yield from p.scalars

    def __len__(self) -> int:
        return sum(1 for _ in self)


def _integration_rtol(meta: dict[str, Any]) -> float:
    integ = meta.get("integration") or {}
    try:
        return float(integ.get("rtol", 0.0))
    except (TypeError, ValueError):
        return 0.0


def _time_origin(meta: dict[str, Any]) -> float:
    """The time at which a closed form's time argument is zero (``meta["time_origin"]``,
    default 0): a phase ω (t − t0) is rounded to ε |ω (t − t0)|."""
    try:
        t0 = float(meta.get("time_origin", 0.0))
    except (TypeError, ValueError):
        return 0.0
    return t0 if math.isfinite(t0) else 0.0


def _integration_steps(meta: dict[str, Any], fallback: int) -> float:
    """Integrator steps over which local errors of a conserved quantity may add up."""
    integ = meta.get("integration") or {}
    try:
        return max(1.0, float(integ["steps"]))
    except (KeyError, TypeError, ValueError):
        return max(1.0, math.sqrt(max(fallback, 1)) * 10)


# -- one window, and the whole log ---------------------------------------------------------------
def check_window(w: Window, keep: bool = False) -> tuple[int, list[Item]]:
    """Every check over one window's core: (samples judged, the items in report order)."""
    return check_planes(w.planes(), keep)


def check_planes(p: Planes, keep: bool = False) -> tuple[int, list[Item]]:
    """Every check over the core of one window's planes."""
    t = p.t[p.core]
    items: list[Item] = []
    items += _structure(p, t, keep)
    items += _bases(p, t, keep)
    found, lift = _identities(p, t, keep)
    items += found
    items += _special(p, t, keep)
    items += _momentum(p, t, keep)
    items += _derivatives(p, t, lift, keep)
    items += _dynamics(p, t, keep)
    return int(t.shape[0]), items


class Checker:
    """Merges the windows of one log, in order, into its report."""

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
        """The checks made once, from the first window's run."""
        self.meta = run.meta
        missing = [n for n in REQUIRED if n not in run]
        a = self._a("required quantities", "structure")
        if missing:
            a.res.status, a.res.detail = "fail", "missing: " + ", ".join(missing)
            a.res.failures = len(missing)
        a.res.samples = len(REQUIRED)
        sv = run.meta.get("schema_version")
        a = self._a("schema version", "structure")
        if sv is None:
            a.res.status, a.res.detail = "skip", "no schema_version in the metadata"
        elif sv != SCHEMA_VERSION:
            a.res.status, a.res.detail = "fail", f"schema_version {sv!r}, known: {SCHEMA_VERSION}"
            a.res.failures = 1

    def merge(self, n: int, items: list[Item]) -> None:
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
        v0, m0 = self.q0[c.quantity]
        n_int = _integration_steps(self.meta, self.n)
        tol = K_ROUND * (EPS + _integration_rtol(self.meta) * n_int) * (c.mag + m0)
        self._a(c.key, "dynamics", c.quantity).merge(
            judge(c.key, "dynamics", c.t, np.abs(c.val - v0), tol, c.quantity, keep=self.keep))

    def report(self) -> Report:
        res = Report(self.source, self.n, [a.finish() for a in self.acc.values()])
        if self.keep:
            for key, a in self.acc.items():
                if a.series:
                    cols = zip(*a.series, strict=True)
                    res.residuals[key] = tuple(np.concatenate(c) for c in cols)
        return res


def default_jobs() -> int:
    """Windows checked at once: the cores this process may use, at most 4."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    return max(1, min(4, cores))


def check_windows(wins: Iterable[Window], source: str, keep_residuals: bool = False,
                  jobs: int | None = None) -> Report:
    """Check a log given as windows, ``jobs`` at a time (the report is that of one pass in
    order): on forked processes where the platform allows it (each window's planes are
    built in shared memory, so nothing large is pickled), else on threads.  At most
    ``jobs + 2`` windows are held at a time."""
    keep_freed_memory()
    jobs = default_jobs() if jobs is None else max(1, int(jobs))
    if jobs > 1 and _fork_available() and hasattr(os, "memfd_create"):
        return _check_windows_forked(wins, source, keep_residuals, jobs)
    return _check_windows_threads(wins, source, keep_residuals, jobs)


def _check_windows_threads(wins: Iterable[Window], source: str, keep_residuals: bool,
                           jobs: int) -> Report:
    checker = Checker(source, keep_residuals)
    it = iter(wins)
    first = next(it, None)
    if first is None:
        return checker.report()
    checker.start(first.pieces[0][0])
    if jobs == 1:
        checker.merge(*check_window(first, keep_residuals))
        for w in it:
            checker.merge(*check_window(w, keep_residuals))
        return checker.report()
    with ThreadPoolExecutor(max_workers=jobs, thread_name_prefix="rotframes-check") as pool:
        pending: deque[Future[tuple[int, list[Item]]]] = deque()
        pending.append(pool.submit(check_window, first, keep_residuals))
        for w in it:
            pending.append(pool.submit(check_window, w, keep_residuals))
            if len(pending) > jobs:
                checker.merge(*pending.popleft().result())
        while pending:
            checker.merge(*pending.popleft().result())
    return checker.report()


# -- an in-memory Run on forked processes ----------------------------------------------------
#: the Run the forked workers check: inherited copy-on-write at the fork, never pickled
_FORKED_RUN: Run | None = None
#: fewer windows than this are not worth starting processes for
MIN_FORK_WINDOWS = 4


def _fork_available() -> bool:
    """Forked workers need Linux's fork (macOS offers it but its system libraries are not
    fork-safe) and a parent that may have children (a Dask worker is a daemonic process: it
    checks on threads instead)."""
    import multiprocessing as mp
    import sys

    return (sys.platform.startswith("linux") and "fork" in mp.get_all_start_methods()
            and not mp.current_process().daemon)


def _check_span(span: tuple[int, int, int, int, bool]) -> tuple[int, list[Item]]:
    lo, hi, c0, c1, keep = span
    assert _FORKED_RUN is not None
    return check_window(Window([(_FORKED_RUN, lo, hi)], slice(c0, c1)), keep)


def _check_forked(run: Run, wins: list[Window], source: str, keep: bool, jobs: int) -> Report:
    """The windows of an in-memory Run on ``jobs`` forked processes, merged in order.

    Threads share the GIL between numpy calls: on 2 cores they reach 1.25x, processes 1.7x
    (measured, 10^6 steps).  Each worker sees the Run through the fork (copy-on-write) and
    sends back only the per-window verdicts."""
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    global _FORKED_RUN
    checker = Checker(source, keep)
    checker.start(run)
    spans = [(w.pieces[0][1], w.pieces[0][2], w.core.start, w.core.stop, keep) for w in wins]
    _FORKED_RUN = run
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as pool:
            for n, items in pool.map(_check_span, spans):
                checker.merge(n, items)
    finally:
        _FORKED_RUN = None
    return checker.report()


# -- a stream of windows on forked processes ---------------------------------------------------
#: the slots' memory files, created before the workers fork (so they inherit them)
_SLOT_FDS: list[int] = []
#: a worker's mappings of the slots: slot -> (size, mmap)
_MAPPED: dict[int, tuple[int, Any]] = {}


def _slot_arrays(mm: Any, rows: int, n: int) -> tuple[Array, Array]:
    """The (rows, n) planes and the (n,) times of a window at the start of a slot."""
    buf = np.ndarray((rows, n), dtype=np.float64, buffer=mm)
    t = np.ndarray((n,), dtype=np.float64, buffer=mm, offset=rows * n * 8)
    return buf, t


def _check_slot(task: tuple[int, int, int, int, int, int, Layout, dict[str, Any], bool]
                ) -> tuple[int, list[Item]]:
    """In a worker: check the window whose planes the parent built in slot ``k``."""
    import mmap

    k, size, rows, n, c0, c1, lay, meta, keep = task
    have = _MAPPED.get(k)
    if have is None or have[0] != size:
        _MAPPED[k] = have = (size, mmap.mmap(_SLOT_FDS[k], size))
    buf, t = _slot_arrays(have[1], rows, n)
    # the items go back pickled: copies, so the slot may be reused at once
    return check_planes(planes_of(buf, t, lay, meta, slice(c0, c1)), keep)


def _check_windows_forked(wins: Iterable[Window], source: str, keep: bool, jobs: int
                          ) -> Report:
    """The windows of a stream (a file being read) on ``jobs`` forked processes.

    ``jobs + 2`` slots are anonymous memory files (``memfd_create``: no name, nothing in
    /dev/shm, whose size a container may cap, and gone with the last process that holds
    them, even a killed one).  The workers are forked first, inheriting the slots, while
    this process has one thread (the reader starts its prefetch thread later).  The parent
    reads, sizes the slots from the first window, and builds each window's planes straight
    into a free slot (the copy it makes anyway); a worker checks the slot and sends back
    only the verdicts.  A window larger than a slot is checked in the parent."""
    import mmap
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    global _SLOT_FDS
    checker = Checker(source, keep)
    fds = [os.memfd_create(f"rotframes-window-{k}") for k in range(jobs + 2)]
    maps: list[Any] = []
    try:
        _SLOT_FDS = fds
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as pool:
            pool.submit(int).result()  # fork every worker now, with the slots, one thread
            it = iter(wins)
            first = next(it, None)
            if first is None:
                return checker.report()
            run0 = first.pieces[0][0]
            checker.start(run0)
            lay, meta = layout_of(run0), run0.meta
            cap = first.n + 4 * OVERLAP
            size = (lay.rows + 1) * cap * 8
            for fd in fds:
                os.ftruncate(fd, size)
                maps.append(mmap.mmap(fd, size))
            free = list(range(len(fds)))
            pending: deque[tuple[int, Future[tuple[int, list[Item]]]]] = deque()

            def drain_one() -> None:
                slot, fut = pending.popleft()
                checker.merge(*fut.result())
                free.append(slot)

            for w in itertools.chain([first], it):
                n = w.n
                if n > cap:  # an unusually long window: checked here, in order
                    while pending:
                        drain_one()
                    checker.merge(*check_window(w, keep))
                    continue
                if not free:
                    drain_one()
                k = free.pop()
                buf, t = _slot_arrays(maps[k], lay.rows, n)
                fill_planes(w.pieces, lay, buf, t)
                del buf, t
                pending.append((k, pool.submit(_check_slot, (k, size, lay.rows, n,
                                                             w.core.start, w.core.stop, lay,
                                                             meta, keep))))
            while pending:
                drain_one()
    finally:
        _SLOT_FDS = []
        for mm in maps:
            try:
                mm.close()
            except BufferError:  # a view still alive (an error mid-window): the GC frees it
                pass
        for fd in fds:
            os.close(fd)
    return checker.report()


def check_chunks(chunks: Iterable[Run], source: str, keep_residuals: bool = False,
                 jobs: int | None = None) -> Report:
    """Check a log given as consecutive chunks of samples, ``jobs`` windows at a time."""
    return check_windows(windows(chunks), source, keep_residuals, jobs)


def check_run(run: Run, source: str = "<run>", *, window: int | None = None,
              keep_residuals: bool = False, jobs: int | None = None) -> Report:
    """Check an in-memory Run in windows of ``window`` samples, ``jobs`` at once: on forked
    worker processes when the platform allows it and the run has enough windows, else on
    threads."""
    keep_freed_memory()
    wins = list(run_windows(run, window or DEFAULT_WINDOW))
    jobs = default_jobs() if jobs is None else max(1, int(jobs))
    if jobs > 1 and len(wins) >= MIN_FORK_WINDOWS and _fork_available():
        return _check_forked(run, wins, source, keep_residuals, jobs)
    return _check_windows_threads(iter(wins), source, keep_residuals, jobs)
