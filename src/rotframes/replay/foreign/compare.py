"""One measured stream held to its pose: the intervals, the pose's increments, the stream's.

:func:`design` picks the intervals a stream is judged over — the attitude's own intervals for
an angular rate, the position's for a velocity, windows of the position for an acceleration
— and the pose's increments over them; :meth:`Design.measured` integrates a reading of the
stream over the same intervals (:mod:`.increments`; docs/checks.md, "6. measured").
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.kinematics import Array

from . import error_model as em
from .increments import Integral, attitude_at, coverage, relative_rotvec, rotation_increments
from .kernels import Ends, LazyRotation, table_of
from .mapping import Attitude, Mapped
from .readings import Reading, Samples
from .segments import GAP_FACTOR

#: an acceleration's windows are long enough that the pose's noise, twice differenced, is
#: below this (m/s²) ...
ACCEL_RESOLUTION = 0.05
#: ... at most this long (s); the noise counted is the IMU point's, ``σ_p² + (σ_θ |r'|)²``
#: (the attitude's noise σ_θ carried by the lever arm given)
MAX_WINDOW = 2.0
#: an angular rate's and a velocity's intervals are long enough that the pose's noise through
#: the increment is below these (rad/s, m/s), at most MAX_WINDOW
ANGULAR_RESOLUTION = 0.01
LINEAR_RESOLUTION = 0.01
#: fewest intervals a stream is judged on
MIN_INTERVALS = 8


@dataclass
class Design:
    """A measured stream and the pose's increments it is held to.

    Attributes
    ----------
    kind : str
        ``"angular"`` (a rate, body axes), ``"linear"`` (a velocity, S components) or
        ``"accel"`` (an acceleration, S components).
    t : (M,) float64
        The stream's times, s, increasing; ``m`` (M, 3) its samples.
    ends : tuple of (K,) float64
        The intervals' ends (t0, t1), or the windows' (t−, t_c, t+) for an acceleration.
    norm : (K,) float64
        Each interval's length, or each window's kernel area (s): increments / norm are rates.
    centre : (K,) float64
        The intervals' centres, s.
    pose : dict
        The pose's increments (K, 3), rate units, by lever arm (``None``: the mount's).
    h_pose, h_stream : float
        The two streams' median steps, s.
    noise_pose : (3,) float64
        The pose's own noise propagated to an increment (rate units).
    rot_c : Rotation or None
        The attitude at the windows' centres (an acceleration's bias is turned by it).
    left_out : dict
        What was left out and why (counts).
    mask : (K, 3) bool
        The interval components judged (a position component or a twist's flagged not
        valid is left out of its residual).
    """

    kind: str
    t: Array
    m: Array
    ends: tuple[Array, ...]
    norm: Array
    centre: Array
    pose: dict[tuple[float, float, float] | None, Array]
    h_pose: float
    h_stream: float
    noise_pose: Array
    samples: Samples
    own: Attitude
    rot_c: Rotation | None = None
    left_out: dict[str, int | str] = field(default_factory=dict)
    mask: Array | None = None
    _pose_lever: object = None
    #: the readings' increments by (integrand, τ, attitude shifted): :meth:`measured`
    memo: dict[tuple[int, float, bool], tuple[object, Array]] = field(
        default_factory=dict, repr=False)
    _ends: Ends | None = field(default=None, repr=False)
    _last: tuple[object, Integral] | None = field(default=None, repr=False)
    _rate: Array | None = field(default=None, repr=False)
    #: an accelerometer's bias design (:func:`.estimates.bias_matrix`), made once
    _bias: Array | None = field(default=None, repr=False)
    #: the integrands (by id) that do not read the attitude (:meth:`measured`)
    _unturned: dict[int, object] = field(default_factory=dict, repr=False)
    #: judged sample by sample at the stream's own stamps (:class:`.point.PointDesign`)
    point: ClassVar[bool] = False

    def timing(self) -> float:
        """The timing allowance (s): one step of the slower stream (a pose integrated from
        its twist lags by half a step, a filter's output by up to a step)."""
        return max(self.h_pose, self.h_stream)

    @property
    def K(self) -> int:  # noqa: N802 - the intervals' count
        return int(self.norm.shape[0])

    def integral(self, y: Array) -> Integral:
        """The running integrals of the series y (M, 3) at the stream's stamps (II for an
        acceleration alone: the only increments that read it)."""
        return Integral.of(self.t, y, second_order=self.kind == "angular",
                           double=self.kind == "accel")

    def integrate(self, y: Array | Integral, tau: float = 0.0) -> Array:
        """The increments (K, 3), rate units, of the series y (M, 3) at the stream's stamps
        (or of its :meth:`integral`), the stamps taken ``tau`` late (the sample at stamp s is
        the motion at s − τ): :meth:`integrate_reference`'s, read from the integral's table
        at the shifted ends (:mod:`.kernels`)."""
        integ = y if isinstance(y, Integral) else self.integral(y)
        return self.end_points.increments(table_of(integ), tau)

    def integrate_many(self, y: Integral, taus: Array) -> Array:
        """:meth:`integrate` at every shift of ``taus`` (G,): (G, K, 3)
        (:meth:`.kernels.Ends.increments_many`)."""
        return self.end_points.increments_many(table_of(y), taus)

    @property
    def end_points(self) -> Ends:
        """The intervals' ends as one set of points (:class:`.kernels.Ends`), made once."""
        if self._ends is None:
            self._ends = Ends(self.kind, self.ends, self.norm, self.h_stream)
        return self._ends

    def integrate_reference(self, y: Array | Integral, tau: float = 0.0) -> Array:
        """:meth:`integrate` the straightforward way: the integral evaluated at each end
        (:meth:`.increments.Integral.at`, :meth:`.increments.Integral.rotation`)."""
        integ = y if isinstance(y, Integral) else self.integral(y)
        ends = [e + tau for e in self.ends]
        if self.kind == "angular":
            return integ.rotation(*ends) / self.norm[:, None]
        if self.kind == "linear":
            return (integ.at(ends[1]) - integ.at(ends[0])) / self.norm[:, None]
        tm, tc, tp = ends
        x = [integ.at(e, order=2) for e in (tm, tc, tp)]
        dv = (x[2] - x[1]) / (tp - tc)[:, None] - (x[1] - x[0]) / (tc - tm)[:, None]
        return dv / self.norm[:, None]

    def samples_at(self, tau: float) -> Samples:
        """The stream's samples with the attitude at their true times s − τ."""
        if tau == 0.0:
            return self.samples
        s = self.samples
        own, t = self.own, self.t - tau
        rot = LazyRotation(lambda: attitude_at(own.att_t, own.att_q, t))
        return Samples(s.m, rot, s.C, s.g, s.omega_b)  # type: ignore[arg-type]

    def measured(self, r: Reading, tau: float = 0.0, exact: bool = True) -> Array:
        """The increments of reading ``r`` of the stream (K, 3), rate units (read-only).

        ``exact``: the attitude taken at the shifted times too (else at the stamps, for a
        coarse search).  The reading is integrated once for every shift (its last integral is
        kept, :meth:`reading_integral`), once more for the attitude at shifted times only when
        that changes its integrand; its increments at τ = 0 are kept, and the last shift's
        (:attr:`memo`: the offset's estimate, then its reading's fit and its scale).
        """
        assert r.integrand is not None
        shifted = bool(exact and tau != 0.0)
        key = (id(r.integrand), float(tau), shifted)
        hit = self.memo.get(key)
        if hit is not None and hit[0] is r.integrand:
            return hit[1]
        integ = self.reading_integral(r)
        if shifted and self._unturned.get(id(r.integrand)) is not r.integrand:
            sm = self.samples_at(tau)
            y = r.integrand(sm)
            rot = sm.rot
            if isinstance(rot, LazyRotation) and not rot.made:
                # the integrand never read the attitude: its samples are the stamps' own
                # (integ.y), at this shift and every other
                self._unturned[id(r.integrand)] = r.integrand
            elif not (y.shape == integ.y.shape and np.array_equal(y, integ.y)):
                integ = self.integral(y)
        out = self.integrate(integ, tau)
        out.flags.writeable = False
        if tau != 0.0:  # the last shift's alone (the offset found, read again by its fits)
            for k in [k for k in self.memo if k[1] != 0.0]:
                del self.memo[k]
        self.memo[key] = (r.integrand, out)
        return out

    def reading_integral(self, r: Reading) -> Integral:
        """The integral of reading ``r``'s integrand at the stream's stamps (the attitude at
        them): the last reading's is kept (and taken by the next reading whose integrand gives
        the same samples, e.g. an accelerometer's with and without its lever arm)."""
        assert r.integrand is not None
        last = self._last
        if last is None or last[0] is not r.integrand:
            y = r.integrand(self.samples)
            if last is not None and y.shape == last[1].y.shape and np.array_equal(y, last[1].y):
                last = (r.integrand, last[1])  # another reading of the same integrand
            else:
                last = (r.integrand, self.integral(y))
            self._last = last
        return last[1]

    def subset(self, sel: Array) -> Design:
        """The design on the intervals ``sel`` alone (the pose's increments at the levers
        already taken, the noise and the stream's samples shared)."""
        return replace(self, ends=tuple(e[sel] for e in self.ends), norm=self.norm[sel],
                       centre=self.centre[sel], pose={k: v[sel] for k, v in self.pose.items()},
                       rot_c=None if self.rot_c is None else self.rot_c[sel],
                       mask=None if self.mask is None else self.mask[sel], _pose_lever=None,
                       memo={}, _ends=None, _last=None, _rate=None,
                       _bias=None, _unturned={})

    def pose_rate(self) -> Array:
        """|dP/dt| (K, 3) of the pose's increments (:func:`.error_model.rate_of_change`),
        made once."""
        if self._rate is None:
            self._rate = em.rate_of_change(self.centre, self.pose_at(None))
        return self._rate

    def pose_at(self, lever: tuple[float, float, float] | None) -> Array:
        """The pose's increments at the IMU point ``lever`` (S' components, m)."""
        if lever not in self.pose:
            assert callable(self._pose_lever)
            self.pose[lever] = self._pose_lever(np.asarray(lever, dtype=np.float64))
        return self.pose[lever]


def _baseline(sigma: Array, h: float, res: float, signal: float = 0.0) -> int:
    """Pose steps per interval: the fewest for which the pose's noise through the increment,
    √2 σ / (m h), is below ``res`` or below the scale the tolerance allows of the motion,
    :data:`.error_model.REL_TOL` × ``signal`` (the one-step increments' robust RMS), whichever
    is larger (at most :data:`MAX_WINDOW`): a fast vehicle is judged on short intervals."""
    res = max(res, em.REL_TOL * signal)
    need = np.sqrt(2.0) * float(np.max(sigma)) / max(res * h, 1e-300)
    return int(np.clip(np.ceil(need), 1, max(1, int(MAX_WINDOW / max(h, 1e-12)))))


def _pairs(seg: Array, t: Array, m: int, stream: Array, gap: float,
           bad_cum: Array | None) -> tuple[Array, int, int]:
    """Pose samples (i, i + m), i = 0, m, 2m ..., in one segment, inside the stream's span."""
    i = np.arange(0, t.shape[0] - m, m)
    cs = np.concatenate([[0], np.cumsum(seg[1:] != seg[:-1])])
    same = (seg[i] >= 0) & (cs[i + m] == cs[i])
    n_seg = int((~same).sum())
    i = i[same]
    ok = coverage(stream, t[i], t[i + m], gap)
    if bad_cum is not None:
        j0 = np.searchsorted(stream, t[i], "left")
        j1 = np.searchsorted(stream, t[i + m], "right")
        ok &= bad_cum[j1] == bad_cum[j0]
    return i[ok], n_seg, int((~ok).sum())


def design(mp: Mapped, kind: str, t_ns: Array, meas: Array, C: Array, lever: Array,
           bad: Array | None = None, other: Callable[..., Design | str | None] | None = None
           ) -> Design | str:
    """The intervals and the pose's increments a stream is judged on, or why there are none.

    Parameters
    ----------
    mp : Mapped
        The mapped log (its pose at its own stamps: ``mp.own``).
    kind : str
        ``"angular"``, ``"linear"`` or ``"accel"``.
    t_ns : (M,) int64
        The stream's stamps; ``meas`` (M, 3) its samples (NaN rows are left out).
    C : (3, 3) float64
        The mount (IMU -> S'), identity for a twist.
    lever : (3,) float64
        The IMU point in S' (the claimed reading's), m.
    bad : (M,) or (M, 3) bool, optional
        Samples (or their components) flagged not valid: an interval holding one is left out
        (or that component of it).
    other : callable, optional
        Another design, tried first on the stream's samples (``other(own, kind, t, m,
        samples, h_m, left, bad_cum, comp_cum, pos_cum)``: the design, why none, or None
        where it does not apply): a stream slower than its pose, :func:`.point.point_design`.

    Returns
    -------
    Design or str
    """
    own = mp.own
    assert own is not None
    t = mp.seconds(t_ns)
    order = np.argsort(t, kind="stable")
    t, m = t[order], np.asarray(meas, dtype=np.float64)[order]
    keep = np.isfinite(m).all(axis=1)
    bad_c = None
    if bad is not None:
        bad = np.asarray(bad, bool)[order]
        if bad.ndim == 2:
            bad_c, bad = bad, None
    keep[1:] &= np.diff(t) > 0
    left: dict[str, int | str] = {}
    if (~keep).any():
        left["samples not finite or repeated"] = int((~keep).sum())
    t, m = t[keep], m[keep]
    bad_cum = None
    if bad is not None and bad[keep].any():
        left["samples flagged not valid"] = int(bad[keep].sum())
        bad_cum = np.concatenate([[0], np.cumsum(bad[keep])])
    comp_cum = None
    if bad_c is not None and bad_c[keep].any():
        left["sample components flagged not valid"] = int(bad_c[keep].sum())
        comp_cum = np.concatenate([np.zeros((1, 3), np.int64), np.cumsum(bad_c[keep], axis=0)])
    pos_cum = None
    if own.pos_ok is not None and not own.pos_ok.all():
        pos_cum = np.concatenate([np.zeros((1, 3), np.int64), np.cumsum(~own.pos_ok, axis=0)])
    if t.shape[0] < 4:
        return f"{t.shape[0]} samples"
    h_m = em.median_step(t)
    gap = GAP_FACTOR * max(h_m, 1e-12)
    rot = _attitude_at_stamps(own, t)
    g = np.asarray(mp.gravity, dtype=np.float64)

    made: list[tuple[Array, Array]] = []

    def omega_b() -> tuple[Array, Array]:
        # ω (S components) and b at the stream's stamps: the attitude's increments, and the
        # positions joined by lines; made once (every reading and shift asks for the same)
        if not made:
            made.append(_omega_b())
        return made[0]

    def _omega_b() -> tuple[Array, Array]:
        dth = rotation_increments(own.att_q)
        dt = np.diff(own.att_t)
        j = np.clip(np.searchsorted(own.att_t, t, "right") - 1, 0, dt.shape[0] - 1)
        w_body = dth[j] / np.maximum(dt[j], 1e-12)[:, None]
        w_S = rot.apply(w_body)  # the attitude at the stamps (made above)
        b = np.stack([np.interp(t, own.t, own.pos[:, c]) for c in range(3)], axis=1)
        return w_S, b

    samples = Samples(m, rot, np.asarray(C, dtype=np.float64), g, omega_b)
    if other is not None:  # (a stream slower than its pose: each sample at its own stamp)
        pd = other(own, kind, t, m, samples, h_m, left, bad_cum, comp_cum, pos_cum)
        if pd is not None:
            return pd

    if kind == "angular":
        h_p = em.median_step(own.att_t)
        sig = _seg_noise(own.att_seg, _angles(own.att_q))
        mm = max(_baseline(sig, h_p, ANGULAR_RESOLUTION, _signal(own.att_seg, own.att_t,
                                                                  _angles(own.att_q))),
                 int(np.ceil(h_m / max(h_p, 1e-12))))
        i, n_seg, n_cov = _pairs(own.att_seg, own.att_t, mm, t, gap, bad_cum)
        t0, t1 = own.att_t[i], own.att_t[i + mm]
        norm = t1 - t0
        P = relative_rotvec(own.att_q[i], own.att_q[i + mm]) / norm[:, None]  # Log(R_i R_j ᵀ)
        ends: tuple[Array, ...] = (t0, t1)
        noise = np.sqrt(2.0) * sig / max(mm * h_p, 1e-12)
        centre = 0.5 * (t0 + t1)
        pose: dict = {None: P}
        pose_lever = None
        first = last = None
    elif kind == "linear":
        h_p = em.median_step(own.t)
        sig = _seg_noise(own.seg, own.pos)
        mm = max(_baseline(sig, h_p, LINEAR_RESOLUTION, _signal(own.seg, own.t, own.pos)),
                 int(np.ceil(h_m / max(h_p, 1e-12))))
        i, n_seg, n_cov = _pairs(own.seg, own.t, mm, t, gap, bad_cum)
        t0, t1 = own.t[i], own.t[i + mm]
        norm = t1 - t0
        P = (own.pos[i + mm] - own.pos[i]) / norm[:, None]
        ends = (t0, t1)
        noise = np.sqrt(2.0) * sig / max(mm * h_p, 1e-12)
        centre = 0.5 * (t0 + t1)
        pose = {None: P}
        pose_lever = None
        first, last = i, i + mm
    else:
        h_p = em.median_step(own.t)
        sig = _seg_noise(own.seg, own.pos)
        sig_th = float(np.max(_seg_noise(own.att_seg, _angles(own.att_q))))
        arm = float(np.linalg.norm(lever))
        sig_x = np.hypot(float(np.max(sig)), arm * sig_th)
        need = np.sqrt(np.sqrt(6.0) * sig_x / ACCEL_RESOLUTION)
        mm = int(np.clip(np.ceil(max(need, 2.0 * h_m, 2.0 * h_p) / max(h_p, 1e-12)), 1,
                         max(1, int(MAX_WINDOW / max(h_p, 1e-12)))))
        rot_p = attitude_at(own.att_t, own.att_q, own.t)
        k = np.arange(mm, own.t.shape[0] - mm, mm)
        same = (own.seg[k - mm] == own.seg[k]) & (own.seg[k + mm] == own.seg[k]) & (own.seg[k] >= 0)
        # every sample in between in the segment too (a flagged sample splits it)
        cs = np.concatenate([[0], np.cumsum(own.seg[1:] != own.seg[:-1])])
        same &= cs[k + mm] == cs[k - mm]
        k = k[same]
        tm, tc, tp = own.t[k - mm], own.t[k], own.t[k + mm]
        ok = coverage(t, tm, tp, gap)
        if bad_cum is not None:
            j0, j1 = np.searchsorted(t, tm, "left"), np.searchsorted(t, tp, "right")
            ok &= bad_cum[j1] == bad_cum[j0]
        n_seg = int((~same).sum())
        n_cov = int((~ok).sum())
        k, tm, tc, tp = k[ok], tm[ok], tc[ok], tp[ok]
        ends = (tm, tc, tp)
        norm = 0.5 * (tp - tm)
        centre = tc
        first, last = k - mm, k + mm
        sel = np.unique(np.concatenate([k - mm, k, k + mm]))

        def pose_lever(arm: Array, k=k, mm=mm, sel=sel) -> Array:  # noqa: ANN001
            x = own.pos.copy()
            if np.any(arm != 0):
                x[sel] = x[sel] + rot_p[sel].apply(arm)
            dv = (x[k + mm] - x[k]) / (own.t[k + mm] - own.t[k])[:, None] - (
                x[k] - x[k - mm]) / (own.t[k] - own.t[k - mm])[:, None]
            return dv / (0.5 * (own.t[k + mm] - own.t[k - mm]))[:, None]

        pose = {None: pose_lever(np.asarray(lever, dtype=np.float64))}
        noise = np.sqrt(6.0) * np.hypot(sig, arm * sig_th) / max(mm * h_p, 1e-12) ** 2
    left["interval"] = f"{mm} pose steps"
    mask = np.ones((norm.shape[0], 3), bool)
    if pos_cum is not None and first is not None and last is not None:
        mask &= pos_cum[last + 1] == pos_cum[first]
    if comp_cum is not None:
        j0 = np.searchsorted(t, ends[0], "left")
        j1 = np.searchsorted(t, ends[-1], "right")
        mask &= comp_cum[j1] == comp_cum[j0]
    if not mask.all():
        left["interval components flagged not valid"] = int((~mask).sum())
    keep_k = mask.any(axis=1)
    if not keep_k.all():
        ends = tuple(e[keep_k] for e in ends)
        norm, centre, mask = norm[keep_k], centre[keep_k], mask[keep_k]
        pose = {key: v[keep_k] for key, v in pose.items()}
        if pose_lever is not None:
            inner = pose_lever

            def pose_lever(arm: Array, inner=inner, keep_k=keep_k) -> Array:  # noqa: ANN001
                return inner(arm)[keep_k]
    if n_seg:
        left["intervals across a gap, a reset or a flagged sample"] = n_seg
    if n_cov:
        left["intervals the stream does not cover"] = n_cov
    if norm.shape[0] < MIN_INTERVALS:
        return (f"{norm.shape[0]} intervals of the pose inside the stream's span "
                f"(fewer than {MIN_INTERVALS})")

    rot_c = attitude_at(own.att_t, own.att_q, centre) if kind == "accel" else None
    d = Design(kind, t, m, ends, norm, centre, pose, h_p, h_m, noise, samples, own, rot_c,
               left, mask=mask)
    d._pose_lever = pose_lever
    d.pose[tuple(float(x) for x in lever)] = pose[None]  # type: ignore[index]
    return d


def _signal(seg: Array, t: Array, x: Array) -> float:
    """The robust RMS of |Δx/Δt| over one pose step inside the segments (rate units)."""
    if t.shape[0] < 3:
        return 0.0
    dt = np.diff(t)
    same = (seg[1:] == seg[:-1]) & (seg[1:] >= 0) & (dt > 0)
    if not same.any():
        return 0.0
    rate = np.linalg.norm(np.diff(x, axis=0)[same], axis=1) / dt[same]
    return em.robust_rms(rate)[0]


#: the attitude at the last stream's stamps (an IMU's gyro and accelerometer share them)
_AT_STAMPS: list[tuple[Array, Array, Rotation]] = []


def _attitude_at_stamps(own: Attitude, t: Array) -> Rotation:
    """:func:`.increments.attitude_at` of the pose's attitude at the stamps ``t``, the last
    stamps' kept."""
    if _AT_STAMPS:
        q, t0, rot = _AT_STAMPS[0]
        if q is own.att_q and t0.shape == t.shape and np.array_equal(t0, t):
            return rot
    rot = attitude_at(own.att_t, own.att_q, t)
    _AT_STAMPS[:] = [(own.att_q, t, rot)]
    return rot


#: the last attitude's :func:`_angles` (every design of a log asks for them, up to 3 times)
_ANGLES: list[tuple[Array, Array]] = []


def _angles(q: Array) -> Array:
    """The attitude as the running sum of its body increments (continuous; for its noise: the
    path's own third difference is far below the noise at the attitude's rate)."""
    if _ANGLES and _ANGLES[0][0] is q:
        return _ANGLES[0][1]
    out = np.cumsum(np.concatenate([np.zeros((1, 3)), rotation_increments(q)]), axis=0)
    out.flags.writeable = False
    _ANGLES[:] = [(q, out)]
    return out


def _seg_noise(seg: Array, x: Array) -> Array:
    """The pose's white noise per component (:func:`.error_model.pose_noise`), the median over
    its segments weighted by their samples."""
    ids, start = np.unique(seg, return_index=True)
    vals, wts = [], []
    for sid, a in zip(ids, start, strict=True):
        if sid < 0:
            continue
        idx = np.flatnonzero(seg == sid) if ids.shape[0] < 50 else np.arange(a, a + 1)
        if idx.shape[0] >= 8:
            vals.append(em.pose_noise(x[idx]))
            wts.append(idx.shape[0])
    if not vals:
        return np.zeros(3)
    return np.max(np.stack(vals)[np.argsort(wts)[-3:]], axis=0)


__all__ = ["Design", "design"]
