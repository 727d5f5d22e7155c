"""Nuisance estimates of a measured stream: time offset, scale and bias, with uncertainties.

Each is a least-squares fit of the measured vector m_i against the quantity p derived from the
pose; the derivations are in docs/checks.md, "6. measured".
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from rotframes.kinematics import Array

#: largest offset searched: this fraction of the span, at most MAX_OFFSET seconds
OFFSET_SPAN = 0.25
MAX_OFFSET = 0.5
#: shifts of the coarse search, and the samples it uses (at most)
COARSE_SHIFTS = 201
COARSE_SAMPLES = 1000
#: samples of the fine minimisation and of the standard error (at most)
FINE_SAMPLES = 10_000
#: an offset is significant beyond this many standard errors ...
OFFSET_SIGMAS = 4.0
#: ... when the cost at its minimum is below 1/PROMINENCE of the cost on both sides of it
#: within the search range (a well-defined minimum, not a flat valley)
PROMINENCE = 2.0


@dataclass
class Offset:
    """A stream's estimated time offset: its stamps minus the pose's.

    Attributes
    ----------
    value, sigma : float
        τ and its standard error, s.
    significant : bool
        The cost has a well-defined minimum there, the shifted reading fits within tolerance,
        and |τ| > :data:`OFFSET_SIGMAS` σ.
    step : float
        The stream's median sample step, s.
    why : str
        Why not significant ("" when it is).
    """

    value: float
    sigma: float
    significant: bool
    step: float
    why: str = ""

    def to_dict(self) -> dict[str, float | bool]:
        """``{"value", "sigma", "significant"}`` (s)."""
        return {"value": self.value, "sigma": self.sigma, "significant": self.significant}


def lsq_scale(meas: Array, pred: Array, intercept: bool) -> tuple[float, float, Array]:
    """meas ≈ k pred (+ c): k, its standard error and c (3,) (zeros without intercept).

    Parameters
    ----------
    meas, pred : (M, 3) float64
    intercept : bool
        Fit a constant c too (a bias).

    Returns
    -------
    k : float
    sigma_k : float
        From the residual's variance, σ² / Σ|p − p̄|².
    c : (3,) float64
    """
    if intercept:
        pm, mm = pred - pred.mean(axis=0), meas - meas.mean(axis=0)
    else:
        pm, mm = pred, meas
    den = float(np.sum(pm * pm))
    k = float(np.sum(pm * mm)) / den if den > 0 else 1.0
    c = meas.mean(axis=0) - k * pred.mean(axis=0) if intercept else np.zeros(3)
    res = meas - k * pred - c
    s2 = float(np.mean(res * res))
    return k, float(np.sqrt(s2 / den)) if den > 0 else float("inf"), c


def clipped_bias(meas: Array, pred: Array, limit: float) -> Array:
    """The mean of meas − pred, its magnitude clipped to ``limit`` (a plausible sensor bias).

    Parameters
    ----------
    meas, pred : (M, 3) float64
    limit : float
        Largest bias magnitude; 0 for none.

    Returns
    -------
    (3,) float64
    """
    if limit <= 0 or meas.shape[0] == 0:
        return np.zeros(3)
    b = (meas - pred).mean(axis=0)
    nb = float(np.linalg.norm(b))
    return b if nb <= limit else b * (limit / nb)


def correlation_length(res: Array) -> float:
    """Samples per independent value of a residual series: 1 + 2 Σ ρ_k up to ρ's first zero.

    The integrated autocorrelation time (per component, the largest), from the FFT.

    Parameters
    ----------
    res : (M, 3) float64
        A residual, at consecutive samples.

    Returns
    -------
    float
        At least 1.
    """
    m = res.shape[0]
    if m < 8:
        return 1.0
    x = res - res.mean(axis=0)
    nfft = 1 << int(np.ceil(np.log2(2 * m)))
    spec = np.fft.rfft(x, nfft, axis=0)
    acf = np.fft.irfft(spec * np.conj(spec), nfft, axis=0)[:m]
    out = 1.0
    for c in range(x.shape[1]):
        if acf[0, c] <= 0:
            continue
        rho = acf[:, c] / acf[0, c]
        neg = np.flatnonzero(rho[1:] <= 0)
        stop = int(neg[0]) + 1 if neg.size else m
        out = max(out, 1.0 + 2.0 * float(np.sum(rho[1:stop])))
    return out


def _grid_costs(t: Array, m: Array, grid: Array,
                predict_at: Callable[[Array], tuple[Array, Array]]) -> Array:
    """The cost of every shift of ``grid`` at once: one evaluation of the prediction."""
    times = (t[None, :] - grid[:, None]).ravel()
    order = np.argsort(times, kind="stable")
    p_sorted, ok_sorted = predict_at(times[order])
    p = np.empty_like(p_sorted)
    p[order] = p_sorted
    ok = np.empty_like(ok_sorted)
    ok[order] = ok_sorted
    p = p.reshape(grid.shape[0], t.shape[0], 3)
    ok = ok.reshape(grid.shape[0], t.shape[0]) & np.isfinite(p).all(axis=2)
    out = np.full(grid.shape[0], np.inf)
    for j in range(grid.shape[0]):  # one shift per row: small, vectorised within
        pj, mj = p[j][ok[j]], m[ok[j]]
        if pj.shape[0] < 8:
            continue
        pm, mm = pj - pj.mean(axis=0), mj - mj.mean(axis=0)
        den = float(np.sum(pm * pm))
        k = float(np.sum(pm * mm)) / den if den > 0 else 0.0
        out[j] = float(np.sum((mm - k * pm) ** 2)) / pj.shape[0]
    return out


def estimate_offset(t: Array, meas: Array, predict_at: Callable[[Array], tuple[Array, Array]],
                    fits_at: Callable[[float], float], inner: Array, n_corr: float = 1.0,
                    ) -> Offset | None:
    """The time offset τ of a stream: its stamps are ``true time + τ``.

    Parameters
    ----------
    t : (M,) float64
        The stream's times, s on the mapped Run's clock, increasing.
    meas : (M, 3) float64
        The measured vector.
    predict_at : callable
        ``predict_at(times) -> (p (k, 3), ok (k,))``: the claimed derived quantity.
    fits_at : callable
        ``fits_at(τ) -> q``: the fit statistic of the claimed reading shifted by τ (≤ 1 fits).
    inner : (M,) bool
        Samples judged for every shift searched (inside the pose's judged spans by the
        largest shift).
    n_corr : float, optional
        Samples per independent error at least (the residual's own correlation length,
        :func:`correlation_length`, when longer): the standard error is scaled by its square
        root.

    Returns
    -------
    Offset or None
        None with fewer than 16 usable samples.

    Notes
    -----
    The cost ``S(τ) = Σ |m_i − k p(t_i − τ) − c|²`` (k, c fitted at each τ) is evaluated on a
    grid of shifts up to ± min(:data:`MAX_OFFSET`, :data:`OFFSET_SPAN` · span) over a subsample,
    then minimised (bounded, sub-sample) around the best shift on up to :data:`FINE_SAMPLES`.
    Near its minimum ``S ≈ S₀ + ½ S'' (τ − τ̂)²`` with ``S'' = 2 k² Σ|ṗ_i|²`` (Gauss-Newton), so
    ``σ_τ² = n_corr σ_e² / (k² Σ|ṗ_i|²)``, σ_e² = S₀ / 3 the residual variance per component
    and n_corr the residual's correlation length (a systematic residual is not white).
    ``significant`` needs a well-defined minimum — inside the search range, the cost rising to
    :data:`PROMINENCE` × S₀ on both sides of it —, the shifted reading fitting within tolerance
    there (``fits_at(τ̂) ≤ 1``), |τ̂| > :data:`OFFSET_SIGMAS` σ_τ, and the cost's drop from τ = 0
    as large: ``M (S(0) − S₀) / (n_corr σ_e²) > OFFSET_SIGMAS²`` (the likelihood ratio).
    """
    step = float(np.median(np.diff(t))) if t.shape[0] > 2 else 0.0
    if step <= 0 or inner.sum() < 16:
        return None
    span = float(t[-1] - t[0])
    lim = min(MAX_OFFSET, OFFSET_SPAN * span)
    ti, mi = t[inner], meas[inner]
    fine = max(1, ti.shape[0] // FINE_SAMPLES)
    ti, mi = ti[::fine], mi[::fine]

    def cost(tau: float, idx: Array | slice = slice(None)) -> float:
        p, ok = predict_at(ti[idx] - tau)
        m = mi[idx][ok]
        p = p[ok]
        if m.shape[0] < 8:
            return float("inf")
        pm, mm = p - p.mean(axis=0), m - m.mean(axis=0)
        den = float(np.sum(pm * pm))
        k = float(np.sum(pm * mm)) / den if den > 0 else 0.0
        return float(np.sum((mm - k * pm) ** 2)) / m.shape[0]

    sub = slice(None, None, max(1, int(ti.shape[0] // COARSE_SAMPLES)))
    n_grid = int(min(COARSE_SHIFTS, 2 * lim / step + 1)) | 1
    grid = np.linspace(-lim, lim, n_grid)
    costs = _grid_costs(ti[sub], mi[sub], grid, predict_at)
    j = int(np.argmin(costs))
    spacing = float(grid[1] - grid[0]) if n_grid > 1 else step
    res = minimize_scalar(cost, bounds=(grid[j] - spacing, grid[j] + spacing), method="bounded",
                          options={"xatol": step * 1e-3})
    tau = float(res.x)
    s0 = cost(tau)
    # Gauss-Newton standard error from the slope of the prediction
    p, ok = predict_at(ti - tau)
    dp = (predict_at(ti - tau + step / 2)[0] - predict_at(ti - tau - step / 2)[0]) / step
    ok &= np.isfinite(dp).all(axis=1)
    m = mi[ok]
    pm = p[ok] - p[ok].mean(axis=0)
    den = float(np.sum(pm * pm))
    k = float(np.sum(pm * (m - m.mean(axis=0)))) / den if den > 0 else 0.0
    s2 = float(np.sum(k * k * dp[ok] ** 2))
    sig_e2 = s0 / 3.0
    resid = m - m.mean(axis=0) - k * pm
    n_corr = max(n_corr, correlation_length(resid))
    sigma = float(np.sqrt(n_corr * sig_e2 / s2)) if s2 > 0 else float("inf")
    # the likelihood ratio of τ̂ against 0, as a z-score
    z_lr = float(np.sqrt(max(cost(0.0) - s0, 0.0) * ok.sum() / (n_corr * max(sig_e2, 1e-300))))
    why = ""
    c_min = costs[j]
    if j in (0, n_grid - 1):
        why = "the cost is least at the end of the range searched"
    elif not (costs[:j].max() >= PROMINENCE * c_min and costs[j + 1:].max() >= PROMINENCE * c_min):
        why = "no well-defined minimum (the cost is flat)"
    elif fits_at(tau) > 1.0:
        why = "the reading does not fit there"
    elif abs(tau) <= OFFSET_SIGMAS * sigma or z_lr <= OFFSET_SIGMAS:
        why = f"within {OFFSET_SIGMAS:g} σ of 0"
    return Offset(tau, sigma, why == "", step, why)
