"""A user's own fixed-step simulator, recorded through the Recorder with its integrator declared:
judged by the step relation of semi-implicit Euler (exact for its state), planted mistakes named;
and the verdict of a log with nothing judged."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotframes
from rotframes.cli import main
from rotframes.errors import RecordError
from rotframes.kinematics import FrameMotion, ParticleMotion
from rotframes.recorders.stream import Recorder

G = np.array([0.0, 0.0, -9.81])
I_BODY = np.array([0.3, 0.5, 0.8])  # principal moments, S' axes
RHO = np.array([0.4, -0.1, 0.25])  # the particle: a point fixed in the body, S' components


def simulate(n: int, h: float) -> tuple[np.ndarray, FrameMotion, ParticleMotion]:
    """A tumbling rigid body with drag in gravity, by semi-implicit Euler.

    State (b, ḃ, R, ω'), R with the body axes as rows: accelerations at the state k,
    ḃ_(k+1) = ḃ_k + h b̈_k, b_(k+1) = b_k + h ḃ_(k+1), ω'_(k+1) = ω'_k + h α'_k,
    R_(k+1) = exp(−h [ω'_(k+1)]×) R_k.
    """
    t = np.arange(n) * h
    b, bd = np.zeros((n, 3)), np.zeros((n, 3))
    R, wp = np.zeros((n, 3, 3)), np.zeros((n, 3))
    bdd, alpha = np.zeros((n, 3)), np.zeros((n, 3))
    b[0], bd[0], R[0], wp[0] = [0.0, 0.0, 5.0], [1.0, -0.5, 4.0], np.eye(3), [2.0, 0.3, -1.0]
    for k in range(n):
        torque = np.array([0.2 * np.sin(3 * t[k]), 0.0, 0.1])  # a time-varying control
        alpha[k] = (torque - np.cross(wp[k], I_BODY * wp[k])) / I_BODY
        bdd[k] = G - 0.3 * bd[k] + 0.5 * np.sign(np.sin(7 * t[k]))  # a jumping force
        if k + 1 < n:
            bd[k + 1] = bd[k] + h * bdd[k]
            b[k + 1] = b[k] + h * bd[k + 1]
            wp[k + 1] = wp[k] + h * alpha[k]
            R[k + 1] = Rotation.from_rotvec(-h * wp[k + 1]).as_matrix() @ R[k]
    omega = np.einsum("nji,nj->ni", R, wp)  # S components: Rᵀ ω'
    omega_dot = np.einsum("nji,nj->ni", R, alpha)
    rp = np.einsum("nji,j->ni", R, RHO)
    r = b + rp
    v = bd + np.cross(omega, rp)
    a = bdd + np.cross(omega_dot, rp) + np.cross(omega, np.cross(omega, rp))
    return t, FrameMotion(R, omega, omega_dot, b, bd, bdd), ParticleMotion(r, v, a)


STEP = {"method": "semi-implicit Euler", "timestep": 0.002, "start": 0.0,
        "exact": ["omega", "b", "b_S", "R"],
        "sample": "the state before the step", "accelerations": "those the step used"}


def _record(path: Path, t, frame, particle, step=STEP) -> None:
    meta = {"scenario": "tumbler", "mass": 1.0, "inertial": True, "gravity": G.tolist()}
    with Recorder(path, meta=meta, steps=t.shape[0], integration=step) as rec:
        rec.append(t=t, frame=frame, r=particle)


def test_a_declared_semi_implicit_euler_log_passes_exactly(tmp_path: Path) -> None:
    t, fm, pm = simulate(400, 0.002)
    _record(tmp_path / "u.mcap", t, fm, pm)
    rep = rotframes.check(tmp_path / "u.mcap")
    assert rep.verdict == "pass", [r.line() for r in rep.failed]
    der = {r.name: r for r in rep.results if r.cls == "derivatives"}
    assert len(der) == 21 and all(r.status == "pass" for r in der.values())
    for key in ("d/dt_S ω = ω̇", "d/dt_S' ω = ω̇", "d/dt_S b = ḃ_S", "d/dt_S ḃ_S = b̈_S",
                "Ṙ Rᵀ = −[ω']× (ω from the attitude)"):
        assert "exact" in der[key].detail and der[key].worst < 1e-11, der[key].line()
    # the same log by finite differences: the jumping force is not differentiable
    _record(tmp_path / "fd.mcap", t, fm, pm, {**STEP, "method": "none"})
    fd = rotframes.check(tmp_path / "fd.mcap")
    assert not all(r.status == "pass" for r in fd.results if r.cls == "derivatives")


def test_planted_mistakes_fail_and_are_named(tmp_path: Path) -> None:
    t, fm, pm = simulate(300, 0.002)
    no_g = FrameMotion(fm.R, fm.omega, fm.omega_dot, fm.b, fm.b_S, fm.b_SS - G)
    _record(tmp_path / "g.mcap", t, no_g, ParticleMotion(pm.x, pm.x_d, pm.x_dd - G))
    line = {r.name: r for r in rotframes.check(tmp_path / "g.mcap").results}[
        "d/dt_S ḃ_S = b̈_S"]
    assert line.status == "fail" and "without gravity" in line.detail, line.line()
    # velocities of the state after the step with the positions before it
    ahead = np.concatenate([fm.b_S[1:], fm.b_S[-1:]])
    bad = FrameMotion(fm.R, fm.omega, fm.omega_dot, fm.b, ahead, fm.b_SS)
    rep = rotframes.check(tmp_path / "g.mcap")
    assert rep.verdict == "fail"
    _record(tmp_path / "s.mcap", t, bad, pm)
    line = {r.name: r for r in rotframes.check(tmp_path / "s.mcap").results}[
        "d/dt_S b = ḃ_S"]
    assert line.status == "fail" and "one step" in line.detail, line.line()
    _record(tmp_path / "late.mcap", t + 0.002, fm, pm)
    line = {r.name: r for r in rotframes.check(tmp_path / "late.mcap").results}[
        "stamps step by the declared timestep"]
    assert line.status == "fail" and "steps off their stamps" in line.detail, line.line()


def test_a_bad_declaration_is_refused(tmp_path: Path) -> None:
    with pytest.raises(RecordError, match="integration method"):
        Recorder(tmp_path / "x.mcap", integration={"method": "leapfrog", "timestep": 0.1})
    with pytest.raises(RecordError, match="timestep"):
        Recorder(tmp_path / "x.mcap", integration={"method": "RK4", "timestep": float("nan")})


def test_nothing_judged_is_nothing_to_check(tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    """Two samples: every identity, derivative and dynamics check judged nothing; the structure
    alone is no verdict (exit 3), and skipped derivative checks are said in the verdict."""
    t, fm, pm = simulate(400, 0.002)
    _record(tmp_path / "u.mcap", t, fm, pm, {**STEP, "method": "none"})
    run = rotframes.load(tmp_path / "u.mcap")
    sub = run.between(0.0, 0.011)  # 6 samples: too few to differentiate
    with Recorder(tmp_path / "few.mcap", meta=run.meta, steps=sub.n) as rec:
        rec.append(sub)
    rep = rotframes.check(tmp_path / "few.mcap")
    assert rep.verdict == "pass" and "derivative checks were all skipped" in rep.caveat
    assert "derivative checks were all skipped" in rep.table().splitlines()[0]
    assert main(["check", str(tmp_path / "few.mcap")]) == 0
    assert "not judged: the" in capsys.readouterr().out
    # a native report whose only passes are of its structure: nothing to check
    from rotframes.replay.checks.verdicts import CheckResult, Report

    only = Report("x", 6, [CheckResult("required quantities", "structure"),
                           CheckResult("d/dt_S r = v", "derivatives", status="skip",
                                       detail="fewer than 7 samples")])
    assert only.verdict == "nothing to check"


def test_the_declaration_joins_a_runs_own_meta(tmp_path: Path) -> None:
    """Recorder(integration=...) with Run blocks and no meta: the blocks' meta, declared."""
    t, fm, pm = simulate(50, 0.002)
    _record(tmp_path / "u.mcap", t, fm, pm)
    run = rotframes.load(tmp_path / "u.mcap")
    plain = dict(run.meta)
    del plain["integration"]
    block = rotframes.Run(run.t, run.R, dict(run.vectors), plain, scalars=dict(run.scalars))
    with Recorder(tmp_path / "v.mcap", steps=run.n, integration=STEP) as rec:
        rec.append(block[:20])
        rec.append(block[20:])
    out = rotframes.load(tmp_path / "v.mcap")
    assert out.meta["integration"]["step"]["method"] == "semi-implicit Euler"
    assert out.meta["scenario"] == "tumbler"
    assert rotframes.check(tmp_path / "v.mcap").verdict == "pass"
