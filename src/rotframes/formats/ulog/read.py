"""PX4 ULog flight logs (``.ulg``, read with pyulog) to a :class:`ForeignLog`.

S = the local NED frame, S' = the FRD body frame; the topics and their conventions are in
:mod:`.topics` and :func:`read_ulog`'s notes.
"""

from __future__ import annotations

import contextlib
import io
import os
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.interpolate import make_interp_spline

from rotframes.errors import FileFormatError
from rotframes.formats.streams import (
    ForeignLog,
    ImuStream,
    PoseStream,
    StaticTransform,
    TwistStream,
)

from .framing import validate
from .topics import (
    CHILD,
    GRAVITY_NED,
    IMU_FRAME,
    OLD_BODY_FRD,
    OLD_LOCAL_FRD,
    OLD_LOCAL_NED,
    PARENT,
    POSE_FRAME_FRD,
    POSE_FRAME_NED,
    Q_FIELDS,
    TOPICS,
    VELOCITY_FRAME_BODY_FRD,
    VELOCITY_FRAME_FRD,
    VELOCITY_FRAME_NED,
    xyz,
)

if TYPE_CHECKING:
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection

#: sensor_combined's accelerometer_timestamp_relative when the accelerometer sample is invalid
RELATIVE_TIMESTAMP_INVALID = 2**31 - 1
#: the earth-fixed frame of a vehicle_odometry whose pose_frame is FRD (z down, any heading)
WORLD_FRD = "FRD-world"
#: the largest µs stamp read (2^62 ns, 146 years since boot): its ns, sums and differences
#: stay within int64
MAX_STAMP_US = 2**62 // 1000

Topic = dict[str, np.ndarray]


def _load(path: str) -> Any:
    """The pyulog ULog of ``path``, topics of :data:`~.topics.TOPICS` only.

    The file's framing is walked first (:func:`.framing.validate`): pyulog reads only a file
    it can read to the end.  Raises FileFormatError on a bad magic, a cut or corrupt file.
    """
    from pyulog import ULog

    validate(path, frozenset(TOPICS))
    with open(path, "rb") as f, contextlib.redirect_stdout(io.StringIO()) as out:
        ulog = ULog(f, message_name_filter_list=list(TOPICS), disable_str_exceptions=True)
    said = out.getvalue().strip().splitlines()
    if ulog.file_corruption:  # the walk refuses all pyulog knows of: a last line of defence
        why = said[0] if said else "corrupt data"
        raise FileFormatError(f"{path}: corrupt PX4 ULog ({why.rstrip('!')})")
    return ulog


def _topics(path: str, ulog: Any) -> dict[str, Topic]:
    """Every loaded topic instance by its id: ``name`` for instance 0, ``name.N`` else.

    A topic instance subscribed under two message ids (a logger that subscribed twice) has
    two datasets: their samples are merged, in ``timestamp`` order (stable).  Raises
    FileFormatError on a stamp beyond :data:`MAX_STAMP_US` (its ns would not be exact int64).
    """
    parts: dict[str, list[Topic]] = {}
    for d in ulog.data_list:
        tid = d.name if d.multi_id == 0 else f"{d.name}.{d.multi_id}"
        parts.setdefault(tid, []).append(d.data)
    out: dict[str, Topic] = {}
    for tid, ds in parts.items():
        if len(ds) == 1:
            out[tid] = ds[0]
            continue
        keys = [k for k in ds[0] if all(k in d for d in ds[1:])]
        merged = {k: np.concatenate([d[k] for d in ds]) for k in keys}
        order = np.argsort(merged["timestamp"], kind="stable")
        out[tid] = {k: v[order] for k, v in merged.items()}
    for tid, data in out.items():
        for key in ("timestamp", "timestamp_sample"):
            t = data.get(key)
            if t is not None and t.size and int(t.max()) > MAX_STAMP_US:
                i = int(np.argmax(t))
                raise FileFormatError(
                    f"{path}: PX4 ULog {tid} {key} {int(t[i])} µs at sample {i} is beyond "
                    f"{MAX_STAMP_US} µs (2^62 ns): not a time since boot")
    return out


