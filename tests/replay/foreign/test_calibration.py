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

from .realistic import Plant, euroc_log, robot_log, true_mount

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
    assert gyro.time_offset["value"] == pytest.approx(-lag, abs=1e-3)


@pytest.mark.parametrize("kind,plant,key", [
    ("ros2", Plant("lever arm", 3.0), "accel"),
    ("ros1", Plant("scale", 1.1), "linear"),
    ("ros2", Plant("imu rotation", 90, "nostatic"), "accel"),
    ("ros2", Plant("basis"), "linear"),
    ("euroc", Plant("time offset", 0.030), "gyro"),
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
