"""A subset of the calibration (benchmarks/calibration.py) on realistic logs from independent
writers: clean logs pass, planted mistakes are named, the estimates are close to the truth."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotframes.formats.read import read_foreign
from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import MeasuredResult, check_measured

from .realistic import (
    Plant,
    euroc_log,
    pose_only_log,
    px4_log,
    robot_log,
    rosbag2_log,
    true_mount,
)

DURATION = 20.0


def _lines(kind: str, plant: Plant, tmp: Path, seed: int = 7) -> dict[str, MeasuredResult]:
    if kind == "euroc":
        path = euroc_log(tmp, plant, duration=DURATION, seed=seed)
    else:
        path = robot_log(tmp / ("log.mcap" if kind == "ros2" else "log.bag"), plant,
                         odom_rate=50.0 if kind == "ros2" else 20.0, writer=kind,
                         duration=DURATION, seed=seed)
    out = {}
    for r in check_measured(map_log(read_foreign(path))):
        if isinstance(r, MeasuredResult):
            key = ("linear" if r.source.endswith(("twist.linear", "v_RS_R_z")) else
                   "angular" if r.source.endswith("twist.angular") else
                   "gyro" if r.source.endswith(("angular_velocity", "w_RS_S_z")) else "accel")
            out[key] = r
    return out


@pytest.mark.parametrize("kind", ["ros2", "ros1", "euroc"])
def test_clean_logs_no_false_alarm(kind: str, tmp_path: Path) -> None:
    lines = _lines(kind, Plant(), tmp_path)
    assert all(r.status == "pass" for r in lines.values()), [r.line() for r in lines.values()]
    gyro = lines["gyro"]
    assert gyro.bias == pytest.approx([0.004, -0.006, 0.01], abs=2e-3)
    true_C = true_mount(Plant()) if kind != "euroc" else Rotation.identity()
    err = (Rotation.from_quat(gyro.imu_rotation).inv() * true_C).magnitude()
    assert np.degrees(err) < 1.0
    # the pose integrated from its twist lags the IMU by half an odometry step
    lag = {"ros2": 0.01, "ros1": 0.025, "euroc": 0.0}[kind]
    assert gyro.time_offset["value"] == pytest.approx(-lag, abs=2e-3)


@pytest.mark.parametrize("kind,plant,key", [
    ("ros2", Plant("lever arm", 3.0), "accel"),
    ("ros1", Plant("scale", 1.1), "linear"),
    ("ros2", Plant("imu rotation", 90, "nostatic"), "accel"),
    ("ros2", Plant("basis"), "linear"),
    pytest.param("euroc", Plant("time offset", 0.030), "gyro", marks=pytest.mark.xfail(
        reason="open: +31.1 ± 7.5 ms estimated (4.2σ, the sandwich σ of its residual on "
        "29-step intervals): not pinned at 5σ, a false PASS", strict=False)),
    ("euroc", Plant("gravity sign"), "accel"),
    ("euroc", Plant("sign"), "gyro"),
])
def test_planted_mistake_is_named(kind: str, plant: Plant, key: str, tmp_path: Path) -> None:
    lines = _lines(kind, plant, tmp_path)
    line = lines[key]
    assert line.status == "fail" and line.cause == plant.kind, line.detail_verbose
    for other in lines.values():
        assert other.status == "pass" or other.cause == plant.kind, other.line()
    if plant.kind == "lever arm":
        assert line.lever_arm[:2] == pytest.approx([3.0, 0.0], abs=0.05)
    if plant.kind == "scale":
        assert line.scale == pytest.approx(1.1, abs=5e-3)
    if plant.kind == "imu rotation":
        err = (Rotation.from_quat(line.imu_rotation).inv() * true_mount(plant)).magnitude()
        assert np.degrees(err) < 1.0
    if plant.kind == "time offset":
        assert line.time_offset["value"] == pytest.approx(0.030, abs=1e-3)
        assert line.time_offset["significant"]


# -- the other formats: rosbag2 (.db3), PX4 ULog, and the pose-only Foxglove and TUM ---------
def _class_lines(path: Path) -> list[MeasuredResult]:
    """The measured class's lines of a log (PX4's mix-ups included)."""
    from rotframes.replay.foreign import report as measured_checks

    return [r for r in measured_checks.check(map_log(read_foreign(path)))
            if isinstance(r, MeasuredResult)]


@pytest.mark.parametrize("kind,plant,source", [
    ("rosbag2", Plant(), ""),
    ("rosbag2", Plant("lever arm", 3.0), "/imu linear_acceleration"),
    ("px4", Plant(), ""),
    ("px4", Plant("basis", 0.0, "FRD/FLU"), "sensor_combined gyro_rad"),
    ("px4", Plant("gravity sign"), "sensor_combined accelerometer_m_s2"),
])
def test_other_formats_no_false_alarm_cause_named(kind: str, plant: Plant, source: str,
                                                  tmp_path: Path) -> None:
    path = (rosbag2_log(tmp_path / "bag", plant, duration=DURATION, seed=7) if kind == "rosbag2"
            else px4_log(tmp_path / "log.ulg", plant, duration=DURATION, seed=7))
    if kind == "rosbag2":
        assert (path / "metadata.yaml").is_file() and list(path.glob("*.db3"))
    lines = _class_lines(path)
    assert len(lines) >= 4
    if plant.kind == "clean":
        assert all(r.status == "pass" for r in lines), [r.line() for r in lines]
        return
    (line,) = [r for r in lines if r.source == source]
    assert line.status == "fail" and line.cause == plant.kind, line.detail_verbose
    for other in lines:  # no line names another cause
        assert other.status == "pass" or other.cause == plant.kind, other.line()
    if plant.stream == "FRD/FLU":  # the line's words and its cause name the same mistake
        assert "FRD/FLU mix-up" in line.detail
        (av,) = [r for r in lines if r.source == "vehicle_angular_velocity xyz"]
        assert av.status == "fail" and av.cause == "basis"
    if kind == "rosbag2":  # the lever arm the data fit, against the planted 3 m along x
        assert line.lever_arm[:2] == pytest.approx([3.0, 0.0], abs=0.05)


@pytest.mark.parametrize("fmt,name", [("foxglove", "log.mcap"), ("tum", "log.txt")])
def test_pose_only_logs_nothing_to_check(fmt: str, name: str, tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    from rotframes.cli import main
    from rotframes.replay.foreign.frontend import check_foreign

    path = pose_only_log(tmp_path / name, fmt, duration=DURATION, seed=7)
    rep = check_foreign(path)
    assert rep.verdict == "nothing to check"
    assert not [r for r in rep.results if isinstance(r, MeasuredResult)]
    assert main(["check", str(path)]) == 3
    capsys.readouterr()