def stamps_ns(data: Topic) -> tuple[np.ndarray, str]:
    """Exact int64 ns stamps of a topic and the field they come from.

    ``timestamp_sample`` (the sensor sample's time) where the topic has it, else
    ``timestamp`` (also where ``timestamp_sample`` is 0: unset, as in the simulator's
    ground truth topics); both are microseconds since boot (uint64), so ×1000 is exact.
    """
    t = data["timestamp"].astype(np.int64)
    if "timestamp_sample" not in data:
        return t * 1000, "timestamp"
    ts = data["timestamp_sample"].astype(np.int64)
    unset = ts == 0
    if unset.all():
        return t * 1000, "timestamp; timestamp_sample unset"
    if unset.any():
        return np.where(unset, t, ts) * 1000, "timestamp_sample, timestamp where it is unset"
    return ts * 1000, "timestamp_sample"


def _vec(data: Topic, names: tuple[str, ...]) -> np.ndarray | None:
    if not all(n in data for n in names):
        return None
    return np.stack([data[n].astype(np.float64) for n in names], axis=1)


def _valid(data: Topic, *flags: str) -> np.ndarray:
    n = data["timestamp"].shape[0]
    ok = np.ones(n, bool)
    for fl in flags:
        if fl in data:
            ok &= data[fl].astype(bool)
    return ok


def _quat(data: Topic) -> np.ndarray | None:
    """(N, 4) float64 x, y, z, w of a ``q[4]`` field (w first in the file)."""
    return _vec(data, Q_FIELDS)


def _note(kept: int, total: int) -> str:
    return "" if kept == total else f" ({total - kept} non-finite samples dropped)"


def _flag_note(data: Topic, idx: np.ndarray, *flags: str) -> str:
    """How many of the samples kept the estimator flags not valid (kept as written)."""
    bad = int((~_valid(data, *flags)[idx]).sum())
    return (f"; {bad} of {idx.shape[0]} samples not flagged {'/'.join(flags)}: kept as "
            "written" if bad else "")


def _resets(data: Topic, idx: np.ndarray, *counters: str) -> int:
    """How many estimator resets (a counter changing) lie within the samples kept."""
    n = 0
    for c in counters:
        if c in data and idx.shape[0] > 1:
            n += int(np.count_nonzero(np.diff(data[c][idx].astype(np.int64))))
    return n


def _increasing(t: np.ndarray) -> np.ndarray:
    """Indices of the samples whose stamps rise strictly above every earlier one."""
    if t.size == 0:
        return np.zeros(0, np.int64)
    keep = np.ones(t.shape[0], bool)
    keep[1:] = t[1:] > np.maximum.accumulate(t)[:-1]
    return np.flatnonzero(keep)


def attitude_at(t_att: np.ndarray, q_xyzw: np.ndarray, t_ns: np.ndarray) -> np.ndarray:
    """Attitude quaternions interpolated to other stamps.

    The unit quaternions, sign-continuous, are interpolated component-wise by the cubic
    interpolating spline through them (not-a-knot ends) and renormalised: smooth, so that
    the mapping's derivatives see no kinks, and O(h⁴) accurate.

    Parameters
    ----------
    t_att : (M,) int64
        The attitude's stamps, ns, strictly increasing.
    q_xyzw : (M, 4) float64
        Its quaternions, FRD → NED, scalar last.
    t_ns : (N,) int64
        Stamps within ``[t_att[0], t_att[-1]]``.

    Returns
    -------
    (N, 4) float64
        Unit quaternions, scalar last.
    """
    q = q_xyzw / np.linalg.norm(q_xyzw, axis=1, keepdims=True)
    flip = np.sum(q[1:] * q[:-1], axis=1) < 0  # q and −q are one rotation: take the branch
    q = q * np.concatenate([[1.0], np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)])[:, None]
    x = (t_att - t_att[0]) * 1e-9
    spl = make_interp_spline(x, q, k=min(3, x.shape[0] - 1))
    out = spl((t_ns - t_att[0]) * 1e-9)
    return out / np.linalg.norm(out, axis=1, keepdims=True)


