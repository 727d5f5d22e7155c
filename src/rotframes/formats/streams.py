"""Typed streams read from foreign logs (ROS 2 / Foxglove MCAP, ROS bags, TUM, EuRoC).

Float64 arrays with the exact header stamps (int64 ns) and each array's provenance.  Readers
decode; what no stream can use (non-finite samples, zero quaternions, repeated measured
stamps) is dropped with a count by :func:`without_degenerate`, the pose's stamps are left to
``replay.foreign.mapping`` (which reports what it drops); the conventions are in
:class:`ForeignLog`'s notes.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np
from numpy.typing import NDArray

I64 = NDArray[np.int64]
F64 = NDArray[np.float64]


@dataclass(frozen=True)
class PoseStream:
    """Poses of ``child`` in ``parent`` at N stamps.

    Attributes
    ----------
    source : provenance, e.g. ``"/odom pose.pose"``, ``"/tf odom->base_link"``,
        ``"traj.txt columns tx ty tz qx qy qz qw"``.
    parent, child : frame ids (S and S').
    t_ns : (N,) int64 header stamps, nanoseconds, in file order.
    position : (N, 3) float64, child origin in parent components.
    quat_xyzw : (N, 4) float64, child -> parent rotation, scalar last.
    """

    source: str
    parent: str
    child: str
    t_ns: I64
    position: F64
    quat_xyzw: F64


@dataclass(frozen=True)
class TwistStream:
    """Linear and/or angular velocity of ``child`` relative to ``parent`` at N stamps.

    Attributes
    ----------
    source : provenance of the stream (topic or file).
    parent, child : the frames whose relative motion it is (S, S').
    frame : frame id whose axes the components are in (Odometry: child_frame_id, REP 105;
        TwistStamped: header.frame_id; EuRoC v_RS_R: the parent R).
    t_ns : (N,) int64 stamps.
    linear : (N, 3) float64 or None, velocity of the child origin (∂S b as claimed).
    angular : (N, 3) float64 or None, ω of child relative to parent.
    linear_field, angular_field : provenance of each array (``"twist.twist.linear"``,
        ``"columns v_RS_R_x v_RS_R_y v_RS_R_z"``).
    """

    source: str
    parent: str
    child: str
    frame: str
    t_ns: I64
    linear: F64 | None
    angular: F64 | None
    linear_field: str = ""
    angular_field: str = ""


@dataclass(frozen=True)
class ImuStream:
    """An IMU's samples (REP 145).

    Attributes
    ----------
    source : topic or file.
    frame : header.frame_id of the IMU (its axes and its point).
    t_ns : (N,) int64 stamps.
    angular_velocity : (N, 3) float64 rad/s in IMU axes, or None.
    linear_acceleration : (N, 3) float64 m/s² specific force (a − g) in IMU axes, or None.
    angular_field, linear_field : provenance of each array.
    angular_unknown, linear_unknown : (N,) bool or None, the samples whose field the message
        marks "no estimate" (sensor_msgs/Imu: its covariance's element 0 is −1, REP 145);
        the measured checks leave them out and count them.
    not_provided : the fields marked so in every message (their arrays are None).
    angular_window : the time (s) each angular-velocity sample averages over, when the format
        says (PX4 ``sensor_combined``'s ``gyro_integral_dt``), else None.
    """

    source: str
    frame: str
    t_ns: I64
    angular_velocity: F64 | None
    linear_acceleration: F64 | None
    angular_field: str = "angular_velocity"
    linear_field: str = "linear_acceleration"
    angular_unknown: NDArray[np.bool_] | None = None
    linear_unknown: NDArray[np.bool_] | None = None
    not_provided: tuple[str, ...] = ()
    angular_window: float | None = None


@dataclass(frozen=True)
class StaticTransform:
    """A fixed transform (``/tf_static``, a calibration): child pose in parent.

    ``translation`` (3,) child origin in parent components; ``quat_xyzw`` (4,) child ->
    parent rotation.
    """

    source: str
    parent: str
    child: str
    translation: F64
    quat_xyzw: F64


@dataclass(frozen=True)
class ForeignLog:
    """Everything one foreign file holds that rotframes can map.

    Attributes
    ----------
    path : the file or folder read.
    format : ``"ros2-mcap"``, ``"foxglove-mcap"``, ``"rosbag2"``, ``"ros1-bag"``, ``"tum"``,
        ``"euroc-groundtruth"``, ``"euroc-imu"``, ``"euroc"`` (a ``mav0`` folder).
    topics : every (topic, message type) in the file, mapped or not (for error messages).
    poses : pose streams (Odometry pose, PoseStamped, PoseWithCovarianceStamped, Foxglove
        PoseInFrame(s), TUM/EuRoC trajectories).  Dynamic /tf edges are in ``tf``.
    twists : twist streams (Odometry twist, TwistStamped, EuRoC v_RS_R).
    imus : IMU streams.
    tf : dynamic transform edges, one PoseStream per (parent, child) pair, from /tf,
        TransformStamped or Foxglove FrameTransform(s).
    tf_static : fixed transforms.
    extras : named extra series with their stamps, e.g. EuRoC's gyro and accelerometer
        biases ``{"b_w_RS_S": (t_ns, (N, 3))}``.
    gravity : g in the parent frame as the format defines it (PX4: (0, 0, +9.80665) m/s² in
        NED), or None for the default (0, 0, −9.80665) (z up, REP 103).
    default_pose : the pose source mapped when none is chosen and the log has several (PX4:
        its estimate rather than the simulator's ground truth), or None.
    coordinates : the axes conventions of S and S' for the viewers (``{"S": "NED", "Sp":
        "FRD"}``, see ``rotframes.display.COORDINATES``), or None (z up).
    complete : False when the file ends early (a killed recorder): the streams hold what
        came before the cut, ``why`` says where the file ends (as the native readers say
        it), ``messages`` how many messages were read.
    twist_convention : the convention a twist in the pose's child frame follows, named in
        its line (``"REP 105"``: a ROS Odometry twist), or "".
    frame_mixups : the log follows PX4's conventions (NED, FRD): a failed measured line is
        also tried against their mix-ups with ROS's (ENU, FLU), and a ``… ax ay az`` extra
        in NED is judged too.
    dropped : one line per stream that lost samples in reading (:func:`without_degenerate`
        and the readers' own drops, e.g. PX4 attitudes that are not finite), each with its
        count; :func:`~rotframes.formats.read.read_foreign` warns of each.

    Notes
    -----
    A reader turns a file into a :class:`ForeignLog`: every pose, twist and IMU stream it holds,
    as float64 arrays with the exact header stamps (int64 nanoseconds) and the provenance of
    each array (topic and field, or CSV columns).  Readers only decode and, for the container
    formats whose file order need not be time order (MCAP, rosbag2: a merge of two recordings),
    put each stream in stamp order (:func:`in_stamp_order`, stable); they never differentiate.
    What no stream can use is dropped in reading, counted in ``dropped``
    (:func:`without_degenerate`): samples that are not finite or whose quaternion is zero, and
    the twist and IMU samples whose stamps repeat or go back; the pose's stamps are left to
    the mapping onto the catalogue (``replay.foreign.mapping``), which reports (and warns of)
    stamps that jump, repeat or go back.

    Conventions, as in the files (ROS REP 103/105, scipy's quaternion order):

    - a pose of ``child`` in ``parent``: ``position`` is the child origin in parent components
      (b in S components); ``quat_xyzw`` rotates child components into parent components
      (v_parent = Rot(q) v_child), so rotframes' R = Rot(q)ᵀ (rows of R are e'_n in S).
    - a twist carries the axes it is expressed in (``frame``): Odometry twists are in the
      child frame (REP 105), TwistStamped in its header frame.
    - an IMU's ``linear_acceleration`` is the specific force f = a − g at the IMU point, in IMU
      axes (REP 145); ``angular_velocity`` is ω of the IMU frame in its own axes.
    """

    path: str
    format: str
    topics: tuple[tuple[str, str], ...] = ()
    poses: tuple[PoseStream, ...] = ()
    twists: tuple[TwistStream, ...] = ()
    imus: tuple[ImuStream, ...] = ()
    tf: tuple[PoseStream, ...] = ()
    tf_static: tuple[StaticTransform, ...] = ()
    extras: dict[str, tuple[I64, F64]] = field(default_factory=dict)
    gravity: tuple[float, float, float] | None = None
    default_pose: str | None = None
    coordinates: dict[str, str] | None = None
    complete: bool = True
    why: str = ""
    messages: int | None = None
    dropped: tuple[str, ...] = ()
    twist_convention: str = ""
    frame_mixups: bool = False


@dataclass
class TopicStreams:
    """Streams found on topics (a decoder's), to be gathered into a ForeignLog."""

    poses: list[PoseStream] = field(default_factory=list)
    twists: list[TwistStream] = field(default_factory=list)
    imus: list[ImuStream] = field(default_factory=list)
    tf: list[PoseStream] = field(default_factory=list)
    tf_static: list[StaticTransform] = field(default_factory=list)

    def extend(self, other: TopicStreams) -> None:
        """Append ``other``'s streams to these."""
        for name in ("poses", "twists", "imus", "tf", "tf_static"):
            getattr(self, name).extend(getattr(other, name))


def plausible_counts(counts: dict[int, int], most: int) -> dict[int, int]:
    """Announced message counts, or {} when together they exceed what the file can hold.

    A count only sizes arrays in advance; one that lies (a Statistics record, a bag's
    metadata) must not allocate beyond the file's size.

    Parameters
    ----------
    counts : dict of int to int
        Messages per channel or connection, as the file announces them.
    most : int
        The most messages the file's bytes can hold (its size over the smallest message
        record).

    Returns
    -------
    dict of int to int
        ``counts``, or {} if their sum exceeds ``most`` or one is negative.
    """
    if any(n < 0 for n in counts.values()) or sum(counts.values()) > most:
        return {}
    return dict(counts)


def in_stamp_order(log: ForeignLog) -> ForeignLog:
    """``log`` with every stream's samples in stamp order (a stable sort; equal stamps kept).

    Parameters
    ----------
    log : ForeignLog
        Streams in file order.

    Returns
    -------
    ForeignLog
        The same log when every stream is in order already, else one whose out-of-order
        streams are sorted by ``t_ns`` (all arrays of a stream permuted together).
    """
    def fix(stream: PoseStream | TwistStream | ImuStream) -> PoseStream | TwistStream | ImuStream:
        t = np.asarray(stream.t_ns)
        if t.size < 2 or bool(np.all(t[1:] >= t[:-1])):
            return stream
        order = np.argsort(t, kind="stable")
        new = {f.name: np.ascontiguousarray(np.asarray(getattr(stream, f.name))[order])
               for f in fields(stream)
               if isinstance(getattr(stream, f.name), np.ndarray)
               and getattr(stream, f.name).shape[:1] == t.shape}
        return replace(stream, **new)

    return replace(log, poses=tuple(fix(s) for s in log.poses),  # type: ignore[misc]
                   twists=tuple(fix(s) for s in log.twists),  # type: ignore[misc]
                   imus=tuple(fix(s) for s in log.imus),  # type: ignore[misc]
                   tf=tuple(fix(s) for s in log.tf))  # type: ignore[misc]


Stream = PoseStream | TwistStream | ImuStream


def _select(stream: Stream, keep: np.ndarray) -> Stream:
    n = np.asarray(stream.t_ns).shape[0]
    new = {f.name: np.ascontiguousarray(np.asarray(getattr(stream, f.name))[keep])
           for f in fields(stream)
           if isinstance(getattr(stream, f.name), np.ndarray)
           and getattr(stream, f.name).shape[:1] == (n,)}
    return replace(stream, **new)


def unit_scaled(q: F64) -> F64:
    """Quaternions scaled by exact powers of two so that each row's largest |component| is in
    [0.5, 1): the rotation and the digits as written, without overflow in ``|q|²``
    (a quaternion written as 1e160 × a unit one).

    Parameters
    ----------
    q : (N, 4) float64
        Quaternions, any scale; rows of zeros or non-finite values are left as they are.

    Returns
    -------
    (N, 4) float64
    """
    q = np.asarray(q, dtype=np.float64)
    big = np.max(np.abs(q), axis=1) if q.size else np.zeros(q.shape[0])
    ok = np.isfinite(big) & (big > 0)
    _, e = np.frexp(np.where(ok, big, 1.0))
    return np.ldexp(q, -np.where(ok, e, 0)[:, None])


def _degenerate(stream: Stream, measured: bool) -> tuple[Stream, str | None]:
    """``stream`` without the samples nothing can use, and a line counting them."""
    t = np.asarray(stream.t_ns, dtype=np.int64)
    n = t.shape[0]
    arrays = [np.asarray(a, dtype=np.float64).reshape(n, -1) for a in (
        (stream.position, stream.quat_xyzw) if isinstance(stream, PoseStream) else
        (stream.linear, stream.angular) if isinstance(stream, TwistStream) else
        (stream.angular_velocity, stream.linear_acceleration)) if a is not None]
    finite = np.ones(n, bool)
    for a in arrays:
        finite &= np.isfinite(a).all(axis=1)
    zero = np.zeros(n, bool)
    if isinstance(stream, PoseStream):
        q = unit_scaled(np.asarray(stream.quat_xyzw, dtype=np.float64))
        zero = finite & ~np.any(q != 0, axis=1)
        stream = replace(stream, quat_xyzw=q)
    keep = finite & ~zero
    back = np.zeros(n, bool)
    if measured and n > 1:  # a repeated or earlier stamp: no rate to compare against
        tk = np.where(keep, t, np.iinfo(np.int64).min)
        prev = np.maximum.accumulate(tk)
        back[1:] = keep[1:] & (t[1:] <= prev[:-1])
        keep &= ~back
    if keep.all():
        return stream, None
    parts = [f"{int((~finite).sum())} samples not finite" if (~finite).any() else "",
             f"{int(zero.sum())} zero quaternions" if zero.any() else "",
             f"{int(back.sum())} stamps that repeat or go back" if back.any() else ""]
    first = int(np.flatnonzero(~keep)[0])
    line = (f"{stream.source}: {', '.join(p for p in parts if p)} (first at sample {first}): "
            f"dropped, {int(keep.sum())} of {n} kept")
    return _select(stream, keep), line


def without_degenerate(log: ForeignLog) -> ForeignLog:
    """``log`` without the samples no check can use, each stream's drop counted.

    Every stream loses its samples that are not finite and, for poses and transforms, those
    whose quaternion is zero (quaternions are scaled by exact powers of two,
    :func:`unit_scaled`); twists and IMUs also lose the samples whose stamp repeats or goes
    back from an earlier one (a measured stream is compared by rate; the pose's own stamps
    are the mapping's).

    Parameters
    ----------
    log : ForeignLog
        As read.

    Returns
    -------
    ForeignLog
        The same log when nothing is dropped (its quaternions scaled), else one whose
        ``dropped`` holds a line per stream that lost samples.
    """
    lines = list(log.dropped)

    def fix(streams: tuple[Stream, ...], measured: bool) -> tuple[Stream, ...]:
        out = []
        for s in streams:
            s2, line = _degenerate(s, measured)
            out.append(s2)
            if line:
                lines.append(line)
        return tuple(out)

    return replace(log, poses=fix(log.poses, False), tf=fix(log.tf, False),  # type: ignore[arg-type]
                   twists=fix(log.twists, True), imus=fix(log.imus, True),  # type: ignore[arg-type]
                   dropped=tuple(lines))
