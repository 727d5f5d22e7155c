"""The ``measured`` checks: each measured vector of a foreign log held to its pose's increments.

Every measured stream is integrated over the pose's own intervals and compared with the pose's
change over them (:mod:`.compare`), every reading of it at once (the claimed one and the
usual mistakes, :mod:`.readings`), with a tolerance from the increments' own noise
(:mod:`.error_model`), its bias, scale, time offset and (an IMU's) mount estimated with their
σ (:mod:`.estimates`, :mod:`.mount`), and the verdict taken from all of it (:mod:`.judge`).
The method: docs/checks.md, "6. measured"; the lines: :mod:`.lines`.
"""

from __future__ import annotations

from copy import deepcopy
from dataclasses import dataclass, field, fields
from functools import partial
from typing import Any

import numpy as np

from rotframes.kinematics import Array, to_Sp
from rotframes.replay.checks.measured import MAPPING
from rotframes.replay.checks.verdicts import CheckResult, Report

from . import error_model as em
from . import lines as text
from . import px4
from .compare import Design, design
from .estimates import BIAS_LIMIT, Estimate, bias_matrix, offset, scale
from .judge import MIN_MOTION, Cand, Decision, decide, excitation, fits, noise, score
from .kernels import one_blas_thread
from .mapping import Mapped, Mount
from .mount import MountEstimate, angle_between, estimate_mount
from .point import PointDesign, point_design
from .point import offset as point_offset
from .readings import (
    Names,
    Reading,
    accel_readings,
    angular_readings,
    gyro_readings,
    linear_readings,
    turned,
    with_lever,
)

#: the values of :attr:`MeasuredResult.status`
STATUSES = ("pass", "fail", "not judged", "not measured")
#: the values of :attr:`MeasuredResult.cause` (None when it passes)
CAUSES = ("basis", "sign", "scale", "time offset", "lever arm", "gravity missing",
          "gravity sign", "imu rotation", "derivative frame", "not measured", "unknown")
#: the evidence series of a :class:`MeasuredResult`: arrays, left out of its JSON
EVIDENCE = ("t", "residual", "tolerance", "measured", "derived")
#: (the MuJoCo sensors' rule) another reading fitting this many times better names the cause
BETTER = 2.0
#: a mount angle above this many standard errors (and MIN_MOUNT_DEG) is a turned mount
MOUNT_SIGMAS = 5.0
MIN_MOUNT_DEG = 2.0
#: the streams judged only when the pose's motion stands above the increments' noise
#: (:func:`.judge.excitation`); an accelerometer sees gravity whatever the motion
MOTION_KINDS = ("gyro", "angular", "linear")


def _empty(*shape: int) -> Array:
    return np.zeros((0, *shape), dtype=np.float64)


