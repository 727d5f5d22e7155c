"""A stream slower than its pose: each sample judged at its own stamp.

A gyro logged at 9 Hz against a 28 Hz attitude (a PX4 ``sensor_combined`` decimated by the
logger) holds samples that are instantaneous or short-window readings (PX4's
``gyro_integral_dt``: 4 ms), not integrals over the 111 ms between them: joining them by lines
and integrating over the attitude's intervals (:mod:`.compare`) averages the motion away and
keeps their noise.  Here the pose, the faster stream, is differentiated locally at each
sample's stamp instead (:func:`local_rate`: a cubic fitted to its path's 2m + 1 samples about
the stamp, its slope there; m the fewest, at least 2, for which the path's noise through the
slope is below the resolution, :func:`_points`), and the comparison is made at the stream's
own rate: the sample against the pose's rate there (docs/checks.md, "6. measured", A stream
slower than its pose).  The path is the attitude's body increments summed (its derivative is
the body rate) or the positions (a velocity).

A time offset τ (the sample stamped s is the motion at s − τ) moves the pose's window, not the
samples: the stream is never interpolated between its own samples, whose noise would change
with the shift (a shift half-way between two samples halves a white noise's variance, and a
cost would be least there whatever the offset).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from rotframes.kinematics import Array

from . import error_model as em
from .compare import ANGULAR_RESOLUTION, LINEAR_RESOLUTION, MIN_INTERVALS, Design, _angles
from .estimates import (
    COARSE_SHIFTS,
    MAX_OFFSET,
    MAX_WIDE,
    OFFSET_SPAN,
    SIGMAS,
    Estimate,
    _fit,
    correlation_length,
    orthogonal_to_pose,
)
from .kernels import finite_rows, row_sq
from .mapping import Attitude
from .readings import Reading, Samples
from .segments import GAP_FACTOR

#: a stream is judged sample by sample when its median step is at least this many of its pose's
#: (below, the pose's intervals of ⌈h_m/h_p⌉ steps each hold about one sample: .compare)
POINT_RATIO = 2.0
RESOLUTION = {"angular": ANGULAR_RESOLUTION, "linear": LINEAR_RESOLUTION}


def local_rate(tp: Array, x: Array, s: Array, m: int) -> tuple[Array, Array]:
    """The derivative at times ``s`` (K,) of a path x (N, 3) sampled at ``tp`` (N,): a cubic
    fitted by least squares to its 2m + 1 samples about each time (m ≥ 2), its slope there.

    Exact for a cubic path (the mean rate over a window errs by ẍ‴ T²/24: a 3 Hz wobble
    over 71 ms reads 8 % low; interpolating the path between samples loses as much again);
    for the attitude the path is the running sum of its body increments, whose derivative
    is the body rate.  Vectorised: one batched 4 × 4 solve.

    Returns
    -------
    rate : (K, 3) float64
    gain : (K,) float64
        The rate's noise per unit of the path's white noise σ: √((VᵀV)⁻¹)₁₁ (1/s).
    """
    n = tp.shape[0]
    c = np.clip(np.searchsorted(tp, s), m, n - 1 - m)
    idx = c[:, None] + np.arange(-m, m + 1)[None, :]
    scale = np.maximum(tp[idx[:, -1]] - tp[idx[:, 0]], 1e-12)[:, None]
    v = (tp[idx] - s[:, None]) / scale
    V = np.stack([np.ones_like(v), v, v * v, v * v * v], axis=2)
    A = np.einsum("kni,knj->kij", V, V)
    B = np.einsum("kni,knc->kic", V, x[idx] - x[c][:, None, :])
    coef = np.linalg.solve(A, B)
    inv11 = np.linalg.solve(A, np.broadcast_to(np.eye(4)[:, 1:2], (s.shape[0], 4, 1)))[:, 1, 0]
    return coef[:, 1, :] / scale, np.sqrt(np.maximum(inv11, 0.0)) / scale[:, 0]


@dataclass
class PointDesign(Design):
    """:class:`.compare.Design` of a stream slower than its pose: interval k is centred on
    sample ``j[k]`` (stamp ``centre[k]``), the sample itself its measured value, the pose's
    local rate there its pose value; :meth:`pose_shifted` the pose's at the stamps − τ."""

    point: ClassVar[bool] = True
    j: Array = field(default_factory=lambda: np.zeros(0, np.int64))
    half: float = 0.0
    #: the pose's path its rate is the derivative of (the attitude's body increments summed,
    #: or the positions) at its stamps, and the samples each side of a stamp its fit takes
    path_t: Array = field(default_factory=lambda: np.zeros(0))
    path: Array = field(default_factory=lambda: np.zeros((0, 3)))
    npts: int = 2
    #: the time each sample averages over (s): its format's, else its own step
    window: float = 0.0
    _y0: dict[int, tuple[object, Array]] = field(default_factory=dict, repr=False)

    def pose_shifted(self, tau: float) -> Array:
        """The pose's rate (K, 3) at every sample's stamp s less τ (the motion a sample late by
        τ holds): :func:`local_rate` of its path over its 2m + 1 samples about s − τ."""
        return local_rate(self.path_t, self.path, self.centre - tau, self.npts)[0]

    def values(self, r: Reading) -> Array:
        """Reading ``r``'s value at the samples judged (K, 3), kept per reading (read-only)."""
        assert r.integrand is not None
        hit = self._y0.get(id(r.integrand))
        if hit is None or hit[0] is not r.integrand:
            y = np.asarray(r.integrand(self.samples), dtype=np.float64)[self.j]
            y.flags.writeable = False
            hit = (r.integrand, y)
            self._y0[id(r.integrand)] = hit
        return hit[1]

    def measured(self, r: Reading, tau: float = 0.0, exact: bool = True) -> Array:
        """Reading ``r``'s values, against the pose's at the stamps − τ: ``Y + P(0) − P(τ)``,
        so that ``measured − pose`` is the residual ``Y − P(τ)`` of the unscaled reading."""
        y = self.values(r)
        if tau == 0.0:
            return y
        return y + self.pose_at(None) - self.pose_shifted(tau)

    def integrate(self, y: object, tau: float = 0.0) -> Array:
        """The samples of a series y (M, 3) at the stream's stamps that are judged (K, 3)."""
        arr = np.asarray(getattr(y, "y", y), dtype=np.float64)[self.j]
        return arr if tau == 0.0 else arr + self.pose_at(None) - self.pose_shifted(tau)

    def integrate_many(self, y: object, taus: Array) -> Array:
        """:meth:`integrate` at every shift (G, K, 3)."""
        return np.stack([self.integrate(y, float(t)) for t in taus])

    def timing(self) -> float:
        """The timing allowance (s): the pose's step (a filter's output lags by up to one)
        plus half the window each sample averages over (stamped at its end, its mean is half
        the window late): the format's window when it says (PX4 ``gyro_integral_dt``), else
        the stream's own step.  The samples' spacing adds no lag to a value read at its
        stamp."""
        return self.h_pose + 0.5 * self.window

    def subset(self, sel: Array) -> PointDesign:
        out = super().subset(sel)
        assert isinstance(out, PointDesign)
        return replace(out, j=self.j[sel], _y0={})