def combined_pose(pos_id: str, pos: Topic, att_id: str, att: Topic
                  ) -> tuple[PoseStream, dict[str, tuple[np.ndarray, np.ndarray]]] | None:
    """The pose of FRD in NED from a position topic and an attitude topic.

    At the position topic's stamps (exact), those within the attitude's span; the attitude
    interpolated to them (:func:`attitude_at`).  Samples not finite are dropped; those the
    estimator flags not valid (``xy_valid``, ``z_valid``: no absolute reference, as on a bench
    without GPS) are kept as written, and counted in the source.  The extras returned beside
    it: the attitude at its own stamps, the flags and the reset counters (the measured checks
    leave invalid samples out and split the segments at resets).
    """
    t_p, f_p = stamps_ns(pos)
    p = _vec(pos, ("x", "y", "z"))
    t_a, f_a = stamps_ns(att)
    q = _quat(att)
    if p is None or q is None:
        return None
    fin = np.isfinite(p).all(axis=1)
    ok_a = np.isfinite(q).all(axis=1) & (np.linalg.norm(np.nan_to_num(q), axis=1) > 0.5)
    bad_a = int((~ok_a).sum())
    ia = np.flatnonzero(ok_a)
    ia = ia[_increasing(t_a[ia])]
    if ia.shape[0] < 2:
        return None
    t_a, q = t_a[ia], q[ia]
    inside = (t_p >= t_a[0]) & (t_p <= t_a[-1])
    ip = np.flatnonzero(inside & fin)
    if ip.shape[0] == 0:
        return None
    out = int((~inside).sum())
    src = (f"{pos_id} x y z ({f_p}) + {att_id} q (w first, FRD→NED; cubic-interpolated to "
           f"the {pos_id} stamps){_note(int(fin.sum()), t_p.shape[0])}"
           f"{f'; {out} samples outside the attitude span dropped' if out else ''}"
           f"{f'; {bad_a} {att_id} samples not finite or not unit dropped' if bad_a else ''}"
           f"{_flag_note(pos, ip, 'xy_valid', 'z_valid')}")
    jumps = _resets(pos, ip, "xy_reset_counter", "z_reset_counter") + _resets(
        att, ia[(t_a >= t_p[ip][0]) & (t_a <= t_p[ip][-1])], "quat_reset_counter")
    if jumps:
        src += (f"; {jumps} estimator resets (xy_/z_/quat_reset_counter): the pose jumps there, "
                "kept as written")
    pose = PoseStream(src, PARENT, CHILD, t_p[ip], np.ascontiguousarray(p[ip]),
                      attitude_at(t_a, q, t_p[ip]))
    # the series the measured checks honour (keys as replay.foreign.mapping's ATTITUDE,
    # RESETS, VALID): the attitude at its own stamps, the estimator's resets and flags
    extras = {f"{src} | attitude": (t_a, q),
              f"{src} | valid": (t_p[ip], _flags(pos, ("xy_valid", "z_valid"))[ip])}
    res = _counters(pos, ("xy_reset_counter", "z_reset_counter"))
    if res is not None:
        extras[f"{src} | resets"] = (t_p[ip], res[ip])
    res = _counters(att, ("quat_reset_counter",))
    if res is not None:
        extras[f"{src} | resets attitude"] = (t_a, res[ia])
    return pose, extras


def _flags(data: Topic, names: tuple[str, ...]) -> np.ndarray:
    """(N, k) float64: each flag, 1 where the topic has no such field."""
    n = data["timestamp"].shape[0]
    return np.stack([data[f].astype(np.float64) if f in data else np.ones(n)
                     for f in names], axis=1)


def _counters(data: Topic, names: tuple[str, ...]) -> np.ndarray | None:
    """(N, k) float64 of the reset counters the topic has, None without any."""
    have = [f for f in names if f in data]
    return np.stack([data[f].astype(np.float64) for f in have], axis=1) if have else None