@dataclass
class MeasuredResult(CheckResult):
    """A ``measured`` line: one measured vector of a foreign log held to its pose's.

    :class:`CheckResult`'s ``worst`` is the worst interval's residual, ``tol`` the RMS
    tolerance and ``ratio`` = ``q``; ``samples`` the intervals judged.

    Attributes
    ----------
    cause : str or None
        The mistake the data name (:data:`CAUSES`), None when it passes or is not judged.
    q : float
        The claimed reading's fit statistic: the robust RMS of |e_k / tol_k| (≤ 1 fits).
    rms, signal_rms : float
        The claimed reading's RMS residual and the pose's RMS increment (rate units).
    scale : float or None
        measured ≈ scale · pose (+ bias); ``estimates["scale"]`` holds its σ.
    gravity : list of float or None
        An accelerometer's g in S, m/s².
    time_offset : dict or None
        ``{"value": τ, "sigma": σ, "significant": bool}``, s: the stream's stamps minus the
        pose's.
    bias : list of float or None
        The IMU's bias, its own axes (rad/s or m/s²).
    imu_rotation : list of float or None
        ``[x, y, z, w]``: the rotation /tf_static would carry from the pose's child frame to
        the IMU frame, as the data fit it.
    lever_arm : list of float or None
        ``[x, y, z]`` m: the IMU point in the pose's child frame, as the data fit it.
    estimates : dict
        Each estimate structured: ``scale``, ``time_offset`` ({value, sigma, significant}),
        ``bias`` ({value}), ``imu_rotation`` ({value, angle_deg, sigma_deg, significant,
        unobservable_axes}), ``lever_arm`` ({value, sigma, significant, unobservable}).
    frames : dict
        The frames' own names: ``parent``, ``child``, ``sensor``.
    best : dict
        The reading the verdict rests on (and ``tie``: the readings that fit as well).
    readings : list of dict
        Each reading's q, RMS, cause and distance from the claimed one (``sep``, tolerances).
    noise : dict
        The error model's terms: ``sigma`` (3,), ``spread`` (3,), ``pose`` (3,), ``lag`` s,
        ``jitter`` s, ``spikes``, ``excited`` (whether the motion tells readings apart).
    left_out : dict
        What was not judged and why (counts).
    t, residual, tolerance : (K,) float64
        The intervals' centres (s), |e_k| and the tolerance's norm, in ``unit``.
    measured, derived : (K, 3) float64
        The stream's increments (rate units) and the pose's.
    """

    source: str = ""
    basis: str = ""
    axes: str = ""
    unit: str = ""
    cause: str | None = None
    q: float = 0.0
    rms: float = 0.0
    signal_rms: float = 0.0
    scale: float | None = None
    gravity: list[float] | None = None
    time_offset: dict[str, Any] | None = None
    bias: list[float] | None = None
    imu_rotation: list[float] | None = None
    lever_arm: list[float] | None = None
    estimates: dict[str, Any] = field(default_factory=dict)
    frames: dict[str, str] = field(default_factory=dict)
    best: dict[str, Any] = field(default_factory=dict)
    readings: list[dict[str, Any]] = field(default_factory=list)
    noise: dict[str, Any] = field(default_factory=dict)
    left_out: dict[str, Any] = field(default_factory=dict)
    detail_verbose: str = ""
    t: Array = field(default_factory=_empty, repr=False)  # type: ignore[assignment]
    residual: Array = field(default_factory=_empty, repr=False)
    tolerance: Array = field(default_factory=_empty, repr=False)
    measured: Array = field(default_factory=lambda: _empty(3), repr=False)
    derived: Array = field(default_factory=lambda: _empty(3), repr=False)

    def line(self) -> str:
        if self.status == "skip":
            return f"SKIP  {self.cls:<11} {self.name}: {self.detail}"
        st = "NOT JUDGED" if self.status == "not judged" else self.status.upper()
        return f"{st:<5} {self.cls:<11} {self.detail}"

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready fields: every field but the evidence series (:data:`EVIDENCE`)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in EVIDENCE}
        return deepcopy(out)


@dataclass
class Stream:
    """One measured vector to judge: its names, stamps, samples and what it claims.

    ``kind`` is ``"linear"``, ``"angular"`` (a twist), ``"gyro"`` or ``"accel"``; ``bad`` the
    samples its source flags not valid.
    """

    name: str
    source: str
    t_ns: Array
    meas: Array
    readings: list[Reading]
    unit: str
    axes: str
    kind: str
    sensor: str = ""
    mount: Mount | None = None
    bad: Array | None = None
    note: str = ""
    #: samples dropped before judging (e.g. their messages mark the field "no estimate"), and why
    dropped: int = 0
    dropped_why: str = ""
    #: the time (s) each sample averages over, when its format says (None: unknown)
    window: float | None = None


@dataclass
class Context:
    """What every measured check of a mapped log shares: its frames, the pose's steps."""

    mp: Mapped
    names: Names
    h_pose: float
    jitter: float
    designs: dict[tuple[int, str], Design | str] = field(default_factory=dict)


def context(mp: Mapped) -> Context:
    """The :class:`Context` of a mapped log."""
    own = mp.own
    assert own is not None
    return Context(mp, Names(mp.pose.parent, mp.pose.child), em.median_step(own.att_t),
                   em.stamp_jitter(own.t))


def _design(ctx: Context, s: Stream) -> Design | str:
    key = (id(s.t_ns), s.kind)
    if key not in ctx.designs:
        base = "angular" if s.kind in ("gyro", "angular") else "linear" if (
            s.kind == "linear") else "accel"
        C = s.mount.C if s.mount is not None else np.eye(3)
        arm = s.mount.lever_arm if s.mount is not None and s.kind == "accel" else np.zeros(3)
        # a stream slower than its pose is judged sample by sample (.point)
        ctx.designs[key] = design(ctx.mp, base, s.t_ns, s.meas, C, arm, s.bad,
                                  partial(point_design, window=s.window))
    return ctx.designs[key]


