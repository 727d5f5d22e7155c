"""The values of a declared story line (:class:`rotframes.display.declarations.Line`).

Vectors in S or S' components, their sizes, polar angles and azimuths, the scalars as angles
(wrapped, unwrapped, mod π), the swing plane of a pendulum, the line of apsides of an orbit and
the terms of (7.6a); unwrapped angles continue from block to block through ``state``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from rotframes.display.declarations import declared
from rotframes.display.logs import residual, stream_rms
from rotframes.display.series import magnitude
from rotframes.kinematics import Array, acceleration_split
from rotframes.run import Run


def _swing_plane(rp: Array, t: Array, period: float) -> Array:
    """Azimuth of the swing plane from north toward east, (M,) rad, unwrapped.

    The principal axis of the horizontal positions (x north, y east) over half a swing period
    (one sweep from side to side) around each sample (running sums; a swing plane is a line, so
    the angle is taken mod π). Within half a period of the ends the window is cut short.
    """
    x, y = rp[:, 0], rp[:, 1]
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    half = max(1, int(round(0.25 * period / dt))) if dt > 0 else 1
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)

    def window_sum(v: Array) -> Array:
        c = np.concatenate([[0.0], np.cumsum(v)])
        return c[hi] - c[lo]

    cnt = (hi - lo).astype(np.float64)
    mx, my = window_sum(x) / cnt, window_sum(y) / cnt
    sxx = window_sum(x * x) / cnt - mx * mx
    syy = window_sum(y * y) / cnt - my * my
    sxy = window_sum(x * y) / cnt - mx * my
    psi2 = np.unwrap(np.arctan2(2.0 * sxy, sxx - syy))
    return 0.5 * psi2


def _apsis_axis(r: Array, t: Array) -> Array | None:
    """Azimuth of the line of apsides of a path's x, y components, (M,) rad, unwrapped.

    The apsides are the local maxima of x² + y², each refined to the vertex of the parabola
    through its three samples; the azimuth there (interpolated between the samples) is taken
    mod π (an orbit about its centre has two opposite apocentres per turn) and drawn through
    them linearly, continued at the end rates before the first and after the last, the first
    within ±90°.  Fewer than two apsides: None (the line is left out).
    """
    if len(t) < 3:
        return None
    rho2 = r[:, 0] ** 2 + r[:, 1] ** 2
    az = np.unwrap(np.arctan2(r[:, 1], r[:, 0]))
    i = np.flatnonzero((rho2[1:-1] >= rho2[:-2]) & (rho2[1:-1] > rho2[2:])) + 1
    if i.size < 2:
        return None
    a, b, c = rho2[i - 1], rho2[i], rho2[i + 1]
    den = a - 2.0 * b + c
    d = np.where(den < 0, 0.5 * (a - c) / np.where(den < 0, den, -1.0), 0.0)  # in (−½, ½)
    j = np.where(d < 0, i - 1, i)
    f = np.where(d < 0, 1.0 + d, d)
    t_k = t[j] + f * (t[j + 1] - t[j])
    psi = 0.5 * np.unwrap(2.0 * (az[j] + f * (az[j + 1] - az[j])))
    psi = psi - math.pi * round(float(psi[0]) / math.pi)
    out = np.interp(t, t_k, psi)
    lo, hi = t < t_k[0], t > t_k[-1]
    out[lo] = psi[0] + (psi[1] - psi[0]) / (t_k[1] - t_k[0]) * (t[lo] - t_k[0])
    out[hi] = psi[-1] + (psi[-1] - psi[-2]) / (t_k[-1] - t_k[-2]) * (t[hi] - t_k[-1])
    return out


def _continue(values: Array, state: dict[str, Any] | None, key: str, period: float) -> Array:
    """Shift an unwrapped angle by whole periods to continue the previous block's."""
    if state is not None and len(values):
        last = state.get(key)
        if last is not None:
            values = values + period * round((last - float(values[0])) / period)
        state[key] = float(values[-1])
    return values


def angle_shown(values: Array, kind: str | None, state: dict[str, Any] | None = None,
                key: str = "") -> Array:
    """An angle series as the viewers show it, rad.

    Parameters
    ----------
    values : (M,) float64
        The angle, rad.
    kind : str or None
        ``spin``: wrapped to [−π, π); ``azimuth``: unwrapped; ``axial``: the direction of a
        line, unwrapped mod π; None: as it is.
    state : dict, optional
        Carried from block to block (the unwrapping continues across them).
    key : str
        This series' key in ``state``.

    Returns
    -------
    (M,) float64
    """
    v = np.asarray(values, dtype=np.float64)
    if kind == "spin":
        return (v + math.pi) % (2.0 * math.pi) - math.pi
    if kind == "azimuth":
        return _continue(np.unwrap(v), state, key, 2.0 * math.pi)
    if kind == "axial":
        return _continue(0.5 * np.unwrap(2.0 * v), state, key, math.pi)
    return v


