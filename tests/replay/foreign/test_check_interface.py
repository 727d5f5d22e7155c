"""``rotframes check`` of robot logs as a user and a CI gate see it: the verdict (pass, fail,
nothing to check) and its exit code, the JSON fields of each measured line, the defaults
(the pose chosen, topics with or without the slash, streams that cannot be judged get a
line), ``--imu-rotation`` and the fleet forwarding the selection.  Every log is written by an
independent writer (mcap_ros2, rosbags, plain text)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotframes
from rotframes.cli import main
from tests.formats.writers import (
    odometry_msgs,
    pose_stamped_msgs,
    tf_msgs,
    transform_stamped_msgs,
    twist_stamped_msgs,
    write_ros1_bag,
    write_ros2_mcap,
    write_rosbag2,
    write_tum,
)

from .motions import MOTIONS, Sampling, foreign_log
from .test_foreign_cli import write_log

POSE_STAMPED, TWIST = "geometry_msgs/msg/PoseStamped", "geometry_msgs/msg/TwistStamped"


def _json(path: Path) -> dict:
    return json.loads(path.read_text())


def _pose(name: str = "flying-camera"):  # noqa: ANN202 - a PoseStream and a TwistStream
    log = foreign_log(MOTIONS[name](), Sampling(duration=10.0), imu=False)
    return log.poses[0], log.twists[0]


# -- nothing to check --------------------------------------------------------------------
def test_a_trajectory_alone_is_nothing_to_check(tmp_path: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    """A TUM file, a PoseStamped-only rosbag2 and a tf-only ROS 1 bag: exit 3, verdict
    'nothing to check', never PASS."""
    pose, _ = _pose()
    tum = write_tum(tmp_path / "traj.txt", pose.t_ns, pose.position, pose.quat_xyzw)
    bag2 = write_rosbag2(tmp_path / "poses", {"/slam": (POSE_STAMPED, pose_stamped_msgs(
        pose.t_ns, pose.position, pose.quat_xyzw, "map"))})
    tf = write_ros1_bag(tmp_path / "tf.bag", {"/tf": ("tf2_msgs/msg/TFMessage", tf_msgs(
        [[m] for m in transform_stamped_msgs(pose.t_ns, pose.position, pose.quat_xyzw,
                                             "odom", "base_link")]))})
    for f in (tum, bag2, tf):
        out = tmp_path / f"{f.name}.json"
        assert main(["check", str(f), "--json", str(out)]) == 3, f
        text = capsys.readouterr().out
        assert "-> NOTHING TO CHECK" in text and "-> PASS" not in text
        rep = _json(out)
        assert rep["verdict"] == "nothing to check" and rep["failed"] == 0
        assert not [c for c in rep["checks"] if c["cls"] == "measured"]
        assert rotframes.check(f).verdict == "nothing to check"


def test_verdicts_of_several_files(tmp_path: Path) -> None:
    """A passing log and a trajectory: 3; with a failing one: 1; the JSON lists each."""
    pose, _ = _pose()
    tum = write_tum(tmp_path / "traj.txt", pose.t_ns, pose.position, pose.quat_xyzw)
    good = write_log(tmp_path / "good.mcap", "diff-drive")
    bad = write_log(tmp_path / "bad.mcap", "diff-drive",
                    Sampling(mistakes=frozenset({"twist_parent"})))
    out = tmp_path / "r.json"
    assert main(["check", str(good)]) == 0
    assert main(["check", str(good), str(tum), "--json", str(out)]) == 3
    assert [r["verdict"] for r in _json(out)] == ["pass", "nothing to check"]
    assert main(["check", str(tum), str(bad), str(good)]) == 1


# -- the JSON of a measured line ---------------------------------------------------------
def test_json_fields_of_measured_lines(tmp_path: Path) -> None:
    f = write_log(tmp_path / "robot.mcap", "turntable-cart")
    out = tmp_path / "r.json"
    assert main(["check", str(f), "--json", str(out)]) == 0
    rep = _json(out)
    assert rep["verdict"] == "pass"
    lines = [c for c in rep["checks"] if c["cls"] == "measured"]
    assert lines
    for c in lines:
        for key in ("status", "cause", "scale", "time_offset", "bias", "imu_rotation",
                    "lever_arm", "frames", "detail_verbose"):
            assert key in c, (key, c["name"])
        assert c["status"] in ("pass", "fail", "not measured")
        assert c["cause"] is None  # every line passes
        for arr in ("residual", "tolerance", "measured", "derived"):
            assert arr not in c  # the evidence series stay out of the JSON
    gyro = next(c for c in lines if c["source"] == "/imu angular_velocity")
    off = gyro["time_offset"]
    assert set(off) == {"value", "sigma", "significant"} and off["significant"] is False


# -- defaults ------------------------------------------------------------------------------
def test_topics_with_or_without_the_slash(tmp_path: Path) -> None:
    f = write_log(tmp_path / "robot.mcap", "diff-drive")
    a = rotframes.check(f, pose="/odom", imu="/imu")
    b = rotframes.check(f, pose="odom", imu="imu")
    assert a.verdict == b.verdict == "pass"
    assert [r.line() for r in a.results] == [r.line() for r in b.results]


def test_a_twist_that_cannot_be_judged_gets_a_line(tmp_path: Path,
                                                   capsys: pytest.CaptureFixture[str]) -> None:
    """TwistStamped beside an Odometry: in base_link it is judged; with an empty frame_id
    or a frame the pose does not know, a SKIP line says why (it is not silently left out)."""
    pose, tw = _pose("diff-drive")
    odom = odometry_msgs(pose.t_ns, pose.position, pose.quat_xyzw, tw.linear, tw.angular)
    topics = {"/odom": ("nav_msgs/msg/Odometry", odom),
              "/vel": (TWIST, twist_stamped_msgs(pose.t_ns, tw.linear, tw.angular, "base_link")),
              "/blank": (TWIST, twist_stamped_msgs(pose.t_ns, tw.linear, tw.angular, "")),
              "/cam": (TWIST, twist_stamped_msgs(pose.t_ns, tw.linear, tw.angular, "camera"))}
    f = write_ros2_mcap(tmp_path / "twists.mcap", topics)
    out = tmp_path / "r.json"
    assert main(["check", str(f), "--json", str(out)]) == 0
    text = capsys.readouterr().out
    vel = next(ln for ln in text.splitlines() if "/vel twist.linear" in ln)
    assert vel.lstrip().startswith("PASS") and "base_link" in vel  # judged, base_link axes
    blank = next(ln for ln in text.splitlines() if "/blank twist" in ln)
    cam = next(ln for ln in text.splitlines() if "/cam twist" in ln)
    assert blank.lstrip().startswith("SKIP") and "frame_id is empty" in blank
    assert cam.lstrip().startswith("SKIP") and "'camera'" in cam and "base_link" in cam
    skipped = {c["name"] for c in _json(out)["checks"] if c["status"] == "skip"}
    assert {"/blank twist", "/cam twist"} <= skipped


# -- --imu-rotation ------------------------------------------------------------------------
def test_imu_rotation_without_tf_static(tmp_path: Path) -> None:
    """No /tf_static: the IMU's mount given as --lever-arm and --imu-rotation, a quaternion
    or roll,pitch,yaw in degrees, checks as the log with /tf_static does."""
    m = MOTIONS["flying-camera"]()
    f = write_log(tmp_path / "nostatic.mcap", "flying-camera", static=False)
    arm = ",".join(repr(float(x)) for x in m.lever_arm)
    q = ",".join(repr(float(x)) for x in m.imu_axes.as_quat())
    rpy = ",".join(repr(float(x)) for x in m.imu_axes.as_euler("xyz", degrees=True))
    with_static = rotframes.check(write_log(tmp_path / "static.mcap", "flying-camera"))
    by_q = rotframes.check(f, lever_arm=arm, imu_rotation=q)
    by_rpy = rotframes.check(f, lever_arm=arm, imu_rotation=rpy)
    assert with_static.verdict == by_q.verdict == by_rpy.verdict == "pass", by_q.table()
    imu = [r for r in by_q.results if getattr(r, "source", "").startswith("/imu ")]
    assert len(imu) == 2
    for a, b in zip(imu, [r for r in by_rpy.results
                          if getattr(r, "source", "").startswith("/imu ")], strict=True):
        assert a.rms == pytest.approx(b.rms, rel=1e-9)
    # the axes left out: estimated, never assumed; the turned mount is the cause
    assumed = rotframes.check(f, lever_arm=arm)
    assert assumed.verdict == "fail"
    assert {r.cause for r in assumed.failed} == {"imu rotation"}
    run = rotframes.load(f, lever_arm=arm)
    assert "axes estimated" in run.meta["provenance"]["rp"]


@pytest.mark.parametrize("text", ["1,2", "0,0,0,0", "1,2,x", "nan,0,0"])
def test_bad_imu_rotation_is_one_line(tmp_path: Path, text: str,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    f = write_log(tmp_path / "nostatic.mcap", "diff-drive", static=False)
    try:
        code = main(["check", str(f), "--lever-arm", "0.2,0,0.1", "--imu-rotation", text])
    except SystemExit as exc:  # refused by the option's own type while the line is parsed
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--imu-rotation" in err[0]


def test_imu_rotation_quaternion_is_normalised() -> None:
    from rotframes.formats.selection import Selection

    q = Rotation.from_euler("z", 90, degrees=True).as_quat()
    sel = Selection.parse(imu_rotation=",".join(str(2 * x) for x in q))
    assert np.allclose(sel.imu_rotation, q, atol=1e-15)
    sel = Selection.parse(imu_rotation="0,0,90")
    assert np.allclose(sel.imu_rotation, q, atol=1e-15)


# -- fleets --------------------------------------------------------------------------------
def test_fleet_forwards_the_selection(tmp_path: Path) -> None:
    """Logs without /tf_static need --lever-arm/--imu-rotation: the fleet forwards them to
    every task and gives the verdicts of one-by-one checks, with the failed checks' causes."""
    from rotframes.distributed import check_files

    m = MOTIONS["flying-camera"]()  # its IMU's axes turned from base_link
    sel = {"lever_arm": ",".join(repr(float(x)) for x in m.lever_arm),
           "imu_rotation": ",".join(repr(float(x)) for x in m.imu_axes.as_quat())}
    files = [str(write_log(tmp_path / "a.mcap", "flying-camera", static=False)),
             str(write_log(tmp_path / "b.bag", "diff-drive", static=False, writer="ros1",
                           s=Sampling(mistakes=frozenset({"twist_parent"})))),
             str(write_tum(tmp_path / "c.txt", *(lambda p: (p.t_ns, p.position,
                                                            p.quat_xyzw))(_pose()[0])))]
    fleet = check_files(files, workers=0, selection=sel)
    serial = [rotframes.check(f, **sel).verdict for f in files]
    assert [f.status for f in fleet.files] == serial == ["pass", "fail", "nothing to check"]
    assert fleet.exit_code == 1
    table = fleet.summary_table()
    assert "NOTHING TO CHECK" in table and "FAIL" in table
    bad = fleet.to_dict()["files"][1]
    assert bad["verdict"] == "fail" and bad["failed_checks"]
    assert bad["causes"] == fleet.files[1].causes
    # without the selection the turned mount is what fails: the options did reach the task
    bare = check_files(files[:1], workers=0)
    assert bare.files[0].status == "fail" and bare.files[0].causes == ["imu rotation"]