# -- the three steps of one stream: the estimates, the error model, the decision -----------
@dataclass
class Fit:
    """A stream's fits: the readings', the error model, and the estimates."""

    d: Design
    cands: list[Cand]
    extra: list[Cand]
    nz: Any
    k: Estimate | None
    off: Estimate | None


def _error_model(ctx: Context, s: Stream, d: Design) -> tuple[list[Cand], Any]:
    """Every reading's residual and the tolerance from them (their q is scored once, with the
    estimates' readings: :func:`check_vector`)."""
    first = fits(d, s.readings, s.kind)
    jit = float(np.hypot(ctx.jitter, em.stamp_jitter(d.t)))
    h_pose = d.h_pose
    nz = noise(d, first, h_pose, jit)
    cands = fits(d, s.readings, s.kind, nz.sigma)
    return cands, nz  # scored once, with the estimates' readings (check_vector)


def _estimates(s: Stream, d: Design, cands: list[Cand], nz: Any, est: MountEstimate | None,
               off_given: Estimate | None, child: str, slack: Array | None = None
               ) -> tuple[list[Cand], Estimate | None, Estimate | None]:
    """Scale and offset of the claimed reading, and their readings (and the mount's;
    ``slack`` (3,) m: the lever arm the pose's timing allowance stands for,
    :func:`_lag_slack`)."""
    claimed = s.readings[0]
    M = bias_matrix(d, s.kind)
    limit = BIAS_LIMIT.get(s.kind, 0.0)
    G = d.samples.g if s.kind == "accel" else np.zeros(3)
    # the attitude at the shifted times too: the value stamped s is the motion at s − τ, in
    # the body's axes at s − τ (an IMU's; a body twist's alike, its values lagging the pose's
    # by a filter's delay: a 1 s rolling mean's 0.5 s turns a yawing robot's axes by 0.1 rad)
    turn = True
    if off_given is not None:
        off = off_given
    elif isinstance(d, PointDesign):  # the pose's fit moves with τ, not the samples
        off = point_offset(d, claimed, M if limit > 0 else None, nz.sigma, limit,
                           free_scale=s.kind != "accel")
    else:
        off = offset(d, claimed, d.pose_at(claimed.lever), M if limit > 0 else None, nz.sigma,
                     limit, turn=turn, free_scale=s.kind != "accel")
    # the scale at the offset the data pin (a lag left in would read as a smaller scale)
    tau = off.value if off is not None and off.significant and s.kind != "accel" else 0.0
    Y = d.measured(claimed, tau, turn)
    P_k = d.pose_at(claimed.lever)
    if isinstance(d, PointDesign) and tau != 0.0:  # the samples, the pose at their stamps − τ
        Y, P_k = d.values(claimed), d.pose_shifted(tau)
    if s.kind == "accel":  # gravity pins the scale: the bias taken off, not centred away
        Y = Y - (M @ cands[0].bias if M is not None else 0.0)
    k = scale(Y, P_k, G, s.kind == "gyro", nz.sigma, nz.pose)
    extra: list[Reading] = []
    if k.sigma < np.inf and k.value > 0 and abs(k.value - 1.0) > 1e-9:
        kv = k.value
        base = claimed.integrand
        assert base is not None
        extra.append(Reading(f"{kv:.4g} × ({claimed.label})", claimed.quantity, claimed.basis,
                             kv, claimed.lever_arm, claimed.predict, f"scaled by {kv:.4g}",
                             cause="scale", short=f"{kv:.4g} × the claimed",
                             integrand=lambda sm, kv=kv: (base(sm) - sm.g * (G != 0)) / kv
                             + sm.g * (G != 0), lever=claimed.lever))
    out = fits(d, extra, s.kind, nz.sigma) if extra else []
    if off is not None and off.significant:
        r = Reading(f"{claimed.label} at t − {off.value:.4g} s", claimed.quantity, claimed.basis,
                    1.0, claimed.lever_arm, claimed.predict, f"stamps offset {off.value:+.4g} s",
                    cause="time offset",
                    short=f"the claimed, stamps offset {off.value * 1e3:+.3g} ms",
                    integrand=claimed.integrand, lever=claimed.lever)
        out += fits(d, [r], s.kind, nz.sigma, tau=off.value, turn=turn)
    if est is not None and s.mount is not None:
        out += fits(d, _mount_readings(s, est, child, slack), s.kind, nz.sigma)
    return out, k, off


