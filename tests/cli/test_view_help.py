"""``rotframes view`` where no viewer can be reached: one line that says what to do (``--web``,
``--connect URL``, or the .rrd opened elsewhere), at once rather than after a timeout."""

from __future__ import annotations

import socket
from pathlib import Path

import pytest

from rotframes.cli import main
from rotframes.recorders.viewer_help import DISPLAY_VARIABLES


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("view")
    assert main(["record", "turntable-ant", "--steps", "51", "-o", str(d / "a.rrd")]) == 0
    return d / "a.rrd"


def _error(capsys: pytest.CaptureFixture[str], *argv: object) -> str:
    assert main([str(a) for a in argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_no_display_says_what_to_do(capsys: pytest.CaptureFixture[str], rrd: Path,
                                    monkeypatch: pytest.MonkeyPatch) -> None:
    import sys

    if sys.platform == "darwin" or sys.platform.startswith("win"):
        pytest.skip("a native viewer needs no DISPLAY there")
    for v in DISPLAY_VARIABLES:
        monkeypatch.delenv(v, raising=False)
    err = _error(capsys, "view", rrd)
    assert "no display for a Rerun viewer window" in err
    assert f"rotframes view {rrd} --web" in err and "--connect rerun+http://" in err
    assert "rerun a.rrd" in err and "transport error" not in err


def test_connect_to_nobody(capsys: pytest.CaptureFixture[str], rrd: Path) -> None:
    with socket.socket() as s:  # a port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    url = f"rerun+http://127.0.0.1:{port}/proxy"
    err = _error(capsys, "view", rrd, "--connect", url)
    assert f"cannot reach a Rerun viewer at {url}" in err and "--web" in err
    with socket.socket() as s:  # a port that accepts connections and never speaks gRPC
        s.bind(("127.0.0.1", 0))
        s.listen()
        url = f"rerun+http://127.0.0.1:{s.getsockname()[1]}/proxy"
        err = _error(capsys, "view", rrd, "--connect", url)
    assert "no gRPC answer" in err
    assert "not a Rerun gRPC URL" in _error(capsys, "view", rrd, "--connect", "http://")
