"""Progress on a terminal only: drawn on a pseudo-terminal, never into a pipe, a file or a CI
log (``CI=true``), and erased before the report."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rotframes.progress import CI_VARIABLES, Ticker, on_terminal
from tests.replay.foreign.motions import Sampling
from tests.replay.foreign.test_foreign_cli import write_log


@pytest.fixture
def no_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    for v in CI_VARIABLES:
        monkeypatch.delenv(v, raising=False)
    monkeypatch.setenv("TERM", "xterm")


def _read_all(fd: int) -> bytes:
    out = b""
    while True:
        try:
            chunk = os.read(fd, 65536)
        except OSError:  # the slave side closed (Linux: EIO)
            return out
        if not chunk:
            return out
        out += chunk


def test_on_terminal_only(no_ci: None, monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    master, slave = os.openpty()
    try:
        with open(slave, "w", closefd=False) as tty:
            assert on_terminal(tty)
            monkeypatch.setenv("CI", "true")
            assert not on_terminal(tty)
            monkeypatch.setenv("CI", "false")
            assert on_terminal(tty)
            monkeypatch.setenv("GITHUB_ACTIONS", "1")
            assert not on_terminal(tty)
            monkeypatch.delenv("GITHUB_ACTIONS")
            monkeypatch.setenv("TERM", "dumb")
            assert not on_terminal(tty)
    finally:
        os.close(master)
        os.close(slave)
    r, w = os.pipe()
    with open(w, "w") as pipe:
        assert not on_terminal(pipe)
    os.close(r)
    with open(tmp_path / "log.txt", "w") as f:
        assert not on_terminal(f)


def test_ticker_draws_then_erases(no_ci: None) -> None:
    master, slave = os.openpty()
    with open(slave, "w", closefd=True) as tty:
        with Ticker("check x.ulg", on_terminal(tty), interval=0.01, delay=0.0,
                    stream=tty) as tick:
            tick.stage("samples checked", 0, 200)
            time.sleep(0.1)
            tick(100)
            time.sleep(0.1)
    text = _read_all(master).decode()
    os.close(master)
    assert "check x.ulg: samples checked [" in text and " 50.0%" in text
    assert text.endswith("\r\x1b[K")  # erased: the report starts on a clean line


def test_ticker_disabled_writes_nothing(tmp_path: Path) -> None:
    with open(tmp_path / "err.txt", "w") as f:
        with Ticker("check", False, delay=0.0, interval=0.01, stream=f):
            time.sleep(0.05)
    assert (tmp_path / "err.txt").read_text() == ""


def _check_on_a_pty(path: Path, env: dict[str, str]) -> tuple[bytes, bytes]:
    """``rotframes check PATH``: stderr on a pseudo-terminal, stdout into a pipe."""
    master, slave = os.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "rotframes.cli", "check", str(path)],
                            stdout=subprocess.PIPE, stderr=slave, env=env)
    os.close(slave)
    err = _read_all(master)
    out, _ = proc.communicate(timeout=300)
    os.close(master)
    assert proc.returncode == 0
    return out, err


def test_check_progress_on_a_terminal_not_in_ci(tmp_path: Path) -> None:
    """A robot log (mcap_ros2's writer) takes a second or more: the line is drawn on the
    terminal (stderr), the report in the pipe has none of it; under CI=true nothing."""
    f = write_log(tmp_path / "robot.mcap", "turntable-cart",
                  Sampling(duration=180.0, imu_rate=100.0))  # ~1.5 s to check on an idle core
    env = {k: v for k, v in os.environ.items() if k not in CI_VARIABLES}
    env["TERM"] = "xterm"
    out, err = _check_on_a_pty(f, env)
    assert f"check {f}: ".encode() in err, err  # the phase drawn: reading, mapping, checking
    assert b"\r" not in out and b"-> PASS" in out
    out, err = _check_on_a_pty(f, {**env, "CI": "true"})
    assert err == b"" and b"-> PASS" in out