def _lag_slack(ctx: Context, d: Design, lag: float) -> Array:
    """The lever arm (3,) m, S' components, that a pose late by up to ``lag`` s stands for.

    A pose that lags by τ (a twist integrated by forward Euler: half a step; a filter: up to a
    step) puts the body's point where it was τ earlier, −τ v' along the travel (v' = R ḃ_S,
    body axes); at a near-constant speed that displacement is a lever arm, so the data's lever
    arm is a mistake only beyond τ |v'| (rms over the intervals' centres) per component.
    """
    f = ctx.mp.frame_at(d.centre, judged_only=False, lean=True)
    ok = f.ok & np.isfinite(f.b_S).all(axis=1)
    if not ok.any():
        return np.zeros(3)
    v_body = to_Sp(f.R[ok], f.b_S[ok])  # (a)' = R (a): R takes S components to S
    return lag * np.sqrt(np.mean(v_body * v_body, axis=0))


def _mount_readings(s: Stream, est: MountEstimate, child: str,
                    slack: Array | None = None) -> list[Reading]:
    """The mount as the data fit it, as readings: the turned axes (an IMU whose frame is the
    body's own too: its axes are the body's by name, and data that fit other axes are its
    mistake, not a /tf_static to publish) and the data's lever arm, where it is pinned beyond
    ``slack`` (:func:`_lag_slack`) and 5 cm."""
    m = s.mount
    assert m is not None
    out = []
    claimed = s.readings[0]
    ang = np.degrees(angle_between(m.C, est.C))
    sig = np.degrees(est.rotation_sigma)
    if ang > max(MOUNT_SIGMAS * sig, MIN_MOUNT_DEG):
        out.append(turned(claimed, est.C, f"{claimed.label} in axes turned {ang:.3g}° "
                          "(the data's mount)", f"{claimed.short} turned {ang:.3g}°"))
    if s.kind == "accel" and est.lever_arm is not None and est.lever_sigma is not None:
        dl = np.abs(est.lever_arm - m.lever_arm) - (0.0 if slack is None else slack)
        fin = np.isfinite(est.lever_sigma)
        if (fin & (dl > MOUNT_SIGMAS * est.lever_sigma) & (dl > 0.05)).any():
            out.append(with_lever(claimed, est.lever_arm,
                                  f"a − g at r' = {text.vec(est.lever_arm)} m (the data's)",
                                  f"a − g at r' = {text.vec(est.lever_arm, '.2g')} m"))
    return out