def _odometry(tid: str, od: Topic) -> tuple[list[PoseStream], list[TwistStream], list[str]]:
    """The pose and twists of a vehicle_odometry topic, its frame fields honoured."""
    new = "pose_frame" in od
    t, f_t = stamps_ns(od)
    notes: list[str] = []
    if new:
        pframe, pos, vframe = od["pose_frame"], _vec(od, xyz("position")), od.get("velocity_frame")
        vel, ang = _vec(od, xyz("velocity")), _vec(od, xyz("angular_velocity"))
        p_ned, p_frd = POSE_FRAME_NED, POSE_FRAME_FRD
        v_world = {VELOCITY_FRAME_NED: "NED", VELOCITY_FRAME_FRD: "FRD"}
        v_body = VELOCITY_FRAME_BODY_FRD
        names = ("position", "velocity", "angular_velocity")
    else:
        pframe, pos, vframe = od.get("local_frame"), _vec(od, ("x", "y", "z")), od.get(
            "velocity_frame")
        vel = _vec(od, ("vx", "vy", "vz"))
        ang = _vec(od, ("rollspeed", "pitchspeed", "yawspeed"))
        p_ned, p_frd = OLD_LOCAL_NED, OLD_LOCAL_FRD
        v_world = {OLD_LOCAL_NED: "NED", OLD_LOCAL_FRD: "FRD"}
        v_body = OLD_BODY_FRD
        names = ("x y z", "vx vy vz", "rollspeed pitchspeed yawspeed")
    q = _quat(od)
    poses: list[PoseStream] = []
    twists: list[TwistStream] = []
    parent = PARENT
    if pframe is not None and pos is not None and q is not None:
        vals, counts = np.unique(pframe, return_counts=True)
        mode = int(vals[np.argmax(counts)])
        if mode in (p_ned, p_frd):
            parent = PARENT if mode == p_ned else WORLD_FRD
            ok = ((pframe == mode) & np.isfinite(pos).all(axis=1) & np.isfinite(q).all(axis=1)
                  & (np.linalg.norm(np.nan_to_num(q), axis=1) > 0.5))
            idx = np.flatnonzero(ok)
            src = (f"{tid} {names[0]} + q (pose_frame {parent}, {f_t})"
                   f"{_note(idx.shape[0], t.shape[0])}")
            poses.append(PoseStream(src, parent, CHILD, t[idx], pos[idx], q[idx]))
        else:
            notes.append(f"{tid}: pose_frame {mode} is neither NED nor FRD: no pose")
    if vel is not None and vframe is not None:
        vals, counts = np.unique(vframe, return_counts=True)
        mode = int(vals[np.argmax(counts)])
        frame = CHILD if mode == v_body else (
            (PARENT if parent == PARENT else WORLD_FRD) if mode in v_world else None)
        if mode in v_world and v_world[mode] == "FRD" and parent == PARENT:
            frame = None  # an earth-fixed FRD velocity against a NED pose: not comparable
        if frame is not None:
            idx = np.flatnonzero(vframe == mode)
            field = f"{tid} {names[1]} (velocity_frame {frame})"
            twists.append(TwistStream(field, parent, CHILD, frame, t[idx], vel[idx], None,
                                      field, ""))
    if ang is not None:
        field = f"{tid} {names[2]} (FRD)"
        twists.append(TwistStream(field, parent, CHILD, CHILD, t, None, ang, "", field))
    return poses, twists, notes


def _imu_params(path: str, ulog: Any) -> np.ndarray:
    """The IMU's position in FRD (m) from ``EKF2_IMU_POS_X/Y/Z``; raises when not finite."""
    p = ulog.initial_parameters
    arm = np.array([float(p.get(f"EKF2_IMU_POS_{c}", 0.0)) for c in "XYZ"])
    if not np.isfinite(arm).all():
        bad = next(c for c, v in zip("XYZ", arm, strict=True) if not np.isfinite(v))
        raise FileFormatError(f"{path}: PX4 ULog parameter EKF2_IMU_POS_{bad} is "
                              f"{arm['XYZ'.index(bad)]}: not an IMU position")
    return arm


