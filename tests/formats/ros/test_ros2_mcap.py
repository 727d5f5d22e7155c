"""ROS 2 MCAP (mcap_ros2's writer) read back: every type, exact arrays and stamps, frames,
the numpy fast path against the library decoder bit for bit, and bad files."""

from __future__ import annotations

import numpy as np
import pytest

from rotframes.errors import DataLossWarning, FileFormatError, RecoveredWarning
from rotframes.formats.mcap.chunks import scan_mcap
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect
from rotframes.formats.ros.ros2 import Ros2Topic, same_part
from tests.formats import writers as wr

ODOM, IMU = "nav_msgs/msg/Odometry", "sensor_msgs/msg/Imu"
POSE, POSE_COV = "geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/PoseWithCovarianceStamped"
TWIST, TRANSFORM = "geometry_msgs/msg/TwistStamped", "geometry_msgs/msg/TransformStamped"
TF = "tf2_msgs/msg/TFMessage"


def _all_types(m, mi, fixed_q):
    """Topics of every supported type; /tf carries two edges, /tf_static one."""
    tf_a = wr.transform_stamped_msgs(m.t_ns, m.position, m.quat, "odom", "base_link")
    tf_b = wr.transform_stamped_msgs(m.t_ns, m.linear, m.quat[::-1], "map", "odom")
    static = wr.transform_stamped_msgs(m.t_ns[:1], np.array([[0.1, 0.2, 0.3]]), fixed_q[None],
                                      "base_link", "imu_link")
    return {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular)),
        "/imu": (IMU, wr.imu_msgs(mi.t_ns, mi.angular, mi.accel, "imu_link")),
        "/pose": (POSE, wr.pose_stamped_msgs(m.t_ns, m.position, m.quat, "map")),
        "/pose_cov": (POSE_COV, wr.pose_cov_stamped_msgs(m.t_ns, m.linear, m.quat, "world")),
        "/cmd": (TWIST, wr.twist_stamped_msgs(m.t_ns, m.linear, m.angular, "base_link")),
        "/gt": (TRANSFORM, wr.transform_stamped_msgs(m.t_ns, m.position, m.quat, "world", "gt")),
        "/tf": (TF, wr.tf_msgs(list(zip(tf_a, tf_b, strict=True)))),
        "/tf_static": (TF, wr.tf_msgs([static])),
    }


@pytest.mark.parametrize("compression", ["zstd", "lz4", "none"])
def test_every_type_exact(tmp_path, motion, compression):
    m, mi = motion(300, 50.0), motion(1200, 200.0, seed=1)
    q_static = np.array([0.0, 0.0, np.sin(0.2), np.cos(0.2)])
    path = wr.write_ros2_mcap(tmp_path / "all.mcap", _all_types(m, mi, q_static),
                             compression=compression, chunk_size=16_000)
    log = read_foreign(path)
    assert log.format == "ros2-mcap"
    assert dict(log.topics)["/odom"] == ODOM and len(log.topics) == 8
    poses = {p.source: p for p in log.poses}
    odom = poses["/odom pose.pose"]
    assert (odom.parent, odom.child) == ("odom", "base_link")
    assert odom.t_ns.dtype == np.int64 and np.array_equal(odom.t_ns, m.t_ns)
    assert np.array_equal(odom.position, m.position) and np.array_equal(odom.quat_xyzw, m.quat)
    pose = poses["/pose pose"]
    assert (pose.parent, pose.child) == ("map", "/pose")
    assert np.array_equal(pose.position, m.position) and np.array_equal(pose.t_ns, m.t_ns)
    cov = poses["/pose_cov pose.pose"]
    assert cov.parent == "world" and np.array_equal(cov.position, m.linear)
    assert np.array_equal(cov.quat_xyzw, m.quat)
    twists = {t.source: t for t in log.twists}
    tw = twists["/odom twist.twist"]
    assert (tw.parent, tw.child, tw.frame) == ("odom", "base_link", "base_link")  # REP 105
    assert np.array_equal(tw.linear, m.linear) and np.array_equal(tw.angular, m.angular)
    assert tw.linear_field == "/odom twist.twist.linear"
    cmd = twists["/cmd twist"]
    assert cmd.frame == "base_link" and np.array_equal(cmd.angular, m.angular)
    (imu,) = log.imus
    assert imu.frame == "imu_link" and np.array_equal(imu.t_ns, mi.t_ns)
    assert np.array_equal(imu.angular_velocity, mi.angular)
    assert np.array_equal(imu.linear_acceleration, mi.accel)
    edges = {(e.parent, e.child): e for e in log.tf}
    assert set(edges) == {("odom", "base_link"), ("map", "odom"), ("world", "gt")}
    assert np.array_equal(edges["odom", "base_link"].position, m.position)
    assert np.array_equal(edges["map", "odom"].quat_xyzw, m.quat[::-1])
    assert np.array_equal(edges["map", "odom"].t_ns, m.t_ns)
    assert edges["world", "gt"].source == "/gt transform"
    (st,) = log.tf_static
    assert (st.parent, st.child) == ("base_link", "imu_link")
    assert np.array_equal(st.translation, [0.1, 0.2, 0.3]) and np.array_equal(st.quat_xyzw,
                                                                               q_static)


