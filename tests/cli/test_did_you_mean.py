"""Unknown names get the list and the closest ones: subcommands, options, scenarios,
parameters and their choices, topics, frames, MuJoCo bodies; one line, exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from rotframes.cli import main
from rotframes.errors import did_you_mean
from tests.replay.foreign.motions import Sampling
from tests.replay.foreign.test_foreign_cli import write_log

DATA = Path(__file__).resolve().parents[1] / "data" / "mujoco"


def _error(capsys: pytest.CaptureFixture[str], *argv: object) -> str:
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse's own errors exit
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_did_you_mean() -> None:
    assert did_you_mean("odm", ["/odom", "/imu"]) == "; did you mean '/odom'?"
    assert did_you_mean("/imu0", ["/imu", "/odom"]) == "; did you mean '/imu'?"
    assert did_you_mean("zzz", ["/imu", "/odom"]) == ""
    assert did_you_mean("x", []) == ""


@pytest.mark.parametrize("argv, suggestion", [
    (["chek", "x.mcap"], "did you mean 'check'?"),
    (["check", "--lever_arm", "1,2,3", "x.mcap"], "did you mean '--lever-arm'?"),
    (["simulate", "turntable-spirl"], "did you mean 'turntable-spiral'"),
    (["simulate", "turntable-spiral", "-p", "omga=2"], "did you mean 'omega'"),
    (["simulate", "larmor", "-p", "mode=rotr"], "did you mean 'rotor'?"),
])
def test_names_of_the_command_line(capsys: pytest.CaptureFixture[str], argv: list[str],
                                   suggestion: str) -> None:
    assert suggestion in _error(capsys, *argv)


@pytest.fixture(scope="module")
def bag(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A rosbag2 folder by rosbags' writer: /odom (odom -> base_link), /imu, /tf_static."""
    return write_log(tmp_path_factory.mktemp("dym") / "bag", "diff-drive",
                     Sampling(duration=2.0), writer="rosbag2")


@pytest.mark.parametrize("option, suggestion", [
    (["--pose", "odm"], "did you mean '/odom'?"),
    (["--imu", "/imu0"], "did you mean '/imu'?"),
    (["--pose", "odom:base_lnk"], "did you mean 'base_link'?"),
])
def test_names_in_a_robot_log(capsys: pytest.CaptureFixture[str], bag: Path,
                              option: list[str], suggestion: str) -> None:
    for cmd in ("check", "info"):
        err = _error(capsys, cmd, bag, *option)
        assert suggestion in err and err.startswith(f"rotframes {cmd}: error: ")


def test_names_in_a_mujoco_model(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    pytest.importorskip("mujoco", reason="the mujoco extra is not installed")
    err = _error(capsys, "mujoco", DATA / "ant.xml", "--frame", "torsoo", "--point", "aux_1",
                 "--steps", "10", "-o", tmp_path / "a.mcap")
    assert "did you mean 'torso'?" in err
    err = _error(capsys, "mujoco", DATA / "ant.xml", "--frame", "torso", "--point", "aux1",
                 "--steps", "10", "-o", tmp_path / "a.mcap")
    assert "did you mean 'aux_1'" in err
