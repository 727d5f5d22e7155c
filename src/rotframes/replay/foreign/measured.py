"""The ``measured`` checks: each measured vector of a foreign log against its pose's.

Every measured vector is compared with the same quantity derived from the pose
(:mod:`.mapping`), with a tolerance from the data's own noise.  What each reading claims, the
tolerance and the diagnosis: docs/checks.md, "6. measured"; the method: :func:`check_vector`.
"""

from __future__ import annotations

from collections.abc import Callable
from copy import deepcopy
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from rotframes.kinematics import Array, cross, to_S, to_Sp
from rotframes.replay.checks import CheckResult, Report

from . import error_model as em
from .estimates import MAX_OFFSET, OFFSET_SPAN, Offset, clipped_bias, estimate_offset, lsq_scale
from .mapping import FrameAt, Mapped, Mount
from .mount import MountEstimate, angle_between, estimate_mount, omega_imu, specific_force
from .smoothing import OUTLIER_SIGMAS

#: the values of :attr:`MeasuredResult.status`
STATUSES = ("pass", "fail", "not measured")
#: the values of :attr:`MeasuredResult.cause` (None when the stream passes)
CAUSES = ("basis", "sign", "scale", "time offset", "lever arm", "gravity missing",
          "gravity sign", "imu rotation", "derivative frame", "not measured", "unknown")
#: the evidence series of a :class:`MeasuredResult`: arrays, left out of its JSON
EVIDENCE = ("t", "residual", "tolerance", "measured", "derived", "offset_estimate")


def _empty(*shape: int) -> Array:
    return np.zeros((0, *shape), dtype=np.float64)


@dataclass
class MeasuredResult(CheckResult):
    """A ``measured`` line: one measured vector of a foreign log held to its pose's.

    The verdict (``status``: ``pass``, ``fail`` or ``not measured``; ``cause``: None when it
    passes, else one of :data:`CAUSES`), the nuisance estimates as the data fit them, and the
    evidence series, one row per judged sample.  :class:`CheckResult`'s ``worst`` is the worst
    residual magnitude, ``tol`` the RMS tolerance and ``ratio`` RMS / tolerance; its ``t`` is
    the evidence series here (the worst residual's time is ``t_worst``).

    Attributes
    ----------
    cause : str or None
        The mistake the data name (:data:`CAUSES`), None when the stream passes.
    scale : float or None
        measured ≈ scale · derived (+ bias), least squares.
    time_offset : dict or None
        ``{"value": τ, "sigma": σ, "significant": bool}``, s: the stream's stamps minus the
        pose's.
    bias : list of float or None
        A gyro's bias, rad/s, its own axes.
    imu_rotation : list of float or None
        ``[x, y, z, w]``: the rotation ``/tf_static`` would carry from the pose's child frame
        to the IMU frame, as the data fit it.
    lever_arm : list of float or None
        ``[x, y, z]`` m: the IMU point in the pose's child frame, as the data fit it.
    frames : dict
        The frames' own names: ``parent`` (``odom``), ``child`` (``base_link``), ``sensor``
        (``imu_link``, or the twist's frame).
    t : (n,) float64
        The judged samples' times, s on the mapped Run's clock.
    residual : (n,) float64
        ``|measured − derived|`` per sample, in ``unit``.
    tolerance : (n,) float64
        The per-sample tolerance on ``residual``, in ``unit``.
    measured, derived : (n, 3) float64
        The measured vector and the claimed reading of it derived from the pose.
    detail_verbose : str
        The textbook reading (∂S b in S' components ...), for ``--verbose`` and the JSON.
    """

    source: str = ""
    basis: str = ""
    axes: str = ""
    unit: str = ""
    cause: str | None = None
    q: float = 0.0
    best_q: float = 0.0
    rms: float = 0.0
    rms_rel: float = 0.0
    worst_rel: float = 0.0
    t_worst: float | None = None
    signal_rms: float = 0.0
    noise_measured: float = 0.0
    noise_derived: float = 0.0
    not_judged: int = 0
    best: dict[str, Any] = field(default_factory=dict)
    readings: list[dict[str, Any]] = field(default_factory=list)
    time_offset: dict[str, Any] | None = None
    gravity: list[float] | None = None
    bias: list[float] | None = None
    scale: float | None = None
    scale_sigma: float | None = None
    outliers: int = 0
    pose_outlier_samples: int = 0
    imu_rotation: list[float] | None = None
    lever_arm: list[float] | None = None
    frames: dict[str, str] = field(default_factory=dict)
    detail_verbose: str = ""
    offset_estimate: Any = field(default=None, repr=False)
    t: Array = field(default_factory=_empty, repr=False)  # type: ignore[assignment]
    residual: Array = field(default_factory=_empty, repr=False)
    tolerance: Array = field(default_factory=_empty, repr=False)
    measured: Array = field(default_factory=lambda: _empty(3), repr=False)
    derived: Array = field(default_factory=lambda: _empty(3), repr=False)

    def line(self) -> str:
        if self.status == "skip":
            return f"SKIP  {self.cls:<11} {self.name}: {self.detail}"
        return f"{self.status.upper():<5} {self.cls:<11} {self.detail}"

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready fields: every field but the evidence series (:data:`EVIDENCE`)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in EVIDENCE}
        return deepcopy(out)