def read_ulog(path: str | os.PathLike[str]) -> ForeignLog:
    """Read a PX4 ULog into poses, twists and IMU streams.

    Parameters
    ----------
    path : str or os.PathLike
        A ``.ulg`` file.

    Returns
    -------
    ForeignLog
        Format ``"px4-ulog"``, S = ``"NED"``, S' = ``"FRD"``, gravity (0, 0, +9.80665) m/s² in
        S, the default pose ``vehicle_odometry`` when the log has one, else
        ``vehicle_local_position``.

    Raises
    ------
    FileFormatError
        Not a ULog, truncated, corrupt, or without an attitude (``vehicle_attitude``,
        ``vehicle_odometry`` or ``vehicle_attitude_groundtruth``).

    Notes
    -----
    Stamps are ``timestamp_sample`` where a topic has it, else ``timestamp`` (µs since boot,
    ×1000: exact int64 ns); sensor_combined's accelerometer at ``timestamp +
    accelerometer_timestamp_relative``.  Streams (each field's provenance in the stream):

    - pose ``vehicle_local_position`` x, y, z (b in NED) with ``vehicle_attitude`` q (FRD →
      NED, w first) interpolated to its stamps; the same from the ``*_groundtruth`` topics of a
      simulation; ``vehicle_odometry`` position and q in its ``pose_frame`` (NED, or an
      earth-fixed FRD frame ``"FRD-world"``);
    - twists ``vehicle_local_position`` vx, vy, vz (∂S b, NED components);
      ``vehicle_odometry`` velocity in its ``velocity_frame`` (NED / FRD-world: S components;
      BODY_FRD: S' components) and angular_velocity (ω, FRD);
    - IMUs ``vehicle_angular_velocity`` xyz and ``sensor_combined`` gyro_rad (ω in FRD),
      ``sensor_combined`` accelerometer_m_s2 and ``vehicle_acceleration`` xyz (a − g in FRD),
      every instance of ``sensor_gyro`` and ``sensor_accel`` (``sensor_accel.1`` ...);
    - the IMU point: ``EKF2_IMU_POS_X/Y/Z`` (FRD, m) as a static transform FRD → ``"imu"`` when
      not zero;
    - extras: ``vehicle_local_position`` ax, ay, az (∂S∂S b, NED), checked by
      :func:`rotframes.replay.foreign.px4.accel_ned_lines`; the attitude at its own stamps, the
      validity flags and the reset counters of the pose and of vx, vy, vz (``"<source> |
      attitude"``, ``"| valid"``, ``"| resets"``), honoured by the measured checks.
    """
    path = os.fspath(path)
    ulog = _load(path)
    tops = _topics(path, ulog)
    topics = tuple((tid, f"uORB {tid.split('.')[0]}") for tid in tops)
    poses: list[PoseStream] = []
    twists: list[TwistStream] = []
    imus: list[ImuStream] = []
    extras: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    dropped: list[str] = []
    for pos_id, att_id in (("vehicle_local_position", "vehicle_attitude"),
                           ("vehicle_local_position_groundtruth",
                            "vehicle_attitude_groundtruth")):
        if pos_id in tops and att_id in tops:
            found = combined_pose(pos_id, tops[pos_id], att_id, tops[att_id])
            if found is not None:
                poses.append(found[0])
                extras.update(found[1])
                q_all = _quat(tops[att_id])
                bad = 0 if q_all is None else int((~(np.isfinite(q_all).all(axis=1) & (
                    np.linalg.norm(np.nan_to_num(q_all), axis=1) > 0.5))).sum())
                if bad:
                    dropped.append(f"{att_id} q: {bad} samples not finite or not unit: dropped "
                                   f"before interpolation to the {pos_id} stamps")
        if pos_id in tops:
            lp = tops[pos_id]
            t, f_t = stamps_ns(lp)
            v = _vec(lp, ("vx", "vy", "vz"))
            if v is not None:
                ok = np.flatnonzero(np.isfinite(v).all(axis=1))
                field = f"{pos_id} vx vy vz ({f_t})"
                twists.append(TwistStream(field, PARENT, CHILD, PARENT, t[ok], v[ok], None,
                                          field, ""))
                fl = _flags(lp, ("v_xy_valid", "v_xy_valid", "v_z_valid"))
                extras[f"{field} | valid"] = (t[ok], fl[ok])
                res = _counters(lp, ("vxy_reset_counter", "vz_reset_counter"))
                if res is not None:
                    extras[f"{field} | resets"] = (t[ok], res[ok])
            a = _vec(lp, ("ax", "ay", "az"))
            if a is not None:
                extras[f"{pos_id} ax ay az"] = (t, a)
    notes: list[str] = []
    if "vehicle_odometry" in tops:
        po, tw, notes = _odometry("vehicle_odometry", tops["vehicle_odometry"])
        poses = po + poses
        twists.extend(tw)
    if not poses:
        have = ", ".join(tops) or "no topics"
        raise FileFormatError(
            f"{path}: PX4 ULog without a pose: needs vehicle_attitude with "
            f"vehicle_local_position, vehicle_odometry or the *_groundtruth pair (found: "
            f"{have}{'; ' + '; '.join(notes) if notes else ''})")
    arm = _imu_params(path, ulog)
    frame = IMU_FRAME if np.any(arm != 0) else CHILD
    statics = ((StaticTransform("parameters EKF2_IMU_POS_X/Y/Z", CHILD, IMU_FRAME, arm,
                                np.array([0.0, 0.0, 0.0, 1.0])),) if frame == IMU_FRAME else ())
    for tid, data in tops.items():
        name = tid.split(".")[0]
        t, f_t = stamps_ns(data)
        if name in ("vehicle_angular_velocity", "vehicle_angular_velocity_groundtruth"):
            w = _vec(data, xyz("xyz"))
            if w is not None:
                imus.append(ImuStream(f"{tid} xyz ({f_t})", frame, t, w, None,
                                      f"{tid} xyz", ""))
        elif name == "vehicle_acceleration":
            a = _vec(data, xyz("xyz"))
            if a is not None:
                imus.append(ImuStream(f"{tid} xyz ({f_t})", frame, t, None, a, "",
                                      f"{tid} xyz"))
        elif name == "sensor_combined":
            w = _vec(data, xyz("gyro_rad"))
            if w is not None:
                dt_us = data.get("gyro_integral_dt")  # each sample's averaging window, µs
                win = (float(np.median(dt_us)) * 1e-6 if dt_us is not None and len(dt_us)
                       and float(np.median(dt_us)) > 0 else None)
                imus.append(ImuStream(f"{tid} gyro_rad (timestamp)", frame, t, w, None,
                                      f"{tid} gyro_rad", "", angular_window=win))
            a = _vec(data, xyz("accelerometer_m_s2"))
            rel = data.get("accelerometer_timestamp_relative")
            if a is not None and rel is not None:
                ok = np.flatnonzero(rel.astype(np.int64) != RELATIVE_TIMESTAMP_INVALID)
                ta = t[ok] + rel[ok].astype(np.int64) * 1000
                imus.append(ImuStream(
                    f"{tid} accelerometer_m_s2 (timestamp + accelerometer_timestamp_relative)",
                    frame, ta, None, a[ok], "", f"{tid} accelerometer_m_s2"))
        elif name in ("sensor_gyro", "sensor_accel"):
            v = _vec(data, ("x", "y", "z"))
            if v is not None:
                gyro = name == "sensor_gyro"
                imus.append(ImuStream(f"{tid} x y z ({f_t})", frame, t,
                                      v if gyro else None, None if gyro else v,
                                      f"{tid} x y z" if gyro else "",
                                      "" if gyro else f"{tid} x y z"))
    default = poses[0].source
    return ForeignLog(path, "px4-ulog", topics, poses=tuple(poses), twists=tuple(twists),
                      imus=tuple(imus), tf_static=statics, extras=extras,
                      gravity=GRAVITY_NED, default_pose=default, dropped=tuple(dropped),
                      coordinates={"S": "NED", "Sp": "FRD"}, frame_mixups=True)


def read(found: Detected, selection: Selection) -> ForeignLog:
    """The registry's reader (:class:`~rotframes.formats.base.ForeignReader`)."""
    return read_ulog(found.path)