def point_design(own: Attitude, kind: str, t: Array, m: Array, samples: Samples, h_m: float,
                 left: dict[str, int | str], bad_cum: Array | None, comp_cum: Array | None,
                 pos_cum: Array | None, window: float | None = None
                 ) -> PointDesign | str | None:  # (:func:`.compare.design`'s ``other``)
    """The design of a stream sample by sample, or None when it is not slower than its pose
    (by :data:`POINT_RATIO`) or is an acceleration (judged on windows of the position).

    Parameters
    ----------
    own : Attitude
        The pose at its own stamps.
    kind : str
        ``"angular"`` or ``"linear"``.
    t : (M,) float64
        The stream's times, s (sorted, finite samples only); ``m`` (M, 3) its samples.
    samples : Samples
        Its samples for the readings.
    h_m : float
        Its median step, s.
    left : dict
        What was left out so far (added to).
    bad_cum, comp_cum, pos_cum : array or None
        Cumulative counts of the stream's samples flagged not valid, of its components, and of
        the positions' components flagged not valid (:func:`.compare.design`).
    window : float, optional
        The time (s) each sample averages over, when the format says (PX4
        ``gyro_integral_dt``); unknown, a sample may be the mean over its whole step.

    Returns
    -------
    PointDesign, str (why there is nothing to judge) or None
    """
    if kind == "angular":
        tp, seg, x = own.att_t, own.att_seg, _angles(own.att_q)
    elif kind == "linear":
        tp, seg, x = own.t, own.seg, own.pos
    else:
        return None
    h_p = em.median_step(tp)
    if tp.shape[0] < 4 or h_m < POINT_RATIO * h_p:
        return None
    sig_w = _white_noise(x, seg)
    mm = _points(tp, sig_w, h_p, h_m, RESOLUTION[kind])
    half = mm * h_p  # the fit's reach each side of a stamp
    t0, t1 = t - half, t + half
    ok = (t0 >= tp[0]) & (t1 <= tp[-1])
    # the pose's samples about each window: one segment, no gap (a step of the pose longer
    # than GAP_FACTOR of its median), none flagged
    i0 = np.clip(np.searchsorted(tp, t0, "right") - 1, 0, tp.shape[0] - 1)
    i1 = np.clip(np.searchsorted(tp, t1, "left"), 0, tp.shape[0] - 1)
    cs = np.concatenate([[0], np.cumsum(seg[1:] != seg[:-1])])
    big = np.concatenate([[0], np.cumsum(np.diff(tp) > GAP_FACTOR * h_p)])
    same = (seg[i0] >= 0) & (cs[i1] == cs[i0]) & (big[i1] == big[i0])
    n_seg = int((ok & ~same).sum())
    ok &= same
    if bad_cum is not None:
        ok &= bad_cum[1:] == bad_cum[:-1]  # the sample itself not flagged
    j = np.flatnonzero(ok)
    left["interval"] = (f"a cubic over {2 * mm + 1} pose samples about each sample (the "
                        "stream is slower than its pose)")
    if n_seg:
        left["samples whose window crosses a gap, a reset or a flagged pose"] = n_seg
    n_out = int((~ok).sum()) - n_seg
    if n_out:
        left["samples outside the pose's span or flagged not valid"] = n_out
    mask = np.ones((j.shape[0], 3), bool)
    if kind == "linear" and pos_cum is not None:
        mask &= pos_cum[i1[j] + 1] == pos_cum[i0[j]]
    if comp_cum is not None:
        mask &= comp_cum[j + 1] == comp_cum[j]
    if not mask.all():
        left["sample components flagged not valid"] = int((~mask).sum())
    keep = mask.any(axis=1)
    j, mask = j[keep], mask[keep]
    if j.shape[0] < MIN_INTERVALS:
        return f"{j.shape[0]} samples inside the pose's span (fewer than {MIN_INTERVALS})"
    centre = t[j]
    norm = np.full(j.shape[0], 2.0 * half)
    P, gain = local_rate(tp, x, centre, mm)
    noise = np.full(3, sig_w * float(np.median(gain)))  # the path's white noise through the fit
    d = PointDesign(kind, t, m, (centre - half, centre + half), norm, centre, {}, h_p, h_m,
                    noise, samples, own, None, left, mask=mask, j=j, half=half,
                    window=h_m if window is None else min(float(window), h_m),
                    path_t=tp, path=x, npts=mm)
    d.pose[None] = P
    d.pose[(0.0, 0.0, 0.0)] = P
    return d