@dataclass(frozen=True)
class Reading:
    """One way to read a measured vector: what it would be, and the mistake it names.

    ``label`` is the textbook reading (∂S b in S' components ...), ``short`` the same in the
    frames' own names, ``cause`` the mistake (:data:`CAUSES`; "" for the claimed reading).
    """

    label: str
    quantity: str
    basis: str
    sign: float
    lever_arm: bool
    predict: Callable[[FrameAt], Array]
    mistake: str = ""
    gravity: str = "a − g"
    cause: str = ""
    short: str = ""


@dataclass
class Names:
    """The frames' own names: S (``parent``), S' (``child``), the sensor's frame."""

    parent: str = "S"
    child: str = "S'"
    sensor: str = ""

    def of(self, basis: str) -> str:
        return self.child if basis == "Sp" else self.parent


def _rms(x: Array) -> float:
    return float(np.sqrt(np.mean(np.sum(x * x, axis=1)))) if x.size else 0.0


def _fmt(x: float, unit: str) -> str:
    return f"{x:.2g} {unit}"


def _pct(x: float) -> str:
    return f"{100 * x:.2g} %"


def _vec(v: Any, fmt: str = ".3g") -> str:
    return "(" + ", ".join(format(float(x), fmt) for x in v) + ")"


# -- readings ----------------------------------------------------------------------------
def _in(basis: str, f: FrameAt, v_S: Array) -> Array:
    return to_Sp(f.R, v_S) if basis == "Sp" else v_S


def _other(basis: str) -> str:
    return "S" if basis == "Sp" else "Sp"


def _bname(basis: str) -> str:
    return "S'" if basis == "Sp" else "S"


def linear_readings(basis: str, conv: str, nm: Names | None = None) -> list[Reading]:
    """The readings of a linear velocity (twist.linear, EuRoC v_RS_R) given in ``basis``."""
    nm = nm or Names()
    o = _other(basis)
    c = f" ({conv})" if conv else ""
    v = f"velocity of {nm.child} in {nm.parent}"
    return [
        Reading(f"∂S b in {_bname(basis)} components{c}", "b_S", basis, 1.0, False,
                lambda f: _in(basis, f, f.b_S), short=f"{v}, {nm.of(basis)} axes{c}"),
        Reading(f"∂S b in {_bname(o)} components", "b_S", o, 1.0, False,
                lambda f: _in(o, f, f.b_S), "the other basis"
                + (": a twist written in the parent frame" if o == "S" else ""),
                cause="basis", short=f"{v}, {nm.of(o)} axes"),
        Reading(f"∂S' b in {_bname(basis)} components", "b_Sp", basis, 1.0, False,
                lambda f: _in(basis, f, f.b_Sp), "∂S' b = ḃ_S − ω×b taken for ∂S b",
                cause="derivative frame", short=f"∂S'b (differentiated in {nm.child})"),
        Reading(f"∂S' b in {_bname(o)} components", "b_Sp", o, 1.0, False,
                lambda f: _in(o, f, f.b_Sp), "∂S' b for ∂S b, in the other basis",
                cause="derivative frame",
                short=f"∂S'b (differentiated in {nm.child}), {nm.of(o)} axes"),
        Reading(f"−∂S b in {_bname(basis)} components", "b_S", basis, -1.0, False,
                lambda f: -_in(basis, f, f.b_S), "the sign flipped", cause="sign",
                short=f"−({v})"),
    ]


def angular_readings(basis: str, conv: str, nm: Names | None = None) -> list[Reading]:
    """The readings of an angular velocity (twist.angular) given in ``basis``."""
    nm = nm or Names()
    o = _other(basis)
    c = f" ({conv})" if conv else ""
    w = f"ω of {nm.child} in {nm.parent}"
    return [
        Reading(f"ω in {_bname(basis)} components{c}", "omega", basis, 1.0, False,
                lambda f: _in(basis, f, f.omega), short=f"{w}, {nm.of(basis)} axes{c}"),
        Reading(f"ω in {_bname(o)} components", "omega", o, 1.0, False,
                lambda f: _in(o, f, f.omega), "the other basis", cause="basis",
                short=f"{w}, {nm.of(o)} axes"),
        Reading(f"−ω in {_bname(basis)} components", "omega", basis, -1.0, False,
                lambda f: -_in(basis, f, f.omega), "the sign flipped", cause="sign",
                short=f"−({w})"),
    ]


def _imu_axes(m: Mount, f: FrameAt, v_S: Array, basis: str = "Sp") -> Array:
    """IMU components of a vector.

    IMU components Cᵀ (v)' of a vector given in S components (``basis`` "S": Cᵀ (v), the S
    components taken for S' ones).
    """
    v = to_Sp(f.R, v_S) if basis == "Sp" else v_S
    return v @ m.C  # rows: Cᵀ v


def gyro_readings(m: Mount, nm: Names | None = None) -> list[Reading]:
    """The readings of an IMU's angular_velocity (REP 145) on mount ``m``."""
    nm = nm or Names(sensor=m.frame)
    return [
        Reading(f"ω in IMU ({m.frame}) axes (REP 145)", "omega", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, f.omega), short=f"ω, {m.frame} axes (REP 145)"),
        Reading("ω in S components", "omega", "S", 1.0, True,
                lambda f: _imu_axes(m, f, f.omega, "S"), "S components for IMU axes",
                cause="basis", short=f"ω in {nm.parent} axes"),
        Reading(f"−ω in IMU ({m.frame}) axes", "omega", "Sp", -1.0, True,
                lambda f: -_imu_axes(m, f, f.omega), "the gyro's sign flipped", cause="sign",
                short=f"−ω, {m.frame} axes"),
    ]


