"""PX4 ULog: real logs (pyulog's samples, trimmed by pyulog's writer) and logs of a known flight
written by pyulog's writer, through read, check, import, inspect and the bad-input lines."""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest
from pyulog import ULog
from scipy.spatial.transform import Rotation, Slerp

import rotframes
from rotframes.cli import main
from rotframes.errors import FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect
from rotframes.formats.selection import Selection
from rotframes.formats.ulog import read_ulog
from rotframes.replay.foreign.frontend import check_foreign, map_file

from .ulog_writer import G, flight, px4_topics, us, write_ulog

DATA = Path(__file__).resolve().parents[1] / "data" / "px4"
SITL = DATA / "px4_sitl_tagged_trimmed.ulg"  # PX4 SITL, with *_groundtruth, 3 IMU instances
FLIGHT = DATA / "px4_small_trimmed.ulg"  # a real flight log
FLU = np.diag([1.0, -1.0, -1.0])
ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _pyulog(path: Path, name: str, inst: int = 0) -> dict[str, np.ndarray]:
    with contextlib.redirect_stdout(io.StringIO()):
        return ULog(str(path), message_name_filter_list=[name]).get_dataset(name, inst).data


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("ulog")
    kinds = {"good": {}, "flu": {"gyro_axes": FLU}, "enu": {"vel_axes": ENU},
             "gravity": {"gravity_sign": -1.0}, "odometry_body": {"odometry": 3},
             "odometry_ned": {"odometry": 1}, "no_attitude": {"attitude": False},
             "odometry_old_body": {"odometry": 3, "odometry_old": True}}
    return {k: write_ulog(d / f"{k}.ulg", px4_topics(**kw)) for k, kw in kinds.items()}


def _lines(path: Path, **sel: str) -> list:
    return [r for r in check_foreign(path, Selection.parse(**sel)).results if r.cls == "measured"]


# -- real logs ---------------------------------------------------------------------------
def test_real_sitl_log_read(logs: dict[str, Path]) -> None:
    assert detect(SITL).kind == "px4-ulog" and detect(logs["good"]).kind == "px4-ulog"
    log = read_foreign(SITL)
    assert log.format == "px4-ulog" and log.gravity == (0.0, 0.0, 9.80665)
    srcs = [p.source.split()[0] for p in log.poses]
    assert srcs == ["vehicle_local_position", "vehicle_local_position_groundtruth"]
    assert log.default_pose == log.poses[0].source  # the estimate, not the simulator's truth
    att = _pyulog(SITL, "vehicle_attitude")
    assert len(set(att["quat_reset_counter"].tolist())) > 1  # the EKF reset its heading ...
    assert "estimator resets" in log.poses[0].source  # ... and the pose's source says so
    imus = {i.source.split()[0] for i in log.imus}
    assert {"sensor_accel", "sensor_accel.1", "sensor_accel.2", "sensor_gyro.2",
            "sensor_combined", "vehicle_angular_velocity", "vehicle_acceleration"} <= imus
    # stamps: timestamp_sample (µs) × 1000 exactly, as pyulog reads the file
    av = _pyulog(SITL, "vehicle_angular_velocity")
    (imu,) = [i for i in log.imus if i.source.startswith("vehicle_angular_velocity ")]
    assert imu.t_ns.dtype == np.int64
    assert np.array_equal(imu.t_ns, av["timestamp_sample"].astype(np.int64) * 1000)
    assert np.array_equal(imu.angular_velocity[:, 1], av["xyz[1]"].astype(np.float64))
    # the simulator's ground truth leaves timestamp_sample 0: its timestamp is used
    gt = _pyulog(SITL, "vehicle_local_position_groundtruth")
    assert not gt["timestamp_sample"].any()
    assert np.array_equal(log.poses[1].t_ns, gt["timestamp"].astype(np.int64) * 1000)
    # the instance 1 accelerometer, selectable
    mp = map_file(SITL, Selection.parse(imu="sensor_accel.1"))
    assert [m.imu.source.split()[0] for m in mp.mounts] == ["sensor_accel.1"]
    acc1 = _pyulog(SITL, "sensor_accel", 1)
    assert np.array_equal(mp.mounts[0].imu.linear_acceleration[:, 2],
                          acc1["z"].astype(np.float64))


def test_real_attitude_interpolated_to_position_stamps() -> None:
    """The pose's q at vehicle_local_position's stamps against scipy's Slerp of the file's q."""
    (pose, _) = read_ulog(SITL).poses
    att = _pyulog(SITL, "vehicle_attitude")
    t_a = att["timestamp_sample"].astype(np.int64) * 1000
    q = np.stack([att[f"q[{k}]"] for k in (1, 2, 3, 0)], 1).astype(np.float64)
    slerp = Slerp(t_a * 1e-9, Rotation.from_quat(q))
    ang = (slerp(pose.t_ns * 1e-9).inv() * Rotation.from_quat(pose.quat_xyzw)).magnitude()
    assert ang.max() < 2e-4  # rad: cubic and geodesic interpolation of a 250 Hz attitude