def check_vector(ctx: Context | Mapped, s: Stream, est: MountEstimate | None = None,
                 off: Estimate | None = None, off_lag: float | None = None,
                 device_late: bool = False) -> MeasuredResult:
    """Judge one measured stream against its claimed reading; name the mistake if one fits.

    Parameters
    ----------
    ctx : Context or Mapped
        The mapped log and what its checks share.
    s : Stream
        The stream: names, stamps, samples, readings (the claimed first), unit, mount.
    est : MountEstimate, optional
        An IMU's mount as the data fit it.
    off : Estimate, optional
        The stream's time offset when another stream with the same stamps estimated it.
    off_lag : float, optional
        That stream's timing allowance (s): an offset is the device's, and is judged at the
        resolution of the stream that estimated it (an IMU's gyro against the attitude's
        step, not its accelerometer against the position's).
    device_late : bool, optional
        That stream's line failed on the offset (:func:`.judge.decide`).

    Returns
    -------
    MeasuredResult
    """
    if isinstance(ctx, Mapped):
        ctx = context(ctx)
    nm = ctx.names
    claimed = s.readings[0]
    res = MeasuredResult(s.name, "measured", quantity=claimed.quantity, source=s.source,
                         basis=claimed.basis, axes=s.axes, unit=s.unit,
                         frames={"parent": nm.parent, "child": nm.child,
                                 "sensor": s.sensor or s.axes})
    meas = np.asarray(s.meas, dtype=np.float64)
    fin = np.isfinite(meas).all(axis=1)
    if fin.sum() >= 2 and np.all(np.ptp(meas[fin], axis=0) == 0):
        return text.not_measured(res, f"{text.short_source(s.source)}: every sample is "
                                 f"{text.vec(meas[fin][0])} {s.unit}: the field is not filled")
    d = _design(ctx, s)
    if isinstance(d, str):
        return text.not_measured(res, f"{text.short_source(s.source)}: {d}: nothing to judge")
    cands, nz = _error_model(ctx, s, d)
    given = off is not None
    slack = (_lag_slack(ctx, d, nz.lag if off_lag is None else max(off_lag, 0.5 * d.h_pose))
             if s.kind == "accel" and est is not None else None)
    extra, k, off = _estimates(s, d, cands, nz, est, off, nm.child, slack)
    # the noise again with every reading (the estimates' too): the best one's residual
    jit = float(np.hypot(ctx.jitter, em.stamp_jitter(d.t)))
    nz = noise(d, cands + extra, d.h_pose, jit)
    score(cands + extra, nz, d.mask)
    prefer = "imu rotation" if s.mount is not None and not s.mount.rotation_known else ""
    # the offset allowed: one step of the slower stream (a pose integrated from its twist
    # lags by half a step, a filter's output up to a step; an offset estimated against an
    # Euler-integrated pose scatters by a few ms beyond its σ).  An accelerometer on its
    # gyro's clock takes the gyro's offset with the gyro's allowance, but no less than half
    # its own pose's step: what its own increments can tell
    allow = nz.lag if off_lag is None else max(off_lag, 0.5 * d.h_pose)
    best = min(cands + extra, key=lambda c: c.q)
    motion = excitation(d, s.kind, cands[0].e, best.e)
    if s.kind in MOTION_KINDS:
        dec = decide(cands, extra, k, off, allow, prefer, motion, device_late)
    else:  # gravity judges an accelerometer at rest, but its scale and offset need motion
        moved = motion[0] >= MIN_MOTION
        dec = decide(cands, extra, k if moved else None, off if moved or given else None,
                     allow, prefer, device_late=device_late)
    if (dec.cause == "lever arm" and cands[0].q <= 1.0 and s.mount is not None
            and not s.mount.lever_known):
        # a lever arm nobody gave (no /tf_static, no --lever-arm) is assumed 0 and estimated:
        # the data's figure is reported, not held against a claim that was never made
        dec = Decision("pass", None, cands[0], None)
    if (dec.cause == "imu rotation" and dec.tie and s.mount is not None
            and s.mount.frame == nm.child):
        # an IMU in the body's own frame: a named convention (FLU for FRD: 180° about x) that
        # fits alike is the more specific cause, the data's turned axes its tie
        t = dec.tie[0]
        dec = Decision("fail", t.reading.cause, t, dec.best, tie=[dec.best, *dec.tie[1:]])
    _fill(res, s, d, Fit(d, cands, extra, nz, k, off), est, dec)
    res.detail = text.line(res, s, dec, off, est)
    res.detail_verbose = text.verbose(res, s, cands + extra, dec, off, est, nz)
    d.memo.clear()  # the readings' increments, kept while this stream is judged
    return res


