"""MuJoCo recordings: a closed-form free body, MuJoCo's own sensors, planted convention mistakes,
the native checks of the files, Gymnasium's ant.xml, and the bad-input lines."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotframes
from rotframes.cli import main
from rotframes.sources.mujoco import record_mujoco
from rotframes.sources.mujoco_model import find_body, find_point, load_model
from rotframes.sources.mujoco_sensors import check_sensors

pytest.importorskip("mujoco")

DATA = Path(__file__).resolve().parents[1] / "data" / "mujoco"
ARM = DATA / "arm.xml"  # a free base with an IMU site and a hinged arm, every frame sensor
ANT = DATA / "ant.xml"  # Gymnasium's ant (MIT)

BALL = """<mujoco><option timestep="0.001" integrator="RK4" gravity="0 0 -9.81"/>
<worldbody><body name="ball" pos="0.3 -0.2 10"><freejoint/>
<geom type="sphere" size="0.1" mass="1.5"/><site name="p" pos="0.1 0.05 -0.02"/></body>
</worldbody><keyframe><key qpos="0.3 -0.2 10 1 0 0 0" qvel="1 2 3 0.4 -0.7 1.1"/></keyframe>
</mujoco>"""


def test_free_ball_against_closed_form(tmp_path: Path) -> None:
    """A torque-free sphere in gravity: b = b0 + v0 t + g t²/2, ω constant, R = exp([ω]t)."""
    model = tmp_path / "ball.xml"
    model.write_text(BALL)
    rec = record_mujoco(model, "ball", "p", 1000, tmp_path / "b.mcap", tmp_path / "b.rrd")
    run = rotframes.load(tmp_path / "b.mcap")
    t = run.t
    assert np.array_equal(t, np.arange(1000) * 0.001) or np.abs(t - np.arange(1000) * 1e-3
                                                                 ).max() < 1e-12
    g = np.array([0.0, 0.0, -9.81])
    b = np.array([0.3, -0.2, 10.0]) + np.outer(t, [1.0, 2.0, 3.0]) + 0.5 * np.outer(t * t, g)
    w = np.array([0.4, -0.7, 1.1])  # body axes = world axes at t = 0 (identity qpos)
    Rmj = Rotation.from_rotvec(np.outer(t, w)).as_matrix()  # body -> world
    rho = Rmj @ np.array([0.1, 0.05, -0.02])
    assert np.abs(run["b"] - b).max() < 1e-10
    assert np.abs(run.R - Rmj.transpose(0, 2, 1)).max() < 1e-10
    assert np.abs(run["omega"] - w).max() < 1e-12
    assert np.abs(run["omega_dot"]).max() < 1e-10
    assert np.abs(run["b_S"] - ([1.0, 2.0, 3.0] + np.outer(t, g))).max() < 1e-10
    assert np.abs(run["b_SS"] - g).max() < 1e-10
    assert np.abs(run["r"] - (b + rho)).max() < 1e-10
    assert np.abs(run["rp"] - rho).max() < 1e-10
    assert np.abs(run["vp_Sp"]).max() < 1e-10  # the point is fixed in the body
    assert np.abs(run["a_SS"] - (g + np.cross(w, np.cross(w, rho)))).max() < 1e-9
    assert rotframes.check(tmp_path / "b.mcap").ok
    assert rotframes.load(tmp_path / "b.rrd") == run
    assert all(s.status == "pass" for s in rec.sensors)  # its free joint's qvel and cvel


@pytest.fixture(scope="module")
def arm(tmp_path_factory: pytest.TempPathFactory):
    d = tmp_path_factory.mktemp("arm")
    return record_mujoco(ARM, "base", "tip", 1500, d / "arm.mcap"), d / "arm.mcap"


def test_sensors_agree_with_the_recorded_vectors(arm) -> None:
    rec, _ = arm
    lines = {s.source.split(" (")[0]: s for s in rec.sensors}
    for name in ("sensor gyro", "sensor acc", "sensor vel", "sensor imu_v", "sensor base_w",
                 "sensor base_com_a", "sensor base_wdot", "sensor tip_v", "sensor tip_a"):
        assert lines[name].status == "pass", lines[name].detail
        assert lines[name].rms <= 1e-9 * lines[name].signal_rms
        assert lines[name].signal_rms > 0.1  # a motion, not zeros
    assert lines["sensor tip_gyro"].status == "skip"
    assert lines["qvel of the free joint of base [3:6]"].status == "pass"
    # the accelerometer includes gravity: without it, it is 9.81 m/s² off
    acc = lines["sensor acc"]
    (no_g,) = [r for r in acc.readings if "gravity left out" in r["reading"]]
    assert no_g["rms"] == pytest.approx(9.81, rel=1e-6)


@pytest.mark.parametrize("claims, source, words", [
    ({"qvel_angular": "world"}, "qvel of the free joint of base [3:6]",
     "a free joint's angular qvel is in the body's axes"),
    ({"cvel_linear": "origin"}, "cvel of base [3:6]",
     "cvel is about the subtree's centre of mass"),
    ({"cvel_angular": "linear-first"}, "cvel of base [0:3]", "rotation first"),
])
def test_planted_conventions_caught_and_named(arm, claims, source, words) -> None:
    rec, _ = arm
    model = load_model(ARM)
    lines = check_sensors(model, rec.trace, find_body(model, "base"), find_point(model, "tip"),
                          np.array(model.opt.gravity), True, claims)
    (line,) = [s for s in lines if s.source == source]
    assert line.status == "fail" and words in line.detail, line.detail


def test_recording_passes_the_native_checks(arm) -> None:
    """Every identity, and the derivatives of the logged histories to RK4's accuracy."""
    _, path = arm
    rep = rotframes.check(path)
    bad = [r.line() for r in rep.results if r.status == "fail"]
    assert rep.ok, bad
    assert any(r.cls == "derivatives" and r.status == "pass" for r in rep.results)
    run = rotframes.load(path)
    assert "measured_acc_x" in run.scalars and "measured_qvel_base_5" in run.scalars
    sensors = {s["scalars"]: s for s in run.meta["sensors"]}
    assert sensors["measured_acc_*"]["convention"].startswith("a − g at the site")
    assert sensors["measured_acc_*"]["object"] == "site imu"
    assert "ω in the body's axes" in sensors["measured_qvel_base_*"]["convention"]
    # the arm swings: r' moves in S'
    assert np.ptp(run.in_Sp("rp"), axis=0).max() > 0.01


