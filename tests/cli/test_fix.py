"""A failed measured line ends with what to type, and the JSON carries it as ``fix``: each
planted fault in a log written by mcap_ros2's writer (or rosbags'), then the same log checked
again with the fix given passes (the fix is judged by the check it fixes, not by the code
that derived it)."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotframes.cli import main
from rotframes.formats.selection import parse_imu_rotation
from rotframes.replay.checks.fixes import rotation_flag
from tests.formats.writers import (
    imu_msgs,
    odometry_msgs,
    tf_msgs,
    transform_stamped_msgs,
    write_ros2_mcap,
)
from tests.replay.foreign.motions import MOTIONS, Sampling, foreign_log
from tests.replay.foreign.test_foreign_cli import write_log

TEN = Sampling(duration=10.0)


def _check(capsys: pytest.CaptureFixture[str], *argv: Any) -> tuple[int, dict[str, Any], str]:
    """``check --json -``: the exit code, the JSON (stdout) and the text report (stderr)."""
    code = main(["check", *map(str, argv), "--json", "-"])
    out, err = capsys.readouterr()
    return code, json.loads(out), err


def _failed(doc: dict[str, Any]) -> list[dict[str, Any]]:
    return [c for c in doc["checks"] if c["status"] == "fail"]


def write_turned(path: Path, yaw_deg: float) -> Path:
    """The IMU's axes turned by ``yaw_deg`` about base_link's z, /tf_static saying unturned."""
    m = dataclasses.replace(MOTIONS["diff-drive"](),
                            imu_axes=Rotation.from_euler("z", yaw_deg, degrees=True))
    log = foreign_log(m, TEN)
    pose, tw, imu, st = log.poses[0], log.twists[0], log.imus[0], log.tf_static[0]
    return write_ros2_mcap(path, {
        "/odom": ("nav_msgs/msg/Odometry", odometry_msgs(pose.t_ns, pose.position,
                                                         pose.quat_xyzw, tw.linear, tw.angular)),
        "/imu": ("sensor_msgs/msg/Imu", imu_msgs(imu.t_ns, imu.angular_velocity,
                                                 imu.linear_acceleration)),
        "/tf_static": ("tf2_msgs/msg/TFMessage", tf_msgs([transform_stamped_msgs(
            pose.t_ns[:1], st.translation[None], np.array([[0.0, 0.0, 0.0, 1.0]]),
            "base_link", "imu_link")])),
    })


def test_turned_imu_ends_with_its_imu_rotation(tmp_path: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    f = write_turned(tmp_path / "turned.mcap", 90.0)
    code, doc, text = _check(capsys, f)
    assert code == 1
    (line,) = _failed(doc)
    assert line["cause"] == "imu rotation"
    assert line["fix"] == {"cause": "imu rotation", "flag": "--imu-rotation", "value": "0,0,90",
                           "text": "--imu-rotation 0,0,90"}
    fail_line = next(x for x in text.splitlines() if x.lstrip().startswith("FAIL"))
    assert fail_line.endswith("fix: --imu-rotation 0,0,90") and len(fail_line) <= 160
    # the yaw seen by the accelerometer's horizontal accelerations alone (a planar gyro's ω is
    # along the turn's axis): the angle as estimated, within a degree of the planted 90°
    ang = float(fail_line.split("turned from base_link by ")[1].split("°")[0])
    assert abs(ang - 90.0) < 1.0, fail_line
    code, doc, _ = _check(capsys, f, f"--imu-rotation={line['fix']['value']}")
    assert code == 0 and doc["verdict"] == "pass"
    assert all(c.get("fix") is None for c in doc["checks"])


def test_missing_lever_arm_ends_with_the_fitted_one(tmp_path: Path,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """The accelerometer read at O' while /tf_static says (0.3, 0.05, 0.02) m: the fix is the
    lever arm the data fit (near 0), and with it the check passes."""
    f = write_log(tmp_path / "lever.mcap", "turntable-cart",
                  dataclasses.replace(TEN, mistakes=frozenset({"no_lever"})))
    code, doc, text = _check(capsys, f)
    assert code == 1
    (line,) = _failed(doc)
    assert line["cause"] == "lever arm" and line["fix"]["flag"] == "--lever-arm"
    arm = np.array([float(x) for x in line["fix"]["value"].split(",")])
    assert np.linalg.norm(arm) < 0.03  # the truth is 0; /tf_static's is 0.30 m away
    assert text.rstrip().splitlines()[-1].endswith(f"fix: {line['fix']['text']}")
    assert line["fix"]["text"].split(maxsplit=1)[0] in ("--lever-arm", "--lever-arm=" + line[
        "fix"]["value"])
    code, doc, _ = _check(capsys, f, f"--lever-arm={line['fix']['value']}")
    assert code == 0, [c["detail"] for c in _failed(doc)]


def test_gravity_sign_ends_with_the_gravity_that_fits(tmp_path: Path,
                                                      capsys: pytest.CaptureFixture[str]) -> None:
    """rosbags' rosbag2 writer; an IMU reporting a + g: the fix is ``--gravity 0,0,9.80665``."""
    f = write_log(tmp_path / "gsign", "turntable-cart",
                  dataclasses.replace(TEN, mistakes=frozenset({"gravity_sign"})),
                  writer="rosbag2")
    code, doc, _ = _check(capsys, f)
    (line,) = _failed(doc)
    assert line["cause"] == "gravity sign" and line["fix"]["value"] == "0,0,9.80665"
    code, _doc, _ = _check(capsys, f, f"--gravity={line['fix']['value']}")
    assert code == 0


