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
from rotframes.sources.mujoco_model import load_model

pytest.importorskip("mujoco")

DATA = Path(__file__).resolve().parents[1] / "data" / "mujoco"
ARM = DATA / "arm.xml"  # a free base with an IMU site and a hinged arm, every frame sensor
ANT = DATA / "ant.xml"  # Gymnasium's ant (MIT)
BIPED = DATA / "biped.xml"  # a humanoid-like model written for these tests (damped Euler)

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
    """At record time and from the file: the same lines, every judged sensor to round-off."""
    rec, path = arm
    lines = {s.name.split(" (")[0]: s for s in rec.sensors}
    for name in ("sensor gyro", "sensor acc", "sensor vel", "sensor imu_v", "sensor base_w",
                 "sensor base_com_a", "sensor base_wdot", "sensor tip_v", "sensor tip_a",
                 "qvel of the free joint of base [3:6]", "cvel of base [3:6]"):
        assert lines[name].status == "pass", lines[name].line()
        assert lines[name].samples == 1500
    assert lines["sensor tip_gyro"].status == "skip"
    rep = rotframes.check(path)
    # the same lines (the worst samples may differ by rounding: the file holds some vectors in
    # S' components only)
    measured = {r.name: (r.status, r.detail, r.samples) for r in rep.results
                if r.cls == "measured"}
    assert measured == {r.name: (r.status, r.detail, r.samples) for r in rec.sensors}
    # the arm falls freely: its accelerometer reads a − g, near 0, not 9.81 m/s²
    run = rotframes.load(path)
    acc = np.stack([run.scalars[f"measured_acc_{a}"] for a in "xyz"], axis=1)
    assert np.linalg.norm(acc, axis=1).max() < 2.0


@pytest.mark.parametrize("claims, source, words", [
    ({"gyro": "world"}, "sensor gyro (gyro)", "world axes for the site's"),
    ({"accelerometer": "no gravity"}, "sensor acc (accelerometer)", "gravity left out"),
    ({"qvel_angular": "world"}, "qvel of the free joint of base [3:6]",
     "angular part of a free joint's qvel read in world axes"),
    ({"cvel_linear": "origin"}, "cvel of base [3:6]",
     "cvel taken as the body origin's velocity"),
    ({"cvel_angular": "linear-first"}, "cvel of base [0:3]", "rotation first"),
    ({"framequat": "inverse"}, "sensor torso_q (framequat)", "the inverse rotation"),
    ({"framequat": "xyzw"}, "sensor torso_q (framequat)", "scalar-last order"),
])
def test_planted_conventions_named_from_the_file(tmp_path: Path, claims, source,
                                                  words) -> None:
    model, frame, point = (BIPED, "torso", "toe_r") if "framequat" in claims else (
        ARM, "base", "tip")
    rec = record_mujoco(model, frame, point, 300, tmp_path / "p.mcap", claims=claims,
                        ctrl="random")
    (line,) = [s for s in rec.sensors if s.name == source]
    assert line.status == "fail" and words in line.detail, line.line()
    rep = rotframes.check(tmp_path / "p.mcap")
    (line,) = [r for r in rep.results if r.name == source]
    assert line.status == "fail" and words in line.detail, line.line()
    assert rep.verdict == "fail"


def test_recording_passes_the_native_checks(arm) -> None:
    """Every identity, the step relations of RK4, and the metadata of the streams."""
    _, path = arm
    rep = rotframes.check(path)
    bad = [r.line() for r in rep.results if r.status == "fail"]
    assert rep.ok, bad
    der = [r for r in rep.results if r.cls == "derivatives"]
    assert len(der) == 21 and all(r.status == "pass" for r in der)
    run = rotframes.load(path)
    assert "measured_acc_x" in run.scalars and "measured_qvel_base_5" in run.scalars
    sensors = {s["scalars"]: s for s in run.meta["sensors"]}
    assert sensors["measured_acc_*"]["convention"].startswith("a − g at the site")
    assert sensors["measured_acc_*"]["object"] == "site imu"
    step = run.meta["integration"]["step"]
    assert step["method"] == "RK4" and step["timestep"] == 0.002 and step["start"] == 0.0
    assert set(step["exact"]) == {"omega", "b", "b_S", "R"}
    # the arm swings: r' moves in S'
    assert np.ptp(run.in_Sp("rp"), axis=0).max() > 0.01