def test_forces_pass_the_dynamics_checks(tmp_path: Path) -> None:
    """--forces: the arm's centre of mass with its mass and MuJoCo's net force on it."""
    rec = record_mujoco(ARM, "base", "arm", 1200, tmp_path / "f.mcap", forces=True)
    assert rec.meta["mass"] == pytest.approx(0.3)
    rep = rotframes.check(tmp_path / "f.mcap")
    dyn = {r.name: r for r in rep.results if r.cls == "dynamics"}
    assert rep.ok and dyn["F = m a (S inertial)"].status == "pass"
    assert any(n.startswith("m a' = F") and r.status == "pass" for n, r in dyn.items())
    run = rotframes.load(tmp_path / "f.mcap")
    # the hinge pulls the arm: F is not its weight alone
    assert np.abs(run["F"] - 0.3 * np.array([0.0, 0.0, -9.81])).max() > 0.1


def test_ant_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    ctrl = tmp_path / "ctrl.txt"
    np.savetxt(ctrl, np.tile(np.linspace(-0.5, 0.5, 8), (50, 1)))
    for c in ("random", str(ctrl)):
        assert main(["mujoco", str(ANT), "--frame", "torso", "--point", "aux_1", "--steps", "300",
                     "--ctrl", c, "-o", str(tmp_path / "ant.mcap"), "-o",
                     str(tmp_path / "ant.rrd"), "--force"]) == 0
    out = capsys.readouterr().out
    assert "ant.mcap: 300 steps" in out and "qvel of the free joint of torso" in out
    run = rotframes.load(tmp_path / "ant.rrd")
    assert run.n == 300 and run.meta["frames"] == {"S": "world", "Sp": "torso"}


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str], words: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_bad_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = ["-o", str(tmp_path / "x.mcap")]
    base = ["mujoco", str(ANT), "--steps", "10"]
    _one_line(capsys, [*base, "--frame", "tail", "--point", "aux_1", *out],
              "no body of that name")
    _one_line(capsys, [*base, "--frame", "torso", "--point", "nose", *out],
              "no site or body of that name")
    _one_line(capsys, ["mujoco", str(tmp_path / "none.xml"), "--frame", "a", "--point", "b",
                       "--steps", "10", *out], "no such model file")
    bad = tmp_path / "bad.xml"
    bad.write_text("<mujoco><worldbody><body name='a'><geom size='x'/></body></worldbody>"
                   "</mujoco>")
    _one_line(capsys, ["mujoco", str(bad), "--frame", "a", "--point", "a", "--steps", "10",
                       *out], "not a MuJoCo model")
    ctrl = tmp_path / "c.txt"
    np.savetxt(ctrl, np.zeros((5, 3)))
    _one_line(capsys, [*base, "--frame", "torso", "--point", "aux_1", "--ctrl", str(ctrl), *out],
              "expected (K, 8)")
    _one_line(capsys, [*base, "--frame", "torso", "--point", "aux_1", "--dt", "-1", *out],
              "--dt")
    _one_line(capsys, ["mujoco", str(ANT), "--steps", "1", "--frame", "torso", "--point",
                       "aux_1", *out], "--steps")
    _one_line(capsys, ["mujoco", str(ARM), "--steps", "10", "--frame", "base", "--point",
                       "tip", "--forces", *out], "forces need a body")
    assert not (tmp_path / "x.mcap").exists()
    table = tmp_path / "table.mcap"  # a control table is an input: never an output, --force or not
    np.savetxt(table, np.zeros((5, 8)))
    before = table.read_bytes()
    _one_line(capsys, [*base, "--frame", "torso", "--point", "aux_1", "--ctrl", str(table),
                       "-o", str(table), "--force"], "input")
    assert table.read_bytes() == before