def _fill(res: MeasuredResult, s: Stream, d: Design, f: Fit, est: MountEstimate | None,
          dec: Any) -> None:
    c0, nz = f.cands[0], f.nz
    res.status, res.cause = dec.status, dec.cause
    res.failures = int(dec.status == "fail")
    res.samples = d.K
    res.q = res.ratio = c0.q
    res.rms = c0.rms
    P = d.pose_at(s.readings[0].lever)
    res.signal_rms = float(np.sqrt(np.mean(np.sum(P * P, axis=1))))
    mag = np.linalg.norm(c0.e, axis=1)
    res.t, res.residual, res.tolerance = d.centre, mag, np.linalg.norm(nz.tol, axis=1)
    res.measured, res.derived = c0.e + P, P
    iw = int(np.nanargmax(mag)) if mag.size else 0
    res.worst, res.tol = float(mag[iw]), float(np.sqrt(np.mean(res.tolerance ** 2)))
    res.scale = None if f.k is None else f.k.value
    if s.kind == "accel":
        res.gravity = [float(x) for x in d.samples.g]
    if s.kind in BIAS_LIMIT:
        res.bias = [float(x) for x in c0.bias]
    res.time_offset = None if f.off is None else f.off.to_dict()
    res.estimates = {"scale": None if f.k is None else f.k.to_dict(),
                     "time_offset": res.time_offset,
                     "bias": None if res.bias is None else {"value": res.bias}}
    if est is not None and s.mount is not None:
        res.imu_rotation = [float(x) for x in est.quat_xyzw]
        ang = float(np.degrees(angle_between(s.mount.C, est.C)))
        sig = float(np.degrees(est.rotation_sigma))
        res.estimates["imu_rotation"] = {
            "value": res.imu_rotation, "angle_deg": ang, "sigma_deg": sig,
            "significant": bool(ang > MOUNT_SIGMAS * sig),
            "unobservable_axes": est.unobservable.tolist()}
        if est.lever_arm is not None and s.kind == "accel":
            res.lever_arm = [float(x) for x in est.lever_arm]
            sg = est.lever_sigma if est.lever_sigma is not None else np.full(3, np.inf)
            res.estimates["lever_arm"] = {
                "value": res.lever_arm, "sigma": [float(x) for x in sg],
                "significant": bool((np.abs(est.lever_arm - s.mount.lever_arm)
                                     > MOUNT_SIGMAS * sg).any()),
                "unobservable": ["xyz"[i] for i in est.lever_unobservable]}
    best = dec.best
    res.best = {"reading": best.reading.label, "cause": best.reading.cause or None,
                "quantity": best.reading.quantity, "basis": best.reading.basis,
                "sign": best.reading.sign, "lever_arm": best.reading.lever_arm, "q": best.q,
                "rms": best.rms, "tie": [t.reading.cause for t in dec.tie]}
    if s.kind == "accel":
        res.best["gravity"] = best.reading.gravity
    res.readings = [{"reading": c.reading.label, "cause": c.reading.cause or None,
                     "quantity": c.reading.quantity, "basis": c.reading.basis,
                     "sign": c.reading.sign, "lever_arm": c.reading.lever_arm, "q": c.q,
                     "rms": c.rms, "sep": c.sep, "lr": c.lr} for c in f.cands + f.extra]
    res.noise = {"sigma": nz.sigma.tolist(), "spread": nz.spread.tolist(),
                 "pose": nz.pose.tolist(), "lag": nz.lag, "jitter": nz.jitter,
                 "spikes": c0.spikes, "excited": dec.status != "not judged"}
    res.left_out = dict(d.left_out)
    if s.dropped:
        res.left_out[f"samples with {s.dropped_why}"] = s.dropped
    if dec.why:
        res.left_out["why not judged"] = dec.why


# -- every measured vector of a mapped log -----------------------------------------------
def streams(mp: Mapped, nm: Names) -> tuple[list[Stream], list[tuple[Stream | None,
                                                                       Stream | None]]]:
    """The twists' streams, and each IMU's (gyro, accelerometer) pair."""
    from .mapping import COV_UNKNOWN, VALID

    pose = mp.pose
    earth = bool(mp.log.frame_mixups)
    out: list[Stream] = []
    for tw in mp.twists:
        basis = "Sp" if tw.frame == pose.child else "S"
        conv = mp.log.twist_convention if basis == "Sp" else ""
        flags = mp.log.extras.get(VALID.format(tw.source))
        bad = None
        if flags is not None and np.asarray(flags[1]).shape[0] == tw.t_ns.shape[0]:
            bad = ~np.asarray(flags[1]).astype(bool)  # per component
        if tw.linear is not None:
            rd = linear_readings(basis, conv, nm)
            out.append(Stream(f"{tw.linear_field} = ∂S b", tw.linear_field, tw.t_ns,
                              tw.linear, _px4(rd, earth, basis == "S"), "m/s", tw.frame,
                              "linear", tw.frame, bad=bad))
        if tw.angular is not None:
            rd = angular_readings(basis, conv, nm)
            out.append(Stream(f"{tw.angular_field} = ω", tw.angular_field, tw.t_ns,
                              tw.angular, _px4(rd, earth, basis == "S"), "rad/s", tw.frame,
                              "angular", tw.frame, bad=bad))
    imus: list[tuple[Stream | None, Stream | None]] = []
    for m in mp.mounts:
        imu = m.imu
        gy = ac = None
        if imu.angular_velocity is not None:
            t, w, gone = _known(imu.t_ns, imu.angular_velocity, imu.angular_unknown)
            gy = Stream(f"{imu.angular_field} = ω", imu.angular_field, t, w,
                        _px4(gyro_readings(m, nm), earth, False), "rad/s", m.frame, "gyro",
                        m.frame, m, dropped=gone, dropped_why=COV_UNKNOWN,
                        window=imu.angular_window)
        if imu.linear_acceleration is not None:
            t, f, gone = _known(imu.t_ns, imu.linear_acceleration, imu.linear_unknown)
            ac = Stream(f"{imu.linear_field} = a − g", imu.linear_field, t, f,
                        _px4(accel_readings(m, mp.gravity, nm), earth, False), "m/s²",
                        m.frame, "accel", m.frame, m, note=f", r' = {text.vec(m.lever_arm)} m",
                        dropped=gone, dropped_why=COV_UNKNOWN)
        imus.append((gy, ac))
    return out, imus