def _parts(path, fast):
    handlers = {}

    def on_batch(batch, contents):
        for ch in np.unique(batch.channel):
            c = contents.channels[int(ch)]
            h = handlers.get(c.topic)
            if h is None:
                h = Ros2Topic.from_schema(str(path), c.topic, contents.schemas[c.schema_id])
                h.fast, h.keep_parts = fast, True
                handlers[c.topic] = h
            h.feed(batch, np.flatnonzero(batch.channel == ch))

    scan_mcap(path, on_batch)
    return handlers


def test_fast_path_bit_for_bit(tmp_path, motion):
    """Odometry, Imu, PoseStamped, TwistStamped: the numpy path gives the library's bits,
    NaN payloads, infinities, −0.0 and subnormals included."""
    m = motion(500, 100.0)
    odd = np.array([np.nan, -0.0, np.inf, -np.inf, 5e-324, 1.7976931348623157e308])
    m.position[:6, 0] = odd
    m.linear[6:12, 2] = odd
    m.t_ns[-1] = (2**31 - 1) * 1_000_000_000 + 999_999_999  # the largest int32 sec
    topics = {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular,
                                        "odom_with_a_long_frame_name", "b")),
        "/imu": (IMU, wr.imu_msgs(m.t_ns, m.angular, m.linear, "i")),
        "/pose": (POSE, wr.pose_stamped_msgs(m.t_ns, m.position, m.quat, "map")),
        "/cmd": (TWIST, wr.twist_stamped_msgs(m.t_ns, m.linear, m.angular, "base")),
    }
    path = wr.write_ros2_mcap(tmp_path / "f.mcap", topics, chunk_size=50_000)
    fast, slow = _parts(path, True), _parts(path, False)
    for topic in topics:
        assert fast[topic].fast_count == 500, topic
        assert slow[topic].fast_count == 0
        assert len(fast[topic].parts) > 1  # several chunks
        for a, b in zip(fast[topic].parts, slow[topic].parts, strict=True):
            assert same_part(a, b), topic
    # read_foreign sets the non-finite samples aside, counted; every other one keeps its bits
    with pytest.warns(DataLossWarning):
        log = read_foreign(path)
    odom = log.poses[0]
    keep = np.isfinite(m.position).all(axis=1)
    assert keep.sum() == 497
    assert np.array_equal(odom.position.view(np.uint64), m.position[keep].view(np.uint64))
    assert np.array_equal(odom.t_ns, m.t_ns[keep])


def test_frames_that_change_split_streams(tmp_path, motion):
    """Frame ids that change mid-topic: the library path, one stream per frame pair."""
    m = motion(60)
    msgs = (wr.odometry_msgs(m.t_ns[:20], m.position[:20], m.quat[:20], m.linear[:20],
                            m.angular[:20], "odom", "base_link")
            + wr.odometry_msgs(m.t_ns[20:], m.position[20:], m.quat[20:], m.linear[20:],
                              m.angular[20:], "odom", "base_footprint"))
    path = wr.write_ros2_mcap(tmp_path / "split.mcap", {"/odom": (ODOM, msgs)})
    log = read_foreign(path)
    by_child = {p.child: p for p in log.poses}
    assert set(by_child) == {"base_link", "base_footprint"}
    assert np.array_equal(by_child["base_footprint"].position, m.position[20:])
    assert np.array_equal(by_child["base_link"].t_ns, m.t_ns[:20])
    assert {t.frame for t in log.twists} == {"base_link", "base_footprint"}


def test_imu_without_gyro_is_none(tmp_path, motion):
    m = motion(10)
    msgs = wr.imu_msgs(m.t_ns, m.angular, m.accel, "imu")
    for x in msgs:
        x["angular_velocity_covariance"] = [-1.0] + [0.0] * 8
    log = read_foreign(wr.write_ros2_mcap(tmp_path / "imu.mcap", {"/imu": (IMU, msgs)}))
    assert log.imus[0].angular_velocity is None
    assert np.array_equal(log.imus[0].linear_acceleration, m.accel)


def test_detected_by_content(tmp_path, motion):
    m = motion(5)
    path = wr.write_ros2_mcap(tmp_path / "odom.txt", {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))})
    assert detect(path).kind == "ros2-mcap"
    assert read_foreign(path).poses[0].child == "base_link"


