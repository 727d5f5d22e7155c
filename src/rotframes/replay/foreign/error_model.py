"""The error model of the ``measured`` checks: one robust statistic, the increments' tolerance.

A measured stream is judged by its increments over the pose's own intervals
(:mod:`.increments`); ``e_k = Y_k − P_k − b`` is the residual of interval k (rate units: the
increment over the interval's length, or over its kernel's area), per component c.  Its
tolerance (docs/checks.md, "6. measured"):

    tol_kc = K √(σ_c² + (ṗ_kc σ_j)²) + |ṗ_kc| δt + ε |P_k|

- ``σ_c``: the increments' noise, from the residual itself: the robust spread of its
  differences between intervals that share no sample (white noise survives a difference,
  a smooth systematic error does not), of the reading that fits best, or the pose's own noise
  propagated through the increment when that is larger (:func:`spread`, :func:`pose_noise`);
- ``ṗ σ_j``, ``|ṗ| δt``: a time error δ moves an increment by ṗ δ: the stamps' jitter σ_j in
  quadrature, and δt, half the slower stream's step (a pose integrated from its own twist lags
  by that much, an IMU averaging over its step too), added;
- ``ε |P_k|``: the scale the tolerance allows (:data:`REL_TOL`, 2 %: a wheel radius, a gyro's
  scale factor within its datasheet).

One robust statistic serves everywhere (:func:`robust_rms`): the RMS of the values left after
setting aside those beyond :data:`SPIKE` robust σ, at most :data:`SPIKE_FRACTION` of them
(spikes: reported, never hiding a mistake nor raising an alarm); the noise σ is that statistic
of the differences over √2, and the fit statistic ``q`` that statistic of ``|e_k / tol_k|``.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import median_filter, uniform_filter1d

from rotframes.kinematics import Array

from .kernels import median

#: the tolerance is this multiple of the noise σ (q of noise alone ≈ 1/K)
K_NOISE = 3.0
#: σ = MAD / this for normal noise
MAD_NORMAL = 0.6744897501960817
#: values beyond this many robust σ (MAD) are spikes ...
SPIKE = 5.0
#: ... set aside when at most this fraction of the values are (the largest first; at least
#: six of a hundred or more: three glitches of a pose touch six differences)
SPIKE_FRACTION = 0.02
#: the relative error the tolerance allows: a scale within 1 ± REL_TOL passes
REL_TOL = 0.02
#: samples a noise or jitter estimate uses (at most, evenly spread)
NOISE_SAMPLES = 200_000


def spikes(x: Array) -> Array:
    """The values set aside as spikes: beyond :data:`SPIKE` robust σ, the largest first.

    Parameters
    ----------
    x : (n,) float64
        Magnitudes (≥ 0), e.g. normalised residuals.

    Returns
    -------
    (n,) bool
        At most :data:`SPIKE_FRACTION` of the values (none of fewer than 20).
    """
    out = np.zeros(x.shape[0], bool)
    if x.shape[0] < 20:
        return out
    fin = np.isfinite(x)
    s = median(x if fin.all() else x[fin]) / MAD_NORMAL if fin.any() else 0.0
    beyond = (~fin) | (x > SPIKE * max(s, 1e-300))
    cap = max(int(SPIKE_FRACTION * x.shape[0]), min(6, x.shape[0] // 10))
    if beyond.sum() <= cap:
        return beyond
    order = np.argsort(np.where(fin, -x, -np.inf))
    out[order[:cap]] = True
    return out


def robust_rms(x: Array) -> tuple[float, int]:
    """√(mean x²) over the values that are not spikes (:func:`spikes`), and how many were.

    Parameters
    ----------
    x : (n,) float64
        Magnitudes, e.g. ``|e_k / tol_k|``.

    Returns
    -------
    rms : float
        0 for no values; inf when a value left is not finite.
    spikes : int
    """
    x = np.abs(np.asarray(x, dtype=np.float64))
    if x.size == 0:
        return 0.0, 0
    sp = spikes(x)
    r = x[~sp]
    with np.errstate(over="ignore", invalid="ignore"):
        v = float(np.sqrt(np.mean(r * r))) if r.size else 0.0
    return (v if np.isfinite(v) else float("inf")), int(sp.sum())


def robust_rms_rows(x: Array) -> Array:
    """:func:`robust_rms` of each row of finite magnitudes x (G, n): (G,), the spikes of each
    row set aside by the same rule (:func:`spikes`), the rows' medians by one partition."""
    x = np.abs(np.asarray(x, dtype=np.float64))
    g, n = x.shape
    if n == 0:
        return np.zeros(g)
    sp = np.zeros(x.shape, bool)
    if n >= 20:
        k = n // 2
        part = np.partition(x, k, axis=1)
        med = part[:, k] if n % 2 else (part[:, :k].max(axis=1) + part[:, k]) / 2.0
        s = med / MAD_NORMAL
        sp = x > (SPIKE * np.maximum(s, 1e-300))[:, None]
        cap = max(int(SPIKE_FRACTION * n), min(6, n // 10))
        for j in np.flatnonzero(sp.sum(axis=1) > cap):  # beyond the cap: the largest only
            sp[j] = False
            sp[j, np.argsort(-x[j])[:cap]] = True
    left = n - sp.sum(axis=1)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        v = np.sqrt(np.einsum("gk,gk->g", np.where(sp, 0.0, x), x) / left)
    return np.where(left > 0, np.where(np.isfinite(v), v, np.inf), 0.0)


def spread(e: Array, lag: int = 1, mask: Array | None = None) -> Array:
    """The white noise σ of each component of a residual series, robustly.

    ``σ_c = robust_rms(e_{k+lag,c} − e_{k,c}) / √2``: intervals ``lag`` apart share no sample,
    so their noise is independent, and a residual that varies slowly (a bias drift, a scale
    error on a slow signal) cancels in the difference.

    Parameters
    ----------
    e : (K, 3) float64
        Residuals of consecutive intervals.
    lag : int, optional
        Intervals between the two of a difference.
    mask : (K, 3) bool, optional
        The components judged (the others are left out of their component's spread).

    Returns
    -------
    (3,) float64
        inf for a component with too few intervals.
    """
    out = np.full(e.shape[1], np.inf)
    if e.shape[0] <= lag + 1:
        return out
    d = e[lag:] - e[:-lag]
    ok = np.ones(d.shape, bool) if mask is None else (mask[lag:] & mask[:-lag])
    stride = max(1, d.shape[0] // NOISE_SAMPLES)
    d, ok = d[::stride], ok[::stride]
    for c in range(d.shape[1]):
        if ok[:, c].sum() > 4:
            out[c] = robust_rms(d[ok[:, c], c])[0] / np.sqrt(2.0)
    return out


def pose_noise(x: Array) -> Array:
    """A pose sample's white noise per component, from its third differences (robust).

    For white noise of σ, ``Δ³x = x_{i+2} − 3x_{i+1} + 3x_i − x_{i−1}`` has variance 20σ²; a
    smooth motion's own third difference (x''' h³) is far smaller at the pose's rate.

    Parameters
    ----------
    x : (N, 3) float64
        Positions (m) or attitude angles (rad) at consecutive samples of one segment.

    Returns
    -------
    (3,) float64
    """
    if x.shape[0] < 8:
        return np.zeros(x.shape[1])
    stride = max(1, (x.shape[0] - 3) // NOISE_SAMPLES)
    i = np.arange(1, x.shape[0] - 2, stride)
    d3 = x[i + 2] - 3.0 * x[i + 1] + 3.0 * x[i] - x[i - 1]
    return np.median(np.abs(d3), axis=0) / MAD_NORMAL / np.sqrt(20.0)


def stamp_jitter(t: Array) -> float:
    """Jitter of a stream's stamps: robust σ of Δ²t / √6 (s), 0 for a perfect clock.

    Parameters
    ----------
    t : (M,) float64
        Stamps, s, increasing.

    Returns
    -------
    float
    """
    if t.shape[0] < 5:
        return 0.0
    stride = max(1, (t.shape[0] - 2) // NOISE_SAMPLES)
    i = np.arange(1, t.shape[0] - 1, stride)
    d2 = t[i + 1] - 2.0 * t[i] + t[i - 1]
    return float(np.median(np.abs(d2 - np.median(d2))) / MAD_NORMAL / np.sqrt(6.0))


def median_step(t: Array) -> float:
    """The median sample step of stamps ``t`` (s), 0 for fewer than two."""
    return float(np.median(np.diff(t))) if t.shape[0] > 1 else 0.0


def rate_of_change(t: Array, p: Array, window: int = 5) -> Array:
    """|dp/dt| per interval and component, of the pose's increments smoothed over ``window``.

    Parameters
    ----------
    t : (K,) float64
        The intervals' centres, s, increasing.
    p : (K, 3) float64
        The pose's increments (rate units).
    window : int, optional
        Intervals over which the increments are median-filtered, then averaged, before
        differencing (the increments' noise and a glitch are not the signal's rate of change).

    Returns
    -------
    (K, 3) float64
    """
    if t.shape[0] < 3:
        return np.zeros_like(p)
    w = max(1, min(window, p.shape[0]))
    ps = uniform_filter1d(median_filter(p, size=(w, 1), mode="nearest"), w, axis=0,
                          mode="nearest")
    return np.abs(np.gradient(ps, t, axis=0))


def tolerance(sigma: Array, rate: Array, lag: float, jitter: float, signal: Array,
              k: float = K_NOISE) -> Array:
    """``tol_kc = K √(σ_c² + (ṗ_kc σ_j)²) + |ṗ_kc| δt + ε |P_k|`` (module docstring).

    Parameters
    ----------
    sigma : (3,) or (K, 3) float64
        The increments' noise σ.
    rate : (K, 3) float64
        |ṗ| (:func:`rate_of_change`).
    lag : float
        δt, s.
    jitter : float
        σ_j, s.
    signal : (K,) float64
        |P_k|.
    k : float, optional
        The noise multiple.

    Returns
    -------
    (K, 3) float64
    """
    rj = rate * jitter
    return (k * np.sqrt(sigma * sigma + rj * rj) + rate * lag
            + REL_TOL * signal[:, None])


def ratio(e: Array, tol: Array, mask: Array | None = None) -> Array:
    """Per interval ``√(mean_c (e_kc / tol_kc)²)`` over its judged components (``mask``):
    (K,), 1/K for noise alone."""
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.divide(e, np.maximum(tol, 1e-300))
    fin = np.isfinite(tol)
    if not fin.all():
        z[~fin] = 0.0
    if mask is None:  # (the rows' sums by einsum: numpy reduces a short axis slowly)
        return np.sqrt(np.einsum("kc,kc->k", z, z) / z.shape[1])
    n = np.maximum(np.count_nonzero(mask, axis=1), 1)
    z[~mask] = 0.0
    return np.sqrt(np.einsum("kc,kc->k", z, z) / n)