def _known(t_ns: Array, meas: Array, unknown: Array | None) -> tuple[Array, Array, int]:
    """A field's samples without those its messages mark "no estimate", and how many."""
    if unknown is None or not np.any(unknown):
        return t_ns, meas, 0
    keep = ~np.asarray(unknown, bool)
    return t_ns[keep], meas[keep], int((~keep).sum())


def _px4(readings: list[Reading], earth: bool, parent: bool) -> list[Reading]:
    """A NED/FRD pose's readings with the PX4/ROS mix-ups (:func:`.px4.mixups`)."""
    if not earth:
        return readings
    return [*readings, *px4.mixups(readings[0], parent)]


def _mount(ctx: Context, gy: Stream | None, ac: Stream | None) -> MountEstimate | None:
    m = (gy or ac).mount if (gy or ac) is not None else None  # type: ignore[union-attr]
    if m is None:
        return None
    dg = _design(ctx, gy) if gy is not None else None
    da = _design(ctx, ac) if ac is not None else None
    dg = dg if isinstance(dg, Design) else None
    da = da if isinstance(da, Design) else None
    for dd in (dg, da):
        if dd is not None and np.all(np.ptp(dd.m, axis=0) == 0):
            return None  # a field not filled
    return estimate_mount(dg, da, ctx.mp.gravity, m.C, m.lever_arm)


def _one_message(ctx: Context, tw: list[Stream], lines: list[MeasuredResult]
                 ) -> list[MeasuredResult]:
    """A twist's fields are one message's, one filter's output: a field whose line failed on
    its offset lends it (with its allowance) to the message's other fields, which fail on it
    too unless their own data contradict it (:func:`.judge.decide`, as an accelerometer takes
    its gyro's); a twist.linear at near-constant speed shows a rolling mean's lag far less
    than its twist.angular does."""
    out = list(lines)
    for i, (s, ln) in enumerate(zip(tw, lines, strict=True)):
        o = ln.time_offset
        if ln.status != "fail" or ln.cause != "time offset" or not o:
            continue
        off = Estimate(o["value"], o["sigma"], o["significant"])
        lag = ln.noise.get("lag") if ln.noise else None
        for j, s2 in enumerate(tw):
            if j != i and _device(s2.source) == _device(s.source) and out[j].status in (
                    "pass", "not judged"):
                b = check_vector(ctx, s2, None, off, lag, True)
                if b.status == "fail" and b.cause == "time offset":
                    out[j] = b
    return out


def _own_mount(gy: MeasuredResult, ac: MeasuredResult) -> bool:
    """Whether the accelerometer's mount is to be fitted from the accelerometer alone: its
    line fails and either the gyro's failed on a discrete cause that is not the mount (its
    increments are that wrong reading's: a flipped gyro in Wahba's sets turns the joint axes
    away from the accelerometer's), or the joint mount does not fit the accelerometer (its
    turned-axes reading, if any, beyond tolerance)."""
    if ac.status != "fail" or ac.cause == "imu rotation":
        return False
    if gy.status == "fail" and gy.cause not in (None, "imu rotation", "time offset", "scale",
                                                  "unknown"):
        return True
    rot = [r for r in ac.readings if r["cause"] == "imu rotation"]
    return not rot or min(r["q"] for r in rot) > 1.0