def test_step_acceleration_is_mujocos(tmp_path: Path) -> None:
    """The recorded accelerations are those the step used: MuJoCo's qacc for undamped Euler,
    (M + h D)⁻¹ (qfrc_smooth + qfrc_constraint) for damped Euler (computed here densely)."""
    mujoco = pytest.importorskip("mujoco")
    model = load_model(BIPED)
    data = mujoco.MjData(model)
    data.ctrl[:] = 0.3
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    col = np.zeros(model.nv)
    for j, e in enumerate(np.eye(model.nv)):  # the mass matrix, column by column
        mujoco.mj_mulM(model, data, col, e)
        M[:, j] = col
    h = model.opt.timestep
    qacc = np.linalg.solve(M + h * np.diag(model.dof_damping),
                           data.qfrc_smooth + data.qfrc_constraint)
    v0 = data.qvel.copy()
    mujoco.mj_Euler(model, data)
    used = (data.qvel - v0) / h
    assert np.abs(used - qacc).max() < 1e-9 * np.abs(qacc).max()
    assert np.abs(used - data.qacc).max() > 1e-3  # damping: not the explicit qacc
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EULERDAMP)  # undamped Euler
    data = mujoco.MjData(model)
    data.ctrl[:] = 0.3
    mujoco.mj_forward(model, data)
    v0 = data.qvel.copy()
    mujoco.mj_Euler(model, data)
    assert np.abs((data.qvel - v0) / h - data.qacc).max() < 1e-12 * np.abs(data.qacc).max()


@pytest.mark.parametrize("model, frame, point, steps, ctrl", [
    (ANT, "torso", "aux_1", 300, "zero"),
    (ANT, "torso", "aux_1", 300, "random"),
    (BIPED, "torso", "toe_r", 400, "random"),
    (BIPED, "torso", "imu", 300, "file"),
])
def test_step_relations_judge_every_control(tmp_path: Path, model, frame, point, steps,
                                            ctrl) -> None:
    """Ant (RK4, 0.01 s) and the biped (damped Euler, 0.003 s) with contacts: every derivative
    relation judged and passing, the free torso's to round-off."""
    if ctrl == "file":
        ctrl = tmp_path / "u.txt"
        np.savetxt(ctrl, np.random.default_rng(1).uniform(-1, 1, (steps, 7)))
    path = tmp_path / "x.mcap"
    assert main(["mujoco", str(model), "--frame", frame, "--point", point, "--steps",
                 str(steps), "--ctrl", str(ctrl), "-o", str(path)]) == 0
    rep = rotframes.check(path)
    assert rep.verdict == "pass", [r.line() for r in rep.failed]
    der = {r.name: r for r in rep.results if r.cls == "derivatives"}
    assert sum(r.status == "pass" for r in der.values()) >= 15
    meas = {r.name: r for r in rep.results if r.cls == "measured"}
    if model == BIPED:
        for name in ("sensor torso_q (framequat)", "sensor torso_p (framepos)",
                     "sensor gyro (gyro)", "sensor acc (accelerometer)"):
            assert meas[name].status == "pass" and meas[name].samples == steps
    exact = der["d/dt_S ḃ_S = b̈_S"]
    assert "exact" in exact.detail and exact.worst <= 1e-12 * 10
    run = rotframes.load(path)
    assert np.ptp(run["b"][:, 2]) > 0.01 or ctrl == "zero"  # it moves
    assert main(["check", str(path)]) == 0


def _rewrite(src: Path, out: Path, change) -> None:
    """The log of ``src`` with its vectors changed by ``change(run) -> (t, frame, particle)``."""
    from rotframes.kinematics import FrameMotion, ParticleMotion
    from rotframes.recorders.stream import Recorder

    run = rotframes.load(src)
    t, fm, pm = change(run, FrameMotion, ParticleMotion)
    with Recorder(out, meta=run.meta, steps=run.n) as rec:
        rec.append(t=t, frame=fm, r=pm, scalars=dict(run.scalars))


def test_planted_vector_mistakes_named(tmp_path: Path) -> None:
    """The accelerations without gravity, and stamps one step late (data.time after mj_step
    with the state before it): each FAILs, named, from check of the file."""
    src = tmp_path / "b.mcap"
    record_mujoco(BIPED, "torso", "toe_r", 200, src, ctrl="random")
    g = np.array([0.0, 0.0, -9.81])

    def no_gravity(run, FM, PM):
        return (run.t, FM(run.R, run["omega"], run["omega_dot"], run["b"], run["b_S"],
                          run["b_SS"] - g), PM(run["r"], run["v_S"], run["a_SS"] - g))

    def late(run, FM, PM):
        h = run.meta["integration"]["step"]["timestep"]
        return (run.t + h, FM(run.R, run["omega"], run["omega_dot"], run["b"], run["b_S"],
                              run["b_SS"]), PM(run["r"], run["v_S"], run["a_SS"]))

    _rewrite(src, tmp_path / "g.mcap", no_gravity)
    rep = rotframes.check(tmp_path / "g.mcap")
    line = {r.name: r for r in rep.results}["d/dt_S ḃ_S = b̈_S"]
    assert line.status == "fail" and "without gravity" in line.detail, line.line()
    _rewrite(src, tmp_path / "l.mcap", late)
    rep = rotframes.check(tmp_path / "l.mcap")
    line = {r.name: r for r in rep.results}["stamps step by the declared timestep"]
    assert line.status == "fail" and "1 steps off their stamps" in line.detail, line.line()
    assert rotframes.check(src).verdict == "pass"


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


