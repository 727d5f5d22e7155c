"""A stream slower than its pose: each sample judged at its own stamp.

A gyro logged at 9 Hz against a 28 Hz attitude (a PX4 ``sensor_combined`` decimated by the
logger) holds samples that are instantaneous or short-window readings (PX4's
``gyro_integral_dt``: 4 ms), not integrals over the 111 ms between them: joining them by lines
and integrating over the attitude's intervals (:mod:`.compare`) averages the motion away and
keeps their noise.  Here the pose, the faster stream, is differentiated locally at each
sample's stamp instead, over ``[s_j − T/2, s_j + T/2]`` (T a few of its own steps, the fewest
for which its own noise through the increment is below the resolution, as
:func:`.compare._baseline`), and the comparison is made at the stream's own rate: the sample
against the pose's rate there (docs/checks.md, "6. measured", A stream slower than its pose).

- an angular rate: ``Log(R(s − T/2) R(s + T/2)ᵀ) / T``, the attitude interpolated (nlerp) at the
  two ends between its own samples;
- a velocity: ``(b(s + T/2) − b(s − T/2)) / T``, the positions joined by lines.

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
from .compare import (
    ANGULAR_RESOLUTION,
    LINEAR_RESOLUTION,
    Design,
    _angles,
    _baseline,
    _seg_noise,
    _signal,
)
from .estimates import (
    COARSE_SHIFTS,
    MAX_OFFSET,
    MAX_WIDE,
    OFFSET_SPAN,
    SIGMAS,
    Estimate,
    _fit,
    correlation_length,
)
from .increments import relative_rotvec
from .kernels import finite_rows, row_sq
from .mapping import Attitude
from .readings import Reading, Samples
from .segments import GAP_FACTOR

#: a stream is judged sample by sample when its median step is at least this many of its pose's
#: (below, the pose's intervals of ⌈h_m/h_p⌉ steps each hold about one sample: .compare)
POINT_RATIO = 2.0


def _nlerp(t_att: Array, q: Array, t: Array) -> Array:
    """The attitude's quaternions (continuous, scalar last) at times ``t`` (K,) by normalised
    linear interpolation between its samples (:func:`.increments.attitude_at`), unnormalised."""
    i = np.clip(np.searchsorted(t_att, t, "right") - 1, 0, t_att.shape[0] - 2)
    w = np.clip((t - t_att[i]) / (t_att[i + 1] - t_att[i]), 0.0, 1.0)[:, None]
    return (1.0 - w) * q[i] + w * q[i + 1]


@dataclass
class PointDesign(Design):
    """:class:`.compare.Design` of a stream slower than its pose: interval k is centred on
    sample ``j[k]`` (stamp ``centre[k]``), the sample itself its measured value, the pose's
    local rate there its pose value; :meth:`pose_shifted` the pose's at the stamps − τ."""

    point: ClassVar[bool] = True
    j: Array = field(default_factory=lambda: np.zeros(0, np.int64))
    half: float = 0.0
    #: the time each sample averages over (s): its format's, else its own step
    window: float = 0.0
    _y0: dict[int, tuple[object, Array]] = field(default_factory=dict, repr=False)

    def pose_shifted(self, tau: float) -> Array:
        """The pose's rate (K, 3) over ``[s − τ − T/2, s − τ + T/2]`` at every sample's stamp s:
        the motion a sample late by τ holds."""
        s = self.centre - tau
        t0, t1 = s - self.half, s + self.half
        own: Attitude = self.own
        if self.kind == "angular":
            return relative_rotvec(_nlerp(own.att_t, own.att_q, t0),
                                   _nlerp(own.att_t, own.att_q, t1)) / self.norm[:, None]
        x0 = np.stack([np.interp(t0, own.t, own.pos[:, c]) for c in range(3)], axis=1)
        x1 = np.stack([np.interp(t1, own.t, own.pos[:, c]) for c in range(3)], axis=1)
        return (x1 - x0) / self.norm[:, None]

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
                 ) -> PointDesign | str | None:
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
        res = ANGULAR_RESOLUTION
    elif kind == "linear":
        tp, seg, x = own.t, own.seg, own.pos
        res = LINEAR_RESOLUTION
    else:
        return None
    h_p = em.median_step(tp)
    if tp.shape[0] < 4 or h_m < POINT_RATIO * h_p:
        return None
    sig = _seg_noise(seg, x)
    # the pose's noise through its window need only be small beside the stream's own noise
    # per sample (a third of it adds 5 % in quadrature), which no window averages down: the
    # shortest window keeps the motion at the sample's stamp
    mm = _baseline(sig, h_p, max(res, _sample_noise(m) / 3.0), _signal(seg, tp, x))
    half = 0.5 * mm * h_p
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
    left["interval"] = f"{mm} pose steps about each sample (the stream is slower than its pose)"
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
    from .compare import MIN_INTERVALS
    if j.shape[0] < MIN_INTERVALS:
        return f"{j.shape[0]} samples inside the pose's span (fewer than {MIN_INTERVALS})"
    centre = t[j]
    norm = np.full(j.shape[0], 2.0 * half)
    noise = np.sqrt(2.0) * sig / max(2.0 * half, 1e-12)
    d = PointDesign(kind, t, m, (centre - half, centre + half), norm, centre, {}, h_p, h_m,
                    noise, samples, own, None, left, mask=mask, j=j, half=half,
                    window=h_m if window is None else min(float(window), h_m))
    P = d.pose_shifted(0.0)
    d.pose[None] = P
    d.pose[(0.0, 0.0, 0.0)] = P
    return d


def _sample_noise(m: Array) -> float:
    """The stream's white noise per sample, the least over its components: the robust σ of its
    second differences over √6 (var Δ²m = 6σ² for white noise; the motion between samples
    counts too, so the least component is taken)."""
    if m.shape[0] < 5:
        return 0.0
    d2 = m[2:] - 2.0 * m[1:-1] + m[:-2]
    mad = np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0)
    return float(np.min(mad)) / em.MAD_NORMAL / np.sqrt(6.0)


def offset(d: PointDesign, r: Reading, M: Array | None, sigma: Array, limit: float,
           free_scale: bool = True) -> Estimate:
    """The time offset τ of a stream judged sample by sample, with σ_τ.

    The residual ``e(τ) = Y − k P(τ) − M b`` (P(τ) :meth:`PointDesign.pose_shifted`; k profiled
    with ``free_scale``, b fitted): the least robust cost Σ_k min(Σ_c w_c e_kc², SIGMAS²) over
    shifts of half a pose step up to ± min(:data:`.estimates.MAX_OFFSET`, ¼ span), the range
    doubled while the least lies at its end (up to :data:`.estimates.MAX_WIDE`), then
    Gauss-Newton on ``J = ∂e/∂τ = −k ∂P/∂τ`` (central differences of the pose, which is smooth
    at its own rate; J orthogonal to P and the bias's constant when k is fitted).  σ_τ is the
    sandwich error of the step, ``σ_τ² = n_u Σ u_k² / (Σ w J²)²``, ``u_k = Σ_c w_c J_kc e_kc``
    (as :func:`.estimates.offset`).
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
            Jc, Pc = J, P
            if M is not None:  # the bias's constant
                Jc, Pc = J - J[ok].mean(axis=0), P - P[ok].mean(axis=0)
            pp = float(np.sum(Pc[ok] ** 2 * w))
            J = Jc - (float(np.sum(Jc[ok] * Pc[ok] * w)) / pp) * Pc if pp > 0 else Jc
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
