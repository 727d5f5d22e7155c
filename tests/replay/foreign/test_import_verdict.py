"""``rotframes import`` keeps the verdict: ``check`` of the .rrd / .mcap it writes gives the
original log's measured lines and verdict (the streams travel in the metadata), and the
exact-log checks judge its spline-derived vectors by increments with the log's own noise
(replay/checks/spline.py): a clean import passes, a planted fault in a derivative fails.
Logs written by mcap_ros2, rosbags and plain text."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

import rotframes
from rotframes.cli import main
from rotframes.errors import FileFormatError
from rotframes.replay.checks import check_run
from rotframes.replay.checks.spline import ACROSS_GAP, ACROSS_RESET, AT_OUTLIER, END_STEP
from rotframes.replay.foreign.carry import KEY, carried_log
from rotframes.run import Run
from tests.formats.writers import write_tum

from .motions import MOTIONS, Sampling, foreign_log
from .test_foreign_cli import write_log


def _measured(rep: rotframes.replay.checks.Report) -> list[str]:
    return [r.line() for r in rep.results if r.cls in ("measured", "mapping")
            and r.name != "identities and derivatives"]


@pytest.mark.parametrize("name,writer,s", [
    ("turntable-cart", "mcap", Sampling()),
    ("turntable-cart", "mcap", Sampling(mistakes=frozenset({"no_lever"}), imu_offset=0.02)),
    ("diff-drive", "rosbag2", Sampling(mistakes=frozenset({"twist_parent"}))),
    ("flying-camera", "ros1", Sampling(mistakes=frozenset({"gravity_sign"}))),
])
def test_import_keeps_the_measured_verdicts(tmp_path: Path, name: str, writer: str,
                                            s: Sampling) -> None:
    f = write_log(tmp_path / ("log.bag" if writer == "ros1" else "log"), name, s, writer=writer)
    orig = rotframes.check(f)
    rrd, mc = tmp_path / "imp.rrd", tmp_path / "imp.mcap"
    assert main(["import", str(f), "-o", str(rrd), "-o", str(mc)]) == 0
    for out in (rrd, mc):
        back = rotframes.check(out)
        assert back.verdict == orig.verdict, back.table()
        assert _measured(back) == _measured(orig)  # the same lines, figure for figure
        exact = [r for r in back.results if r.cls == "derivatives"]
        assert exact and all(r.status == "pass" for r in exact), back.table()
        assert main(["check", str(out)]) == main(["check", str(f)])


def test_a_trajectory_import_is_nothing_to_check_too(tmp_path: Path) -> None:
    """Issue 22's case: a clean TUM trajectory; its import used to FAIL 10 derivative
    checks.  Now every derivative check judges every sample but the segment's first and last
    (its end steps, :data:`END_STEP`) and passes, and the verdict is the original's: nothing
    to check."""
    pose = foreign_log(MOTIONS["flying-camera"](), Sampling(pos_noise=1e-5, att_noise=1e-5),
                       imu=False).poses[0]
    tum = write_tum(tmp_path / "traj.txt", pose.t_ns, pose.position, pose.quat_xyzw)
    out = tmp_path / "traj.rrd"
    assert main(["import", str(tum), "-o", str(out)]) == 0
    rep = rotframes.check(out)
    assert rep.verdict == rotframes.check(tum).verdict == "nothing to check"
    assert rep.ok
    deriv = [r for r in rep.results if r.cls == "derivatives"]
    assert len(deriv) == 21
    assert all(r.status == "pass" and r.samples >= rep.n - 2 for r in deriv), rep.table()
    assert main(["check", str(out)]) == 3


def _mapped_run(noise: float = 1e-4, gap: bool = False) -> Run:
    pose = foreign_log(MOTIONS["flying-camera"](), Sampling(pos_noise=noise, att_noise=noise,
                                                            duration=10.0), imu=False).poses[0]
    from rotframes.formats.streams import ForeignLog, PoseStream
    from rotframes.replay.foreign.mapping import map_log

    t_ns, pos, q = pose.t_ns, pose.position, pose.quat_xyzw
    if gap:  # two seconds missing: two smoothing segments
        keep = (t_ns - t_ns[0] < 4e9) | (t_ns - t_ns[0] > 6e9)
        t_ns, pos, q = t_ns[keep], pos[keep], q[keep]
    log = ForeignLog("<mem>", "tum", poses=(PoseStream("traj", "world", "body", t_ns, pos, q),))
    return map_log(log).run


def test_spline_checks_see_a_planted_fault() -> None:
    run = _mapped_run()
    assert check_run(run).ok

    def planted(name: str, f) -> rotframes.replay.checks.Report:  # noqa: ANN001
        vectors = dict(run.vectors)
        vectors[name] = f(vectors[name].copy())
        return check_run(Run(run.t, run.R, vectors, run.meta, scalars=run.scalars))

    def failed(rep: rotframes.replay.checks.Report) -> set[str]:
        return {r.name for r in rep.failed if r.cls == "derivatives"}

    assert "d/dt_S b = ḃ_S" in failed(planted("b_S", lambda v: 1.05 * v))
    assert "Ṙ Rᵀ = −[ω']× (ω from the attitude)" in failed(planted("omega", lambda v: -v))

    def glitch(v: np.ndarray) -> np.ndarray:
        v[500] += 0.05 * np.abs(v).max()
        return v

    assert "d/dt_S ḃ_S = b̈_S" in failed(planted("b_SS", glitch))


def test_spline_increment_is_exact_for_a_cubic_spline() -> None:
    """Independent of the smoothing: b from scipy's CubicSpline through a 3D path, ḃ_S and
    b̈_S its derivatives at the knots.  The trapezoid rule on ḃ_S → b̈_S holds to rounding
    (b̈ is linear on each step), so the residual is ~1e-15 of the scale."""
    run = _mapped_run()
    t = run.t
    cs = CubicSpline(t, np.c_[np.sin(t), np.cos(0.7 * t), 0.1 * t ** 2])
    vectors = dict(run.vectors)
    vectors["b_S"], vectors["b_SS"] = cs(t, 1), cs(t, 2)
    rep = check_run(Run(t, run.R, vectors, run.meta), keep_residuals=True)
    line = next(r for r in rep.results if r.name == "d/dt_S ḃ_S = b̈_S")
    assert line.status == "pass" and line.worst < 1e-13
    _, resid, _ = rep.residuals["d/dt_S ḃ_S = b̈_S"]
    h = np.diff(t)
    expected = np.abs(np.diff(cs(t, 1), axis=0) - 0.5 * h[:, None] * (cs(t, 2)[1:] + cs(t, 2)[:-1]))
    assert np.max(np.linalg.norm(expected, axis=1)) < 1e-13 and resid.max() < 1e-13


def test_steps_across_a_gap_are_not_judged() -> None:
    run = _mapped_run(gap=True)
    assert len(run.meta["segments"]) == 2
    rep = check_run(run)
    assert rep.ok, rep.table()
    line = next(r for r in rep.results if r.name == "d/dt_S b = ḃ_S")
    # the step across the gap, and the first and last sample of each of the two segments
    assert line.samples == run.n - 1 - 4 and ACROSS_GAP in line.detail
    assert f"{END_STEP}: 4" in line.detail


def test_damaged_carried_streams_are_one_line() -> None:
    run = _mapped_run()
    log = foreign_log(MOTIONS["diff-drive"](), Sampling(duration=2.0))
    from rotframes.replay.foreign.carry import carry

    meta = {KEY: carry(log, log.poses[0])}
    back, _ = carried_log(meta, "x.rrd")
    assert np.array_equal(back.imus[0].linear_acceleration, log.imus[0].linear_acceleration)
    assert np.array_equal(back.poses[0].t_ns, log.poses[0].t_ns)
    meta[KEY]["imus"][0]["t_ns"]["shape"] = [10 ** 9]
    with pytest.raises(FileFormatError, match="x.rrd: the measured streams its metadata"):
        carried_log(meta, "x.rrd")
    meta[KEY]["pose"]["t_ns"]["data"] = "!!"
    with pytest.raises(FileFormatError):
        carried_log(meta, "x.rrd")
    assert carried_log(run.meta | {KEY: None}, "x") is None


def test_import_keeps_the_selection(tmp_path: Path) -> None:
    """No /tf_static: the mount given to import (--lever-arm, --imu-rotation in degrees)
    travels with the file; check of the import judges as check of the original with them."""
    m = MOTIONS["flying-camera"]()
    f = write_log(tmp_path / "nostatic.mcap", "flying-camera", static=False)
    arm = ",".join(repr(float(x)) for x in m.lever_arm)
    rpy = ",".join(repr(float(x)) for x in m.imu_axes.as_euler("xyz", degrees=True))
    out = tmp_path / "imp.mcap"
    assert main(["import", str(f), "-o", str(out), "--lever-arm", arm, "--imu-rotation", rpy]) == 0
    orig = rotframes.check(f, lever_arm=arm, imu_rotation=rpy)
    back = rotframes.check(out)
    assert orig.verdict == back.verdict == "pass", back.table()
    assert _measured(back) == _measured(orig)
    assert rotframes.check(f).verdict == "fail"  # without them the turned mount fails


def test_euroc_import_keeps_the_verdict(tmp_path: Path) -> None:
    """A EuRoC mav0 folder (plain text): Vicon-like pose, v_RS_R, the IMU in the body frame;
    once clean, once with v_RS_R written in body axes (the wrong basis)."""
    import dataclasses

    from scipy.spatial.transform import Rotation

    from tests.formats.writers import write_euroc_groundtruth, write_euroc_imu

    m = dataclasses.replace(MOTIONS["flying-camera"](), lever_arm=np.zeros(3),
                            imu_axes=Rotation.identity())
    log = foreign_log(m, Sampling(pose_rate=200.0, duration=10.0))
    pose, tw, imu = log.poses[0], log.twists[0], log.imus[0]
    v_S = Rotation.from_quat(pose.quat_xyzw).apply(tw.linear)
    z = np.zeros_like(v_S)
    for name, v in (("clean", v_S), ("body", tw.linear)):
        mav0 = tmp_path / name / "mav0"
        (mav0 / "state_groundtruth_estimate0").mkdir(parents=True)
        (mav0 / "imu0").mkdir()
        write_euroc_groundtruth(mav0 / "state_groundtruth_estimate0" / "data.csv", pose.t_ns,
                                pose.position, pose.quat_xyzw, v, z, z)
        write_euroc_imu(mav0 / "imu0" / "data.csv", imu.t_ns, imu.angular_velocity,
                        imu.linear_acceleration)
        orig = rotframes.check(tmp_path / name)
        out = tmp_path / f"{name}.rrd"
        assert main(["import", str(tmp_path / name), "-o", str(out)]) == 0
        back = rotframes.check(out)
        assert back.verdict == orig.verdict == ("pass" if name == "clean" else "fail")
        assert _measured(back) == _measured(orig)


# -- every foreign kind: check --json of the import, line by line ------------------------------
def _json_lines(path: Path, out: Path, *names: str) -> tuple[int, dict, list[dict], list[dict]]:
    """Exit code, report, measured/mapping entries (paths replaced) and derivative entries of
    ``rotframes check PATH --json OUT``."""
    import json

    code = main(["check", str(path), "--json", str(out)])
    text = out.read_text()
    for name in (str(path), *names):
        text = text.replace(json.dumps(name)[1:-1], "<log>")
    rep = json.loads(text)
    measured = [c for c in rep["checks"] if c["cls"] in ("measured", "mapping")
                and c["name"] != "identities and derivatives"]
    deriv = [c for c in rep["checks"] if c["cls"] == "derivatives"]
    return code, rep, measured, deriv


def _kitti(root: Path) -> Path:
    from tests.formats.test_kitti import motion, write_kitti

    t, R, p = motion(300)
    f = write_kitti(root / "00.txt", R, p)
    (root / "times.txt").write_text("".join(f"{x:.6e}\n" for x in t))
    return f


def _kind(root: Path, kind: str, plant: str) -> Path:
    from .realistic import Plant, euroc_log, px4_log, robot_log, rosbag2_log

    pl = {"clean": Plant(), "scale": Plant("scale", 1.1), "sign": Plant("sign"),
          "FRD/FLU": Plant("basis", stream="FRD/FLU")}[plant]
    if kind == "ros2-mcap":
        return robot_log(root / "log.mcap", pl, writer="ros2", duration=12.0)
    if kind == "ros1-bag":
        return robot_log(root / "log.bag", pl, odom_rate=20.0, writer="ros1", duration=12.0)
    if kind == "rosbag2-db3":
        return rosbag2_log(root / "bag", pl, duration=12.0)
    if kind == "euroc":
        return euroc_log(root, pl, duration=10.0)
    if kind == "px4":
        return px4_log(root / "log.ulg", pl, duration=12.0)
    return _kitti(root)


@pytest.mark.parametrize("kind,plant", [
    ("ros2-mcap", "clean"), ("ros2-mcap", "scale"), ("ros1-bag", "clean"),
    ("rosbag2-db3", "clean"), ("rosbag2-db3", "sign"), ("euroc", "clean"),
    ("px4", "clean"), ("px4", "FRD/FLU"), ("kitti", "clean"),
])
def test_every_kind_keeps_its_verdict(tmp_path: Path, kind: str, plant: str) -> None:
    """Issue 25 (6): ``check --json`` of the .rrd and the .mcap ``import`` writes gives the
    original's measured and mapping lines, every field equal (status, cause, estimates,
    figures), the same verdict and exit code; on a clean log no derivative check of the
    import fails.  Each log from an independent writer (mcap_ros2, rosbags, pyulog's, text)."""
    (tmp_path / "src").mkdir()
    f = _kind(tmp_path / "src", kind, plant)
    rrd, mc = tmp_path / "imp.rrd", tmp_path / "imp.mcap"
    assert main(["import", str(f), "-o", str(rrd), "-o", str(mc)]) == 0
    code, rep, lines, _ = _json_lines(f, tmp_path / "orig.json")
    assert lines or kind == "kitti"
    for out in (rrd, mc):
        c2, rep2, lines2, deriv = _json_lines(out, tmp_path / f"{out.suffix}.json", str(f))
        assert rep2["verdict"] == rep["verdict"], (kind, plant, out)
        assert lines2 == lines, out  # line by line, every field
        assert deriv and all(d["status"] in ("pass", "skip") for d in deriv), [
            (d["name"], d["detail"]) for d in deriv if d["status"] == "fail"]
        assert c2 == code
    if plant != "clean":
        assert rep["verdict"] == "fail"
    elif kind != "kitti":
        assert rep["verdict"] == "pass"


@pytest.mark.parametrize("name", ["px4_small_trimmed", "px4_sitl_tagged_trimmed"])
def test_committed_px4_logs_keep_their_verdict(tmp_path: Path, name: str) -> None:
    """The real PX4 logs in tests/data/px4: the import's measured lines are the original's
    (the attitude at its own rate, the validity flags and reset counters travel with it), and
    its derivative checks pass: steps across the estimator's resets and ends at the outliers
    of the pose's fit are left out, counted on the line (issue 30: 18 samples of
    px4_small_trimmed failed d/dt_S b at its late samples, 140 of px4_sitl_tagged_trimmed at
    its estimator's corrections)."""
    f = Path(__file__).resolve().parents[2] / "data" / "px4" / f"{name}.ulg"
    rrd, mc = tmp_path / "imp.rrd", tmp_path / "imp.mcap"
    assert main(["import", str(f), "-o", str(rrd), "-o", str(mc)]) == 0
    code, rep, lines, _ = _json_lines(f, tmp_path / "orig.json")
    assert code == 0 and rep["verdict"] == "pass"
    for out in (rrd, mc):
        c2, rep2, lines2, deriv = _json_lines(out, tmp_path / f"{out.suffix}.json", str(f))
        assert (c2, rep2["verdict"]) == (0, "pass")
        assert lines2 == lines
        assert all(d["status"] in ("pass", "skip") for d in deriv)
    if name == "px4_sitl_tagged_trimmed":  # two attitude resets, one inside the pose's span
        b = next(d for d in deriv if d["name"] == "d/dt_S b = ḃ_S")
        assert ACROSS_RESET in b["detail"] and AT_OUTLIER in b["detail"]


def test_exact_trajectory_ends_and_a_planted_error() -> None:
    """Issue 30: on exact samples (a KITTI-like circle, 10 m/s, 0.2 rad/s, no noise) the
    natural spline's ω̇ is off at the ends by the motion's own curvature (1.2e-4 rad/s² at the
    first knot, decaying by (2 − √3) per knot) and bends within the end step:
    ``d/dt_S ω = ω̇`` failed there (8.5e-6 against 2.4e-6), and ``d/dt_S ḃ_S' = b̈_SS'`` failed
    on 286 of 300 samples (the spline's steps lack b⁗, which ḃ_S' = ḃ_S − ω×b does not
    cancel on them).  Now each segment's end steps are left out (counted on the line), every
    other sample is judged and passes; ω̇ off by 0.1 % of ω/h, or a b̈_SS' 1 % too large,
    still fails."""
    from scipy.spatial.transform import Rotation

    from rotframes.formats.streams import ForeignLog, PoseStream
    from rotframes.replay.foreign.mapping import map_log

    t = np.arange(300) * 0.1
    psi = 0.2 * t
    q = Rotation.from_rotvec(np.stack([0 * t, psi, 0 * t], 1)).as_quat()
    p = np.stack([50 * (1 - np.cos(psi)), 0 * t, 50 * np.sin(psi)], 1)
    log = ForeignLog("<mem>", "kitti", poses=(PoseStream(
        "poses", "cam0", "camera", np.round(t * 1e9).astype(np.int64), p, q),))
    run = map_log(log).run
    rep = check_run(run)
    deriv = [r for r in rep.results if r.cls == "derivatives" and r.status != "skip"]
    assert deriv and all(r.status == "pass" for r in deriv), rep.table()
    w = next(r for r in deriv if r.name == "d/dt_S ω = ω̇")
    assert w.samples == run.n - 2 and f"{END_STEP}: 2" in w.detail

    def planted(name: str, f) -> set[str]:  # noqa: ANN001
        vectors = dict(run.vectors)
        vectors[name] = f(vectors[name].copy())
        rep = check_run(Run(run.t, run.R, vectors, run.meta, scalars=run.scalars))
        return {r.name for r in rep.failed if r.cls == "derivatives"}

    assert "d/dt_S ω = ω̇" in planted("omega_dot", lambda v: v + [0.0, 2e-3 * 0.2 / 0.1, 0.0])
    assert "d/dt_S ḃ_S' = b̈_SS'" in planted("b_SSp", lambda v: v + 0.01 * np.abs(
        run.vectors["b_SS"]).max())


def test_import_keeps_a_slow_gyros_averaging_window(tmp_path: Path) -> None:
    """A 9 Hz PX4 gyro (each sample a 4 ms mean, ``gyro_integral_dt``) judged at its own
    stamps: its averaging window travels with the import, so the timing allowance and the
    line are the original's (a 100 ms late copy fails ``time offset`` in both)."""
    from .test_slow_streams import wobble_log

    f = wobble_log(tmp_path / "late.ulg", late=0.1)
    orig = rotframes.check(f)
    gyro = [r for r in orig.results if r.cls == "measured" and "gyro" in r.name]
    assert gyro and any(r.status == "fail" and "stamps offset +10" in r.line() for r in gyro), \
        orig.table()
    out = tmp_path / "late.rrd"
    assert main(["import", str(f), "-o", str(out)]) == 0
    back, _ = carried_log(rotframes.load(out).meta, str(out))
    assert back.imus[0].angular_window == pytest.approx(0.004)
    rep = rotframes.check(out)
    assert _measured(rep) == _measured(orig) and rep.verdict == orig.verdict