# -- the text ------------------------------------------------------------------------------
def test_lines_are_short_and_verbose_adds_the_textbook_reading(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """One line per check of at most 160 characters, in the frames' own names; --verbose
    follows each measured line by its textbook reading (∂S b in S' components), indented."""
    f = write_log(tmp_path / "bad.mcap", "turntable-cart",
                  Sampling(mistakes=frozenset({"no_lever"})), extra_pose=True)
    assert main(["check", str(f)]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert all(len(ln) <= 160 for ln in lines), max(lines, key=len)
    measured = [ln for ln in lines if " measured " in ln]
    assert measured and all("∂S" not in ln for ln in measured)
    assert any("base_link" in ln for ln in measured)
    assert main(["check", str(f), "--verbose"]) == 1
    verbose = capsys.readouterr().out.splitlines()
    assert len(verbose) > len(lines)
    extra = [ln for ln in verbose if ln not in lines]
    assert all(ln.startswith("        ") for ln in extra)
    assert any("∂S b in S' components" in ln for ln in extra)


def test_fleet_refuses_a_bad_selection_before_any_task(tmp_path: Path) -> None:
    from rotframes.distributed import check_files
    from rotframes.errors import ParameterError

    f = str(write_log(tmp_path / "a.mcap", "diff-drive"))
    with pytest.raises(ParameterError, match="--imu-rotation"):
        check_files([f], workers=0, selection={"imu_rotation": "1,2"})
    with pytest.raises(ParameterError, match="unknown selection option"):
        check_files([f], workers=0, selection={"topic": "/odom"})


def test_a_passing_line_on_a_long_topic_keeps_its_figures(tmp_path: Path) -> None:
    """What was judged stays on the line: a controller's long odometry topic (ROS 1 bag by
    rosbags) gives its reading up to the verbose line before its figures (q, rms, tol)."""
    log = foreign_log(MOTIONS["turntable-cart"](), Sampling(duration=10.0), imu=False)
    pose, tw = log.poses[0], log.twists[0]
    topic = "/husky_velocity_controller/odom"
    f = write_ros1_bag(tmp_path / "long.bag", {topic: ("nav_msgs/msg/Odometry", odometry_msgs(
        pose.t_ns, pose.position, pose.quat_xyzw, tw.linear, tw.angular))})
    rep = rotframes.check(f)
    lines = [r for r in rep.results if r.cls == "measured"]
    assert len(lines) == 2 and all(r.status == "pass" for r in lines), rep.table()
    for r in lines:
        assert r.detail.startswith(topic) and " q " in f" {r.detail}" and "tol " in r.detail, \
            r.detail
        assert len(r.detail) <= 160