def test_time_offset_ends_with_its_value(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    """IMU stamps 200 ms late (beyond the timing allowance, one step of the 10 Hz pose): no
    option shifts stamps, so the fix is the shift; the log written again with the IMU's
    stamps shifted by it passes."""
    late = 0.2
    f = write_log(tmp_path / "late.mcap", "turntable-cart",
                  dataclasses.replace(TEN, imu_offset=late))
    code, doc, text = _check(capsys, f)
    assert code == 1
    fixes = {c["fix"]["value"] for c in _failed(doc)}
    assert all(c["fix"]["flag"] is None and c["cause"] == "time offset" for c in _failed(doc))
    (shift,) = fixes  # the IMU's one offset, on both of its lines
    assert shift == pytest.approx(-late, abs=0.015)  # within 3σ (σ = 5.5 ms here)
    assert f"shift /imu's stamps by {shift * 1e3:+.3g} ms" in text
    g = write_log(tmp_path / "shifted.mcap", "turntable-cart",
                  dataclasses.replace(TEN, imu_offset=late + shift))
    code, doc, _ = _check(capsys, g)
    assert code == 0, [c["detail"] for c in _failed(doc)]


@pytest.mark.parametrize("rpy", [(0, 0, 90), (180, 0, -90), (0, 90, 0), (10, -20, 5),
                                 (0.4, -0.3, 90.2)])
def test_rotation_flag_reads_back_as_the_rotation(rpy: tuple[float, float, float]) -> None:
    """The flag's text through the option's own parser gives back the rotation (to 0.1°, or
    the square mount it is within 3° of)."""
    q = Rotation.from_euler("xyz", rpy, degrees=True).as_quat()
    flag = rotation_flag(q)
    back = Rotation.from_quat(parse_imu_rotation(flag))
    err = np.degrees((back * Rotation.from_quat(q).inv()).magnitude())
    square = all(abs(a - 90 * round(a / 90)) < 1 for a in rpy)
    assert err < (1.0 if square else 0.1)
    if square:
        assert all(float(x).is_integer() for x in flag.split(","))


def test_a_long_topic_keeps_the_cause_beside_its_fix() -> None:
    """A controller's long topic: the fix says "its stamps" rather than the topic again, so the
    cause and its figure stay on the line; a short topic keeps its name in the fix."""
    from rotframes.replay.checks.fixes import DETAIL_WITH_FIX, ended_with

    topic = "/husky_velocity_controller/odom"
    detail = (f"{topic} twist.twist.angular: stamps offset +497 ms ± 27 ms from the pose's; "
              "q 0.6: rms 0.07 rad/s (60 %), tol 0.11 rad/s")
    out = ended_with(detail, f"shift {topic}'s stamps by -497 ms")
    assert out == (f"{topic} twist.twist.angular: stamps offset +497 ms ± 27 ms from the "
                   "pose's; fix: shift its stamps by -497 ms")
    assert len(out) <= DETAIL_WITH_FIX
    short = ended_with("/imu angular_velocity: stamps offset +200 ms ± 5 ms from the pose's",
                       "shift /imu's stamps by -200 ms")
    assert short.endswith("; fix: shift /imu's stamps by -200 ms")
