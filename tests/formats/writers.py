"""Independent writers of foreign logs for the reader tests (none uses rotframes code).

Messages are built from arrays as nested dicts in each format's own field names, then
written by the format's own library: ``mcap_ros2.writer`` (ROS 2 MCAP), rosbags' writers and
typestore serialisation (rosbag2 ``.db3``/``.mcap``, ROS 1 ``.bag``),
``foxglove_schemas_protobuf`` with ``mcap_protobuf.writer`` (Foxglove protobuf), the
``mcap`` writer with a ``jsonschema`` channel (Foxglove JSON), plain text (TUM, EuRoC).
Message definitions for ``mcap_ros2`` come from rosbags' ROS 2 Humble typestore.
Every record's log time is its stamp plus :data:`LOG_DELAY_NS`, so a reader that took log
times for stamps would fail the tests.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

LOG_DELAY_NS = 1_234_567
Msg = dict[str, Any]
Topics = dict[str, tuple[str, list[Msg]]]


# ---------------------------------------------------------------- ROS messages as dicts
def ros_time(t: int) -> Msg:
    return {"sec": int(t) // 1_000_000_000, "nanosec": int(t) % 1_000_000_000}


def header(t: int, frame_id: str) -> Msg:
    return {"stamp": ros_time(t), "frame_id": frame_id}


def vec3(v: np.ndarray) -> Msg:
    return {"x": float(v[0]), "y": float(v[1]), "z": float(v[2])}


def quat(q: np.ndarray) -> Msg:
    return {"x": float(q[0]), "y": float(q[1]), "z": float(q[2]), "w": float(q[3])}


def odometry_msgs(t_ns: np.ndarray, position: np.ndarray, quat_xyzw: np.ndarray,
                  linear: np.ndarray, angular: np.ndarray, frame_id: str = "odom",
                  child_frame_id: str = "base_link") -> list[Msg]:
    cov = [0.0] * 36
    return [{"header": header(t_ns[i], frame_id), "child_frame_id": child_frame_id,
             "pose": {"pose": {"position": vec3(position[i]),
                               "orientation": quat(quat_xyzw[i])}, "covariance": cov},
             "twist": {"twist": {"linear": vec3(linear[i]), "angular": vec3(angular[i])},
                       "covariance": cov}} for i in range(len(t_ns))]


def pose_stamped_msgs(t_ns: np.ndarray, position: np.ndarray, quat_xyzw: np.ndarray,
                      frame_id: str = "map") -> list[Msg]:
    return [{"header": header(t_ns[i], frame_id),
             "pose": {"position": vec3(position[i]), "orientation": quat(quat_xyzw[i])}}
            for i in range(len(t_ns))]


def pose_cov_stamped_msgs(t_ns: np.ndarray, position: np.ndarray, quat_xyzw: np.ndarray,
                          frame_id: str = "map") -> list[Msg]:
    return [{"header": header(t_ns[i], frame_id),
             "pose": {"pose": {"position": vec3(position[i]), "orientation": quat(quat_xyzw[i])},
                      "covariance": [0.01] * 36}} for i in range(len(t_ns))]


def transform_stamped_msgs(t_ns: np.ndarray, translation: np.ndarray, quat_xyzw: np.ndarray,
                           parent: str, child: str) -> list[Msg]:
    return [{"header": header(t_ns[i], parent), "child_frame_id": child,
             "transform": {"translation": vec3(translation[i]),
                           "rotation": quat(quat_xyzw[i])}} for i in range(len(t_ns))]


def tf_msgs(groups: Sequence[Sequence[Msg]]) -> list[Msg]:
    """One TFMessage per group of TransformStamped dicts."""
    return [{"transforms": list(g)} for g in groups]


def twist_stamped_msgs(t_ns: np.ndarray, linear: np.ndarray, angular: np.ndarray,
                       frame_id: str = "base_link") -> list[Msg]:
    return [{"header": header(t_ns[i], frame_id),
             "twist": {"linear": vec3(linear[i]), "angular": vec3(angular[i])}}
            for i in range(len(t_ns))]


def imu_msgs(t_ns: np.ndarray, angular_velocity: np.ndarray, linear_acceleration: np.ndarray,
             frame_id: str = "imu_link", orientation: bool = False) -> list[Msg]:
    ocov = [0.0] * 9 if orientation else [-1.0] + [0.0] * 8
    return [{"header": header(t_ns[i], frame_id),
             "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0},
             "orientation_covariance": ocov,
             "angular_velocity": vec3(angular_velocity[i]),
             "angular_velocity_covariance": [1e-4] + [0.0] * 8,
             "linear_acceleration": vec3(linear_acceleration[i]),
             "linear_acceleration_covariance": [1e-3] + [0.0] * 8} for i in range(len(t_ns))]


def _stamp_of(msg: Msg) -> int:
    if "header" in msg:
        s = msg["header"]["stamp"]
    else:
        s = msg["transforms"][0]["header"]["stamp"]
    return s["sec"] * 1_000_000_000 + s["nanosec"]


def _in_time_order(topics: Topics) -> list[tuple[str, str, Msg, int]]:
    rows = [(topic, typ, m, _stamp_of(m)) for topic, (typ, msgs) in topics.items() for m in msgs]
    rows.sort(key=lambda r: r[3])
    return rows


def _typestore(ros1: bool = False):  # noqa: ANN202 - a rosbags Typestore
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC if ros1 else Stores.ROS2_HUMBLE)
    if "tf2_msgs/msg/TFMessage" not in ts.types:  # rosbags' Noetic store lacks tf2_msgs
        ts.register(get_types_from_msg("geometry_msgs/TransformStamped[] transforms",
                                       "tf2_msgs/msg/TFMessage"))
    return ts


# ---------------------------------------------------------------- ROS 2 MCAP
def write_ros2_mcap(path: Path, topics: Topics, compression: str = "zstd",
                    chunk_size: int = 1 << 20) -> Path:
    """Write ``{topic: (ros2 type, [message dicts])}`` with ``mcap_ros2.writer``."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    ts = _typestore()
    comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE}[compression]
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=comp)
        schemas = {}
        for typ in {typ for typ, _m in topics.values()}:
            schemas[typ] = w.register_msgdef(typ, ts.generate_msgdef(typ, ros_version=2)[0])
        for topic, typ, m, t in _in_time_order(topics):
            w.write_message(topic, schemas[typ], m, log_time=t + LOG_DELAY_NS,
                            publish_time=t + LOG_DELAY_NS)
        w.finish()
    return path