def _accel_alone(ctx: Context, ac: Stream, a: MeasuredResult, off: Estimate | None,
                 lag: float | None, late: bool) -> MeasuredResult:
    """The accelerometer's line with its mount from its own data (gravity's direction pins the
    tilt, the horizontal accelerations the yaw where they are excited): kept when it names
    ``imu rotation`` with a reading that fits (q ≤ 1) and fits better than ``a``'s best."""
    est = _mount(ctx, None, ac)
    if est is None:
        return a
    b = check_vector(ctx, ac, est, off, lag, late)
    rot = [r["q"] for r in b.readings if r["cause"] == "imu rotation"]
    best_a = float(a.best.get("q", np.inf)) if a.best else float(np.inf)
    if b.status == "fail" and b.cause == "imu rotation" and rot and min(rot) <= 1.0 and (
            min(rot) < best_a):
        b.detail_verbose += ("\nmount: fitted from the accelerometer alone (the gyro's and "
                             "the accelerometer's together leave this line without a cause)")
        return b
    return a


def _device(source: str) -> str:
    """The message a stream's field is read from (its source's first word): one device."""
    return source.split()[0] if source.split() else source


def check_measured(mp: Mapped) -> list[MeasuredResult | CheckResult]:
    """The ``measured`` lines of a mapped log.

    Parameters
    ----------
    mp : Mapped
        The mapped log.

    Returns
    -------
    list of MeasuredResult or CheckResult
        The pose's stamp issues, then its twists' and IMUs' lines (each with its estimates,
        an IMU's with its mount as the data fit it), then a PX4 log's ax, ay, az line.
    """
    with one_blas_thread():  # (.kernels: small products, a loaded machine)
        return _check_measured(mp)


def _check_measured(mp: Mapped) -> list[MeasuredResult | CheckResult]:
    out: list[MeasuredResult | CheckResult] = []
    ctx = context(mp)
    if mp.issues or (mp.own is not None and mp.own.notes):
        notes = list(mp.issues) + (mp.own.notes if mp.own is not None else [])
        out.append(CheckResult("pose stamps", MAPPING, "pass", detail="; ".join(notes)))
    tw, imus = streams(mp, ctx.names)
    out.extend(_one_message(ctx, tw, [check_vector(ctx, s) for s in tw]))
    # one device's clock: a gyro's offset (and its allowance) is its accelerometer's, in one
    # IMU message or in the same topic's other field (PX4 sensor_combined)
    clocks: dict[str, tuple[Estimate | None, float | None, bool]] = {}
    done: dict[int, list[MeasuredResult]] = {}
    for i in sorted(range(len(imus)), key=lambda j: imus[j][0] is None):
        gy, ac = imus[i]
        est = _mount(ctx, gy, ac)
        pair = []
        off, lag, late = clocks.get(_device(ac.source), (None, None, False)) if (
            ac is not None) else (None, None, False)
        if gy is not None:
            g = check_vector(ctx, gy, est)
            pair.append(g)
            o = g.time_offset
            # an offset the gyro's motion did not pin (not judged), or one of a claimed reading
            # that is not the gyro's (it fails on another cause), is no estimate to take
            off = None if o is None or g.status == "not judged" or (
                g.status == "fail" and g.cause != "time offset") else Estimate(
                o["value"], o["sigma"], o["significant"])
            lag = g.noise.get("lag") if g.noise else None
            late = g.status == "fail" and g.cause == "time offset"
            clocks.setdefault(_device(gy.source), (off, lag, late))
        if ac is not None:
            a = check_vector(ctx, ac, est, off, lag, late)
            if gy is not None and est is not None and _own_mount(pair[0], a):
                a = _accel_alone(ctx, ac, a, off, lag, late)
            pair.append(a)
        text.one_mount(pair)
        done[i] = pair
    for i in range(len(imus)):
        out.extend(done[i])
    if mp.log.frame_mixups and mp.pose.parent == "NED":
        out.extend(accel_ned_lines(ctx, mp))
    return out


def accel_ned_lines(ctx: Context, mp: Mapped) -> list[MeasuredResult]:
    """The lines of a NED pose's logged accelerations (``... ax ay az`` extras)."""
    out = []
    for key, (t_ns, a) in mp.log.extras.items():
        if key.endswith("ax ay az"):
            s = Stream(f"{key} = ∂S∂S b", key, t_ns, a, px4.accel_ned_readings(), "m/s²",
                       "NED", "accel_ned", "NED")
            out.append(check_vector(ctx, s))
    return out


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


short_source = text.short_source

__all__ = ["BETTER", "CAUSES", "STATUSES", "Context", "MeasuredResult", "Reading", "Stream",
           "accel_readings", "angular_readings", "check_measured", "check_vector", "context",
           "gyro_readings", "linear_readings", "measured_report", "short_source", "streams"]
