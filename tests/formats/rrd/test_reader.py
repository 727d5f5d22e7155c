""".rrd -> Run: bit-exact round trips, windows, foreign and other-version files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.errors import FileFormatError
from rotframes.formats.rrd import writer as rec_rrd
from rotframes.formats.rrd.layout import LAYOUT
from rotframes.formats.rrd.reader import iter_rrd_windows, read_rrd
from rotframes.run import Run
from tests.helpers import write_rrd_file


# -- round trip ---------------------------------------------------------------------------------
@pytest.mark.parametrize("scenario", [
    "turntable-spiral", "turntable-ant", "turntable-rest", "turntable-flying-ant",
    "turntable-projectiles",
])
def test_round_trip_is_bit_exact(scenario: str, tmp_path: Path) -> None:
    run = rotframes.simulate(scenario, steps=201)
    loaded = read_rrd(write_rrd_file(run, tmp_path))
    assert loaded == run
    assert loaded.meta == run.meta
    assert list(loaded.names()) == list(run.names())
    # the S' components come from the file, not recomputed
    assert set(loaded.vectors_Sp) == set(run.names())
    for name in run.names():
        assert np.array_equal(loaded.vectors_Sp[name], run.in_Sp(name))


def test_round_trip_non_uniform_steps_and_scalars(rrd_spiral: Run, tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(1e-4, 3e-2, rrd_spiral.n)) + 1e-7 * np.pi  # irregular, not on ns
    run = Run(t, rrd_spiral.R, rrd_spiral.vectors, rrd_spiral.meta,
              scalars={"energy": rng.normal(size=rrd_spiral.n), "tension": np.sin(t)})
    loaded = read_rrd(write_rrd_file(run, tmp_path))
    assert loaded == run
    assert np.array_equal(loaded.t, t)
    assert set(loaded.scalars) == {"energy", "tension"}


def test_logged_Sp_components_round_trip_as_logged(rrd_spiral: Run, tmp_path: Path) -> None:
    """A run carrying its own (slightly off) S' components keeps them: the bases check
    must see what was logged, not R (a)."""
    bad = rrd_spiral.in_Sp("v_S").copy()
    bad[100, 1] += 1e-9
    run = Run(rrd_spiral.t, rrd_spiral.R, rrd_spiral.vectors, rrd_spiral.meta,
              vectors_Sp={"v_S": bad}, strict=False)
    loaded = read_rrd(write_rrd_file(run, tmp_path))
    assert np.array_equal(loaded.in_Sp("v_S"), bad)
    assert not np.array_equal(loaded.in_Sp("v_S"), np.einsum("nij,nj->ni", run.R, run["v_S"]))


def test_windows_cover_the_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 70)
    run = rotframes.simulate("turntable-spiral", steps=250)
    path = write_rrd_file(run, tmp_path)
    windows = list(iter_rrd_windows(path, 60))
    assert [w.n for w in windows] == [60, 60, 60, 60, 10]
    for k, w in enumerate(windows):
        assert w == run[60 * k:60 * (k + 1)]


# -- errors -------------------------------------------------------------------------------------
def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match=r"nope\.rrd: no such file"):
        read_rrd(tmp_path / "nope.rrd")


@pytest.mark.parametrize("content", [b"hello, not a recording\n",
                                     b"\x89MCAP0\r\n" + bytes(200), b""])
def test_foreign_file(content: bytes, tmp_path: Path) -> None:
    path = tmp_path / "foreign.rrd"
    path.write_bytes(content)
    with pytest.raises(FileFormatError) as err:
        read_rrd(path)
    msg = str(err.value)
    assert msg.startswith(str(path)) and "\n" not in msg


def test_mcap_renamed(tmp_path: Path) -> None:
    pytest.importorskip("mcap")
    from mcap.writer import Writer

    path = tmp_path / "log.rrd"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        w.finish()
    with pytest.raises(FileFormatError, match="not a Rerun .rrd file"):
        read_rrd(path)


def test_other_schema_version(monkeypatch: pytest.MonkeyPatch, rrd_spiral: Run,
                              tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "SCHEMA_VERSION", 99)
    path = write_rrd_file(rrd_spiral, tmp_path)
    with pytest.raises(FileFormatError, match="schema version 99"):
        read_rrd(path)


def test_foreign_rerun_recording(tmp_path: Path) -> None:
    import rerun as rr

    path = tmp_path / "other.rrd"
    rec = rr.RecordingStream("someone_else")
    rec.save(path)
    rec.log("points", rr.Points3D([[0, 0, 0]]))
    rec.flush()
    rec.disconnect()
    with pytest.raises(FileFormatError, match="not a rotframes recording"):
        read_rrd(path)


def test_minimal_user_run_round_trips(tmp_path: Path) -> None:
    """A user's run with one vector and no scenario metadata records and reads back."""
    n = 40
    t = np.linspace(0.0, 1.0, n)
    ang = 0.3 * t
    R = np.zeros((n, 3, 3))
    R[:, 0, 0] = R[:, 1, 1] = np.cos(ang)
    R[:, 0, 1], R[:, 1, 0] = np.sin(ang), -np.sin(ang)
    R[:, 2, 2] = 1.0
    run = Run(t, R, {"rp": np.random.default_rng(1).normal(size=(n, 3))}, {"note": "mine"})
    assert read_rrd(write_rrd_file(run, tmp_path)) == run
    single = Run(t[:1], R[:1], {}, {})
    assert read_rrd(write_rrd_file(single, tmp_path, "one.rrd")) == single


def test_missing_block_is_named(monkeypatch: pytest.MonkeyPatch, rrd_spiral: Run,
                                tmp_path: Path) -> None:
    """A file whose R column lacks a block (a bad writer) is rejected, naming the entity."""
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 100)
    send = rec_rrd._Writer.send

    def lossy(self, path, index, columns):  # drop the second block of R
        if path == LAYOUT.R and index[1].as_arrow_array()[0].as_py() == 100:
            return
        send(self, path, index, columns)

    monkeypatch.setattr(rec_rrd._Writer, "send", lossy)
    path = write_rrd_file(rrd_spiral, tmp_path)
    with pytest.raises(FileFormatError, match=r"world/Sp/R: 100 of 301 samples missing "
                                              r"\(first at step 100\)"):
        read_rrd(path)
    with pytest.raises(FileFormatError, match=r"world/Sp/R: samples missing from step 100"):
        list(iter_rrd_windows(path, 50))
