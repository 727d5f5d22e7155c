"""Damaged and interrupted .mcap logs: a flipped byte is an error, a cut or killed recording
is recovered up to its last finished chunk."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

import rotframes
from rotframes.errors import FileFormatError
from rotframes.formats.mcap.reader import iter_mcap_windows, read_mcap
from rotframes.run import Run
from tests.helpers import mcap_chunk_offsets


@pytest.mark.parametrize("where", ["chunk", "metadata", "message_index", "summary"])
def test_a_flipped_byte_is_an_error_not_a_wrong_value(mcap_spiral_file: Path, tmp_path: Path,
                                                      where: str) -> None:
    data = bytearray(mcap_spiral_file.read_bytes())
    chunks = mcap_chunk_offsets(mcap_spiral_file)
    pos = {"chunk": chunks[3] + 500,
           "metadata": data.index(b"turntable-spiral"),
           "message_index": chunks[4] - 20,
           "summary": len(data) - 200}[where]
    data[pos] ^= 0x10
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match=r"bad\.mcap: .*(corrupt|CRC)"):
        read_mcap(bad)

RERUN = Path(sys.executable).with_name("rerun")



def test_flipped_byte_via_the_official_path(mcap_spiral_file: Path, tmp_path: Path) -> None:
    from rotframes.formats.mcap.reader import _read_generic
    data = bytearray(mcap_spiral_file.read_bytes())
    data[mcap_chunk_offsets(mcap_spiral_file)[2] + 300] ^= 0x01
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match="bad.mcap"):
        _read_generic(bad)


def test_truncated_file_is_salvaged(mcap_spiral_file: Path, mcap_spiral: Run,
                                    tmp_path: Path) -> None:
    from rotframes.formats.mcap.reader import _read_generic
    data = mcap_spiral_file.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:int(len(data) * 0.6)])
    info = read_mcap(cut)
    loaded = info.run
    assert not info.complete and 0 < info.steps < mcap_spiral.n
    assert info.expected_steps == mcap_spiral.n
    assert f"recovered {info.steps} of {mcap_spiral.n} steps" in info.message
    assert loaded == mcap_spiral[:info.steps]
    ginfo = _read_generic(cut)
    generic = ginfo.run  # the library's stream reader recovers the same
    assert not ginfo.complete and generic == loaded
    from rotframes.replay.load import RecoveredWarning

    with pytest.warns(RecoveredWarning, match=f"recovered {info.steps} of {mcap_spiral.n}"):
        windows = list(iter_mcap_windows(cut, 100))
    assert sum(w.n for w in windows) == info.steps and windows[0] == mcap_spiral[:100]


def test_file_cut_before_any_chunk(mcap_spiral_file: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    first_chunk = mcap_chunk_offsets(mcap_spiral_file)[0]
    cut.write_bytes(mcap_spiral_file.read_bytes()[:first_chunk + 1000])
    with pytest.raises(FileFormatError, match="cut.mcap: no complete chunk"):
        read_mcap(cut)
    cut.write_bytes(mcap_spiral_file.read_bytes()[:first_chunk // 2])  # inside the schemas
    with pytest.raises(FileFormatError, match="cut.mcap: no /rotframes/state messages"):
        read_mcap(cut)


_KILLED_WRITER = """
import sys, time, rotframes
from rotframes.recorders import write_mcap
run = rotframes.simulate("turntable-spiral", steps=200_000)
write_mcap(run, sys.argv[1], progress=lambda done, total: time.sleep(0.05))
"""


def test_sigkill_leaves_readable_finished_chunks(tmp_path: Path, sigkill_when_ready) -> None:
    part = tmp_path / "X.mcap.part"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(part)])

    def ready() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if part.exists() and part.stat().st_size > 8 * 2**20 or proc.poll() is not None:
                break
            time.sleep(0.02)

    sigkill_when_ready(proc, ready)
    info = read_mcap(part)
    loaded = info.run
    assert not info.complete and 1000 < info.steps < 200_000
    full = rotframes.simulate("turntable-spiral", steps=200_000)
    assert loaded == full[:info.steps]
    if RERUN.exists():  # rerun's own reader agrees the data is structurally sound
        out = subprocess.run([str(RERUN), "mcap", "check", "--recover", str(part)],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr
