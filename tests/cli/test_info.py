"""``rotframes info FILE [--json]`` on every kind of log, each written by an independent writer
(rosbags, mcap_ros2, the Foxglove schemas with mcap's writer, pyulog's writer, plain text) or
by ``rotframes record``: kind, topics with counts and rates, span, frames, the transform tree,
what ``check`` would map, a native log's scenario; errors as ``check`` says them."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rotframes.cli import main
from tests.formats.ulog_writer import px4_topics, write_ulog
from tests.formats.writers import (
    frame_transform_msgs,
    write_euroc_groundtruth,
    write_euroc_imu,
    write_foxglove_mcap,
    write_tum,
)
from tests.replay.foreign.motions import MOTIONS, Sampling, foreign_log
from tests.replay.foreign.test_foreign_cli import write_log

#: a short log: 2 s of /odom at 100 Hz, /imu at 400 Hz (Sampling's rates)
SHORT = Sampling(duration=2.0)
T0 = SHORT.t0_ns


def _info(capsys: pytest.CaptureFixture[str], *argv: Any) -> tuple[int, dict[str, Any], str]:
    code = main(["info", *map(str, argv), "--json", "-"])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 else {}), err


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("info")
    out: dict[str, Path] = {}
    assert main(["record", "turntable-ant", "-p", "omega=2", "--steps", "201",
                 "-o", str(d / "a.rrd"), "-o", str(d / "a.mcap")]) == 0
    out["rrd"], out["mcap"] = d / "a.rrd", d / "a.mcap"
    out["ros2"] = write_log(d / "two.mcap", "diff-drive", SHORT, extra_pose=True)
    out["rosbag2"] = write_log(d / "bag2", "diff-drive", SHORT, writer="rosbag2")
    out["ros1"] = write_log(d / "robot.bag", "diff-drive", SHORT, writer="ros1")
    loose = d / "loose"
    loose.mkdir()
    out["db3"] = Path(shutil.copy(next(out["rosbag2"].glob("*.db3")), loose / "copied.db3"))
    log = foreign_log(MOTIONS["diff-drive"](), SHORT)
    pose = log.poses[0]
    out["foxglove"] = write_foxglove_mcap(d / "fox.mcap", {"/tf": (
        "foxglove.FrameTransform",
        frame_transform_msgs(pose.t_ns, pose.position, pose.quat_xyzw, "map", "robot"))})
    out["tum"] = write_tum(d / "traj.txt", pose.t_ns, pose.position, pose.quat_xyzw)
    mav0 = d / "seq" / "mav0"
    (mav0 / "state_groundtruth_estimate0").mkdir(parents=True)
    (mav0 / "imu0").mkdir()
    z = np.zeros_like(pose.position)
    write_euroc_groundtruth(mav0 / "state_groundtruth_estimate0" / "data.csv", pose.t_ns,
                            pose.position, pose.quat_xyzw, z, z, z)
    imu = log.imus[0]
    write_euroc_imu(mav0 / "imu0" / "data.csv", imu.t_ns, imu.angular_velocity,
                    imu.linear_acceleration)
    out["euroc"] = d / "seq"
    kitti = d / "kitti"
    kitti.mkdir()
    from scipy.spatial.transform import Rotation

    R = Rotation.from_rotvec(np.outer(np.linspace(0, 1, 50), [0, 1, 0])).as_matrix()
    rows = np.concatenate([R, np.outer(np.arange(50.0), [0, 0, 1])[:, :, None]], 2)
    np.savetxt(kitti / "00.txt", rows.reshape(50, 12), fmt="%.9e")
    (kitti / "times.txt").write_text("".join(f"{0.1 * i:.6e}\n" for i in range(50)))
    out["kitti"] = kitti / "00.txt"
    out["ulog"] = write_ulog(d / "flight.ulg", px4_topics(seconds=2.0))
    return out


def _topic(doc: dict[str, Any], name: str) -> dict[str, Any]:
    return next(t for t in doc["topics"] if t["topic"] == name)


@pytest.mark.parametrize("which", ["ros2", "rosbag2", "ros1", "db3"])
def test_info_of_ros_logs(capsys: pytest.CaptureFixture[str], logs: dict[str, Path],
                          which: str) -> None:
    code, doc, _ = _info(capsys, logs[which])
    assert code == 0
    assert doc["schema"] == "rotframes.info/1"
    assert doc["kind"] == {"ros2": "ros2-mcap", "rosbag2": "rosbag2", "ros1": "ros1-bag",
                           "db3": "rosbag2"}[which]
    # as written: 2 s at 100 Hz (/odom) and 400 Hz (/imu), one /tf_static message
    assert _topic(doc, "/odom")["messages"] == 200
    assert _topic(doc, "/imu")["messages"] == 800
    assert _topic(doc, "/tf_static")["messages"] == 1
    assert _topic(doc, "/odom")["rate_hz"] == pytest.approx(100.0, rel=1e-6)
    assert _topic(doc, "/imu")["rate_hz"] == pytest.approx(400.0, rel=1e-6)
    assert doc["start_ns"] == T0 and doc["end_ns"] == T0 + 1_997_500_000  # the last IMU stamp
    assert doc["tree"] == {"odom": {"via": "", "children": {"base_link": {
        "via": "/odom pose.pose", "children": {"imu_link": {
            "via": "static /tf_static base_link->imu_link", "children": {}}}}}}} \
        or which == "ros2"
    c = doc["check"]
    assert (c["S"], c["S'"]) == ("odom", "base_link")
    assert c["measured"] == ["/odom twist.twist.linear", "/odom twist.twist.angular",
                             "/imu angular_velocity", "/imu linear_acceleration"]
    assert "lever arm from" in c["imus"][0]["mount"]


def test_info_says_which_pose_check_picks_and_why(capsys: pytest.CaptureFixture[str],
                                                  logs: dict[str, Path]) -> None:
    """Two pose sources, one with the measured streams: the text says which and why; --pose
    picks the other, which then has nothing to judge."""
    assert main(["info", str(logs["ros2"])]) == 0
    out = capsys.readouterr().out
    assert ("check would map: /odom pose.pose (S = odom, S' = base_link): /odom pose.pose "
            "chosen: the only pose source with measured streams") in out
    assert "/slam" in out and "transform tree:" in out and "└─ base_link" in out
    code, doc, _ = _info(capsys, logs["ros2"], "--pose", "slam")
    assert code == 0
    assert doc["check"]["pose"] == "/slam pose" and doc["check"]["why"] == "given (--pose)"
    assert doc["check"]["not_judged"]  # the /odom twist is not the /slam pose's


def test_info_of_other_foreign_kinds(capsys: pytest.CaptureFixture[str],
                                     logs: dict[str, Path]) -> None:
    code, doc, _ = _info(capsys, logs["foxglove"])
    assert code == 0 and doc["kind"] == "foxglove-mcap"
    assert _topic(doc, "/tf")["messages"] == 200
    assert doc["check"]["pose"] == "map:robot" or doc["check"]["S"] == "map"
    assert doc["check"]["nothing_to_check"] is True
    code, doc, _ = _info(capsys, logs["tum"])
    assert code == 0 and doc["kind"] == "tum"
    (pose,) = [s for s in doc["streams"] if s["role"] == "pose"]
    assert pose["count"] == 200 and pose["rate_hz"] == pytest.approx(100.0, rel=1e-6)
    code, doc, _ = _info(capsys, logs["euroc"])
    assert code == 0 and doc["kind"] == "euroc"
    roles = sorted(s["role"] for s in doc["streams"])
    assert roles == ["imu", "pose", "twist"]
    assert any(m.endswith("w_RS_S_x w_RS_S_y w_RS_S_z") for m in doc["check"]["measured"])
    code, doc, _ = _info(capsys, logs["kitti"])
    assert code == 0 and doc["kind"] == "kitti"
    assert doc["streams"][0]["count"] == 50
    assert doc["streams"][0]["rate_hz"] == pytest.approx(10.0, rel=1e-6)
    code, doc, _ = _info(capsys, logs["ulog"])
    assert code == 0 and doc["kind"] == "px4-ulog"
    assert doc["gravity"][2] > 9.8  # NED: g along +z
    imu = [s for s in doc["streams"] if s["role"] == "imu"]
    assert imu and imu[0]["rate_hz"] == pytest.approx(250.0, rel=0.01)
    assert doc["check"]["measured"]


def test_info_of_native_logs(capsys: pytest.CaptureFixture[str], logs: dict[str, Path]) -> None:
    for which in ("rrd", "mcap"):
        code, doc, _ = _info(capsys, logs[which])
        assert code == 0
        assert doc["kind"] == ("rrd" if which == "rrd" else "rotframes")
        assert doc["samples"] == 201 and doc["scenario"] == "turntable-ant"
        assert doc["params"]["omega"] == 2.0
        assert "a_SpS" in doc["quantities"] and doc["t_start"] == 0.0
    # the MCAP's channels, from its summary: one state message per sample
    assert _topic(doc, "/rotframes/state")["messages"] == 201
    assert main(["info", str(logs["mcap"])]) == 0
    out = capsys.readouterr().out
    assert "scenario: turntable-ant" in out and "omega=2.0" in out


def test_info_runs_no_check(capsys: pytest.CaptureFixture[str], logs: dict[str, Path],
                            monkeypatch: pytest.MonkeyPatch) -> None:
    """No smoothing, no measured check, no window is checked."""
    import rotframes.replay.checks as checks
    import rotframes.replay.foreign.mapping as mapping
    import rotframes.replay.foreign.measured as measured

    def boom(*a: Any, **k: Any) -> None:
        raise AssertionError("info ran a check")

    monkeypatch.setattr(measured, "check_measured", boom)
    monkeypatch.setattr(mapping, "map_log", boom)
    monkeypatch.setattr(checks, "check_chunks", boom)
    for which in ("ros2", "ulog", "mcap"):
        assert main(["info", str(logs[which])]) == 0
    capsys.readouterr()


@pytest.mark.parametrize("name, content", [("nope.mcap", None), ("junk.txt", b"x\n"),
                                           ("empty.db3", b"")])
def test_info_errors_are_checks(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                name: str, content: bytes | None) -> None:
    f = tmp_path / name
    if content is not None:
        f.write_bytes(content)
    assert main(["check", str(f)]) == 2
    err_check = capsys.readouterr().err
    assert main(["info", str(f)]) == 2
    _out, err = capsys.readouterr()
    assert err.count("\n") == 1
    assert err.replace("rotframes info:", "rotframes check:") == err_check


def test_info_json_to_a_file_is_guarded(capsys: pytest.CaptureFixture[str],
                                        logs: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "info.json"
    assert main(["info", str(logs["tum"]), "--json", str(out)]) == 0
    assert json.loads(out.read_text())["kind"] == "tum"
    assert main(["info", str(logs["tum"]), "--json", str(out)]) == 2  # exists: --force
    assert main(["info", str(logs["tum"]), "--json", str(logs["tum"]), "--force"]) == 2
    capsys.readouterr()