# ---------------------------------------------------------------- rosbags (rosbag2, ROS 1)
def to_rosbags(ts: Any, typename: str, value: Any) -> Any:
    """A rosbags message object of ``typename`` from a dict (missing fields get zeros)."""
    from rosbags.typesys.base import Nodetype

    _consts, fields = ts.fielddefs[typename]
    kwargs = {}
    for name, (node, desc) in fields:
        v = value.get(name) if isinstance(value, dict) else None
        if node == Nodetype.NAME:
            kwargs[name] = to_rosbags(ts, desc, v or {})
        elif node == Nodetype.BASE:
            base = desc[0]
            kwargs[name] = ("" if base == "string" else 0) if v is None else v
        else:
            (sub_node, sub_desc), count = desc
            if sub_node == Nodetype.NAME:
                kwargs[name] = [to_rosbags(ts, sub_desc, x) for x in (v or [])]
            else:
                dtype = {"float64": np.float64, "float32": np.float32}.get(sub_desc[0], np.int64)
                n = count if node == Nodetype.ARRAY else len(v or [])
                kwargs[name] = np.array(v if v is not None else [0] * n, dtype=dtype)
    return ts.types[typename](**kwargs)


def write_rosbag2(path: Path, topics: Topics, storage: str = "sqlite3") -> Path:
    """A rosbag2 folder (``storage`` ``"sqlite3"`` or ``"mcap"``) with rosbags' writer."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    ts = _typestore()
    plugin = StoragePlugin.SQLITE3 if storage == "sqlite3" else StoragePlugin.MCAP
    with Writer(path, version=9, storage_plugin=plugin) as w:
        conns = {topic: w.add_connection(topic, typ, typestore=ts)
                 for topic, (typ, _m) in topics.items()}
        for topic, typ, m, t in _in_time_order(topics):
            w.write(conns[topic], t + LOG_DELAY_NS, ts.serialize_cdr(to_rosbags(ts, typ, m), typ))
    return path


def write_ros1_bag(path: Path, topics: Topics) -> Path:
    """A ROS 1 bag with rosbags' writer and ROS 1 (Noetic) serialisation."""
    from rosbags.rosbag1 import Writer

    ts = _typestore(ros1=True)
    with Writer(path) as w:
        conns = {topic: w.add_connection(topic, typ, typestore=ts)
                 for topic, (typ, _m) in topics.items()}
        for topic, typ, m, t in _in_time_order(topics):
            w.write(conns[topic], t + LOG_DELAY_NS, ts.serialize_ros1(to_rosbags(ts, typ, m), typ))
    return path


