""".mcap -> Run: bit-exact round trips (fast and official paths), windows, bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.writer import CompressionType, Writer

from rotframes.errors import FileFormatError
from rotframes.formats.mcap import writer as rec_mcap
from rotframes.formats.mcap.layout import (
    file_descriptor_set,
    state_message_class,
)
from rotframes.formats.mcap.reader import iter_mcap_windows, read_mcap
from rotframes.recorders import write_mcap
from rotframes.run import Run


# -- round trips -------------------------------------------------------------------------
@pytest.mark.parametrize("fixture", ["mcap_spiral", "mcap_with_scalars"])
def test_round_trip_fast_path_bit_exact(fixture: str, request: pytest.FixtureRequest,
                                        tmp_path: Path) -> None:
    run = request.getfixturevalue(fixture)
    path = tmp_path / "run.mcap"
    write_mcap(run, path, chunk_size=64 * 1024)
    info = read_mcap(path)
    loaded = info.run
    assert info.complete and info.decoder == "fast" and info.steps == run.n
    assert loaded == run
    assert list(loaded.scalars) == list(run.scalars)
    for name in run.names():  # S' components come from the file, as logged
        assert np.array_equal(loaded.vectors_Sp[name], run.in_Sp(name))


def _write_official(path: Path, run: Run, s_names: tuple[str, ...], rp: bool) -> None:
    """``run`` written by the official encoder (zeros omitted), zstd, a rotframes Metadata
    record without the checksum entry (which only rotframes writes): S components of
    ``s_names``, and r' in S' components with ``rp``."""
    cls = state_message_class()
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=20_000)
        w.start()
        sid = w.register_schema("rotframes.KinematicState", "protobuf", file_descriptor_set())
        ch = w.register_channel("/rotframes/state", "protobuf", sid)
        for i in range(run.n):
            m = cls(schema_version=1, step=i, t=run.t[i])
            m.R.extend(run.R[i].ravel())
            for name in s_names:
                getattr(m.S, name).extend(run[name][i])
            if rp:
                m.Sp.r.extend(run.in_Sp("r")[i])
            ns = int(round(run.t[i] * 1e9))
            w.add_message(ch, ns, m.SerializeToString(), ns)
        w.add_metadata("rotframes", {"schema_version": "1", "meta": "{}",
                                     "steps": str(run.n)})
        w.finish()


def test_file_written_by_the_official_encoder(mcap_spiral: Run, tmp_path: Path) -> None:
    """A user's file: official encoder (zeros omitted), zstd, a rotframes Metadata record
    without the checksum entry (which only rotframes writes)."""
    path = tmp_path / "user.mcap"
    run = mcap_spiral[:300]
    _write_official(path, run, ("r", "v_S", "omega"), rp=True)
    info = read_mcap(path)
    loaded = info.run
    assert info.decoder == "protobuf" and info.complete and loaded.n == run.n
    assert set(loaded.names()) == {"r", "v_S", "omega"} and set(loaded.vectors_Sp) == {"r"}
    assert np.array_equal(loaded.t, run.t) and np.array_equal(loaded.R, run.R)
    assert np.array_equal(loaded["v_S"], run["v_S"])  # zeros in z were omitted, read as 0
    assert np.array_equal(loaded.in_Sp("r"), run.in_Sp("r"))


def test_windows_are_consecutive_slices(mcap_spiral_file: Path, mcap_spiral: Run) -> None:
    windows = list(iter_mcap_windows(mcap_spiral_file, 333))
    assert [w.n for w in windows] == [333] * 6 + [3]
    for i, w in enumerate(windows):
        assert w == mcap_spiral[i * 333:(i + 1) * 333]


def test_abandoned_windows_stop_the_reading_thread(mcap_spiral_file: Path,
                                                   mcap_spiral: Run) -> None:
    import threading

    windows = iter_mcap_windows(mcap_spiral_file, 100)
    assert next(windows) == mcap_spiral[:100]
    windows.close()
    assert not [t for t in threading.enumerate() if t.name == "mcap-read"]


# -- not ours ------------------------------------------------------------------------------
def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="nope.mcap: no such file"):
        read_mcap(tmp_path / "nope.mcap")


def test_foreign_file(tmp_path: Path) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("hello, not an mcap file\n" * 10)
    with pytest.raises(FileFormatError, match="notes.mcap: not an MCAP"):
        read_mcap(text)
    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4)
        w.start()
        ch = w.register_channel("/chatter", "json", w.register_schema("x", "jsonschema", b"{}"))
        w.add_message(ch, 1, b"{}", 1)
        w.finish()
    with pytest.raises(FileFormatError, match="other.mcap: no /rotframes/state"):
        read_mcap(other)


def test_unknown_schema_version(tmp_path: Path, mcap_spiral: Run,
                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rec_mcap, "SCHEMA_VERSION", 99)
    path = tmp_path / "future.mcap"
    write_mcap(mcap_spiral[:50], path)
    with pytest.raises(FileFormatError, match="future.mcap: unknown schema version 99"):
        read_mcap(path)


# -- the records straight into a window's planes (the streamed checks) ----------------------
@pytest.mark.parametrize("fixture", ["mcap_spiral", "mcap_with_scalars"])
def test_state_records_fill_the_planes_their_run_fills(fixture: str,
                                                      request: pytest.FixtureRequest,
                                                      tmp_path: Path) -> None:
    """Windows of 150 over chunks of 64 KiB (a window spans several chunks, a chunk two
    windows): every window's planes, built from the records, bit for bit those built from
    the Runs the same file gives, context included."""
    from rotframes.formats.mcap.reader import StateRecords
    from rotframes.replay.checks.structure import whole_log
    from rotframes.replay.planes import build_planes, layout_of, windows

    run = request.getfixturevalue(fixture)
    path = tmp_path / "run.mcap"
    write_mcap(run, path, chunk_size=64 * 1024)
    records = list(iter_mcap_windows(path, 150, planes=True))
    runs = list(iter_mcap_windows(path, 150))
    assert all(isinstance(r, StateRecords) for r in records)
    assert [r.n for r in records] == [r.n for r in runs]
    assert max(len(r.blocks) for r in records) > 1
    assert records[0].meta == runs[0].meta and layout_of(records[0]) == layout_of(runs[0])  # type: ignore[arg-type]
    assert whole_log(records[0]) == whole_log(runs[0])  # type: ignore[arg-type]
    pairs = list(zip(windows(records), windows(runs), strict=True))  # type: ignore[arg-type]
    assert len(pairs) >= 3
    for a, b in pairs:
        pa, pb = build_planes(a.pieces, a.core), build_planes(b.pieces, b.core)
        assert pa.buffer.shape == pb.buffer.shape and a.core == b.core
        assert np.array_equal(pa.buffer.view(np.uint64), pb.buffer.view(np.uint64))
        assert np.array_equal(pa.t.view(np.uint64), pb.t.view(np.uint64))


def test_state_records_only_for_the_fast_layout(tmp_path: Path, mcap_spiral: Run) -> None:
    """A file the official decoder reads (the official encoder's, zstd) gives Runs even
    when planes are asked for."""
    run = mcap_spiral[:200]
    path = tmp_path / "user.mcap"
    _write_official(path, run, ("r",), rp=False)
    got = list(iter_mcap_windows(path, 64, planes=True))
    assert all(isinstance(w, Run) for w in got) and [w.n for w in got] == [64, 64, 64, 8]
    assert got[0] == read_mcap(path).run[:64]


def test_a_check_over_the_records_reports_what_one_over_the_runs_does(tmp_path: Path) -> None:
    """``check`` (the records into the planes, forked workers) against the same file's Runs
    checked in windows of the same size: the same results and residual series, a planted
    error included."""
    import rotframes
    from rotframes.replay.checks import check_chunks
    from rotframes.replay.load import iter_chunks

    run = rotframes.simulate("turntable-spiral", steps=20_001)
    x = run["a_SS"].copy()
    x[7_777] *= 1 + 1e-9
    path = tmp_path / "bad.mcap"
    rotframes.record(Run(run.t, run.R, {**run.vectors, "a_SS": x}, run.meta), path)
    got = rotframes.check(path, window=4096, jobs=2, keep_residuals=True)
    ref = check_chunks(iter_chunks(path, 4096), str(path), keep_residuals=True, jobs=1)
    assert not got.ok and got.results == ref.results
    for key, cols in ref.residuals.items():
        for a, b in zip(cols, got.residuals[key], strict=True):
            np.testing.assert_array_equal(a, b)
