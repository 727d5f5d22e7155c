"""Reader integrity: every damaged file ends in exact values, one clean FileFormatError line
(exit 2 at the command line), or "recovered k of N" with a bit-exact prefix -- nothing else.

Each test writes a real file, damages it, and reads it back."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import rotframes
from rotframes.errors import FileFormatError
from rotframes.replay.load import load_file


def _cli(*args: object, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rotframes.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _one_line_exit_2(proc: subprocess.CompletedProcess[str], needle: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr


# -- 6. regular files only -----------------------------------------------------------------
@pytest.mark.parametrize("ext", [".mcap", ".rrd"])
def test_named_pipe_is_refused_not_read(tmp_path: Path, ext: str) -> None:
    fifo = tmp_path / f"pipe{ext}"
    os.mkfifo(fifo)
    with pytest.raises(FileFormatError, match="is a named pipe, not a regular file"):
        load_file(fifo)
    _one_line_exit_2(_cli("check", fifo, timeout=60), "is a named pipe")


def test_device_and_directory_are_refused(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="is a device, not a regular file"):
        load_file("/dev/zero")
    folder = tmp_path / "d.mcap"
    folder.mkdir()
    with pytest.raises(FileFormatError, match="is a directory"):
        load_file(folder)
    from rotframes.replay.mcap import read_mcap
    from rotframes.replay.rrd import read_rrd

    with pytest.raises(FileFormatError, match="is a directory"):
        read_mcap(folder)
    with pytest.raises(FileFormatError, match="is a device"):
        read_rrd("/dev/zero")
    _one_line_exit_2(_cli("inspect", "/dev/zero"), "/dev/zero")