# -- issue 30: special files, shared names, degenerate models, bounded memory ---------------
BOX = """<mujoco>{extra}<worldbody><body name="a" pos="0 0 1"><freejoint/><geom size="0.1"/>
</body></worldbody>{sensors}</mujoco>"""


@pytest.mark.parametrize("element", ['<include file="part.xml"/>',
                                     '<asset><mesh name="m" file="part.stl"/></asset>'])
def test_a_fifo_named_by_the_model_is_refused(tmp_path: Path, element: str,
                                              capsys: pytest.CaptureFixture[str]) -> None:
    """An <include> or <mesh> naming a FIFO: one line, exit 2, never a hang."""
    import os

    name = "part.xml" if "include" in element else "part.stl"
    os.mkfifo(tmp_path / name)
    model = tmp_path / "m.xml"
    model.write_text(BOX.format(extra=element, sensors=""))
    _one_line(capsys, ["mujoco", str(model), "--frame", "a", "--point", "a", "--steps", "5",
                       "-o", str(tmp_path / "o.mcap")], "not a regular file")


def test_an_included_part_is_an_input(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`mujoco ... -o` never replaces a file the model includes, --force or not."""
    part = tmp_path / "part.mcap"
    part.write_text('<mujoco><option timestep="0.002"/></mujoco>')
    model = tmp_path / "m.xml"
    model.write_text(BOX.format(extra='<include file="part.mcap"/>', sensors=""))
    before = part.read_bytes()
    _one_line(capsys, ["mujoco", str(model), "--frame", "a", "--point", "a", "--steps", "5",
                       "-o", str(part), "--force"], "input")
    assert part.read_bytes() == before


def test_sensor_names_unique_after_sanitising(tmp_path: Path) -> None:
    """`p-1` and `p_1` both clean to p_1: each keeps its own scalars and its own entry."""
    sensors = ('<sensor><framepos name="p-1" objtype="xbody" objname="a"/>'
               '<framelinvel name="p_1" objtype="xbody" objname="a"/></sensor>')
    model = tmp_path / "m.xml"
    model.write_text(BOX.format(extra="", sensors=sensors))
    record_mujoco(model, "a", "a", 50, tmp_path / "o.mcap")
    run = rotframes.load(tmp_path / "o.mcap")
    pos = np.stack([run.scalars[f"measured_p_1_{a}"] for a in "xyz"], axis=1)
    vel = np.stack([run.scalars[f"measured_p_1_2_{a}"] for a in "xyz"], axis=1)
    assert np.abs(pos - run["b"]).max() < 1e-12  # framepos: the body origin
    assert np.abs(vel - run["b_S"]).max() < 1e-12  # framelinvel of the xbody
    entries = {e["sensor"]: e["scalars"] for e in run.meta["sensors"] if "sensor" in e}
    assert entries == {"p-1": "measured_p_1_*", "p_1": "measured_p_1_2_*"}


@pytest.mark.parametrize("timestep", ["nan", "0", "-0.01"])
def test_a_bad_model_timestep_is_one_line(tmp_path: Path, timestep: str,
                                          capsys: pytest.CaptureFixture[str]) -> None:
    model = tmp_path / "m.xml"
    model.write_text(BOX.format(extra=f'<option timestep="{timestep}"/>', sensors=""))
    _one_line(capsys, ["mujoco", str(model), "--frame", "a", "--point", "a", "--steps", "5",
                       "-o", str(tmp_path / "o.mcap")], "timestep")
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists() and not Path("MUJOCO_LOG.TXT").exists()


def test_steps_capped_and_empty_controls(tmp_path: Path,
                                         capsys: pytest.CaptureFixture[str]) -> None:
    from rotframes.errors import ParameterError

    for steps in (1e20, 10**12, float("inf")):
        with pytest.raises(ParameterError, match="--steps"):
            record_mujoco(ANT, "torso", "torso", steps, tmp_path / "o.mcap")
    empty = tmp_path / "u.txt"
    empty.write_text("\n")
    _one_line(capsys, ["mujoco", str(ANT), "--frame", "torso", "--point", "torso", "--steps",
                       "5", "--ctrl", str(empty), "-o", str(tmp_path / "o.mcap")], "empty")


def test_memory_bounded_by_the_block(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The per-step trace is streamed: ten times the steps, about the same peak."""
    import tracemalloc

    import rotframes.sources.mujoco as src

    monkeypatch.setattr(src, "BLOCK", 100)
    model = tmp_path / "m.xml"
    model.write_text(BOX.format(extra="", sensors=""))
    peaks = []
    for n in (300, 3000):
        tracemalloc.start()
        record_mujoco(model, "a", "a", n, tmp_path / f"o{n}.mcap")
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.5 * peaks[0] + 200_000, peaks