def _one_line_error(path, *words):
    with pytest.raises(FileFormatError) as err:
        read_foreign(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg, msg
    for w in words:
        assert w in msg, msg
    return msg


def _cut(tmp_path, data, cut):
    path = tmp_path / f"trunc{cut}.mcap"
    path.write_bytes(data[:cut])
    return path


def test_bad_inputs(tmp_path, motion):
    empty = tmp_path / "empty.mcap"
    empty.write_bytes(b"")
    _one_line_error(empty, "empty")
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(np.random.default_rng(0).bytes(5000))
    _one_line_error(garbage)
    _one_line_error(tmp_path / "missing.mcap", "no such")
    m = motion(400)
    good = wr.write_ros2_mcap(tmp_path / "good.mcap", {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))},
        chunk_size=20_000)
    data = good.read_bytes()
    whole = read_foreign(good).poses[0]
    # a file cut short (a killed recorder) is read as the prefix before the cut, with the
    # native readers' warning; the prefix is the first k messages, exactly
    for cut, where in ((len(data) // 3, "ends inside a record"),
                       (len(data) - 30, "the summary is missing")):
        trunc = tmp_path / f"trunc{cut}.mcap"
        trunc.write_bytes(data[:cut])
        with pytest.warns(RecoveredWarning, match="incomplete recording: recovered") as w:
            got = read_foreign(trunc).poses[0]
        assert where in str(w[0].message) and str(trunc) in str(w[0].message)
        k = len(got.t_ns)
        assert 0 < k <= len(whole.t_ns) and (k < len(whole.t_ns)) == (cut < len(data) // 2)
        assert np.array_equal(got.t_ns, whole.t_ns[:k])
        assert np.array_equal(got.position, whole.position[:k])
    _one_line_error(_cut(tmp_path, data, 20), "truncated", "nothing to recover")
    flipped = bytearray(data)
    flipped[len(data) // 2] ^= 0x40
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(flipped))
    _one_line_error(bad, "corrupt")
    # a topic of an unsupported type: the message names it and its type
    from mcap_ros2.writer import Writer

    other = tmp_path / "chatter.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        s = w.register_msgdef("std_msgs/msg/String", "string data\n")
        w.write_message("/chatter", s, {"data": "hi"}, log_time=1)
        w.finish()
    _one_line_error(other, "/chatter (std_msgs/msg/String)", "no pose")
    # a supported topic with no messages
    silent = tmp_path / "silent.mcap"
    with open(silent, "wb") as f:
        w = Writer(f)
        w.register_msgdef(ODOM, wr._typestore().generate_msgdef(ODOM, ros_version=2)[0])
        w.finish()
    _one_line_error(silent, "no pose")


def test_payload_that_does_not_decode(tmp_path):
    """A CDR payload too short for its ros2msg schema: the library path names the topic."""
    from mcap.writer import Writer

    path = tmp_path / "short.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start(profile="ros2")
        sid = w.register_schema(ODOM, "ros2msg",
                                wr._typestore().generate_msgdef(ODOM, ros_version=2)[0].encode())
        cid = w.register_channel("/odom", "cdr", sid)
        w.add_message(cid, log_time=1, data=b"\x00\x01\x00\x00" + b"\x07" * 30, publish_time=1)
        w.finish()
    msg = _one_line_error(path, "/odom", "does not decode")
    assert ODOM in msg


def test_unchunked_file_without_statistics(tmp_path, motion):
    """Top-level Message records (no chunks), no Statistics: same arrays."""
    from mcap.writer import Writer
    from mcap_ros2._dynamic import serialize_dynamic

    m = motion(5000)
    msgdef = wr._typestore().generate_msgdef(ODOM, ros_version=2)[0]
    encode = serialize_dynamic(ODOM, msgdef)[ODOM]
    path = tmp_path / "loose.mcap"
    with open(path, "wb") as f:
        w = Writer(f, use_chunking=False, use_statistics=False)
        w.start(profile="ros2")
        cid = w.register_channel("/odom", "cdr", w.register_schema(ODOM, "ros2msg",
                                                                   msgdef.encode()))
        for i, msg in enumerate(wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear,
                                                 m.angular)):
            w.add_message(cid, log_time=i, data=encode(msg), publish_time=i)
        w.finish()
    log = read_foreign(path)
    assert np.array_equal(log.poses[0].t_ns, m.t_ns)
    assert np.array_equal(log.poses[0].quat_xyzw, m.quat)
    assert np.array_equal(log.twists[0].angular, m.angular)


@pytest.mark.parametrize("expected", [None, 10, 7, 13])
def test_accumulator_any_announced_count(expected):
    """The announced count only sizes the arrays: right, short or long, same result."""
    from rotframes.formats.ros.messages import Accumulator, Part, _concat

    rng = np.random.default_rng(1)
    parts = [Part({"t_ns": np.arange(k, dtype=np.int64) + 10 * k, "x": rng.normal(size=(k, 3))},
                  {"header.frame_id": f or "a"}) for k, f in ((3, ""), (4, "b"), (3, ""))]
    want = _concat([Part(dict(p.arrays), dict(p.strings)) for p in parts])
    acc = Accumulator(expected)
    for p in parts:
        acc.add(p)
    got = _concat(acc.take())
    assert np.array_equal(got.arrays["t_ns"], want.arrays["t_ns"])
    assert np.array_equal(got.arrays["x"], want.arrays["x"])
    assert got.strings == want.strings == {"header.frame_id": ["a"] * 3 + ["b"] * 4 + ["a"] * 3}
