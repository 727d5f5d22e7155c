"""A foreign log mapped onto the catalogue: S = the pose's parent frame, S' = its child.

b and R are the file's poses exactly; their derivatives come from smoothing splines
(:mod:`.smoothing`), the particle is the IMU point or O', the rest follows from
:func:`rotframes.kinematics.forward` (details: :func:`map_log`).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.errors import DataLossWarning, FileFormatError, RotframesError, did_you_mean
from rotframes.formats.selection import Selection
from rotframes.formats.streams import (
    ForeignLog,
    ImuStream,
    PoseStream,
    StaticTransform,
    TwistStream,
)
from rotframes.formats.tf import static_between as tf_static_between
from rotframes.kinematics import Array, FrameMotion, ParticleMotion, cross, forward, to_S
from rotframes.replay.checks.heap import keep_freed_memory
from rotframes.replay.frame_at import FrameAt
from rotframes.run import Run
from rotframes.schemas import SCHEMA_VERSION

from .increments import continuous
from .segments import flag_cuts, reset_bounds, split_stamps
from .smoothing import MIN_SAMPLES, SmoothFit, smooth

#: the keys of a pose's extra series in ``ForeignLog.extras``: its attitude at its own stamps
#: (quaternions x, y, z, w, when the pose's were interpolated to its positions' stamps), its
#: reset counters and its validity flags (columns: position xy, z, velocity xy, z)
ATTITUDE, RESETS, VALID = "{} | attitude", "{} | resets", "{} | valid"
#: an IMU field its messages mark "no estimate" (sensor_msgs/Imu, REP 145)
COV_UNKNOWN = "covariance −1 (not provided)"
#: standard gravity (m/s²); g = (0, 0, −G0) in S unless given
G0 = 9.80665
#: measured samples within this many smoothing bandwidths of a segment's end are not judged
#: (the spline's natural end conditions g'' = 0 bias its derivatives there; the equivalent
#: kernel decays as exp(−u/√2), e^(−6/√2) ≈ 1.4 %) ...
END_BANDWIDTHS = 6.0
#: ... nor within this many pose steps (an interpolating spline's end error decays as
#: (2 − √3)^k per knot k: 3e-5 at 8)
END_STEPS = 8


class MappingError(RotframesError):
    """A foreign log that cannot be mapped as asked (no pose, several, missing transform)."""


@dataclass(frozen=True)
class Mount:
    """An IMU on S': its origin and axes in S'.

    An IMU on S': its origin r' (3,) in S' components and ``C`` (3, 3) taking IMU components to
    S' components (the IMU's axes are fixed in S'), with provenance.  ``rotation_known`` and
    ``lever_known``: whether the axes and the lever arm were given (/tf_static or the options);
    when not, the claimed reading takes the IMU axes = S' axes and r' = 0 and the measured
    checks estimate the mount and report it (never silently assumed).
    """

    imu: ImuStream
    frame: str
    lever_arm: Array
    C: Array
    source: str
    rotation_known: bool = True
    lever_known: bool = True


class Segment:
    """One stretch of the pose with no gap, repeat, step back or reset.

    Knots t (n,) seconds and the samples; the smoothing splines of b and of the quaternion
    (``boot_*``: the fits of the same samples plus simulated noise of the estimated level) are
    fitted on first use: the measured checks need none of them (they judge increments), the
    Run and the plots do.
    """

    def __init__(self, t: Array, pos: Array, quat: Array, seed: int) -> None:
        self.t, self._y, self._seed = t, (pos, quat), seed
        self._fits: tuple[SmoothFit, SmoothFit, SmoothFit, SmoothFit] | None = None

    def _fit(self) -> tuple[SmoothFit, SmoothFit, SmoothFit, SmoothFit]:
        if self._fits is None:
            fp = smooth(self.t, self._y[0], seed=self._seed)
            fq = smooth(self.t, self._y[1], seed=self._seed + 7)
            self._fits = (fp, fq, fp.boot(), fq.boot())
        return self._fits

    pos = property(lambda self: self._fit()[0])
    quat = property(lambda self: self._fit()[1])
    boot_pos = property(lambda self: self._fit()[2])
    boot_quat = property(lambda self: self._fit()[3])

    @property
    def margin(self) -> float:
        step = float(np.median(np.diff(self.t)))
        return max(END_BANDWIDTHS * max(self.pos.bandwidth, self.quat.bandwidth),
                   END_STEPS * step)

    @property
    def judged_span(self) -> tuple[float, float]:
        return self.t[0] + self.margin, self.t[-1] - self.margin


@dataclass
class Attitude:
    """The pose's samples at their own stamps, for the increments (:mod:`.increments`).

    ``t`` (n,) s, ``pos`` (n, 3) m, ``seg`` (n,) the segment of each sample (−1: left out, as
    flagged not valid); ``att_t``, ``att_q`` (m, 4) continuous, ``att_seg``: the attitude's
    own samples (the pose's, or those of the stream they were interpolated from); ``notes``:
    what the flags and resets split or left out.
    """

    t: Array
    pos: Array
    seg: Array
    att_t: Array
    att_q: Array
    att_seg: Array
    notes: list[str] = field(default_factory=list)
    pos_ok: Array | None = None

@dataclass
class Mapped:
    """A foreign log on the catalogue.

    The Run at the kept pose stamps (built on first use: a check needs only the fits), the
    segments' fits to evaluate derived quantities at any stamp, and the measured streams.
    """

    t: Array
    log: ForeignLog
    pose: PoseStream
    stamp_origin_ns: int
    segments: list[Segment]
    twists: list[TwistStream]
    mounts: list[Mount]
    gravity: Array
    issues: list[str] = field(default_factory=list)
    #: the measured streams that cannot be judged: (source, why)
    unjudged: list[tuple[str, str]] = field(default_factory=list)
    #: how the pose was chosen, when it was not given (e.g. "the only pose with measured
    #: streams"), else ""
    chosen: str = ""
    #: the pose at its own stamps (and its attitude at its own), for the measured checks
    own: Attitude | None = None
    _knots: dict[tuple[bool, int], FrameAt] = field(default_factory=dict, repr=False)
    _build: Any = field(default=None, repr=False)
    _run: Run | None = field(default=None, repr=False)

    @property
    def n(self) -> int:
        """Pose samples kept."""
        return int(self.t.shape[0])

    @property
    def run(self) -> Run:
        """The Run: b and R of the file, the rest derived (see :func:`map_log`)."""
        if self._run is None:
            self._run = self._build(self)
        return self._run

    def at_knots(self, boot: bool = False, stride: int = 1) -> FrameAt:
        """:meth:`frame_at` the Run's own times, from the fits' values at their knots.

        :meth:`frame_at` the Run's own times ``run.t[::stride]``, from the fits' values
        at their knots (no spline evaluation), ``ok`` where judged.

        Parameters
        ----------
        boot : bool, optional
            Use the fits of the noise-perturbed pose.
        stride : int, optional
            Every ``stride``-th knot.

        Returns
        -------
        FrameAt
        """
        key = (boot, stride)
        if key not in self._knots:
            cols: list[list[Array]] = [[] for _ in range(8)]
            for seg in self.segments:
                fp = seg.boot_pos if boot else seg.pos
                fq = seg.boot_quat if boot else seg.quat
                lo, hi = seg.judged_span
                for c, a in zip(cols, ((seg.t >= lo) & (seg.t <= hi), fp.g, fp.d1, fp.d2,
                                       fq.g, fq.d1, fq.d2, seg.t), strict=True):
                    c.append(a)
            ok, b, b_S, b_SS, q, q_d, q_dd, _ = (
                (c[0] if len(c) == 1 else np.concatenate(c))[::stride] for c in cols)
            R, w, wd = attitude(q, q_d, q_dd)
            self._knots[key] = FrameAt(ok, b, b_S, b_SS, R, w, wd)
        return self._knots[key]

    def seconds(self, t_ns: Array) -> Array:
        """Stamps as seconds on the Run's time axis.

        Parameters
        ----------
        t_ns : (M,) int64
            Stamps, ns.

        Returns
        -------
        (M,) float64
            Seconds since ``stamp_origin_ns``.
        """
        return (np.asarray(t_ns, dtype=np.int64) - self.stamp_origin_ns) * 1e-9

    def frame_at(self, t: Array, boot: bool = False, judged_only: bool = True,
                 lean: bool = False) -> FrameAt:
        """The derived frame motion at times ``t`` (M,) seconds.

        From the smoothing splines (``boot``: from the fits of the noise-perturbed pose).

        Parameters
        ----------
        t : (M,) float64
            Times, s on the Run's time axis, increasing.
        boot : bool, optional
            Use the fits of the noise-perturbed pose.
        judged_only : bool, optional
            Leave undefined (``ok`` False, NaN) the times outside the segments' judged spans
            (else outside the segments).
        lean : bool, optional
            Only ḃ_S and R (the others NaN): the splines' other derivatives are not evaluated.

        Returns
        -------
        FrameAt
            b, ḃ_S, b̈_S (M, 3) m, m/s, m/s²; R (M, 3, 3); ω, ω̇ (M, 3) rad/s, rad/s², S components.
        """
        t = np.asarray(t, dtype=np.float64)
        m = t.shape[0]
        out = FrameAt(np.zeros(m, bool), *(np.full((m, 3), np.nan) for _ in range(3)),
                      np.full((m, 3, 3), np.nan), np.full((m, 3), np.nan),
                      np.full((m, 3), np.nan))
        for seg in self.segments:
            lo, hi = seg.judged_span if judged_only else (seg.t[0], seg.t[-1])
            i0, i1 = np.searchsorted(t, lo, "left"), np.searchsorted(t, hi, "right")
            if i1 <= i0:
                continue
            sl = slice(i0, i1)
            ts = t[sl]
            pp_b = (seg.boot_pos if boot else seg.pos).pp
            pp_q = (seg.boot_quat if boot else seg.quat).pp
            if lean:  # R as attitude() makes it
                out.b_S[sl] = pp_b(ts, 1)
                out.R[sl] = Rotation.from_quat(pp_q(ts)).as_matrix().transpose(0, 2, 1)
                out.ok[sl] = True
                continue
            out.b[sl], out.b_S[sl], out.b_SS[sl] = pp_b(ts), pp_b(ts, 1), pp_b(ts, 2)
            R, w, wd = attitude(pp_q(ts), pp_q(ts, 1), pp_q(ts, 2))
            out.R[sl], out.omega[sl], out.omega_dot[sl] = R, w, wd
            out.ok[sl] = True
        return out


# -- quaternion kinematics ---------------------------------------------------------------
def _qmul_conj_vec(q: Array, p: Array) -> Array:
    """Vector part of q̄ ⊗ p for quaternions (M, 4), scalar last."""
    v, w = q[:, :3], q[:, 3:]
    u, s = p[:, :3], p[:, 3:]
    return w * u - s * v - cross(v, u)


def attitude(q: Array, q_d: Array, q_dd: Array) -> tuple[Array, Array, Array]:
    """R, ω and ω̇ from a quaternion q(t) and its first two time derivatives.

    ``ω' = 2 Im(q̄ ⊗ q̇)/|q|²`` (from q̇ = ½ q ⊗ ω', ``Ṙ Rᵀ = −[ω']×``) and
    ``(ω̇)' = 2 Im(q̄ ⊗ q̈)/|q|² − ω' · 2(q·q̇)/|q|²`` (q̄̇ ⊗ q̇ is real); S components by
    ``(a) = Rᵀ (a)'``.

    Parameters
    ----------
    q : (M, 4) float64
        Child -> parent, scalar last, not necessarily unit.
    q_d, q_dd : (M, 4) float64
        Its first and second time derivatives, 1/s and 1/s².

    Returns
    -------
    R : (M, 3, 3) float64
        Rows e'_n in S components (1.1.2).
    omega : (M, 3) float64
        ω, S components, rad/s.
    omega_dot : (M, 3) float64
        ω̇, S components, rad/s².
    """
    nq = np.sum(q * q, axis=1, keepdims=True)
    w_p = 2.0 * _qmul_conj_vec(q, q_d) / nq
    wd_p = 2.0 * _qmul_conj_vec(q, q_dd) / nq - w_p * (2.0 * np.sum(q * q_d, axis=1,
                                                                     keepdims=True) / nq)
    R = Rotation.from_quat(q).as_matrix().transpose(0, 2, 1)
    return R, to_S(R, w_p), to_S(R, wd_p)


# -- transforms --------------------------------------------------------------------------
def static_between(statics: Sequence[StaticTransform], parent: str, child: str
                   ) -> tuple[Array, Rotation, str] | None:
    """The fixed pose of ``child`` in ``parent`` through a chain of static transforms.

    Parameters
    ----------
    statics : sequence of StaticTransform
        The log's static edges.
    parent, child : str
        Frame ids.

    Returns
    -------
    tuple of ((3,) float64, Rotation, str) or None
        Translation in parent components (m), rotation child -> parent, and provenance; None
        without a chain.
    """
    if parent == child:
        return np.zeros(3), Rotation.identity(), "same frame"
    # the one transform-tree walker (formats.tf), over these static edges alone
    log = ForeignLog("/tf_static", "tf_static", (), tf_static=tuple(statics))
    try:
        st = tf_static_between(log, parent, child)
    except FileFormatError:
        return None
    return (np.asarray(st.translation, dtype=np.float64), Rotation.from_quat(st.quat_xyzw),
            f"static transforms {st.source}")


# -- selection ---------------------------------------------------------------------------
def _topic(source: str) -> str:
    return source.split(" ", 1)[0]


def same_topic(given: str, source: str) -> bool:
    """Whether a ``--pose``/``--imu`` value names ``source``: its whole source or its topic.

    Topic names match with or without their leading slash (``odom`` is ``/odom``).

    Parameters
    ----------
    given : str
        What the user typed.
    source : str
        A stream's source, ``"/odom pose.pose"``.

    Returns
    -------
    bool
    """
    g = given.strip()
    return any(g == c or g.lstrip("/") == c.lstrip("/") for c in (source, _topic(source)))


def pose_sources(log: ForeignLog) -> list[str]:
    """The pose sources one could map: pose streams, else the dynamic transform edges.

    Parameters
    ----------
    log : ForeignLog
        The log.

    Returns
    -------
    list of str
        Their sources, as ``--pose`` takes them.
    """
    if log.poses:
        return [p.source for p in log.poses]
    return [f"{p.parent}:{p.child}" for p in log.tf]


def _describe(log: ForeignLog) -> str:
    return ", ".join(f"{t} ({ty})" for t, ty in log.topics) or "no topics"


def _unspecified_child(tw: TwistStream) -> bool:
    """A twist that names no child frame (a TwistStamped: the reader puts its topic there)."""
    return tw.child == _topic(tw.source)


def _twist_belongs(tw: TwistStream, pose: PoseStream) -> bool:
    """Whether ``tw`` is a twist of ``pose``'s frames (an Odometry's own, or a TwistStamped
    of the pose's child whose frame_id names one of them)."""
    if (tw.parent, tw.child) == (pose.parent, pose.child):
        return True
    return _unspecified_child(tw) and tw.frame in (pose.parent, pose.child)


def _carries(log: ForeignLog, pose: PoseStream) -> int:
    """The measured streams (twists, IMUs) a pose source would judge."""
    n = sum(_twist_belongs(tw, pose) for tw in log.twists)
    statics = _usable_statics(log)[0]
    for imu in log.imus:
        if imu.frame and (imu.frame == pose.child
                          or static_between(statics, pose.child, imu.frame) is not None):
            n += 1
    return n


def choose_pose(log: ForeignLog, pose: str | None) -> tuple[PoseStream, str]:
    """The pose stream asked for, and how it was chosen when it was not given.

    Parameters
    ----------
    log : ForeignLog
        The log.
    pose : str or None
        As :func:`select_pose`.

    Returns
    -------
    PoseStream
    str
        "" when given or the only candidate; else why it was chosen among several.

    Raises
    ------
    MappingError
        As :func:`select_pose`.
    """
    if pose is None and log.default_pose is not None:
        pose = log.default_pose
    if pose is None:
        cands = list(log.poses) or list(log.tf)
        if len(cands) == 1:
            return cands[0], ""
        if not cands:
            raise MappingError(f"{log.path}: no pose to map (found: {_describe(log)})")
        carrying = [p for p in cands if _carries(log, p)]
        if len(carrying) == 1:
            c = carrying[0]
            others = ", ".join(p.source for p in cands if p is not c)
            return c, (f"{c.source} chosen: the only pose source with measured streams "
                       f"(also in the log: {others}; choose another with --pose)")
        raise MappingError(f"{log.path}: {len(cands)} pose sources"
                           + (f", {len(carrying)} with measured streams" if carrying else "")
                           + ", choose one with --pose: " + ", ".join(pose_sources(log)))
    for p in log.poses:
        if same_topic(pose, p.source):
            return p, ""
    if ":" in pose:
        parent, child = pose.split(":", 1)
        for p in log.tf:
            if (p.parent, p.child) == (parent, child):
                return p, ""
        try:
            from rotframes.formats.tf import pose_between  # the readers' transform-tree composition
        except ImportError:  # pragma: no cover - the readers always ship it
            pose_between = None
        if pose_between is not None:
            try:
                return pose_between(log, parent, child), ""
            except RotframesError as exc:
                raise MappingError(str(exc)) from None
    raise MappingError(f"{log.path}: no pose {pose!r}; pose sources: "
                       f"{', '.join(pose_sources(log)) or 'none'} (found: {_describe(log)})"
                       + did_you_mean(pose, [*pose_sources(log), *(t for t, _ in log.topics)]))


#: the IMU frame of an Imu message whose frame_id is empty
NO_FRAME = "(no frame_id)"


def _zero_quaternion(q: Any) -> bool:
    return not bool(np.linalg.norm(np.asarray(q, dtype=np.float64)) > 1e-6)


def _usable_statics(log: ForeignLog) -> tuple[list[StaticTransform], list[StaticTransform]]:
    """The static transforms that are rotations, and those with a zero quaternion (no
    rotation at all: left out of every chain, and named where they matter)."""
    bad = [s for s in log.tf_static if _zero_quaternion(s.quat_xyzw)]
    return [s for s in log.tf_static if not _zero_quaternion(s.quat_xyzw)], bad


def _mounts(log: ForeignLog, pose: PoseStream, sel: Selection
            ) -> tuple[list[Mount], list[tuple[str, str]]]:
    """The IMUs mounted on S', and the IMUs that cannot be judged (source, why)."""
    imus = list(log.imus)
    if sel.imu is not None:
        imus = [i for i in imus if same_topic(sel.imu, i.source)]
        if not imus:
            names = ", ".join(i.source for i in log.imus) or "none"
            raise MappingError(f"{log.path}: no IMU topic {sel.imu!r}; IMU streams: {names}"
                               + did_you_mean(sel.imu, (i.source for i in log.imus)))
    out: list[Mount] = []
    unjudged: list[tuple[str, str]] = []
    statics, broken = _usable_statics(log)
    for imu in imus:
        unjudged.extend((f"{imu.source} {name}", f"left out: {COV_UNKNOWN} in every message")
                        for name in imu.not_provided)
        frame = sel.imu_frame or imu.frame
        why = ""
        if not frame:  # no frame to look up: the mount is estimated, and the line says so
            frame, why = NO_FRAME, "its frame_id is empty: "
        found = static_between(statics, pose.child, frame) if frame != NO_FRAME else None
        bad = [s.source for s in broken if frame in (s.parent, s.child)]
        if found is None and bad:
            why += f"{bad[0]} has a zero quaternion: "
        rot_given = sel.imu_rotation is not None
        if rot_given:
            C = Rotation.from_quat(np.asarray(sel.imu_rotation, dtype=np.float64)).as_matrix()
            axes = "axes given (--imu-rotation)"
        elif found is not None:
            C, axes = found[1].as_matrix(), f"axes from {found[2]}"
        else:
            C = np.eye(3)
            axes = (f"no transform {pose.child}->{frame}: axes estimated" if frame != pose.child
                    else "IMU frame = S'")
        if sel.lever_arm is not None:
            arm, lev = np.asarray(sel.lever_arm, dtype=np.float64), "lever arm given"
        elif found is not None:
            arm, lev = found[0], f"lever arm from {found[2]}"
        else:
            arm = np.zeros(3)
            lev = (f"no transform {pose.child}->{frame}: lever arm estimated"
                   if frame != pose.child else "lever arm 0 (IMU frame = S')")
        known_rot = rot_given or found is not None
        known_lev = sel.lever_arm is not None or found is not None
        out.append(Mount(imu, frame, np.asarray(arm, dtype=np.float64), np.asarray(C),
                         f"{why}{lev}; {axes}", known_rot, known_lev))
    return out, unjudged


def _twists(log: ForeignLog, pose: PoseStream) -> list[TwistStream]:
    return [tw for tw in log.twists if _twist_belongs(tw, pose)]


def _unjudged_twists(log: ForeignLog, pose: PoseStream) -> list[tuple[str, str]]:
    """The twists that are not the pose's, each with why it cannot be judged against it."""
    out = []
    frames = f"neither {pose.parent} nor {pose.child}"
    for tw in log.twists:
        if _twist_belongs(tw, pose):
            continue
        if not tw.frame:
            why = "its frame_id is empty: the axes of its components are unknown"
        elif _unspecified_child(tw) or (tw.parent, tw.child) == (pose.parent, pose.child):
            why = f"its frame_id {tw.frame!r} is {frames}, the frames of {pose.source}"
        else:
            why = (f"a twist of {tw.child} in {tw.parent}, not of the pose mapped "
                   f"({pose.source}: {pose.child} in {pose.parent}; choose it with --pose)")
        out.append((tw.source, why))
    return out


# -- the mapping -------------------------------------------------------------------------
def map_log(log: ForeignLog, sel: Selection | None = None) -> Mapped:
    """Map a foreign log onto the catalogue (the method is in the Notes below).

    Parameters
    ----------
    log : ForeignLog
        The streams read.
    sel : Selection, optional
        What to map; default the only pose (or the log's default), every IMU, gravity the
        log's convention, else (0, 0, −g0) in S.

    Returns
    -------
    Mapped
        The Run at the kept pose stamps, the segments' fits and the measured streams.

    Notes
    -----
    - ``b`` is the file's positions exactly (the child origin in parent components, (6.1));
      ``R = Rot(q)ᵀ`` from its quaternions (rows of R are e'_n in S components, (1.1.2));
      ``t`` is float64 seconds since the first kept stamp, ``stamp = stamp_origin_ns +
      round(t·1e9)`` recovering the exact nanoseconds (``meta["stamp_origin_ns"]``).
    - ``ḃ_S``, ``b̈_S`` are derivatives of the cubic smoothing spline of b, λ chosen by GCV
      (:mod:`.smoothing`); ω and ω̇ come from the smoothing spline of the quaternion's
      components q(t) through the quaternion kinematics ``q̇ = ½ q ⊗ ω'`` (ω' the S' components
      of ω, ``Ṙ Rᵀ = −[ω']×``): ``ω' = 2 Im(q̄ ⊗ q̇)/|q|²``, ``(ω̇)' = d(ω')/dt`` (∂S'ω = ω̇,
      (2.6)) ``= 2 Im(q̄ ⊗ q̈)/|q|² − ω' · 2(q·q̇)/|q|²`` (not scipy's RotationSpline, which
      interpolates the noise: docs/performance.md).
    - the particle is the IMU point (``r'`` = its lever arm, v' = a' = 0, so
      ``a = b̈_S + ω̇×r' + ω×(ω×r')`` (7.6a)) or O' (r' = 0) without an IMU; every other catalogue
      vector follows from :func:`rotframes.kinematics.forward`; ``L`` and ``L'`` are per unit
      mass (``meta["mass"] = 1``).

    Stamps that repeat or go back are dropped, gaps longer than :data:`GAP_FACTOR` median steps
    split the series into segments, each smoothed on its own (never differentiated across); all
    of it is reported in ``meta["stamp_issues"]``, and every drop also as a
    :class:`~rotframes.errors.DataLossWarning` (one line on the command line); the container
    readers put their streams in stamp order first, so a merge of two recordings loses
    nothing.  Each vector's provenance is in ``meta["provenance"]``; the measured streams stay
    at their own stamps in :class:`Mapped`.
    """
    keep_freed_memory()
    sel = sel or Selection()
    pose, chosen = choose_pose(log, sel.pose)
    mounts, unjudged = _mounts(log, pose, sel)
    unjudged = _unjudged_twists(log, pose) + unjudged
    idx, bounds, issues = split_stamps(pose.t_ns, pose.source)
    for issue in issues:
        if issue.endswith("dropped"):  # samples lost: never only a detail of a passing line
            warnings.warn(f"{log.path}: {issue}", DataLossWarning, stacklevel=2)
    if not bounds:
        raise MappingError(f"{log.path}: {pose.source}: fewer than {MIN_SAMPLES} samples "
                           "with increasing stamps: nothing to differentiate")
    t_ns = np.asarray(pose.t_ns, dtype=np.int64)[idx]
    origin = int(t_ns[0])
    t = (t_ns - origin) * 1e-9
    pos = np.ascontiguousarray(np.asarray(pose.position, dtype=np.float64)[idx])
    q_raw = np.asarray(pose.quat_xyzw, dtype=np.float64)[idx]
    if not (np.isfinite(pos).all() and np.isfinite(q_raw).all()):
        raise MappingError(f"{log.path}: {pose.source}: non-finite position or quaternion")
    if (np.linalg.norm(q_raw, axis=1) < 1e-6).any():
        raise MappingError(f"{log.path}: {pose.source}: a zero quaternion")
    quat = continuous(q_raw)
    own = _own(log, pose, idx, bounds, t, pos, quat, origin)
    ex = log.extras
    res, att = ex.get(RESETS.format(pose.source)), ex.get(RESETS.format(pose.source) + " attitude")
    smooth_bounds, starts, bridged = reset_bounds(pose.t_ns, idx, bounds,
                                                  None if res is None else res[1], att)
    issues = issues + bridged
    segs = [Segment(t[a:b], pos[a:b], quat[a:b], seed=k)
            for k, (a, b) in enumerate(smooth_bounds)]
    g = sel.gravity if sel.gravity is not None else log.gravity
    gravity = np.asarray(g if g is not None else (0.0, 0.0, -G0), dtype=np.float64)

    def build(mp: Mapped) -> Run:
        R = Rotation.from_quat(q_raw).as_matrix().transpose(0, 2, 1)
        knots = mp.at_knots()
        b_S, b_SS, w, wd = knots.b_S, knots.b_SS, knots.omega, knots.omega_dot
        arm = mounts[0].lever_arm if mounts else np.zeros(3)
        rp = to_S(R, np.broadcast_to(arm, pos.shape))
        zero = np.zeros_like(pos)
        vectors = forward(FrameMotion(R, w, wd, pos, b_S, b_SS), ParticleMotion(rp, zero, zero))
        vectors["L"] = cross(vectors["r"], vectors["v_S"])  # per unit mass (1.9.3)
        vectors["Lp"] = cross(vectors["rp"], vectors["vp_Sp"])  # (1.9.6)
        meta = _meta(log, pose, sel, mounts, segs, smooth_bounds, issues, origin, gravity,
                     starts)
        return Run(t, R, vectors, meta)

    return Mapped(t, log, pose, origin, segs, _twists(log, pose), mounts, gravity, issues,
                  unjudged=unjudged, chosen=chosen, own=own, _build=build)


def _own(log: ForeignLog, pose: PoseStream, idx: Array, bounds: list[tuple[int, int]],
         t: Array, pos: Array, quat: Array, origin: int) -> Attitude:
    """The pose at its own stamps, its segments split again at resets, its invalid samples
    left out; the attitude at its own stamps when the log has them."""
    from .increments import segment_ids

    ex = log.extras
    resets = ex.get(RESETS.format(pose.source))
    valid = ex.get(VALID.format(pose.source))
    cut, _, notes = flag_cuts(pose.t_ns, idx, None if resets is None else resets[1], None)
    pos_ok = np.ones((t.shape[0], 3), bool)
    if valid is not None:  # columns xy, z: per position component
        v = np.asarray(valid[1])[idx].astype(bool)
        pos_ok = v[:, [0, 0, 1]]
        for name, col in (("xy", 0), ("z", 1)):
            if not v[:, col].all():
                notes.append(f"position {name} flagged not valid in {int((~v[:, col]).sum())} of "
                             f"{v.shape[0]} samples: left out")
    seg = segment_ids(t.shape[0], bounds)
    seg = np.where(pos_ok.any(axis=1) & (seg >= 0),
                   seg * (1 + int(cut.sum())) + np.cumsum(cut), -1)
    att = ex.get(ATTITUDE.format(pose.source))
    if att is None:
        return Attitude(t, pos, seg, t, quat, seg, notes, pos_ok)
    a_ns = np.asarray(att[0], dtype=np.int64)
    a_idx, a_bounds, _ = split_stamps(a_ns, pose.source)
    a_t = (a_ns[a_idx] - origin) * 1e-9
    a_q = continuous(np.asarray(att[1], dtype=np.float64)[a_idx])
    a_seg = segment_ids(a_t.shape[0], a_bounds)
    a_res = ex.get(RESETS.format(pose.source) + " attitude")
    if a_res is not None:
        c2, _, n2 = flag_cuts(a_ns, a_idx, a_res[1], None)
        a_seg = np.where(a_seg >= 0, a_seg * (1 + int(c2.sum())) + np.cumsum(c2), -1)
        notes += [f"attitude: {x}" for x in n2]
    return Attitude(t, pos, seg, a_t, a_q, a_seg, notes, pos_ok)


def _inner(t: Array, outliers: Array) -> Array:
    """The times of a fit's outliers farther than :data:`END_STEPS` samples from its ends.

    Within a few samples of its ends a smoothing spline's residual is biased by its natural
    end conditions (a clean series' first sample may sit 10 σ off): that is the fit's, not
    the file's, and the derivative checks' end-window estimates cover it.
    """
    o = np.asarray(outliers, dtype=np.int64)
    return t[o[(o >= END_STEPS) & (o < t.shape[0] - END_STEPS)]]


def _ns(t: Array) -> list[int]:
    """Times on the Run's axis as integer ns since ``stamp_origin_ns`` (exact in JSON)."""
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64).tolist()


def _meta(log: ForeignLog, pose: PoseStream, sel: Selection, mounts: list[Mount],
          segs: list[Segment], bounds: list[tuple[int, int]], issues: list[str], origin: int,
          gravity: Array, starts: list[str]) -> dict[str, Any]:
    how_b = ("cubic smoothing spline of the positions (λ by GCV), its first and second "
             "derivatives")
    how_w = ("cubic smoothing spline of the quaternion components (λ by GCV); "
             "ω' = 2 Im(q̄ q̇)/|q|², ω̇ its derivative")
    prov: dict[str, str] = {
        "t": f"measured: {pose.source} header stamps (ns), seconds since stamp_origin_ns",
        "b": f"measured: {pose.source} position",
        "R": f"measured: {pose.source} orientation, R = Rot(q)ᵀ",
        "b_S": f"derived: from b, {how_b}",
        "b_SS": f"derived: from b, {how_b}",
        "omega": f"derived: from R, {how_w}",
        "omega_dot": f"derived: from R, {how_w}",
        "rp": ("lever arm of the IMU point: " + mounts[0].source) if mounts
        else "0: the particle is O'",
        "other vectors": "derived: rotframes.kinematics.forward (v' = a' = 0)",
    }
    for tw in _twists(log, pose):
        basis = "S'" if tw.frame == pose.child else "S"
        if tw.linear is not None:
            prov[f"measured {tw.linear_field}"] = f"∂S b in {basis} components"
        if tw.angular is not None:
            prov[f"measured {tw.angular_field}"] = f"ω in {basis} components"
    for m in mounts:
        if m.imu.angular_velocity is not None:
            prov[f"measured {m.imu.angular_field}"] = f"ω in IMU ({m.frame}) axes"
        if m.imu.linear_acceleration is not None:
            prov[f"measured {m.imu.linear_field}"] = (f"a − g at the IMU point, IMU ({m.frame}) "
                                                      "axes")
    view = {"view": {"coordinates": dict(log.coordinates)}} if log.coordinates else {}
    return {
        **view,
        "scenario": "foreign",
        "schema_version": SCHEMA_VERSION,
        "source": {"path": str(log.path), "format": log.format, "pose": pose.source},
        "frames": {"S": pose.parent, "Sp": pose.child},
        "stamp_origin_ns": origin,
        "stamps": "t = (stamp − stamp_origin_ns)·1e-9 s; stamp = stamp_origin_ns + round(t·1e9)",
        "mass": 1.0,
        "mass_note": "L and L' per unit mass: the particle is a point of the body",
        "inertial": False,
        "gravity": gravity.tolist(),
        "imu": [{"source": m.imu.source, "frame": m.frame, "lever_arm": m.lever_arm.tolist(),
                 "C_imu_to_Sp": m.C.tolist(), "from": m.source} for m in mounts],
        "segments": [{"t0": float(s.t[0]), "t1": float(s.t[-1]), "samples": b - a,
                      "lambda_b": s.pos.lam, "bandwidth_b_s": s.pos.bandwidth,
                      "noise_b": s.pos.sigma.tolist(), "lambda_q": s.quat.lam,
                      "bandwidth_q_s": s.quat.bandwidth, "noise_q": s.quat.sigma.tolist(),
                      "starts": why, "outliers_b_ns": _ns(_inner(s.t, s.pos.outliers)),
                      "outliers_q_ns": _ns(_inner(s.t, s.quat.outliers))}
                     for s, (a, b), why in zip(segs, bounds, starts, strict=True)],
        "stamp_issues": issues,
        "provenance": prov,
        # the exact-log checks judge b_S ... by increments with the segments' noise
        # (replay/checks/spline.py), not by finite differences of the noisy b and R
        "spline_derived": {
            "measured": ["b", "R"],
            "spline": ["b_S", "b_SS", "omega", "omega_dot"],
            "forward": "every other vector: rotframes.kinematics.forward of b, R, the splines' "
                       "derivatives and r'",
            "noise": "segments[*].noise_b (m) and noise_q (quaternion components), per segment",
        },
        "selection": {"pose": sel.pose, "imu": sel.imu, "lever_arm": sel.lever_arm,
                      "imu_frame": sel.imu_frame, "imu_rotation": sel.imu_rotation},
    }
