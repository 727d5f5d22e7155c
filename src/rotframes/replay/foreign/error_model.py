"""The per-sample error model of the ``measured`` checks.

A measured vector m_i is held to the quantity p(t_i) derived from the pose; the residual
``r_i = |m_i − p(t_i)|`` is judged against a tolerance of its own at every sample (the derivation
is in docs/checks.md, "6. measured"):

    tol_i = K √(σ_m² + σ_d,i² + (|ṗ_i| σ_j)²) + |ṗ_i| δt

- ``σ_m``: the measured stream's white noise, robustly from its high-frequency residual (the
  median absolute second difference, :func:`robust_noise`);
- ``σ_d,i``: the derived quantity's noise at sample i, the pose's (robust) noise propagated
  through the smoothing spline (:func:`local_rms` of a parametric bootstrap draw);
- ``|ṗ_i| δt``: the timing term, ``δt`` half a sample step of either stream (a pose integrated
  from its twist lags it by about that much; an IMU averages over its step), ``σ_j`` the
  stamps' jitter (:func:`stamp_jitter`) — a time error δ shifts the derived value by ṗ δ.

The fit statistic of a reading is ``q = √(mean_i (r_i / tol_i)²)`` over the judged samples less
the outliers (:func:`outliers`): a few glitches are reported, never allowed to inflate the
tolerance of the whole log.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import uniform_filter1d

from rotframes.kinematics import Array

#: the tolerance is this multiple of the noise standard deviation (the RMS of q is 1/K for
#: residuals that are noise alone)
K_NOISE = 3.0
#: σ = MAD / this for normal noise
MAD_NORMAL = 0.6744897501960817
#: second differences a noise or jitter estimate uses (at most, evenly spread)
NOISE_SAMPLES = 200_000
#: a sample whose residual exceeds this multiple of its tolerance is an outlier ...
OUTLIER_RATIO = 5.0
#: ... when at most this fraction of the samples are (else they are the verdict)
OUTLIER_FRACTION = 0.005


def _second_differences(x: Array) -> Array:
    """x_{i+1} − 2x_i + x_{i−1} at up to :data:`NOISE_SAMPLES` centres i, evenly spread."""
    stride = max(1, (x.shape[0] - 2) // NOISE_SAMPLES)
    i = np.arange(1, x.shape[0] - 1, stride)
    return x[i + 1] - 2.0 * x[i] + x[i - 1]


def robust_noise(x: Array) -> float:
    """White noise of a vector series, robustly, from its second differences.

    For white noise of standard deviation σ, ``Δ²x = x_{i+1} − 2x_i + x_{i−1}`` has variance
    6σ²; the median absolute value over 0.6745 (MAD) estimates its standard deviation whatever
    a few outliers do.  The signal's own curvature (ẍ h²) adds to it: an upper bound.

    Parameters
    ----------
    x : (M, 3) float64
        The series, at consecutive stamps.

    Returns
    -------
    float
        σ = √(σ_x² + σ_y² + σ_z²), the RMS of the noise's norm, in the units of ``x``.
    """
    if x.shape[0] < 5:
        return 0.0
    d2 = _second_differences(x)
    s = np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0) / MAD_NORMAL / np.sqrt(6.0)
    return float(np.sqrt(np.sum(s * s)))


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
    d2 = _second_differences(t)
    return float(np.median(np.abs(d2 - np.median(d2))) / MAD_NORMAL / np.sqrt(6.0))


def median_step(t: Array) -> float:
    """The median sample step of stamps ``t`` (s), 0 for fewer than two."""
    return float(np.median(np.diff(t))) if t.shape[0] > 1 else 0.0


def local_rms(d: Array, window: int) -> Array:
    """Per-sample RMS norm of a (M, 3) series over a moving window of ``window`` samples.

    Parameters
    ----------
    d : (M, 3) float64
        A deviation series (e.g. one bootstrap draw minus the fit).
    window : int
        Samples averaged (odd, at least 1).

    Returns
    -------
    (M,) float64
    """
    sq = np.sum(d * d, axis=1)
    if sq.shape[0] == 0:
        return sq
    w = max(1, min(int(window), sq.shape[0]))
    return np.sqrt(uniform_filter1d(sq, w, mode="nearest"))


def rate_of_change(t: Array, p: Array) -> Array:
    """|ṗ| per sample by central differences of the derived series (one-sided at the ends).

    Parameters
    ----------
    t : (M,) float64
        Times, s, increasing.
    p : (M, 3) float64
        The derived quantity.

    Returns
    -------
    (M,) float64
        |dp/dt|, units of p per s.
    """
    if t.shape[0] < 2:
        return np.zeros(t.shape[0])
    d = np.gradient(p, t, axis=0)
    return np.linalg.norm(d, axis=1)


def tolerance(sigma_m: float, sigma_d: Array, rate: Array, lag: float, jitter: float,
              k: float = K_NOISE) -> Array:
    """Per-sample tolerance ``K √(σ_m² + σ_d,i² + (|ṗ_i| σ_j)²) + |ṗ_i| δt``.

    Parameters
    ----------
    sigma_m : float
        The measured stream's noise (:func:`robust_noise`).
    sigma_d : (M,) float64
        The derived quantity's noise per sample.
    rate : (M,) float64
        |ṗ| per sample (:func:`rate_of_change`).
    lag : float
        δt, s: half a sample step of either stream.
    jitter : float
        σ_j, s: the stamps' jitter (both streams, in quadrature).
    k : float, optional
        The noise multiple, default :data:`K_NOISE`.

    Returns
    -------
    (M,) float64
    """
    rj = rate * jitter
    return k * np.sqrt(sigma_m * sigma_m + sigma_d * sigma_d + rj * rj) + rate * lag


def outliers(ratio: Array) -> Array:
    """The samples set aside as outliers: ratio above :data:`OUTLIER_RATIO`, if few.

    Parameters
    ----------
    ratio : (M,) float64
        r_i / tol_i.

    Returns
    -------
    (M,) bool
        True for the outliers; none when more than :data:`OUTLIER_FRACTION` of the samples
        exceed the ratio (then they are the verdict, not glitches).
    """
    out = ratio > OUTLIER_RATIO
    if out.sum() > OUTLIER_FRACTION * ratio.shape[0]:
        return np.zeros_like(out)
    return out


def fit_statistic(ratio: Array, keep: Array | None = None) -> float:
    """q = √(mean (r_i / tol_i)²) over the kept samples: ≤ 1 fits within tolerance.

    Parameters
    ----------
    ratio : (M,) float64
        r_i / tol_i.
    keep : (M,) bool, optional
        The samples counted (default all).

    Returns
    -------
    float
    """
    r = ratio if keep is None else ratio[keep]
    if r.size == 0:
        return 0.0
    return float(np.sqrt(np.mean(r * r)))
