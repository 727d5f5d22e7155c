"""Derivative checks of a log whose derivatives are smoothing-spline fits (class 4, spline form).

A robot log mapped onto the catalogue (and the file ``rotframes import`` writes of it)
holds the file's own b and R, noisy, beside derivatives taken from cubic smoothing splines of
them (its metadata declares so: ``spline_derived``).  Finite differences of noisy samples do
not judge such a log (their truncation estimate is the noise); these checks hold each pair
(X, ∂X) to the increment it implies instead, with the log's declared noise as tolerance:

    | X(t_{i+1}) − X(t_i) − h_i (Ẋ_i + Ẋ_{i+1}) / 2 |
        ≤ K_NOISE · √2 σ_X + SAFETY · h_i max|Δ²Ẋ| / 12 + rounding,

the trapezoid rule (exact for a cubic spline's ḃ_S → b̈_S, its error −h³ Ẍ'/12 otherwise);
``Ṙ Rᵀ = −[ω']×`` as the rotation between consecutive attitudes against h (ω'_i + ω'_{i+1})/2.
The derivation and σ_X of every vector: docs/checks.md, "Spline-derived logs".
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.verdicts import EPS, K_ROUND, Item, judge, skipped
from rotframes.replay.planes import Planes, norm3
from rotframes.schemas import CATALOGUE

#: the metadata key that declares the spline-derived vectors
KEY = "spline_derived"
#: the residual of an increment may reach this many (bounding) standard deviations of its
#: noise (a norm of three components: P(χ₃ > 6.5) ≈ 5e-9 a sample)
K_NOISE = 6.5
#: multiple of the trapezoid rule's error estimate an increment may reach
SAFETY = 4.0
#: why an increment is not judged
ACROSS_GAP = "the step crosses a gap between two smoothing segments (never differentiated across)"


def declared(meta: dict[str, Any]) -> bool:
    """Whether the log declares its derivatives as smoothing-spline fits (``spline_derived``)."""
    return isinstance(meta.get(KEY), dict) and isinstance(meta.get("segments"), list)


def _segment_noise(p: Planes) -> tuple[Array, Array, Array]:
    """Per sample: σ_b (m) and θ (rad), the noise of the file's b and R, and whether the step
    to the next sample lies inside one smoothing segment."""
    segs = p.meta["segments"]
    t0 = np.array([float(s["t0"]) for s in segs])
    t1 = np.array([float(s["t1"]) for s in segs])
    sb = np.array([float(np.linalg.norm(s.get("noise_b", [0.0]))) for s in segs])
    # a quaternion component's noise σ_q turns R by about 2σ_q about each axis
    th = np.array([2.0 * float(np.linalg.norm(s.get("noise_q", [0.0]))) for s in segs])
    k = np.clip(np.searchsorted(t0, p.t, "right") - 1, 0, len(segs) - 1)
    nxt = np.r_[p.t[1:], np.inf]
    inside = (p.t >= t0[k]) & (nxt <= t1[k])
    return sb[k], th[k], inside


def _noise(name: str, frame: str, p: Planes, sb: Array, th: Array, rp: Array) -> Array:
    """A bound on the noise of one vector's components, (n,): what it takes from b and R.

    In S components ḃ_S, b̈_S, ω and ω̇ are spline values (no noise); b carries σ_b, and every
    vector that holds the IMU point's r'_S = Rᵀ r' carries θ |r'| times its rates; in S'
    components (``R (x)`` with the file's R) each vector also carries θ |x|.
    """
    q = CATALOGUE[name]
    if name in ("b_S", "b_SS", "omega", "omega_dot"):
        base = np.zeros(p.n)
    else:
        w = p.mag("omega") if "omega" in p else np.zeros(p.n)
        wd = p.mag("omega_dot") if "omega_dot" in p else np.zeros(p.n)
        pos = sb + th * rp
        base = {"position": pos, "velocity": 2.0 * w * pos,
                "acceleration": 2.0 * (wd + 3.0 * w * w) * pos}.get(q.kind, pos)
    if frame == "Sp":
        base = base + th * p.mag(name)
    return base


def _increments(t: Array, x: Array, y: Array, core: slice) -> tuple[Array, Array, Array]:
    """Per core sample i: |Δx − h (y_i + y_{i+1})/2|, h, and max|Δ²y| around (3, n) rows.

    The last sample of a window with no successor uses the step before it.
    """
    n = t.shape[0]
    i = np.arange(core.start, core.stop)
    j = np.where(i + 1 < n, i, i - 1)  # the step (j, j+1)
    h = t[j + 1] - t[j]
    res = norm3(x[:, j + 1] - x[:, j] - 0.5 * h * (y[:, j] + y[:, j + 1]))
    d2 = np.zeros(n)
    if n >= 3:
        d2[1:-1] = norm3(y[:, 2:] - 2.0 * y[:, 1:-1] + y[:, :-2])
        d2[0], d2[-1] = d2[1], d2[-2]
    lo, hi = np.maximum(j - 1, 0), np.minimum(j + 2, n - 1)
    curv = np.maximum.reduce([d2[lo], d2[j], d2[np.minimum(j + 1, n - 1)], d2[hi]])
    return res, h, curv


def check(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Every derivative pair of a spline-derived log, and ``Ṙ Rᵀ = −[ω']×``, by increments.

    Parameters
    ----------
    p : Planes
        One window of a log whose metadata declares :data:`KEY`.
    t : (n_core,) float64
        Times of the window's core, s.
    keep : bool
        Keep each check's per-sample series.

    Returns
    -------
    list of Item
        One verdict of the window per check, under the keys of the finite-difference checks.
    """
    core = p.core
    if p.n < 2:
        return [skipped("d/dt of logged histories", "derivatives", "fewer than 2 samples")]
    sb, th, inside = _segment_noise(p)
    i = np.arange(core.start, core.stop)
    j = np.where(i + 1 < p.n, i, i - 1)
    judged = inside[j]
    rp = p.mag("rp") if "rp" in p else np.zeros(p.n)
    out: list[Item] = []
    for q in CATALOGUE.values():
        if q.name not in p:
            continue
        for frame, target in (("S", q.d_S), ("Sp", q.d_Sp)):
            if target is None:
                continue
            fr = "S" if frame == "S" else "S'"
            key = f"d/dt_{fr} {q.label} = {CATALOGUE[target].label}"
            if target not in p:
                out.append(skipped(key, "derivatives", f"{target} not logged", target))
                continue
            x = p.S[q.name] if frame == "S" else p.rows_Sp(q.name)
            y = p.S[target] if frame == "S" else p.rows_Sp(target)
            res, h, curv = _increments(p.t, x, y, core)
            sig = np.maximum(_noise(q.name, frame, p, sb, th, rp)[j],
                             _noise(q.name, frame, p, sb, th, rp)[j + 1])
            rnd = K_ROUND * EPS * (p.mag(q.name)[j] + p.mag(q.name)[j + 1]
                                   + h * (p.mag(target)[j] + p.mag(target)[j + 1]))
            tol = K_NOISE * np.sqrt(2.0) * sig + SAFETY * h * curv / 12.0 + rnd
            out.append(judge(key, "derivatives", t, res, tol, target, judged, keep, ACROSS_GAP))
    key = "Ṙ Rᵀ = −[ω']× (ω from the attitude)"
    if "omega" not in p:
        out.append(skipped(key, "derivatives", "omega not logged", "omega"))
        return out
    w = p.rows_Sp("omega")
    # φ = −rotvec(R_{j+1} R_jᵀ) ≈ ∫ ω' dt (R(t+h) ≈ (I − h[ω']×) R(t))
    Ra, Rb = p.R[:, :, j + 1], p.R[:, :, j]
    M = np.einsum("ack,bck->abk", Ra, Rb)
    v = 0.5 * np.stack([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])
    s = norm3(v)
    ang = np.arctan2(s, 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0))
    scale = np.where(s > 0, ang / np.where(s > 0, s, 1.0), 1.0)
    phi = -v * scale
    h = p.t[j + 1] - p.t[j]
    res = norm3(phi - 0.5 * h * (w[:, j] + w[:, j + 1]))
    d2 = np.zeros(p.n)
    if p.n >= 3:
        d2[1:-1] = norm3(w[:, 2:] - 2.0 * w[:, 1:-1] + w[:, :-2])
        d2[0], d2[-1] = d2[1], d2[-2]
    curv = np.maximum(d2[j], d2[np.minimum(j + 1, p.n - 1)])
    wm = np.maximum(p.mag("omega")[j], p.mag("omega")[j + 1])
    wdm = p.mag("omega_dot")[j] if "omega_dot" in p else np.zeros(j.shape[0])
    thj = np.maximum(th[j], th[j + 1])
    # the noise of both attitudes (and of ω' = R ω through R), the trapezoid rule, the
    # commutator term h³ |ω × ω̇| / 12 of the rotation's increment, rounding
    tol = (K_NOISE * np.sqrt(2.0) * thj * (1.0 + h * wm)
           + SAFETY * (h * curv / 12.0 + h ** 3 * wm * wdm / 12.0)
           + 3 * K_ROUND * EPS * (1.0 + h * wm))
    out.append(judge(key, "derivatives", t, res, tol, "omega", judged, keep, ACROSS_GAP))
    return out


__all__ = ["ACROSS_GAP", "K_NOISE", "KEY", "SAFETY", "check", "declared"]