def test_real_logs_check_and_import(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for f in (SITL, FLIGHT):
        out = tmp_path / f"{f.stem}.json"  # an output is never overwritten unasked
        assert main(["check", str(f), "--json", str(out)]) in (0, 1)
        rep = json.loads(out.read_text())
        names = " ".join(r["name"] for r in rep["checks"])
        assert "sensor_combined gyro_rad" in names and "vehicle_local_position vx" in names
    assert main(["import", str(SITL), "-o", str(tmp_path / "sitl.rrd"),
                 "-o", str(tmp_path / "sitl.mcap")]) == 0
    for f in ("sitl.mcap", "sitl.rrd"):  # the viewers' NED / FRD axes
        run = rotframes.load(tmp_path / f)
        assert run.meta["view"]["coordinates"] == {"S": "NED", "Sp": "FRD"}
    assert main(["inspect", str(tmp_path / "sitl.mcap"), "--at", "5"]) == 0
    out = capsys.readouterr().out
    assert "vehicle_attitude q (w first, FRD→NED" in out or "omega" in out


# -- a known flight, pyulog's writer -------------------------------------------------------
def test_known_flight_read_exact(logs: dict[str, Path]) -> None:
    log = read_ulog(logs["good"])
    pose = log.poses[0]
    tp = np.arange(0, 20.0, 1 / 50)[1:]  # the first is before the first attitude sample
    assert np.array_equal(pose.t_ns, us(tp).astype(np.int64) * 1000)
    assert "1 samples outside the attitude span dropped" in pose.source
    ref = flight(tp)
    assert np.abs(pose.position - ref.b).max() < 0.02  # 2 mm noise, float32
    q_ref = Rotation.from_quat(np.concatenate([ref.q_wxyz[:, 1:], ref.q_wxyz[:, :1]], 1))
    ang = (q_ref.inv() * Rotation.from_quat(pose.quat_xyzw)).magnitude()
    assert ang.max() < 1e-5  # the file's attitude (q and −q both written) at 100 Hz
    (acc,) = [i for i in log.imus if i.linear_field.endswith("accelerometer_m_s2")]
    ti = np.arange(0.0007, 20.0, 1 / 250)
    assert np.array_equal(acc.t_ns, (us(ti).astype(np.int64) + 1000) * 1000)


def test_known_flight_passes_every_measured_check(logs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "rep.json"
    assert main(["check", str(logs["good"]), "--json", str(out)]) == 0
    rep = json.loads(out.read_text())
    measured = [r for r in rep["checks"] if r["cls"] == "measured"]
    # (an IMU's time offset is a field of its lines, not a line of its own)
    assert len(measured) >= 5 and all(r["status"] == "pass" for r in measured)
    (a_ned,) = [r for r in measured if r["name"].startswith("vehicle_local_position ax")]
    assert "= ∂S∂S b in NED components" in a_ned["detail"]
    assert "∂S∂S b in FRD components q" in a_ned["detail_verbose"]
    (acc,) = [r for r in measured if r["name"] == "sensor_combined accelerometer_m_s2 = a − g"]
    assert acc["gravity"] == [0.0, 0.0, G]


@pytest.mark.parametrize("kind, source, words", [
    ("flu", "sensor_combined gyro_rad", "FRD/FLU mix-up"),
    ("flu", "vehicle_angular_velocity xyz", "FRD/FLU mix-up"),
    ("enu", "vehicle_local_position vx vy vz (timestamp_sample)", "NED/ENU mix-up"),
    ("gravity", "sensor_combined accelerometer_m_s2", "gravity with the wrong sign"),
])
def test_planted_mixups_named(logs: dict[str, Path], kind: str, source: str,
                              words: str) -> None:
    lines = {r.source: r for r in _lines(logs[kind])}
    res = lines[source]
    assert res.status == "fail" and words in res.detail
    if kind == "gravity":
        # the reading in words, or (where the line is cut to end with its fix) the z-up
        # gravity the fix gives
        assert "z-up gravity" in res.detail or res.fix["value"] == "0,0,-9.80665"
    # a stream of another kind in the same log still passes
    other = ("vehicle_angular_velocity xyz" if kind == "enu"
             else "vehicle_local_position vx vy vz (timestamp_sample)")
    assert lines[other].status == "pass"


def test_odometry_frames_honoured(logs: dict[str, Path]) -> None:
    for kind, frame in (("odometry_body", "FRD"), ("odometry_ned", "NED"),
                        ("odometry_old_body", "FRD")):
        log = read_ulog(logs[kind])
        assert log.default_pose.startswith("vehicle_odometry")
        (tw,) = [t for t in log.twists if t.linear is not None and "odometry" in t.source]
        assert tw.frame == frame
        lines = {r.source: r for r in _lines(logs[kind])}
        assert lines[tw.linear_field].status == "pass"
        (ang,) = [t for t in log.twists if t.angular is not None]
        assert lines[ang.angular_field].status == "pass"


def test_imu_lever_arm_from_parameters(tmp_path: Path) -> None:
    f = write_ulog(tmp_path / "arm.ulg", px4_topics(),
                   {"EKF2_IMU_POS_X": 0.1, "EKF2_IMU_POS_Y": 0.0, "EKF2_IMU_POS_Z": -0.05})
    mp = map_file(f, Selection.parse(imu="sensor_combined"))
    assert all(m.frame == "imu" for m in mp.mounts)
    assert np.allclose(mp.mounts[0].lever_arm, [0.1, 0.0, -0.05], atol=1e-7)


# -- bad input ---------------------------------------------------------------------------
def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str], words: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_bad_ulogs(logs: dict[str, Path], tmp_path: Path,
                   capsys: pytest.CaptureFixture[str]) -> None:
    data = logs["good"].read_bytes()
    cut = tmp_path / "cut.ulg"
    cut.write_bytes(data[:-5])  # inside the last message (each is longer than 5 bytes)
    _one_line(capsys, ["check", str(cut)], "truncated PX4 ULog")
    head = tmp_path / "head.ulg"
    head.write_bytes(data[:40])
    _one_line(capsys, ["check", str(head)], "PX4 ULog")
    _one_line(capsys, ["check", str(logs["no_attitude"])], "without a pose")
    _one_line(capsys, ["import", str(logs["no_attitude"]), "-o", str(tmp_path / "x.rrd")],
              "vehicle_attitude")
    with pytest.raises(FileFormatError, match="truncated"):
        read_ulog(cut)
