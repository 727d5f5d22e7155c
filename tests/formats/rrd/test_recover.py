"""Damaged and interrupted .rrd recordings: cut at any byte, killed, flipped bytes, no end
marker, a crashing reader."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.errors import FileFormatError
from rotframes.formats.rrd import writer as rec_rrd
from rotframes.formats.rrd.reader import iter_rrd_windows, read_rrd
from rotframes.recorders import write_rrd
from rotframes.replay.load import RecoveredWarning, load_file
from rotframes.run import Run
from tests.helpers import rrd_data_offsets


# the first ~60% of this small file is display data, blueprint and paths (written first)
@pytest.mark.parametrize("fraction", [0.0005, 0.03, 0.5, 0.7, 0.8, 0.97, 0.999, 0.99999])
def test_file_cut_at_any_byte_recovers_whole_blocks(fraction: float,
                                                     rrd_blocks_file: tuple[Run, Path],
                                                     tmp_path: Path) -> None:
    run, full = rrd_blocks_file
    data = full.read_bytes()
    path = tmp_path / "cut.rrd.part"
    path.write_bytes(data[:int(len(data) * fraction)])
    try:
        loaded = load_file(path)
    except FileFormatError as err:  # cut before the first whole block: one line, no data
        assert fraction < 0.65 and "\n" not in str(err) and "truncated" in str(err)
        return
    assert not loaded.complete
    k = loaded.run.n
    assert k % 200 == 0 or k == run.n
    assert f"recovered {k} of {run.n} steps" in loaded.message
    assert loaded.run == run[:k]  # bit-exact prefix, metadata included
    if fraction >= 0.7:
        assert k >= 200
    with pytest.raises(FileFormatError, match="unfinished recording"):
        read_rrd(path)
    with pytest.warns(RecoveredWarning, match=f"recovered {k} of {run.n}"):
        rotframes.load(path)


def test_recovered_steps_grow_with_the_cut(rrd_blocks_file: tuple[Run, Path],
                                           tmp_path: Path) -> None:
    _, full = rrd_blocks_file
    data = full.read_bytes()
    got = []
    for fraction in (0.7, 0.8, 0.9, 0.99):
        path = tmp_path / f"cut{fraction}.rrd.part"
        path.write_bytes(data[:int(len(data) * fraction)])
        got.append(load_file(path).run.n)
    assert got == sorted(got) and got[0] < got[-1]
    # a streamed check sees the same recovered prefix, in windows, and is told so
    loaded = load_file(path)
    with pytest.warns(RecoveredWarning, match=f"recovered {loaded.run.n} of"):
        windows = list(iter_rrd_windows(path, 300))
    assert [w.n for w in windows[:-1]] == [300] * (len(windows) - 1)
    assert sum(w.n for w in windows) == loaded.run.n
    assert windows[-1] == loaded.run[300 * (len(windows) - 1):]


_KILLED_RRD_WRITER = """
import sys, time, rotframes
import rotframes.formats.rrd.writer as rrd
rrd.BLOCK_ROWS = 2000
run = rotframes.simulate("turntable-spiral", steps=60_000)
def slow(done, total):
    print(done, flush=True)
    time.sleep(0.1)
rotframes.record(run, sys.argv[1], progress=lambda path: slow)
"""


def test_sigkill_leaves_a_recoverable_part(tmp_path: Path, sigkill_when_ready) -> None:
    final = tmp_path / "X.rrd"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_RRD_WRITER, str(final)],
                            stdout=subprocess.PIPE, text=True)

    def ready() -> None:
        assert proc.stdout is not None
        for line in proc.stdout:
            if int(line) >= 20_000:
                break
        time.sleep(0.3)

    sigkill_when_ready(proc, ready)
    part = tmp_path / "X.rrd.part"
    assert part.exists() and not final.exists()
    loaded = load_file(part)
    assert not loaded.complete and 0 < loaded.run.n < 60_000 and loaded.run.n % 2000 == 0
    assert "recovered" in loaded.message
    assert loaded.run == rotframes.simulate("turntable-spiral", steps=60_000)[:loaded.run.n]


# rerun's reader warns from native code on some corrupt chunks; under pytest's warning
# capture that native warning aborted the process (rerun-sdk 0.41), so ignore them here
@pytest.mark.filterwarnings("ignore")
@pytest.mark.slow  # 48 reads, each decoded first in a child process (~1 s apiece)
def test_a_flipped_byte_is_an_error_not_a_wrong_value(rrd_blocks_file: tuple[Run, Path],
                                                      tmp_path: Path) -> None:
    run, full = rrd_blocks_file
    data = full.read_bytes()
    spans = rrd_data_offsets(full)
    assert spans
    rng = np.random.default_rng(7)
    errors, caught = 0, None
    for i in range(24):
        start, end = spans[i % len(spans)]
        pos = int(rng.integers(start + (end - start) // 2, end))  # inside the values
        for cut in (len(data), int(len(data) * 0.999)):  # whole, and cut (recovered)
            bad = bytearray(data[:cut])
            bad[pos] ^= 0x04
            path = tmp_path / "flip.rrd"
            path.write_bytes(bytes(bad))
            try:
                loaded = load_file(path)
            except FileFormatError as err:
                errors += 1
                assert "\n" not in str(err)
                if cut == len(data) and "checksum" in str(err):
                    caught = pos
                continue
            assert loaded.run == run[:loaded.run.n], f"wrong values after a flip at {pos}"
    assert errors >= 12 and caught is not None  # the flips inside the values are caught
    bad = bytearray(data)
    bad[caught] ^= 0x04
    path = tmp_path / "flip.rrd"
    path.write_bytes(bytes(bad))
    with pytest.raises(FileFormatError, match="do not match their checksum"):
        list(iter_rrd_windows(path, 300))


def test_interrupted_recording_has_no_end_marker(monkeypatch: pytest.MonkeyPatch,
                                                 rrd_spiral: Run, tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 100)

    def boom(done: int, total: int) -> None:
        if done >= 200:
            raise KeyboardInterrupt

    path = tmp_path / "killed.rrd"
    with pytest.raises(KeyboardInterrupt):
        write_rrd(rrd_spiral, path, progress=boom)
    with pytest.raises(FileFormatError, match="unfinished recording"):
        read_rrd(path)


def test_reader_crash_on_a_cut_file_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch,
                                                         rrd_blocks_file: tuple[Run, Path],
                                                         tmp_path: Path) -> None:
    """rerun's decoder aborted the process on some corrupt chunks of a cut file: the scan
    runs in a child first, and a crash there is a FileFormatError, not a dead interpreter."""
    from rotframes.formats.rrd import child as rrd_child

    _, full = rrd_blocks_file
    path = tmp_path / "cut.rrd"
    path.write_bytes(full.read_bytes()[:int(full.stat().st_size * 0.9)])
    monkeypatch.setattr(rrd_child, "_SCAN", "import os; os.abort()")
    with pytest.raises(FileFormatError, match="rerun's reader crashed scanning it"):
        load_file(path)