def _a_imu(m: Mount, f: FrameAt, lever: bool = True) -> Array:
    """a at the IMU point, S components (7.6a) with v' = a' = 0."""
    if not lever:
        return f.b_SS
    rp = to_S(f.R, np.broadcast_to(m.lever_arm, f.b.shape))
    return f.b_SS + cross(f.omega_dot, rp) + cross(f.omega, cross(f.omega, rp))


def accel_readings(m: Mount, g: Array, nm: Names | None = None) -> list[Reading]:
    """The readings of an IMU's linear_acceleration (REP 145) on mount ``m``, gravity g in S."""
    nm = nm or Names(sensor=m.frame)
    ax = f"IMU ({m.frame}) axes"
    return [
        Reading(f"a − g at the IMU point in {ax} (REP 145)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) - g),
                short=f"a − g at {m.frame}, its axes (REP 145)"),
        Reading("a − g at O' (lever arm left out)", "a_SS", "Sp", 1.0, False,
                lambda f: _imu_axes(m, f, _a_imu(m, f, False) - g),
                "the lever-arm terms ω̇×r' + ω×(ω×r') left out", cause="lever arm",
                short=f"a − g at {nm.child}'s origin (lever arm left out)"),
        Reading("a (gravity left out)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f)), "gravity left out", "a",
                cause="gravity missing", short="a (gravity left out)"),
        Reading("a + g (gravity with the wrong sign)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) + g), "gravity with the wrong sign",
                "a + g", cause="gravity sign", short="a + g (gravity's sign reversed)"),
        Reading(f"−(a − g) in {ax}", "a_SS", "Sp", -1.0, True,
                lambda f: -_imu_axes(m, f, _a_imu(m, f) - g), "the sign flipped",
                cause="sign", short="−(a − g)"),
        Reading("a − g in S components", "a_SS", "S", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) - g, "S"),
                "S components for IMU axes", cause="basis", short=f"a − g in {nm.parent} axes"),
    ]


# -- one measured vector -----------------------------------------------------------------
#: (the older rule, kept for the PX4 mix-ups of :mod:`.px4`) another reading fitting this many
#: times better than the claimed one names the diagnosis
BETTER = 2.0
#: a cause is named when its reading fits within tolerance, or fits this many times better
#: than the claimed reading ...
CAUSE_VS_CLAIMED = 3.0
#: ... and this many times better than the best reading of another cause
CAUSE_VS_RUNNER_UP = 2.0
#: largest bias fitted (a plausible sensor's): gyro rad/s, accelerometer m/s²
BIAS_LIMIT = {"gyro": 0.1, "accel": 1.0}
#: samples on which the other readings and the derived noise are evaluated (at most)
SUBSAMPLE = 50_000
#: samples the IMU's mount is fitted on (at most)
MOUNT_SAMPLES = 30_000
#: the derived noise's per-sample RMS is taken over this many smoothing bandwidths
NOISE_WINDOW_BANDWIDTHS = 10.0
#: measured samples within this many bandwidths (and 2 pose steps) of a pose outlier: not judged
OUTLIER_BANDWIDTHS = 3.0
#: a mount angle above this many standard errors (and MIN_MOUNT_DEG) is a turned mount
MOUNT_SIGMAS = 4.0
MIN_MOUNT_DEG = 2.0
#: the longest line (characters, besides "FAIL  measured    ")
MAX_DETAIL = 142


@dataclass
class Context:
    """What every measured check of a mapped log shares: its frames, bandwidth, outliers."""

    mp: Mapped
    names: Names
    bandwidth: float
    pose_step: float
    pose_jitter: float
    outlier_t: Array
    #: the frame motion at a stream's stamps, shared by the streams with the same stamps
    frames: dict[int, FrameAt] = field(default_factory=dict)

    def frame_at(self, t_ns: Array, t: Array, at_knots: bool) -> FrameAt:
        """The pose's frame motion at the (sorted) times ``t`` of the stamps ``t_ns``."""
        key = id(t_ns)
        if key not in self.frames:
            self.frames[key] = self.mp.at_knots() if at_knots else self.mp.frame_at(t)
        return self.frames[key]


def _context(mp: Mapped) -> Context:
    bw = max(max(s.pos.bandwidth, s.quat.bandwidth) for s in mp.segments)
    out = []
    for s in mp.segments:  # the ends are not judged anyway (and bent by the end conditions)
        tt = s.t[np.union1d(s.pos.outliers, s.quat.outliers)]
        lo, hi = s.judged_span
        out.append(tt[(tt >= lo) & (tt <= hi)])
    return Context(mp, Names(mp.pose.parent, mp.pose.child), bw, em.median_step(mp.t),
                   em.stamp_jitter(mp.t), np.concatenate(out) if out else np.zeros(0))


def _near(t: Array, marks: Array, half: float) -> Array:
    """Samples of ``t`` within ``half`` of any of ``marks`` (sorted)."""
    if marks.size == 0:
        return np.zeros(t.shape[0], bool)
    marks = np.sort(marks)
    i = np.clip(np.searchsorted(marks, t), 1, marks.size) - 1
    j = np.clip(i + 1, 0, marks.size - 1)
    return (np.abs(t - marks[i]) <= half) | (np.abs(t - marks[j]) <= half)


