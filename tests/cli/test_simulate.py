"""The CLI and the API on bad input: one line, exit code 2, a clear exception."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

import rotframes
from rotframes.cli import main
from rotframes.errors import ParameterError, ScenarioError


def _run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_scenarios_lists_every_scenario_with_parameters(capsys):
    code, out, _ = _run(capsys, "scenarios")
    assert code == 0
    for name in ("turntable-rest", "turntable-ant", "turntable-spiral", "turntable-flying-ant",
                 "turntable-projectiles"):
        assert name in out
    assert "-p Omega=6.0 rad/s" in out and "§15.2" in out
    assert "puck=black (black|red|orange|blue)" in out


def test_simulate_prints_a_summary(capsys):
    code, out, _ = _run(capsys, "simulate", "turntable-ant", "-p", "omega=1", "--steps", "11")
    assert code == 0
    assert "11 samples" in out and "-0.27201" in out


@pytest.mark.parametrize("argv, needle", [
    (["simulate", "turntable-nope"], "unknown scenario 'turntable-nope'; known: "),
    (["simulate", "turntable-ant", "-p", "omgea=1"], "unknown parameter 'omgea'; valid: omega"),
    (["simulate", "turntable-ant", "--steps", "1"], "steps = 1 must be >= 2"),
    (["simulate", "turntable-ant", "--t-end", "0"], "t_end = 0.0 must be"),
    (["simulate", "turntable-ant", "--t-end", "-3"], "t_end = -3.0 must be"),
    (["simulate", "turntable-ant", "-p", "omega=nan"], "parameter omega = 'nan' is not finite"),
    (["simulate", "turntable-ant", "-p", "omega=fast"], "parameter omega = 'fast' is not a num"),
    (["simulate", "turntable-ant", "-p", "mass=0"], "parameter mass = 0.0 must be > 0"),
    (["simulate", "turntable-projectiles", "-p", "puck=green"], "choose one of black, red"),
    (["simulate", "turntable-ant", "-p", "omega"], "expected key=value"),
    (["simulate", "turntable-ant", "--dt", "0"], "dt = 0.0 must be"),
])
def test_bad_input_is_one_line_and_exit_2(capsys, argv, needle):
    code, out, err = _run(capsys, *argv)
    assert code == 2
    assert needle in err
    assert err.count("\n") == 1 and "Traceback" not in err


def test_unknown_scenario_lists_known_ones(capsys):
    _, _, err = _run(capsys, "simulate", "nope")
    assert "turntable-spiral" in err and "turntable-ant" in err


def test_console_script_exit_code_and_no_traceback():
    proc = subprocess.run([sys.executable, "-m", "rotframes.cli", "simulate", "nope"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr


def test_api_raises_clear_exceptions():
    with pytest.raises(ScenarioError, match="known: .*turntable-ant"):
        rotframes.simulate("nope")
    with pytest.raises(ParameterError, match="valid: omega, omega_dot, b, phi0, mass, r0, V"):
        rotframes.simulate("turntable-ant", speed=3)
    with pytest.raises(ParameterError, match="steps = 1"):
        rotframes.simulate("turntable-ant", steps=1)
    with pytest.raises(ParameterError, match="t_end"):
        rotframes.simulate("turntable-ant", t_end=0.0)
    with pytest.raises(ParameterError, match="not finite"):
        rotframes.simulate("turntable-ant", omega=math.nan)
    with pytest.raises(ParameterError, match="steps or dt, not both"):
        rotframes.simulate("turntable-ant", steps=10, dt=0.1)


def test_dt_grid_is_exact_multiples():
    run = rotframes.simulate("turntable-ant", dt=0.25)
    assert run.n == 41 and run.t[-1] == 10.0
    assert (run.t == 0.25 * __import__("numpy").arange(41)).all()