# ---------------------------------------------------------------- Foxglove
def fox_time(t: int) -> Msg:
    return {"sec": int(t) // 1_000_000_000, "nsec": int(t) % 1_000_000_000}


def frame_transform_msgs(t_ns: np.ndarray, translation: np.ndarray, quat_xyzw: np.ndarray,
                         parent: str, child: str) -> list[Msg]:
    return [{"timestamp": fox_time(t_ns[i]), "parent_frame_id": parent,
             "child_frame_id": child, "translation": vec3(translation[i]),
             "rotation": quat(quat_xyzw[i])} for i in range(len(t_ns))]


def pose_in_frame_msgs(t_ns: np.ndarray, position: np.ndarray, quat_xyzw: np.ndarray,
                       frame_id: str) -> list[Msg]:
    return [{"timestamp": fox_time(t_ns[i]), "frame_id": frame_id,
             "pose": {"position": vec3(position[i]), "orientation": quat(quat_xyzw[i])}}
            for i in range(len(t_ns))]


def poses_in_frame_msgs(t_ns: np.ndarray, positions: Sequence[np.ndarray],
                        quats: Sequence[np.ndarray], frame_id: str) -> list[Msg]:
    """PosesInFrame with len(positions) poses each (positions[k][i]: pose k at stamp i)."""
    return [{"timestamp": fox_time(t_ns[i]), "frame_id": frame_id,
             "poses": [{"position": vec3(p[i]), "orientation": quat(q[i])}
                       for p, q in zip(positions, quats, strict=True)]}
            for i in range(len(t_ns))]


def _fox_stamp(m: Msg) -> int:
    ts = m["timestamp"] if "timestamp" in m else m["transforms"][0]["timestamp"]
    return ts["sec"] * 1_000_000_000 + ts["nsec"]


def _pb_fill(msg: Any, d: Msg) -> Any:
    for key, v in d.items():
        if key == "timestamp":
            msg.timestamp.seconds, msg.timestamp.nanos = v["sec"], v["nsec"]
        elif isinstance(v, dict):
            _pb_fill(getattr(msg, key), v)
        elif isinstance(v, list):
            for item in v:
                _pb_fill(getattr(msg, key).add(), item)
        else:
            setattr(msg, key, v)
    return msg


def write_foxglove_mcap(path: Path, topics: Topics, encoding: str = "protobuf") -> Path:
    """``{topic: ("foxglove.FrameTransform" etc., [dicts])}`` as Foxglove protobuf (with
    foxglove_schemas_protobuf and mcap_protobuf's writer) or JSON (mcap's writer)."""
    rows = sorted(((topic, kind, m) for topic, (kind, msgs) in topics.items() for m in msgs),
                  key=lambda r: _fox_stamp(r[2]))
    if encoding == "protobuf":
        import foxglove_schemas_protobuf.FrameTransform_pb2 as ft
        import foxglove_schemas_protobuf.FrameTransforms_pb2 as fts
        import foxglove_schemas_protobuf.PoseInFrame_pb2 as pif
        import foxglove_schemas_protobuf.PosesInFrame_pb2 as psif
        from mcap_protobuf.writer import Writer

        classes = {"foxglove.FrameTransform": ft.FrameTransform,
                   "foxglove.FrameTransforms": fts.FrameTransforms,
                   "foxglove.PoseInFrame": pif.PoseInFrame,
                   "foxglove.PosesInFrame": psif.PosesInFrame}
        with open(path, "wb") as f:
            w = Writer(f)
            for topic, kind, m in rows:
                t = _fox_stamp(m) + LOG_DELAY_NS
                w.write_message(topic, _pb_fill(classes[kind](), m), log_time=t, publish_time=t)
            w.finish()
        return path
    from mcap.writer import Writer as McapWriter

    with open(path, "wb") as f:
        w = McapWriter(f)
        w.start(profile="", library="tests")
        chans = {}
        for topic, (kind, _m) in topics.items():
            sid = w.register_schema(kind, "jsonschema", json.dumps(
                {"title": kind, "type": "object"}).encode())
            chans[topic] = w.register_channel(topic, "json", sid)
        for topic, _kind, m in rows:
            t = _fox_stamp(m) + LOG_DELAY_NS
            w.add_message(chans[topic], log_time=t, data=json.dumps(m).encode(), publish_time=t)
        w.finish()
    return path


# ---------------------------------------------------------------- text formats
def write_tum(path: Path, t_ns: np.ndarray, position: np.ndarray, quat_xyzw: np.ndarray,
              comment: str = "# timestamp tx ty tz qx qy qz qw") -> Path:
    """TUM: seconds with 9 decimals (exact ns), %.17g floats (exact float64)."""
    lines = [comment] if comment else []
    for i in range(len(t_ns)):
        t = int(t_ns[i])
        vals = " ".join(repr(float(x)) for x in (*position[i], *quat_xyzw[i]))
        lines.append(f"{t // 1_000_000_000}.{t % 1_000_000_000:09d} {vals}")
    path.write_text("\n".join(lines) + "\n")
    return path


EUROC_GT_HEADER = ("#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], "
                   "q_RS_y [], q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], "
                   "v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
                   "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], "
                   "b_a_RS_S_z [m s^-2]")
EUROC_IMU_HEADER = ("#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],"
                    "w_RS_S_z [rad s^-1],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]")


def write_euroc_groundtruth(path: Path, t_ns: np.ndarray, position: np.ndarray,
                            quat_xyzw: np.ndarray, velocity: np.ndarray, b_w: np.ndarray,
                            b_a: np.ndarray) -> Path:
    lines = [EUROC_GT_HEADER]
    for i in range(len(t_ns)):
        q = quat_xyzw[i]
        vals = (*position[i], q[3], q[0], q[1], q[2], *velocity[i], *b_w[i], *b_a[i])
        lines.append(",".join([str(int(t_ns[i]))] + [repr(float(x)) for x in vals]))
    path.write_text("\n".join(lines) + "\n")
    return path


def write_euroc_imu(path: Path, t_ns: np.ndarray, w: np.ndarray, a: np.ndarray) -> Path:
    lines = [EUROC_IMU_HEADER]
    for i in range(len(t_ns)):
        lines.append(",".join([str(int(t_ns[i]))] + [repr(float(x)) for x in (*w[i], *a[i])]))
    path.write_text("\n".join(lines) + "\n")
    return path