def _white_noise(x: Array, seg: Array) -> float:
    """The pose's white noise σ per sample (the largest over components), from its third
    differences at one and two steps inside its segments.

    ``Δ³_h x = x‴ h³ + ε``, var ε = 20σ² for white noise: with the robust variances v₁ of the
    one-step and v₂ of the two-step differences, the motion's part scales by 2⁶ and the
    noise's not, ``20σ² = v₁ − (v₂ − v₁)/63`` (:func:`.error_model.pose_noise` takes all of
    Δ³ as noise, right at a pose's own rate for slow motion: a 3 Hz wobble at 28 Hz reads as
    5 mrad of noise there)."""
    def var3(step: int) -> Array:
        d = x[3 * step:] - 3 * x[2 * step:-step] + 3 * x[step:-2 * step] - x[:-3 * step]
        same = (seg[3 * step:] == seg[:-3 * step]) & (seg[:-3 * step] >= 0)
        if int(same.sum()) < 8:
            return np.zeros(3)
        d = d[same]
        mad = np.median(np.abs(d - np.median(d, axis=0)), axis=0) / em.MAD_NORMAL
        return mad * mad

    if x.shape[0] < 16:
        return 0.0
    v1, v2 = var3(1), var3(2)
    noise = np.maximum(v1 - np.maximum(v2 - v1, 0.0) / 63.0, 0.0) / 20.0
    return float(np.sqrt(np.max(noise)))


