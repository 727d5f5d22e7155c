"""A measured stream's estimates from its increments: bias, scale, time offset, with σ.

Each is a (weighted, linear or Gauss-Newton) least-squares fit of the stream's increments
``Y_k`` against the pose's ``P_k`` over the same intervals (:mod:`.compare`), the weights
``1/σ_c²`` of the error model's noise, the standard errors from the same residuals: the
normal matrix's inverse times the robust χ² of the normalised residuals and their correlation
length (docs/checks.md, "6. measured").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotframes.kinematics import Array

from . import error_model as em
from .compare import Design
from .increments import Integral
from .kernels import autocorrelation_time, bias_constant, finite_rows, row_sq, solve_within
from .offset_search import coarse_argmin
from .readings import Reading

#: largest offset searched: this fraction of the span, at most MAX_OFFSET seconds
OFFSET_SPAN = 0.25
MAX_OFFSET = 0.5
#: a search whose least cost lies at its end widens (doubling) up to this (s), within the span's
#: fraction: the least at the end says the offset is beyond the range (a 1 s rolling mean lags
#: 0.5 s), and an offset is estimated, not bounded by where the search happened to stop
MAX_WIDE = 2.0
#: shifts of the coarse search (at most)
COARSE_SHIFTS = 101
#: a secant step of the offset's Gauss-Newton search is taken when it goes the Gauss-Newton
#: step's way and is less than this many times it (:func:`offset`)
SECANT_RANGE = 20.0
#: block counts of the offset score's batch means (:func:`offset`: the larger variance is taken)
BATCHES = (8, 16)
#: the offset's weight of a component the pose does not move in, relative to the largest
STILL_WEIGHT = 1e-8
#: an estimate is pinned by the data (``significant``) beyond this many σ from its nominal value
SIGMAS = 5.0
#: largest bias fitted (a plausible sensor's): gyro rad/s, accelerometer m/s²
BIAS_LIMIT = {"gyro": 0.1, "accel": 1.0}


@dataclass
class Estimate:
    """A value the data fit, its standard error, and whether the data pin it.

    ``significant``: ``|value − nominal| > SIGMAS σ``; ``why`` says why not when it is not.
    """

    value: float
    sigma: float
    significant: bool
    why: str = ""
    #: an offset's likelihood ratio against the nominal value as χ²₁ (:func:`offset`): its
    #: cost's drop normalised by the score's variance per unit curvature (NaN: not computed)
    lr: float = float("nan")

    def to_dict(self) -> dict[str, float | bool]:
        """``{"value", "sigma", "significant"}``."""
        return {"value": self.value, "sigma": self.sigma, "significant": self.significant}


#: the older name of a time offset's estimate
Offset = Estimate


def correlation_length(res: Array, cap: float | None = None) -> float:
    """Samples per independent value of a residual series: 1 + 2 Σ ρ_k up to ρ's first zero.

    The integrated autocorrelation time (per component, the largest): the lags' products
    summed directly while ρ stays positive over the first lags, else from the FFT.

    Parameters
    ----------
    res : (M, 3) float64
        A residual, at consecutive intervals.
    cap : float, optional
        The largest value wanted (``min(length, cap)``: the sum stops there).

    Returns
    -------
    float
        At least 1 (or ``cap``).
    """
    return autocorrelation_time(res, cap)  # the first lags directly, else the FFT (.kernels)


def bias_matrix(d: Design, kind: str) -> Array | None:
    """M_k (K, 3, 3): how a bias b in the IMU's axes enters the increments (None: no bias).

    A gyro's: C b (body axes, as its increments); an accelerometer's: Rot(q(t_c)) C b (S
    components, the attitude at the window's centre: within the window the vehicle turns by
    |ω| T, a second-order error |ω| T |b|).
    """
    C = d.samples.C
    if kind == "gyro":
        return np.broadcast_to(C, (d.K, 3, 3))
    if kind == "accel" and d.rot_c is not None:
        if d._bias is None:  # once per design (read-only)
            d._bias = d.rot_c.as_matrix() @ C
            d._bias.flags.writeable = False
        return d._bias
    return None


def fit_bias(e: Array, M: Array | None, w: Array, limit: float) -> tuple[Array, Array]:
    """The bias b minimising Σ_k |e_k − M_k b|²_w, its magnitude at most ``limit``.

    Parameters
    ----------
    e : (K, 3) float64
        Residuals before the bias.
    M : (K, 3, 3) float64 or None
        :func:`bias_matrix`.
    w : (3,) float64
        Weights 1/σ_c².
    limit : float
        Largest |b|.

    Returns
    -------
    b : (3,) float64
        In the IMU's axes (zeros without M).
    fitted : (K, 3) float64
        M_k b.
    """
    if M is None or e.shape[0] == 0:
        return np.zeros(3), np.zeros_like(e)
    if M.ndim == 3 and M.strides[0] == 0:  # one M for all (a gyro's): no (K, 3, 3) copies
        return bias_constant(e, M[0], w, limit)
    ok = finite_rows(e)
    M0 = M
    if not ok.all():
        M, e = M[ok], e[ok]
    Mw, N = _normal(M, w, M is M0 and not M.flags.writeable)
    b = solve_within(N, np.einsum("kci,kc->i", Mw, e), limit)
    return b, M0 @ b


#: the last (M, w)'s weighted design and normal matrix (:func:`_normal`)
_NORMAL: list[tuple[Array, bytes, Array, Array]] = []


def _normal(M: Array, w: Array, keep: bool) -> tuple[Array, Array]:
    """``M W`` and ``N = Σ_k M_kᵀ W M_k`` of a bias's design; the last design's kept
    (``keep``: M is a design's own read-only array, :func:`bias_matrix`, not a selection of
    its rows), as every reading of a stream and every shift of its offset fit the bias on the
    same M and weights."""
    key = w.tobytes()
    if keep and _NORMAL and _NORMAL[0][0] is M and _NORMAL[0][1] == key:
        return _NORMAL[0][2], _NORMAL[0][3]
    Mw = M * w[None, :, None]
    N = np.einsum("kci,kcj->ij", M, Mw)
    if keep:
        _NORMAL[:] = [(M, key, Mw, N)]
    return Mw, N


def scale(Y: Array, P: Array, G: Array, bias: bool, sigma: Array, sigma_pose: Array
          ) -> Estimate:
    """The scale k of a stream, ``Y − G ≈ k (P − G) (+ c)``, with σ_k.

    Both sides are noisy (the pose's increments carry its noise σ_P): ordinary least squares
    of Y on P shrinks k by ``Σp² / (Σp² + 3K σ_P²)`` (regression dilution), so the pose's
    noise is taken off Σp² (the method of moments, at most half of it), after whitening each
    component by σ_c.  σ_k is the sandwich (heteroscedasticity and autocorrelation consistent)
    standard error of that estimator from its own residual r = y − k p: with the per-interval
    score ``u_k = Σ_c p_kc r_kc``,

        σ_k² = n_u Σ_k u_k² / (Σ p²)²,

    n_u the correlation length of u (:func:`correlation_length`).  It holds whatever the
    residual is made of — white noise, the pose's noise, a slow disagreement no reading
    explains — and does not depend on σ_c's overall level (only on the components' weights):
    a tolerance widened by the misfit the scale explains cannot widen σ_k.

    Parameters
    ----------
    Y, P : (K, 3) float64
        The stream's and the pose's increments (rate units); ``G`` (3,) the part of both
        that is not measured (gravity, for an accelerometer).
    bias : bool
        A constant is fitted too (the components are centred).
    sigma, sigma_pose : (3,) float64
        The increments' noise (the weights), and the pose's part of it.

    Returns
    -------
    Estimate
        ``significant`` when |k − 1| > :data:`SIGMAS` σ_k.
    """
    ok = finite_rows(Y, P)
    s = np.maximum(sigma, 1e-300)
    y, p = (Y - G)[ok] / s, (P - G)[ok] / s
    if bias:
        y, p = y - y.mean(axis=0), p - p.mean(axis=0)
    # a glitch must not move the scale: the spikes of a first fit's residual set aside
    k0 = float(np.sum(p * y)) / max(float(np.sum(p * p)), 1e-300)
    keep = ~em.spikes(np.linalg.norm(y - k0 * p, axis=1))
    y, p = y[keep], p[keep]
    if y.shape[0] < 5:
        return Estimate(1.0, float("inf"), False, "too few intervals")
    sp2 = float(np.mean(np.minimum(sigma_pose / s, 1.0) ** 2))
    spp, spy = float(np.sum(p * p)), float(np.sum(p * y))
    if spp <= 0 or spy == 0:
        return Estimate(1.0, float("inf"), False, "no motion")
    # the pose's noise inflates Σp² by about 3 K σ_P² (whitened): take it off, at most half
    den = max(spp - 3.0 * y.shape[0] * sp2, 0.5 * spp)
    k = spy / den
    u = np.sum(p * (y - k * p), axis=1)
    n_u = correlation_length(u[:, None])
    sig = float(np.sqrt(n_u * float(np.sum(u * u)))) / den
    k = float(k)
    return Estimate(k, sig, bool(abs(k - 1.0) > SIGMAS * sig))


def _fit(Yt: Array, P: Array, M: Array | None, w: Array, limit: float, free: bool
         ) -> tuple[Array, float]:
    """The residual ``Yt − k P − M b`` with b (and k when ``free``, else 1) fitted, and k."""
    k = 1.0
    if M is None:  # no bias: the scale in one step (the alternation's fixed point)
        if not free:
            return Yt - P, k
        ok = finite_rows(Yt, P)
        every = bool(ok.all())
        Po, Yo = (P, Yt) if every else (P[ok], Yt[ok])
        pw = Po * w
        den = float(np.sum(pw * Po))
        k = float(np.sum(pw * Yo)) / den if den > 0 else 1.0
        return Yt - k * P, k
    _, fb = fit_bias(Yt - P, M, w, limit)
    if free:
        ok = finite_rows(Yt, P)
        every = bool(ok.all())  # (no copies of the rows then)
        Po = P if every else P[ok]
        pw = Po * w
        den = float(np.sum(pw * Po))
        for _ in range(3):  # alternate: the scale given the bias, the bias given the scale
            r = Yt - fb
            k = float(np.sum(pw * (r if every else r[ok]))) / den if den > 0 else 1.0
            _, fb = fit_bias(Yt - k * P, M, w, limit)
    return Yt - k * P - fb, k


def offset(d: Design, r: Reading, P: Array, M: Array | None, sigma: Array, limit: float,
           turn: bool = True, free_scale: bool = False) -> Estimate:
    """The stream's time offset τ (its stamps minus the pose's, s), with σ_τ.

    A coarse search over shifts up to ± min(:data:`MAX_OFFSET`, :data:`OFFSET_SPAN` · span),
    doubled while its least cost lies at its end (up to :data:`MAX_WIDE`) (the integrals
    evaluated at the shifted interval ends: one integration; on a long log first on a
    decimated set, :func:`.offset_search.coarse_argmin`, every shift's cost at once), then
    Gauss-Newton on the increments' slope ``J_k = ∂Y_k/∂τ`` (central differences of the
    shifted integrals) until a step is below 10⁻³ of the difference step, the last steps with
    the attitude at the shifted times too; a step is the secant of the gradient
    ``g = Σ w_c J_kc e_kc`` between the last two iterates where that goes the Gauss-Newton
    step's way and is less than :data:`SECANT_RANGE` times it (``JᵀJ`` misjudges the cost's
    curvature where the noise a shift interpolates is in e and ∂J/∂τ alike: the same zero,
    reached in fewer steps).  A least cost still at an end of the widest range is not refined
    (that end is the estimate, not significant, its σ taken there).  With ``free_scale`` the
    residual is ``Y(τ) − k P − M b`` with the scale k fitted at every shift (profiled: a
    stream that reads 0.2 × its pose has its offset estimated as well as one that reads 1 ×,
    and its scale then estimated at that offset; an estimate of one assuming the other
    nominal would absorb it), and J is taken orthogonal to P (and, for a gyro, to the
    bias's constant).  A component the pose does not move in (:func:`_moving`: a planar
    pose's z) is weighted :data:`STILL_WEIGHT`: its ∂Y/∂τ is the stream's noise alone.  σ_τ
    is the sandwich standard error of the estimating equation ``g(τ) = Σ_kc w_c J_kc e_kc =
    0``: ``σ_τ² = Var(Σ_k u_k) / H²`` with ``u_k = Σ_c w_c J_kc e_kc``, the meat by batch
    means (:func:`_batch_variance`, the larger over :data:`BATCHES`) and the bread ``H =
    ∂g/∂τ`` the cost's own curvature (:func:`_curvature`), not ``Σ w J²``: J holds the
    stream's noise as e does, and the noise a shift interpolates adds to ``Σ w J²`` what its
    ``e ∂J/∂τ`` takes off the cost's curvature (docs/checks.md, Estimates).  ``lr``: the
    likelihood ratio of τ = 0, ``Σ w (e(0)² − e(τ̂)²) H / Var(Σu)`` (the Wald statistic
    τ̂²/σ_τ² for a quadratic cost).

    Parameters
    ----------
    d : Design
        The stream's intervals.
    r : Reading
        The reading whose offset is estimated (the claimed one).
    P : (K, 3) float64
        The pose's increments for it.
    M : (K, 3, 3) float64 or None
        The bias's design.
    sigma : (3,) float64
        The increments' noise (the weights).
    limit : float
        Largest bias.
    turn : bool, optional
        Take the attitude that turns the stream's samples at the shifted times too (an IMU);
        else at the samples' own stamps (a twist, stamped with its pose: only its values'
        timing is in question, as a pose integrated from its twist lags by half a step).
    free_scale : bool, optional
        Fit the scale with the offset (not for an accelerometer: gravity pins its scale).

    Returns
    -------
    Estimate
        ``significant`` when |τ| > :data:`SIGMAS` σ_τ and the cost is least inside the range.
    """
    w = 1.0 / np.maximum(sigma, 1e-300) ** 2
    # a component the pose does not move in (a planar pose's z) tells nothing about when the
    # motion happened: its ∂Y/∂τ is the stream's own noise and vibration (left out: a weight
    # of STILL_WEIGHT, which keeps the bias's normal equations regular)
    moving = _moving(P, d.noise_pose)
    if not moving.any():
        return Estimate(0.0, float("inf"), False, "the pose does not move")
    w = np.where(moving, w, STILL_WEIGHT * float(np.max(w[moving])))
    span = float(d.t[-1] - d.t[0])
    lim = min(MAX_OFFSET, OFFSET_SPAN * span)
    wide = min(MAX_WIDE, OFFSET_SPAN * span)
    integ = d.reading_integral(r) if r.integrand is not None else d.integral(d.m)

    rows: dict[int, tuple[Array, Array | None]] = {}

    def cost(dd: Design, sel: Array | None, taus: Array) -> Array:
        if sel is None:
            return _costs_y(dd, integ, P, M, w, limit, taus, free_scale)
        if id(sel) not in rows:  # the pose's and the bias's rows of a decimated set
            Ms = None if M is None else np.broadcast_to(M[0], (sel.shape[0], 3, 3)) if (
                M.strides[0] == 0) else M[sel]
            rows[id(sel)] = (P[sel], Ms)
        return _costs_y(dd, integ, *rows[id(sel)], w, limit, taus, free_scale)

    # the grid's least cost, decimated first on a long log (.offset_search); a least cost at
    # the range's end widens the range (doubling, up to ``wide``: the costs of the shifts the
    # wider grid shares with the last one kept, ``memo``)
    memo: dict = {}
    while True:
        step = max(d.h_stream, 2.0 * lim / (COARSE_SHIFTS - 1))
        n = int(2 * lim / step) // 2
        grid = np.arange(-n, n + 1) * step
        found = coarse_argmin(d, grid, cost, memo)
        if found is None:
            return Estimate(0.0, float("inf"), False, "no usable intervals")
        if found not in (0, grid.shape[0] - 1) or lim >= wide:
            break
        lim = min(2.0 * lim, wide)
    j = found
    tau = float(grid[j])
    h = max(0.25 * min(d.h_stream, d.h_pose), 1e-4)
    den = 0.0
    Jp = e0 = np.zeros((0, 3))
    ok = np.zeros(0, bool)
    exact = done = False
    last: tuple[float, float, bool] | None = None
    # a least cost at the end of the range is no estimate to refine (it is not pinned: the
    # steps would walk out of the range searched); its σ is taken there
    for it in range(8 if 0 < j < grid.shape[0] - 1 else 0):
        # Gauss-Newton steps with the attitude at the stamps until they converge (at most 6),
        # then with it at the shifted times (an IMU's) until they converge again: 8 in all
        exact = exact or (turn and it >= 6)
        e0 = _fit(d.measured(r, tau, exact), P, M, w, limit, free_scale)[0]
        Jp, ok = _slope(d, r, P, M, w, tau, h, exact, free_scale, e0)
        den = float(np.sum(Jp[ok] ** 2 * w))
        if den <= 0:
            return Estimate(tau, float("inf"), False, "no motion")
        grad = float(np.sum(Jp[ok] * e0[ok] * w))
        dt = -grad / den
        if last is not None and last[2] == exact and grad != last[1]:
            # the secant of the gradient Σ J e w: the cost's own curvature, where J ᵀJ errs
            # (the noise that a shift interpolates is in e and in ∂J/∂τ alike); the same zero
            sec = -grad * (tau - last[0]) / (grad - last[1])
            if 0.0 < sec / dt < SECANT_RANGE:
                dt = sec
        last = (tau, grad, exact)
        dt = float(np.clip(dt, -step, step))
        done = abs(dt) < 1e-3 * h and (exact or not turn)
        if done:  # converged: the estimate where its residual and slope were just taken
            break
        tau += dt
        if abs(dt) < 1e-3 * h:
            exact = True
    if not done:
        e0 = _fit(d.measured(r, tau, turn), P, M, w, limit, free_scale)[0]
        Jp, ok = _slope(d, r, P, M, w, tau, h, turn, free_scale, e0)
        den = float(np.sum(Jp[ok] ** 2 * w))
        if den <= 0:
            return Estimate(tau, float("inf"), False, "no motion")
    u = np.sum(Jp[ok] * e0[ok] * w, axis=1)
    # the meat: Var(Σu) by batch means (the larger of 8 and 16 contiguous blocks), which
    # counts the negative correlation of overlapping windows' products as well as a slow
    # positive one; the autocorrelation summed to its first zero (at least 1) counts neither
    meat = max(_batch_variance(u, b) for b in BATCHES)
    # the bread: the cost's own curvature, the gradient's slope over one step of the stream
    # (± half a step), not J ᵀJ: the stream's noise a shift interpolates is in e and in J
    # alike, so J ᵀJ counts the noise's own slope as information (its mean e ∂J/∂τ cancels
    # it in the cost), and over a step of the stream that interpolation repeats and averages
    # out while the signal's curvature does not (docs/checks.md, Estimates)
    H = _curvature(d, r, P, M, w, limit, tau, h, turn, free_scale)
    sig = float(np.sqrt(meat)) / H if H > 0 else float("inf")
    # the likelihood ratio of τ = 0 in the same terms: the cost's drop over the score's
    # variance per unit curvature (for a quadratic cost exactly the Wald statistic τ²/σ_τ²)
    e_nom = _fit(d.measured(r, 0.0, turn), P, M, w, limit, free_scale)[0]
    keep = ok & finite_rows(e_nom)
    drop = float(np.sum((e_nom[keep] ** 2 - e0[keep] ** 2) * w))
    lr = drop * H / meat if meat > 0 and H > 0 else 0.0
    why = ""
    if j in (0, grid.shape[0] - 1):
        why = "the cost is least at the end of the range searched"
    elif not H > 0:
        why = "the cost is not convex about its least"
    elif abs(tau) <= SIGMAS * sig:
        why = f"within {SIGMAS:g} σ of 0"
    return Estimate(tau, sig, why == "", why, lr)


def _batch_variance(u: Array, blocks: int) -> float:
    """Var(Σ u) of a score series by batch means: u cut into ``blocks`` contiguous blocks
    (fewer when short: at least 4 values each), B/(B − 1) Σ_b (S_b − S̄)², S_b a block's sum."""
    b = int(max(2, min(blocks, u.shape[0] // 4)))
    if u.shape[0] < 2 * b:
        return float(np.sum(u * u))
    sums = np.array([x.sum() for x in np.array_split(u, b)])
    return float(b / (b - 1.0) * np.sum((sums - sums.mean()) ** 2))


def _moving(P: Array, noise: Array) -> Array:
    """(3,) bool: the components whose pose increments move beyond their own noise through
    the increment (a planar pose's z is held at 0)."""
    out = np.zeros(3, bool)
    for c in range(3):
        x = P[:, c][np.isfinite(P[:, c])]
        if x.shape[0] > 4 and np.ptp(x) > 0:
            out[c] = em.robust_rms(x - np.median(x))[0] > float(noise[c])
    return out


def _curvature(d: Design, r: Reading, P: Array, M: Array | None, w: Array, limit: float,
               tau: float, h: float, turn: bool, free: bool) -> float:
    """H = ∂g/∂τ, the least-squares slope of the gradient g(τ) = Σ w_c J_kc e_kc at
    τ + (−1, −½, ½, 1) steps of the stream (at least the difference step h): the cost's
    curvature (½ its second derivative) over two periods of the noise's interpolation, which
    repeats with the stream's sample period and so averages out of the slope."""
    step = max(d.h_stream, 2.0 * h)
    shifts = np.array([-1.0, -0.5, 0.5, 1.0]) * step
    parts = []
    for x in shifts:
        e = _fit(d.measured(r, tau + x, turn), P, M, w, limit, free)[0]
        J, ok = _slope(d, r, P, M, w, tau + x, h, turn, free, e)
        parts.append((J, e, ok))
    every = np.logical_and.reduce([ok for _, _, ok in parts])
    g = np.array([float(np.sum(J[every] * e[every] * w)) for J, e, _ in parts])
    return float(np.sum(shifts * g) / np.sum(shifts * shifts))


def _slope(d: Design, r: Reading, P: Array, M: Array | None, w: Array, tau: float, h: float,
           exact: bool, free: bool, e0: Array) -> tuple[Array, Array]:
    """J = ∂Y/∂τ at τ (central differences), orthogonal to P (and to a gyro's constant bias)
    when the scale is fitted, and the intervals to use (finite, not spikes)."""
    J = (d.measured(r, tau + h, exact) - d.measured(r, tau - h, exact)) / (2 * h)
    ok = finite_rows(J, e0, P)
    ok &= ~em.spikes(np.sqrt(row_sq(np.where(ok[:, None], e0, 0.0), w)))
    if free and ok.any():
        J = orthogonal_to_pose(J, P, ok, w, M is not None and d.kind == "angular")
    return J, ok


def orthogonal_to_pose(J: Array, P: Array, ok: Array, w: Array, centred: bool) -> Array:
    """J (K, 3) made orthogonal to the pose's P (K, 3) in the weights w (3,) over the rows
    ``ok`` (the scale fitted with the offset: a shift the scale absorbs is no evidence of
    one), both first centred when ``centred`` (a gyro's constant bias fitted too)."""
    Jc, Pc = J, P
    if centred:  # the bias's constant
        Jc, Pc = J - J[ok].mean(axis=0), P - P[ok].mean(axis=0)
    pp = float(np.sum(Pc[ok] ** 2 * w))
    return Jc - (float(np.sum(Jc[ok] * Pc[ok] * w)) / pp) * Pc if pp > 0 else Jc


def _cost_y(d: Design, y: Integral, P: Array, M: Array | None, w: Array, limit: float,
            tau: float, free: bool = False) -> float:
    e, _ = _fit(d.integrate(y, tau), P, M, w, limit, free)
    return em.robust_rms(np.sqrt(row_sq(e, w) / 3.0))[0] ** 2


#: points (shifts x interval ends) evaluated at once by :func:`_costs_y`
BATCH_POINTS = 600_000


def _costs_y(d: Design, y: Integral, P: Array, M: Array | None, w: Array, limit: float,
             taus: Array, free: bool = False) -> Array:
    """:func:`_cost_y` at every shift of ``taus`` (G,): (G,), the shifts' increments and fits
    stacked (in batches of :data:`BATCH_POINTS` points); shift by shift where a batch holds a
    value that is not finite (the rows each fit leaves out are its own then)."""
    taus = np.asarray(taus, dtype=np.float64)
    out = np.empty(taus.shape[0])
    per = max(1, BATCH_POINTS // max(d.end_points.points.shape[0], 1))
    for a in range(0, taus.shape[0], per):
        tt = taus[a:a + per]
        Y = d.integrate_many(y, tt)
        c = _fit_costs(Y, P, M, w, limit, free)
        out[a:a + tt.shape[0]] = c if c is not None else [
            _cost_y(d, y, P, M, w, limit, float(t), free) for t in tt]
    return out


def _bias_many(e: Array, M: Array | None, w: Array, limit: float) -> Array | float:
    """:func:`fit_bias`'s ``M_k b`` of each shift's residual e (G, K, 3), every row finite:
    (G, K, 3) or, one M for all (a gyro's), (G, 1, 3); 0 without M."""
    if M is None or e.shape[1] == 0:
        return 0.0
    g, k = e.shape[0], e.shape[1]
    if M.ndim == 3 and M.strides[0] == 0:  # bias_constant's normal equations
        C = M[0]
        Cw = C * w[:, None]
        N = k * (C.T @ Cw)
        rhs = np.einsum("gkc->gc", e) @ Cw
    else:
        Mw, N = _normal(M, w, not M.flags.writeable)
        rhs = np.einsum("kci,gkc->gi", Mw, e)
    try:
        b = np.linalg.solve(N, rhs.T).T
    except np.linalg.LinAlgError:
        b = np.zeros((g, 3))
    nb = np.linalg.norm(b, axis=1)
    b = b * np.where(nb > limit, limit / np.maximum(nb, 1e-300), 1.0)[:, None]
    if M.ndim == 3 and M.strides[0] == 0:
        return (b @ M[0].T)[:, None, :]
    return np.einsum("kci,gi->gkc", M, b)


def _fit_costs(Y: Array, P: Array, M: Array | None, w: Array, limit: float, free: bool
               ) -> Array | None:
    """:func:`_fit` and the robust cost of each shift's increments Y (G, K, 3) (None when a
    value is not finite)."""
    if not (np.isfinite(Y).all() and np.isfinite(P).all()):
        return None
    fb = _bias_many(Y - P, M, w, limit)
    if free:
        pw = P * w
        den = float(np.sum(pw * P))
        for _ in range(3 if M is not None else 1):  # (without a bias: one step, as _fit)
            k = (np.einsum("gkc,kc->g", Y - fb, pw) / den if den > 0
                 else np.ones(Y.shape[0]))
            E = Y - k[:, None, None] * P
            fb = _bias_many(E, M, w, limit)
        E = E - fb
    else:
        E = Y - P - fb
    z = np.sqrt(np.einsum("gkc,gkc,c->gk", E, E, w) / 3.0)
    return em.robust_rms_rows(z) ** 2


__all__ = ["BIAS_LIMIT", "Estimate", "Offset", "SIGMAS", "bias_matrix", "correlation_length",
           "fit_bias", "offset", "scale"]
