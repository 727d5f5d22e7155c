"""A log is checked streaming through the file: memory does not grow with its length."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest

import rotframes
from rotframes.recorders.stream import write_mcap_chunks
from rotframes.replay.checks import check_chunks, check_run
from rotframes.scenarios.base import get, resolve_params

WINDOW = 4096


def _chunks(n: int, chunk: int = 20_000):
    """turntable-spiral on consecutive slices of its grid (the closed form is exact there)."""
    scenario = get("turntable-spiral")
    values = resolve_params(scenario, {})
    t = np.linspace(0.0, float(scenario.default_t_end(values)), n)
    for i in range(0, n, chunk):
        yield scenario.func(t[i:i + chunk], **values)


def _peak_of_check(path) -> tuple[float, bool]:
    tracemalloc.start()
    try:
        rep = rotframes.check(path, window=WINDOW)
        return tracemalloc.get_traced_memory()[1], rep.ok
    finally:
        tracemalloc.stop()


def test_streamed_check_memory_does_not_grow_with_the_log(tmp_path):
    peaks = {}
    for n in (50_000, 200_000):
        path = tmp_path / f"{n}.mcap"
        write_mcap_chunks(_chunks(n), path)
        peak, ok = _peak_of_check(path)
        assert ok
        peaks[n] = peak
    run_bytes = 200_000 * (8 + 72 + 2 * 3 * 8 * len(list(rotframes.simulate(
        "turntable-spiral", steps=2).names())))
    assert peaks[200_000] < 0.5 * run_bytes, (peaks, run_bytes)
    assert peaks[200_000] < 1.5 * peaks[50_000], peaks  # 4x the samples, not 4x the memory


@pytest.mark.parametrize("split", [[7, 30_000], [5000, 5000, 3, 1, 30_000]])
def test_any_chunking_gives_the_same_report(split):
    """Chunks shorter than the stencil overlap are joined with the next; the verdicts and
    the worst samples do not depend on how the log arrives in chunks."""
    whole = rotframes.simulate("turntable-spiral", steps=40_007)
    bounds = np.cumsum([0, *split, 40_007 - sum(split)])
    pieces = [whole[int(a):int(b)] for a, b in zip(bounds[:-1], bounds[1:], strict=True)]
    one = check_run(whole)
    cut = check_chunks(iter(pieces), "<cut>")
    assert cut.ok and cut.n == 40_007
    assert ([(r.name, r.status, r.samples) for r in one.results]
            == [(r.name, r.status, r.samples) for r in cut.results])


def test_timed_flushes_lose_no_records(tmp_path, monkeypatch):
    """Regression: after a timed flush (a partial state chunk) the record buffer was handed
    back with its last, unsent records: 100 steps went missing in 10^5."""
    import rotframes.formats.mcap.writer as mcap_recorder

    monkeypatch.setattr(mcap_recorder, "FLUSH_SECONDS", 0.0)  # flush after every block
    whole = rotframes.simulate("turntable-spiral", steps=30_011)
    pieces = [whole[0:10_000], whole[10_000:10_007], whole[10_007:30_011]]
    write_mcap_chunks(iter(pieces), tmp_path / "chunks.mcap")
    rotframes.record(whole, tmp_path / "whole.mcap")
    assert rotframes.load(tmp_path / "chunks.mcap") == whole
    assert rotframes.load(tmp_path / "whole.mcap") == whole


def test_forked_workers_give_the_report_of_one_pass():
    """An in-memory Run checked on forked processes: the same report, to the last digit, as
    the same windows checked in this process (residual series included)."""
    run = rotframes.simulate("turntable-spiral", steps=20_000)
    vec = dict(run.vectors)
    vec["a_SpS"] = vec["a_SpS"] * np.array([1.0, -1.0, 1.0])  # a wrong sign
    bad = rotframes.Run(run.t, run.R, vec, run.meta)
    for r in (run, bad):
        serial = check_run(r, window=2000, jobs=1, keep_residuals=True)
        forked = check_run(r, window=2000, jobs=2, keep_residuals=True)
        assert forked.results == serial.results
        assert forked.residuals.keys() == serial.residuals.keys()
        for key, cols in serial.residuals.items():
            for a, b in zip(cols, forked.residuals[key], strict=True):
                np.testing.assert_array_equal(a, b)
    assert not forked.ok and any("G rule on v:" in f.name for f in forked.failed)


def _shm_slots() -> tuple[set[str], int]:
    """What a check could leave behind: files in /dev/shm, and open descriptors.

    The semaphores other processes' ``multiprocessing`` creates for a moment (``sem.*``: the
    other test worker, other programs) are not memory slots, and are not counted.
    """
    import os

    shm = {n for n in os.listdir("/dev/shm") if not n.startswith("sem.")} \
        if os.path.isdir("/dev/shm") else set()
    return shm, len(os.listdir("/proc/self/fd")) if os.path.isdir("/proc/self/fd") else 0


@pytest.mark.parametrize("fmt", ["mcap", "rrd"])
def test_a_file_checked_on_forked_workers_gives_the_report_of_one_pass(tmp_path, fmt):
    """Streamed from a file, each window's planes built in shared memory and checked by a
    forked worker: the report of one pass in this process, to the last digit, residual
    series included; no slot (memory file) is left behind."""
    run = rotframes.simulate("turntable-spiral", steps=30_001)
    vec = dict(run.vectors)
    x = vec["v_Sp"].copy()
    x[12_345] *= 1 + 1e-9  # a tiny error on one sample
    vec["v_Sp"] = x
    path = tmp_path / f"bad.{fmt}"
    rotframes.record(rotframes.Run(run.t, run.R, vec, run.meta), path)
    before = _shm_slots()
    serial = rotframes.check(path, window=4096, jobs=1, keep_residuals=True)
    forked = rotframes.check(path, window=4096, jobs=2, keep_residuals=True)
    assert _shm_slots() == before
    assert not forked.ok and forked.results == serial.results
    for key, cols in serial.residuals.items():
        for a, b in zip(cols, forked.residuals[key], strict=True):
            np.testing.assert_array_equal(a, b)


def test_a_corrupt_file_on_forked_workers_is_one_error_and_leaves_nothing(tmp_path):
    from rotframes.errors import FileFormatError

    path = tmp_path / "run.mcap"
    rotframes.record(rotframes.simulate("turntable-spiral", steps=60_000), path)
    data = bytearray(path.read_bytes())
    data[int(len(data) * 0.7)] ^= 0xFF  # a flipped byte in a late chunk
    path.write_bytes(bytes(data))
    before = _shm_slots()
    with pytest.raises(FileFormatError):
        rotframes.check(path, window=4096, jobs=2)
    assert _shm_slots() == before


def test_a_window_longer_than_the_slots_is_checked_in_order():
    """The slots are sized from the first window; a longer one is checked by the reading
    process itself, between the others, and the report is still that of one pass."""
    whole = rotframes.simulate("turntable-spiral", steps=12_000)
    x = whole["a_SS"].copy()
    x[3_000] *= 1 + 1e-9  # inside the long second chunk
    whole = rotframes.Run(whole.t, whole.R, {**whole.vectors, "a_SS": x}, whole.meta)
    pieces = [whole[0:200], whole[200:6_000], whole[6_000:6_300], whole[6_300:12_000]]
    serial = check_chunks(iter(pieces), "<cut>", jobs=1)
    forked = check_chunks(iter(pieces), "<cut>", jobs=2)
    assert not serial.ok and forked.results == serial.results