def _points(tp: Array, sigma: float, h: float, h_m: float, res: float) -> int:
    """Samples m each side of a stamp the pose's cubic takes (:func:`local_rate`): the fewest,
    at least 2, for which the path's noise through the slope is below ``res`` (the resolution
    the intervals are chosen for, :mod:`.compare`), at most the stream's own step each side
    (beyond, the fit smooths the motion that the samples, one a step, resolve)."""
    top = max(2, int(np.floor(h_m / max(h, 1e-12) + 1e-9)))
    n = tp.shape[0]
    if n < 2 * top + 2:
        return 2
    for m in range(2, top + 1):
        s = tp[n // 2: n // 2 + 1] + 0.5 * h
        if sigma * float(local_rate(tp, np.zeros((n, 3)), s, m)[1][0]) <= res:
            return m
    return top


def offset(d: PointDesign, r: Reading, M: Array | None, sigma: Array, limit: float,
           free_scale: bool = True) -> Estimate:
    """The time offset τ of a stream judged sample by sample, with σ_τ.

    The residual ``e(τ) = Y − k P(τ) − M b`` (P(τ) :meth:`PointDesign.pose_shifted`; k profiled
    with ``free_scale``, b fitted): the least robust cost Σ_k min(Σ_c w_c e_kc², SIGMAS²) over
    shifts of half a pose step up to ± min(:data:`.estimates.MAX_OFFSET`, ¼ span), the range
    doubled while the least lies at its end (up to :data:`.estimates.MAX_WIDE`), then
    Gauss-Newton on ``J = ∂e/∂τ = −k ∂P/∂τ`` (central differences of the pose, which is smooth
    at its own rate; J orthogonal to P and the bias's constant when k is fitted).  σ_τ is the
    sandwich error of the step, ``σ_τ² = n_u Σ u_k² / (Σ w J²)²``, ``u_k = Σ_c w_c J_kc e_kc``,
    n_u the correlation length of u: here J is the pose's slope, smooth at its own rate, so
    ``Σ w J²`` is the cost's curvature (:func:`.estimates.offset`, whose J is made from the
    stream's own noisy samples, needs the curvature measured instead).
    """
    w = 1.0 / np.maximum(sigma, 1e-300) ** 2
    Y = d.values(r)
    if d.mask is not None:
        Y = np.where(d.mask, Y, 0.0)
    span = float(d.centre[-1] - d.centre[0])
    lim = min(MAX_OFFSET, OFFSET_SPAN * span)
    wide = min(MAX_WIDE, OFFSET_SPAN * span)

    def resid(tau: float) -> tuple[Array, float]:
        P = d.pose_shifted(tau)
        if d.mask is not None:
            P = np.where(d.mask, P, 0.0)
        return _fit(Y, P, M, w, limit, free_scale)

    def cost(tau: float) -> float:
        e, _ = resid(tau)
        return float(np.sum(np.minimum(row_sq(e, w), SIGMAS ** 2)))

    while True:
        step = max(0.5 * d.h_pose, 2.0 * lim / (COARSE_SHIFTS - 1))
        n = int(lim / step)
        grid = np.arange(-n, n + 1) * step
        c = np.array([cost(float(x)) for x in grid])
        if not np.isfinite(c).any():
            return Estimate(0.0, float("inf"), False, "no usable samples")
        found = int(np.nanargmin(c))
        if found not in (0, grid.shape[0] - 1) or lim >= wide:
            break
        lim = min(2.0 * lim, wide)
    tau = float(grid[found])
    h = max(0.25 * d.h_pose, 1e-4)
    at_end = found in (0, grid.shape[0] - 1)
    J = e = np.zeros((0, 3))
    ok = np.zeros(0, bool)
    den = 0.0
    for _ in range(1 if at_end else 12):
        e, k = resid(tau)
        J = -k * (d.pose_shifted(tau + h) - d.pose_shifted(tau - h)) / (2.0 * h)
        if d.mask is not None:
            J = np.where(d.mask, J, 0.0)
        P = d.pose_shifted(tau)
        ok = finite_rows(J, e, P) & ~em.spikes(np.sqrt(row_sq(e, w)))
        if free_scale and ok.any():
            J = orthogonal_to_pose(J, P, ok, w, M is not None)
        den = float(np.sum(J[ok] ** 2 * w))
        if den <= 0:
            return Estimate(tau, float("inf"), False, "no motion")
        dt = float(np.clip(-np.sum(J[ok] * e[ok] * w) / den, -step, step))
        if at_end or abs(dt) < 1e-3 * h:
            break
        tau += dt
    u = np.sum(J[ok] * e[ok] * w, axis=1)
    n_u = correlation_length(u[:, None])
    sig = float(np.sqrt(n_u * float(np.sum(u * u)))) / den
    why = ""
    if at_end:
        why = "the cost is least at the end of the range searched"
    elif abs(tau) <= SIGMAS * sig:
        why = f"within {SIGMAS:g} σ of 0"
    return Estimate(tau, sig, why == "", why)


__all__ = ["POINT_RATIO", "PointDesign", "offset", "point_design"]
