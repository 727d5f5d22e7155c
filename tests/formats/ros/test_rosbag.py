"""rosbag2 (.db3 and .mcap storage) and ROS 1 .bag files written by rosbags, read back."""

from __future__ import annotations

import numpy as np
import pytest

from rotframes.errors import FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect
from tests.formats import writers as wr
from tests.formats.ros.test_ros2_mcap import (
    IMU,
    ODOM,
    POSE,
    POSE_COV,
    TF,
    TRANSFORM,
    TWIST,
    _all_types,
)


def _check(log, m, mi, q_static):
    poses = {p.source: p for p in log.poses}
    odom = poses["/odom pose.pose"]
    assert (odom.parent, odom.child) == ("odom", "base_link")
    assert np.array_equal(odom.t_ns, m.t_ns) and odom.t_ns.dtype == np.int64
    assert np.array_equal(odom.position, m.position) and np.array_equal(odom.quat_xyzw, m.quat)
    assert np.array_equal(poses["/pose pose"].position, m.position)
    assert poses["/pose pose"].parent == "map"
    assert np.array_equal(poses["/pose_cov pose.pose"].position, m.linear)
    twists = {t.source: t for t in log.twists}
    tw = twists["/odom twist.twist"]
    assert tw.frame == "base_link"
    assert np.array_equal(tw.linear, m.linear) and np.array_equal(tw.angular, m.angular)
    assert np.array_equal(twists["/cmd twist"].linear, m.linear)
    (imu,) = log.imus
    assert imu.frame == "imu_link" and np.array_equal(imu.t_ns, mi.t_ns)
    assert np.array_equal(imu.angular_velocity, mi.angular)
    assert np.array_equal(imu.linear_acceleration, mi.accel)
    edges = {(e.parent, e.child): e for e in log.tf}
    assert set(edges) == {("odom", "base_link"), ("map", "odom"), ("world", "gt")}
    assert np.array_equal(edges["map", "odom"].quat_xyzw, m.quat[::-1])
    assert np.array_equal(edges["odom", "base_link"].t_ns, m.t_ns)
    (st,) = log.tf_static
    assert (st.parent, st.child) == ("base_link", "imu_link")
    assert np.array_equal(st.quat_xyzw, q_static)
    types = dict(log.topics)
    assert types["/odom"] == ODOM and types["/tf"] == TF and types["/imu"] == IMU
    assert {types["/pose"], types["/pose_cov"], types["/cmd"], types["/gt"]} == {
        POSE, POSE_COV, TWIST, TRANSFORM}


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_rosbag2(tmp_path, motion, storage):
    m, mi = motion(200, 30.0), motion(900, 400.0, seed=3)
    q = np.array([0.0, np.sin(0.1), 0.0, np.cos(0.1)])
    bag = wr.write_rosbag2(tmp_path / "bag", _all_types(m, mi, q), storage=storage)
    assert detect(bag).kind == "rosbag2"
    log = read_foreign(bag)
    assert log.format == "rosbag2"
    _check(log, m, mi, q)
    if storage == "sqlite3":
        (db3,) = bag.glob("*.db3")
        assert detect(db3).kind == "rosbag2"
        _check(read_foreign(db3), m, mi, q)


def test_ros1_bag(tmp_path, motion):
    m, mi = motion(200, 30.0), motion(900, 400.0, seed=3)
    q = np.array([0.0, np.sin(0.1), 0.0, np.cos(0.1)])
    bag = wr.write_ros1_bag(tmp_path / "run.bag", _all_types(m, mi, q))
    assert detect(bag).kind == "ros1-bag"
    log = read_foreign(bag)
    assert log.format == "ros1-bag"
    _check(log, m, mi, q)
    # recognised by content under another name too
    other = tmp_path / "run.dat"
    other.write_bytes(bag.read_bytes())
    assert detect(other).kind == "ros1-bag"
    _check(read_foreign(other), m, mi, q)


def test_bad_bags(tmp_path, motion):
    m = motion(50)
    bag = wr.write_ros1_bag(tmp_path / "run.bag", {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))})
    data = bag.read_bytes()
    trunc = tmp_path / "trunc.bag"
    trunc.write_bytes(data[:len(data) // 2])
    with pytest.raises(FileFormatError) as err:
        read_foreign(trunc)
    assert "\n" not in str(err.value) and "trunc.bag" in str(err.value)
    head = tmp_path / "head.bag"
    head.write_bytes(b"#ROSBAG V2.0\n")
    with pytest.raises(FileFormatError):
        read_foreign(head)
    folder = tmp_path / "empty_bag"
    folder.mkdir()
    (folder / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    with pytest.raises(FileFormatError) as err:
        read_foreign(folder)
    assert "\n" not in str(err.value)
    chatter = wr.write_rosbag2(tmp_path / "chatter", {
        "/chatter": ("std_msgs/msg/String", [])})
    with pytest.raises(FileFormatError, match=r"/chatter \(std_msgs/msg/String\)"):
        read_foreign(chatter)


def test_garbage_db3(tmp_path, motion):
    m = motion(10)
    bag = wr.write_rosbag2(tmp_path / "bag", {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))})
    (db3,) = bag.glob("*.db3")
    db3.write_bytes(b"SQLite format 3\x00" + b"\xff" * 3000)
    for path in (bag, db3):
        with pytest.raises(FileFormatError) as err:
            read_foreign(path)
        assert "\n" not in str(err.value) and str(path) in str(err.value)