def vector_in(run: Run, frame: str, name: str, idx: np.ndarray) -> Array | None:
    """(M, 3) a logged vector in S or S' components at ``idx`` (``e3``: row 3 of R)."""
    if name == "e3":
        e3 = run.R[idx, 2, :]
        return e3 if frame == "S" else np.tile([0.0, 0.0, 1.0], (len(idx), 1))
    if name not in run:
        return None
    return run[name][idx] if frame == "S" else in_Sp(run, name, idx)


def in_Sp(run: Run, name: str, idx: np.ndarray) -> Array:
    """(M, 3) the S' components (a)' = R (a) (1.1.2) of a vector at the samples ``idx`` only."""
    return np.einsum("nij,nj->ni", run.R[idx], run[name][idx])


def source(run: Run, idx: np.ndarray, of: str, state: dict[str, Any] | None, key: str
            ) -> Array | None:
    """(M,) the values of one declared line (:class:`rotframes.scenarios.base.Line`), SI."""
    kind, _, rest = of.partition(":")
    if kind == "residual":  # a measured stream against the pose (rotframes.display.logs)
        rms = state.get(f"{key}/rms") if state is not None else None
        if state is not None and rms is None:
            rms = state[f"{key}/rms"] = stream_rms(run, idx, rest)
        return residual(run, idx, rest, rms)
    if kind == "scalar":
        if rest not in run.scalars:
            return None
        return angle_shown(run.scalars[rest][idx], declared(run).get("angles", {}).get(rest),
                           state, key)
    if kind in ("S", "Sp"):
        name, _, comp = rest.partition(":")
        v = vector_in(run, kind, name, idx)
        if v is None:
            return None
        return magnitude(v) if comp == "norm" else v[:, int(comp)]
    if kind in ("polar", "azimuth"):
        frame, _, name = rest.partition(":")
        v = vector_in(run, frame, name, idx)
        if v is None:
            return None
        if kind == "polar":
            return np.arccos(np.clip(v[:, 2] / np.maximum(magnitude(v), 1e-300), -1.0, 1.0))
        return _continue(np.unwrap(np.arctan2(v[:, 1], v[:, 0])), state, key, 2.0 * math.pi)
    full = None
    if of == "swing_plane" and "rp" in run:
        full = _swing_plane(run.in_Sp("rp"), run.t,
                            float(run.meta.get("swing_period") or 1.0))
    elif kind == "apsis":
        frame, _, name = rest.partition(":")
        if frame in ("S", "Sp") and name in run:
            full = _apsis_axis(run[name] if frame == "S" else run.in_Sp(name), run.t)
    if full is not None:
        if state is not None and len(full):  # continue the unwrapping (a line: mod π)
            if key in state:
                full = full + math.pi * round((state[key] - full[0]) / math.pi)
            state[key] = float(full[-1])
        return full[idx]
    return None


def split_terms(vectors: Mapping[str, Array], sl: slice | np.ndarray = slice(None)
                ) -> dict[str, Array] | None:
    """The terms of (7.6a), S components: ``a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S``.

    Named as :data:`~rotframes.formats.rrd.layout.SPLIT_TERMS`, computed by
    :func:`~rotframes.kinematics.acceleration_split`.

    Parameters
    ----------
    vectors : Mapping of str to (N, 3) float64
        The logged vectors, S components.
    sl : slice or ndarray, optional
        The samples to take (an index array or mask into N).

    Returns
    -------
    dict of str to (M, 3) float64, or None
        Each term, m/s²; None if a needed vector is not logged.
    """
    needs = ("a_SS", "ap_SpSp", "omega", "omega_dot", "rp", "vp_Sp", "b_SS")
    if not all(n in vectors for n in needs):
        return None
    return {"a": vectors["a_SS"][sl], "ap": vectors["ap_SpSp"][sl],
            **acceleration_split(vectors["omega"][sl], vectors["omega_dot"][sl],
                                 vectors["rp"][sl], vectors["vp_Sp"][sl], vectors["b_SS"][sl])}

