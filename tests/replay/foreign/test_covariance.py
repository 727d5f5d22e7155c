"""ROS covariances of −1 (sensor_msgs/Imu, REP 145: "no estimate for this field, disregard
it"): a field marked so in every message is not judged and its line says so; one marked in
some messages loses those samples, counted on its line; the import carries both.  Logs
written by mcap_ros2 (ROS 2 MCAP) and rosbags (rosbag2 .db3)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.cli import main
from rotframes.formats.read import read_foreign
from rotframes.replay.foreign.lines import MAX_DETAIL
from tests.formats.writers import (
    imu_msgs,
    odometry_msgs,
    tf_msgs,
    transform_stamped_msgs,
    write_ros2_mcap,
    write_rosbag2,
)

from .motions import MOTIONS, Sampling, foreign_log

#: every 10th IMU message marks its field "no estimate"
EVERY = 10


def _write(path: Path, writer: str, gyro: str, accel: str) -> tuple[Path, int]:
    """The turntable cart's /odom, /imu, /tf_static; ``gyro`` / ``accel``: "all", "some" or
    "" (the messages whose covariance[0] is −1).  Returns the file and the IMU's count."""
    log = foreign_log(MOTIONS["turntable-cart"](), Sampling(duration=10.0))
    pose, tw, imu = log.poses[0], log.twists[0], log.imus[0]
    msgs = imu_msgs(imu.t_ns, imu.angular_velocity, imu.linear_acceleration)
    for key, which in (("angular_velocity_covariance", gyro),
                       ("linear_acceleration_covariance", accel)):
        for i, m in enumerate(msgs):
            if which == "all" or (which == "some" and i % EVERY == 3):
                m[key] = [-1.0] + [0.0] * 8
    st = log.tf_static[0]
    topics = {
        "/odom": ("nav_msgs/msg/Odometry",
                  odometry_msgs(pose.t_ns, pose.position, pose.quat_xyzw, tw.linear, tw.angular)),
        "/imu": ("sensor_msgs/msg/Imu", msgs),
        "/tf_static": ("tf2_msgs/msg/TFMessage", tf_msgs([transform_stamped_msgs(
            pose.t_ns[:1], st.translation[None], st.quat_xyzw[None], "base_link",
            "imu_link")])),
    }
    f = write_rosbag2(path, topics) if writer == "rosbag2" else write_ros2_mcap(path, topics)
    return f, len(msgs)


def _line(rep: rotframes.replay.checks.Report, words: str) -> rotframes.replay.checks.CheckResult:
    return next(r for r in rep.results if r.cls == "measured" and words in r.name)


@pytest.mark.parametrize("writer", ["mcap", "rosbag2"])
def test_a_field_not_provided_in_every_message(tmp_path: Path, writer: str) -> None:
    f, _ = _write(tmp_path / ("log.mcap" if writer == "mcap" else "bag"), writer, "all", "")
    imu = read_foreign(f).imus[0]
    assert imu.angular_velocity is None and imu.not_provided == ("angular_velocity",)
    rep = rotframes.check(f)
    gyro = _line(rep, "/imu angular_velocity")
    assert gyro.status == "skip"
    assert gyro.detail == "not judged: left out: covariance −1 (not provided) in every message"
    assert _line(rep, "/imu linear_acceleration").status == "pass"
    assert rep.verdict == "pass"


@pytest.mark.parametrize("writer", ["mcap", "rosbag2"])
def test_a_field_not_provided_in_some_messages(tmp_path: Path, writer: str) -> None:
    f, n = _write(tmp_path / ("log.mcap" if writer == "mcap" else "bag"), writer, "", "some")
    imu = read_foreign(f).imus[0]
    marked = int(np.sum(np.arange(n) % EVERY == 3))
    assert imu.linear_unknown is not None and int(imu.linear_unknown.sum()) == marked
    assert imu.angular_unknown is None and imu.not_provided == ()
    rep = rotframes.check(f)
    acc = _line(rep, "/imu linear_acceleration")
    gyro = _line(rep, "/imu angular_velocity")
    assert acc.status == "pass" and gyro.status == "pass", rep.table()
    # the samples marked, counted among those inside the pose's span
    left = acc.left_out["samples with covariance −1 (not provided)"]
    assert 0.9 * marked <= left <= marked
    assert left == marked
    # said on the one line (the figures give way to it) and in the verbose line
    assert f"covariance −1: {left} samples left out" in acc.detail, acc.detail
    assert len(acc.detail) <= MAX_DETAIL + 18
    assert f"samples with covariance −1 (not provided): {left}" in acc.detail_verbose
    assert not any("covariance" in k for k in gyro.left_out)
    # the import carries the marks: the same lines
    out = tmp_path / "imp.mcap"
    assert main(["import", str(f), "-o", str(out)]) == 0
    back = rotframes.check(out)
    assert [r.line() for r in back.results if r.cls == "measured"] == [
        r.line() for r in rep.results if r.cls == "measured"]


def test_odometry_covariance_has_no_such_convention(tmp_path: Path) -> None:
    """nav_msgs/Odometry and geometry_msgs/TwistWithCovariance define no −1 marker (their
    message definitions, docs/formats.md): a twist whose covariance[0] is −1 is judged."""
    log = foreign_log(MOTIONS["turntable-cart"](), Sampling(duration=10.0))
    pose, tw = log.poses[0], log.twists[0]
    msgs = odometry_msgs(pose.t_ns, pose.position, pose.quat_xyzw, tw.linear, tw.angular)
    for m in msgs:
        m["twist"]["covariance"] = [-1.0] + [0.0] * 35
    f = write_ros2_mcap(tmp_path / "odom.mcap", {"/odom": ("nav_msgs/msg/Odometry", msgs)})
    rep = rotframes.check(f)
    assert _line(rep, "twist.twist.linear").status == "pass", rep.table()