@dataclass
class _Cand:
    reading: Reading
    q: float
    bias: Array
    rms: float = 0.0
    p: Array | None = None  # its prediction on the subsample, when not reading.predict(f_s)


def check_vector(ctx: Context | Mapped, name: str, source: str, t_ns: Array, meas: Array,
                 readings: list[Reading], unit: str, *, axes: str, kind: str | None = None,
                 sensor: str | None = None, mount: Mount | None = None,
                 est: MountEstimate | None = None, offset: Offset | None = None,
                 quantity_note: str = "", fit_bias: bool = False,
                 gravity: Array | None = None) -> MeasuredResult:
    """Judge one measured vector against its claimed reading; name the mistake if one fits.

    Parameters
    ----------
    ctx : Context or Mapped
        The mapped log and what its checks share (a Mapped: its own Context).
    name, source : str
        The vector and its stream, for the line.
    t_ns : (M,) int64
        Its stamps, ns.
    meas : (M, 3) float64
        The measured vector.
    readings : list of Reading
        ``readings[0]`` the claimed reading, the others the usual mistakes.
    unit : str
        Its unit, for the line.
    axes : str
        The frame whose axes it is in.
    kind : str, optional
        ``"linear"``, ``"angular"``, ``"gyro"`` or ``"accel"`` (the bias fitted); default from
        ``fit_bias`` (a gyro) and ``gravity`` (an accelerometer), else a velocity.
    sensor : str, optional
        The sensor's frame, for ``frames`` (default ``axes``).
    mount : Mount, optional
        An IMU's mount as given (/tf_static or the options).
    est : MountEstimate, optional
        The IMU's mount as the data fit it.
    offset : Offset, optional
        The stream's time offset when another stream with the same stamps estimated it (an
        IMU's accelerometer takes its gyro's); else it is estimated here.
    quantity_note : str, optional
        A note on the quantity, for the verbose line.
    fit_bias, gravity : optional
        The older way of saying ``kind`` (a gyro; an accelerometer with g in S).

    Returns
    -------
    MeasuredResult

    Notes
    -----
    The claimed reading (REP 105 / REP 145, :func:`linear_readings` ...) is evaluated at every
    judged sample, with a gyro's or accelerometer's bias fitted (its magnitude at most
    :data:`BIAS_LIMIT`); the per-sample tolerance is :func:`.error_model.tolerance` and the fit
    statistic ``q = √(mean (r_i/tol_i)²)``: the stream passes when q ≤ 1.  The other readings
    (the usual mistakes, the fitted scale, the significant time offset, the mount as the data fit
    it) are scored the same way on at most :data:`SUBSAMPLE` samples; a failing stream's cause is
    the best one's when it fits (q ≤ 1), or fits :data:`CAUSE_VS_CLAIMED` times better than the
    claimed reading and :data:`CAUSE_VS_RUNNER_UP` times better than the best reading of another
    cause; else ``unknown``.
    """
    if isinstance(ctx, Mapped):
        ctx = _context(ctx)
    if kind is None:
        kind = "gyro" if fit_bias else "accel" if gravity is not None else "linear"
    sensor = sensor or axes
    mp = ctx.mp
    claimed = readings[0]
    nm = ctx.names
    frames = {"parent": nm.parent, "child": nm.child, "sensor": sensor}
    res = MeasuredResult(name, "measured", quantity=claimed.quantity, source=source,
                         basis=claimed.basis, axes=axes, unit=unit, frames=frames,
                         gravity=mp.gravity.tolist() if kind == "accel" else None)
    t = mp.seconds(t_ns)
    order = np.argsort(t, kind="stable")
    t, meas = t[order], np.asarray(meas, dtype=np.float64)[order]
    fin = np.isfinite(meas).all(axis=1)
    if fin.sum() >= 2 and np.all(np.ptp(meas[fin], axis=0) == 0):
        return _not_measured(res, f"{short_source(source)}: every sample is "
                             f"{_vec(meas[fin][0])} {unit}: the field is not filled")
    at_knots = t.shape[0] == mp.n and np.array_equal(t, mp.t)
    f = ctx.frame_at(t_ns, t, at_knots)
    ok = f.ok & fin
    near = _near(t, ctx.outlier_t, OUTLIER_BANDWIDTHS * ctx.bandwidth + 2 * ctx.pose_step)
    n_near = int((ok & near).sum())
    ok &= ~near
    res.not_judged = int((~ok).sum())
    if ok.sum() < 8:
        return _not_measured(res, f"{short_source(source)}: {int(ok.sum())} samples within "
                             "the pose's segments: nothing to judge")
    idx = np.flatnonzero(ok)
    tj, mj = t[ok], meas[ok]
    res.samples = int(ok.sum())
    blim = BIAS_LIMIT.get(kind, 0.0)
    p0 = claimed.predict(f)[ok]
    b0 = est_bias(mj, p0, blim)
    # -- the error model
    stride = max(1, idx.shape[0] // SUBSAMPLE)
    sub = idx[::stride]
    ts = t[sub]
    f_s, fb_s = _take(f, sub), mp.frame_at(ts, boot=True)
    p0_s = claimed.predict(f_s)
    step_s = em.median_step(ts)
    win = int(max(9, NOISE_WINDOW_BANDWIDTHS * ctx.bandwidth / max(step_s, 1e-12))) | 1
    sd_s = em.local_rms(claimed.predict(fb_s) - p0_s, win)
    sigma_d = np.interp(tj, ts, sd_s)
    sigma_m = em.robust_noise(mj)
    step = em.median_step(tj)
    lag = 0.5 * max(step, ctx.pose_step)
    jitter = float(np.hypot(em.stamp_jitter(tj), ctx.pose_jitter))
    rate = em.rate_of_change(tj, p0)
    tol = em.tolerance(sigma_m, sigma_d, rate, lag, jitter)
    resid = mj - p0 - b0
    mag = np.linalg.norm(resid, axis=1)
    ratio = mag / np.maximum(tol, 1e-300)
    outl = em.outliers(ratio)
    q0 = em.fit_statistic(ratio, ~outl)
    tol_s = tol[::stride]
    m_s = mj[::stride]
    keep_s = ~outl[::stride]

    def q_of(p: Array) -> tuple[float, Array]:
        b = est_bias(m_s, p, blim)
        r = np.linalg.norm(m_s - p - b, axis=1) / np.maximum(tol_s, 1e-300)
        return em.fit_statistic(r, keep_s & np.isfinite(r)), b

    def rms_of(p: Array, b: Array) -> float:
        d = m_s - p - b
        return _rms(d[np.isfinite(d).all(axis=1) & keep_s])

    q0_s, _ = q_of(p0_s)
    # -- nuisance estimates
    k, k_sig, _ = lsq_scale(mj, p0, intercept=blim > 0)
    res.scale = k
    res.scale_sigma = k_sig
    if blim > 0:
        res.bias = b0.tolist()
    n_corr = max(1.0, 2.0 * ctx.bandwidth / max(step, 1e-12))
    pad = min(MAX_OFFSET, OFFSET_SPAN * float(tj[-1] - tj[0])) + 2 * step
    inner = np.zeros(ts.shape[0], bool)
    for seg in mp.segments:
        lo, hi = seg.judged_span
        inner |= (ts >= lo + pad) & (ts <= hi - pad)

    def predict_at(times: Array) -> tuple[Array, Array]:
        fa = mp.frame_at(times)
        return claimed.predict(fa), fa.ok

    def fits_at(tau: float) -> float:
        p, okk = predict_at(ts - tau)
        p = np.where(okk[:, None], p, np.nan)
        return q_of(p)[0]

    off = offset if offset is not None else estimate_offset(ts, m_s, predict_at, fits_at,
                                                            inner & keep_s, n_corr)
    res.offset_estimate = off
    if off is not None:
        res.time_offset = off.to_dict()
    # -- the candidates
    cands = [_Cand(claimed, q0_s, b0)]
    for r in readings[1:]:
        q, b = q_of(r.predict(f_s))
        cands.append(_Cand(r, q, b))
    if k > 0 and abs(k - 1.0) > 1e-9:
        rs = Reading(f"{k:.4g} × ({claimed.label})", claimed.quantity, claimed.basis, k,
                     claimed.lever_arm, lambda fa, k=k: k * claimed.predict(fa),
                     f"scaled by {k:.4g}", cause="scale", short=f"{k:.4g} × the claimed")
        q, b = q_of(k * p0_s)
        cands.append(_Cand(rs, q, b))
    if off is not None and off.significant:
        tau = off.value
        ro = Reading(f"{claimed.label} at t − {tau:.4g} s", claimed.quantity, claimed.basis,
                     1.0, claimed.lever_arm, claimed.predict, f"stamps offset {tau:+.4g} s",
                     cause="time offset", short=f"the claimed, stamps offset {tau * 1e3:+.3g} ms")
        p_off, ok_off = predict_at(ts - tau)
        cands.append(_Cand(ro, fits_at(tau), b0, p=np.where(ok_off[:, None], p_off, np.nan)))
    if est is not None and mount is not None:
        cands.extend(_mount_cands(mount, est, kind, mp.gravity, f_s, q_of))
    for c in cands:  # the RMS residual of each reading, on the same samples as its q
        c.rms = rms_of(c.p if c.p is not None else c.reading.predict(f_s), c.bias)
    res.readings = [{"reading": c.reading.label, "cause": c.reading.cause or None,
                     "quantity": c.reading.quantity, "basis": c.reading.basis,
                     "sign": c.reading.sign, "lever_arm": c.reading.lever_arm, "q": c.q,
                     "rms": c.rms} for c in cands]
    # -- the evidence
    res.t, res.residual, res.tolerance = tj, mag, tol
    res.measured, res.derived = mj, p0 + b0
    iw = int(np.argmax(mag))
    res.rms, res.worst, res.t_worst = _rms(resid), float(mag[iw]), float(tj[iw])
    res.signal_rms = _rms(p0)
    res.rms_rel = res.rms / res.signal_rms if res.signal_rms > 0 else float("inf")
    res.worst_rel = res.worst / res.signal_rms if res.signal_rms > 0 else float("inf")
    res.noise_measured = sigma_m
    res.noise_derived = float(np.sqrt(np.mean(sigma_d ** 2)))
    res.tol = float(np.sqrt(np.mean(tol ** 2)))
    res.q = q0
    res.ratio = q0
    res.outliers = int(outl.sum())
    res.pose_outlier_samples = n_near
    if est is not None:
        res.imu_rotation = est.quat_xyzw
        res.lever_arm = None if est.lever_arm is None else [float(x) for x in est.lever_arm]
    # -- the decision
    # a significant offset beyond the timing term's allowance contradicts the tolerance
    late = bool(off is not None and off.significant
                and abs(off.value) - 3.0 * off.sigma > lag)
    res.status = "pass" if q0 <= 1.0 and not late else "fail"
    res.failures = int(res.status == "fail")
    best = min(cands[1:], key=lambda c: c.q) if len(cands) > 1 else cands[0]
    others = [c for c in cands[1:] if c.reading.cause != best.reading.cause]
    runner = min(others, key=lambda c: c.q) if others else None
    if res.status == "fail":
        named = best.q <= 1.0 or (
            q0_s >= CAUSE_VS_CLAIMED * best.q
            and (runner is None or runner.q >= CAUSE_VS_RUNNER_UP * best.q))
        res.cause = (best.reading.cause or "unknown") if named else "unknown"
        if late and q0 <= 1.0:
            res.cause = "time offset"
            best = next(c for c in cands if c.reading.cause == "time offset")
    else:
        best = cands[0]
    # the reading the verdict rests on: the claimed one when it passes, else the best other
    res.best = {"reading": best.reading.label, "cause": best.reading.cause or None,
                "quantity": best.reading.quantity, "basis": best.reading.basis,
                "sign": best.reading.sign, "lever_arm": best.reading.lever_arm, "q": best.q,
                "rms": best.rms}
    if kind == "accel":
        res.best["gravity"] = best.reading.gravity
    res.best_q = best.q
    res.detail = _line(res, claimed, best, runner, off, est, mount, q0_s)
    res.detail_verbose = _verbose(res, claimed, cands, off, est, mount, quantity_note, lag)
    return res


def est_bias(meas: Array, pred: Array, limit: float) -> Array:
    """The bias fitted to a reading: the mean residual, at most ``limit`` in magnitude."""
    ok = np.isfinite(pred).all(axis=1)
    return clipped_bias(meas[ok], pred[ok], limit)


def _take(f: FrameAt, idx: Array) -> FrameAt:
    return FrameAt(f.ok[idx], f.b[idx], f.b_S[idx], f.b_SS[idx], f.R[idx], f.omega[idx],
                   f.omega_dot[idx])


def _mount_cands(m: Mount, est: MountEstimate, kind: str, g: Array, f_s: FrameAt,
                 q_of: Callable[[Array], tuple[float, Array]]) -> list[_Cand]:
    out = []
    ang = np.degrees(angle_between(m.C, est.C))
    rot_sig = np.degrees(est.rotation_sigma)
    turned = ang > max(MOUNT_SIGMAS * rot_sig, MIN_MOUNT_DEG)
    arm = est.lever_arm if est.lever_arm is not None else m.lever_arm
    # one mistake per reading: the turned axes with the lever arm given (the data's when none
    # was), the data's lever arm with the axes given
    arm_rot = m.lever_arm if m.lever_known else arm
    if kind == "gyro" and turned:
        r = Reading(f"ω in IMU axes turned {ang:.3g}° (the data's mount)", "omega", "Sp", 1.0,
                    True, lambda fa: omega_imu(fa, est.C), "the IMU's axes turned",
                    cause="imu rotation", short=f"ω in {m.frame} axes turned {ang:.3g}°")
        out.append(_Cand(r, *q_of(r.predict(f_s))))
    if kind == "accel":
        if turned:
            r = Reading(f"a − g in IMU axes turned {ang:.3g}° (the data's mount)", "a_SS", "Sp",
                        1.0, True, lambda fa: specific_force(fa, est.C, arm_rot, g),
                        "the IMU's axes turned", cause="imu rotation",
                        short=f"a − g in {m.frame} axes turned {ang:.3g}°")
            out.append(_Cand(r, *q_of(r.predict(f_s))))
        if est.lever_arm is not None and not np.allclose(est.lever_arm, m.lever_arm):
            r = Reading(f"a − g at r' = {_vec(arm)} m (the data's lever arm)", "a_SS", "Sp",
                        1.0, True, lambda fa: specific_force(fa, m.C, arm, g),
                        "the lever arm", cause="lever arm",
                        short=f"a − g at r' = {_vec(arm, '.2g')} m")
            out.append(_Cand(r, *q_of(r.predict(f_s))))
    return out


def _not_measured(res: MeasuredResult, why: str) -> MeasuredResult:
    res.status, res.cause, res.detail = "not measured", "not measured", why
    res.detail_verbose = why
    return res


_CAUSE_TEXT = {
    "sign": "the sign is flipped",
    "derivative frame": "the derivative taken in the moving frame",
    "gravity missing": "gravity left out",
    "gravity sign": "gravity with the wrong sign",
}


def _cause_text(res: MeasuredResult, best: Reading, off: Offset | None,
                est: MountEstimate | None, mount: Mount | None) -> str:
    c = res.cause or ""
    nm = res.frames
    if c == "basis" and best.basis == res.basis and best.mistake:
        return best.mistake  # the same frame's axes in another convention (NED/ENU ...)
    if c == "basis":
        other = nm["child"] if best.basis == "Sp" else nm["parent"]
        return f"components in {other} axes, not {res.axes}'s"
    if c == "scale":
        return f"scaled by {res.scale:.4g} ± {res.scale_sigma:.1g}"
    if c == "time offset" and off is not None:
        return (f"stamps offset {off.value * 1e3:+.3g} ms ± {off.sigma * 1e3:.2g} ms from the "
                "pose's")
    if c == "imu rotation" and est is not None and mount is not None:
        ang = np.degrees(angle_between(mount.C, est.C))
        return (f"IMU axes are turned from {nm['child']} by {ang:.3g}°: publish it in "
                "/tf_static or give --imu-rotation")
    if c == "lever arm" and est is not None and est.lever_arm is not None and mount is not None:
        said = "/tf_static says" if mount.lever_known else "assumed"
        return (f"lever arm: {said} {_vec(mount.lever_arm, '.2g')} m, the data fit "
                f"{_vec(est.lever_arm, '.2g')} m")
    return _CAUSE_TEXT.get(c, best.mistake or c)


def short_source(source: str) -> str:
    """A stream's name for a line: a CSV's folder/file and column stem, else as it is.

    ``/x/mav0/imu0/data.csv columns w_RS_S_x w_RS_S_y w_RS_S_z`` -> ``imu0/data.csv w_RS_S``.
    """
    if " columns " not in source:
        return source
    path, cols = source.split(" columns ", 1)
    parts = path.replace("\\", "/").rstrip("/").split("/")
    names = cols.split()
    stem = names[0][:-2] if names and names[0].endswith(("_x", "_X")) else " ".join(names)
    return "/".join(parts[-2:]) + " " + stem


def _line(res: MeasuredResult, claimed: Reading, best: _Cand, runner: _Cand | None,
          off: Offset | None, est: MountEstimate | None, mount: Mount | None,
          q0_s: float) -> str:
    """The one line of a check (at most ~:data:`MAX_DETAIL` characters), frames' own names."""
    u = res.unit
    src = short_source(res.source)
    fig = f"q {res.q:.2g}: rms {_fmt(res.rms, u)} ({_pct(res.rms_rel)}), tol {_fmt(res.tol, u)}"
    head = f"{src} = {claimed.short or claimed.label}"
    if res.status == "pass":
        first = []
        if mount is not None and est is not None and not mount.rotation_known:
            ang = np.degrees(angle_between(mount.C, est.C))
            first.append(f"no /tf_static: mount estimated, {ang:.2g}° from {res.frames['child']}")
        extras = []
        if off is not None and off.significant:
            extras.append(f"offset {off.value * 1e3:+.2g} ms")
        return _fit(head, [*first, fig, *extras])
    if res.cause == "unknown":
        return _fit(f"{src}: no known mistake fits", [
            f"as {claimed.short or claimed.label} q {res.q:.2g}",
            (f"best: {best.reading.short or best.reading.label} q {best.q:.2g}"
             if best.reading is not claimed else ""),
            fig])
    why = _cause_text(res, best.reading, off, est, mount)
    better = f"{q0_s / best.q:.3g}x better than claimed" if best.q > 0 else "exactly"
    as_ = best.reading.short or best.reading.label
    for text in (f"{src}: {why}; fits as {as_}: q {best.q:.2g}, {better} (q {res.q:.2g})",
                 f"{src}: {why}; q {best.q:.2g}, {better} (q {res.q:.2g})",
                 f"{src}: {why}"):
        if len(text) <= MAX_DETAIL:
            return text
    return text


def _fit(head: str, parts: list[str]) -> str:
    parts = [p for p in parts if p]
    while parts and len(head) + sum(len(p) + 2 for p in parts) > MAX_DETAIL:
        parts.pop()
    return "; ".join([head, *parts]) if parts else head[:MAX_DETAIL + 20]


def _verbose(res: MeasuredResult, claimed: Reading, cands: list[_Cand], off: Offset | None,
             est: MountEstimate | None, mount: Mount | None, note: str, lag: float) -> str:
    u = res.unit
    nm = res.frames
    out = [f"{res.source} claimed: {claimed.label}{note} (S = {nm['parent']}, "
           f"S' = {nm['child']}); {res.samples} samples judged"
           + (f", {res.not_judged} not" if res.not_judged else ""),
           f"tolerance per sample: 3 √(σ_m² + σ_d²) + |ṗ| δt: σ_m {res.noise_measured:.3g} {u}, "
           f"σ_d {res.noise_derived:.3g} {u} (RMS), δt {lag * 1e3:.3g} ms; "
           f"rms {res.rms:.3g} {u}, worst {res.worst:.3g} {u} at t={res.t_worst:.6g} s"]
    if res.outliers:
        out.append(f"{res.outliers} outlier samples (residual > 5 tol) set aside")
    if res.pose_outlier_samples:
        out.append(f"{res.pose_outlier_samples} samples near pose outliers or jumps not judged")
    out.append("readings: " + "; ".join(f"{c.reading.label} q {c.q:.3g}" for c in cands))
    if res.scale is not None:
        out.append(f"scale {res.scale:.5g} ± {res.scale_sigma:.2g}"
                   + (f", bias {_vec(res.bias)} {u}" if res.bias is not None else ""))
    if off is not None:
        out.append(f"stamps − pose stamps {off.value * 1e3:+.4g} ms ± {off.sigma * 1e3:.2g} ms"
                   + (": significant" if off.significant else f": not significant ({off.why})"))
    if est is not None and mount is not None:
        ang = np.degrees(angle_between(mount.C, est.C))
        said = mount.source
        out.append(f"mount as the data fit it: rotation {_vec(est.quat_xyzw, '.4f')} (x, y, z, w), "
                   f"{ang:.3g}° ± {np.degrees(est.rotation_sigma):.2g}° from the one used ({said})"
                   + (f"; lever arm {_vec(est.lever_arm)} ± {_vec(est.lever_sigma, '.1g')} m, "
                      f"used {_vec(mount.lever_arm)} m" if est.lever_arm is not None else ""))
    return "\n".join(out)


# -- every measured vector of a mapped log -----------------------------------------------
def _mount_estimate(ctx: Context, m: Mount) -> MountEstimate | None:
    mp = ctx.mp
    imu = m.imu
    t = mp.seconds(imu.t_ns)
    order = np.argsort(t, kind="stable")
    stride = max(1, t.shape[0] // MOUNT_SAMPLES)
    sel = order[::stride]
    f = mp.frame_at(t[sel])
    gy = None if imu.angular_velocity is None else np.asarray(imu.angular_velocity)[sel]
    ac = None if imu.linear_acceleration is None else np.asarray(imu.linear_acceleration)[sel]
    for x in (gy, ac):
        if x is not None and np.all(np.ptp(x[np.isfinite(x).all(axis=1)], axis=0) == 0):
            return None  # a field not filled
    step = em.median_step(t[sel])
    n_corr = max(1.0, 2.0 * ctx.bandwidth / max(step, 1e-12))
    return estimate_mount(f, gy, ac, mp.gravity, n_corr, prior=m.lever_arm)


def check_measured(mp: Mapped) -> list[MeasuredResult | CheckResult]:
    """The ``measured`` lines of a mapped log.

    Parameters
    ----------
    mp : Mapped
        The mapped log.

    Returns
    -------
    list of MeasuredResult or CheckResult
        Its twists' and IMUs' lines (each with its time offset, scale and bias, an IMU's with
        its mount as the data fit it), and the stamp issues of the pose.
    """
    out: list[MeasuredResult | CheckResult] = []
    pose = mp.pose
    ctx = _context(mp)
    nm = ctx.names
    if mp.issues:
        out.append(CheckResult("pose stamps", "mapping", "pass", detail="; ".join(mp.issues)))
    if ctx.outlier_t.size:
        out.append(CheckResult("pose outliers", "mapping", "pass", detail=(
            f"{pose.source}: {ctx.outlier_t.size} samples off the smooth motion by more than "
            f"{OUTLIER_SIGMAS:g} σ (first at t={ctx.outlier_t.min():.6g} s): a glitch or a jump; "
            "measured samples near them are not judged")))
    for tw in mp.twists:
        basis = "Sp" if tw.frame == pose.child else "S"
        conv = mp.log.twist_convention if basis == "Sp" else ""
        if tw.linear is not None:
            out.append(check_vector(ctx, f"{tw.linear_field} = ∂S b", tw.linear_field,
                                    tw.t_ns, tw.linear, linear_readings(basis, conv, nm),
                                    "m/s", axes=tw.frame, kind="linear", sensor=tw.frame))
        if tw.angular is not None:
            out.append(check_vector(ctx, f"{tw.angular_field} = ω", tw.angular_field,
                                    tw.t_ns, tw.angular, angular_readings(basis, conv, nm),
                                    "rad/s", axes=tw.frame, kind="angular", sensor=tw.frame))
    for m in mp.mounts:
        imu = m.imu
        est = _mount_estimate(ctx, m)
        lines = []
        if imu.angular_velocity is not None:
            lines.append(check_vector(ctx, f"{imu.angular_field} = ω", imu.angular_field,
                                      imu.t_ns, imu.angular_velocity, gyro_readings(m, nm),
                                      "rad/s", axes=m.frame, kind="gyro", sensor=m.frame,
                                      mount=m, est=est))
            off = lines[-1].offset_estimate
        else:
            off = None
        if imu.linear_acceleration is not None:
            note = f", r' = {_vec(m.lever_arm)} m"
            lines.append(check_vector(ctx, f"{imu.linear_field} = a − g", imu.linear_field,
                                      imu.t_ns, imu.linear_acceleration,
                                      accel_readings(m, mp.gravity, nm), "m/s²", axes=m.frame,
                                      kind="accel", sensor=m.frame, mount=m, est=est,
                                      offset=off, quantity_note=note))
        _one_mount(lines)
        out.extend(lines)
    return out


def _one_mount(lines: list[MeasuredResult]) -> None:
    """One IMU, one mount: a gyro whose sign and turned-axes readings both fit takes the cause
    its accelerometer names (the mount explains both; a sign flip explains one)."""
    if len(lines) != 2:
        return
    gy, ac = lines
    if ac.cause == "imu rotation" and gy.status == "fail" and gy.cause != "imu rotation":
        rot = [r for r in gy.readings if r["cause"] == "imu rotation"]
        if rot and rot[0]["q"] <= 1.0:
            gy.cause = "imu rotation"
            gy.detail = (f"{short_source(gy.source)}: the IMU's axes are turned (see "
                         f"{short_source(ac.source)}); as turned, q {rot[0]['q']:.2g}")


def measured_report(mp: Mapped, source: str | None = None) -> Report:
    """A :class:`Report` of the ``measured`` lines alone.

    Parameters
    ----------
    mp : Mapped
        The mapped log.
    source : str, optional
        The report's source, default the log's path.

    Returns
    -------
    Report
    """
    return Report(source or str(mp.log.path), mp.n, list(check_measured(mp)))
