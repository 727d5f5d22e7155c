"""The .rrd recorder and reader on real files: layout, bit-exact round trip, errors."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

import rotframes
from rotframes.errors import FileFormatError
from rotframes.kinematics import cross
from rotframes.recorders import rrd as rec_rrd
from rotframes.recorders.rrd import LAYOUT, display_steps, ns_from_seconds, write_rrd
from rotframes.replay.load import RecoveredWarning, load_file
from rotframes.replay.rrd import iter_rrd_windows, read_rrd, read_rrd_header
from rotframes.run import Run

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))


def _write(run: Run, tmp_path: Path, name: str = "run.rrd") -> Path:
    path = tmp_path / name
    write_rrd(run, path)
    return path


_SCALE_ROWS = ("TransformAxes3D:", "Arrows3D:labels", "Points3D:radii")


def _chunks(path: Path, entity: str) -> list:
    """Temporal record batches of one entity (not the rows of the running display scale)."""
    out = []
    for c in RrdReader(path).store().stream():
        if c.entity_path == "/" + entity and not c.is_static:
            rb = c.to_record_batch()
            if not any(n.startswith(_SCALE_ROWS) for n in rb.schema.names):
                out.append(rb)
    return out


@pytest.fixture(scope="module")
def spiral() -> Run:
    return rotframes.simulate("turntable-spiral", steps=301)


@pytest.fixture(scope="module")
def spiral_file(spiral: Run, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _write(spiral, tmp_path_factory.mktemp("rrd"))


# -- round trip ---------------------------------------------------------------------------------
@pytest.mark.parametrize("scenario", [
    "turntable-spiral", "turntable-ant", "turntable-rest", "turntable-flying-ant",
    "turntable-projectiles",
])
def test_round_trip_is_bit_exact(scenario: str, tmp_path: Path) -> None:
    run = rotframes.simulate(scenario, steps=201)
    loaded = read_rrd(_write(run, tmp_path))
    assert loaded == run
    assert loaded.meta == run.meta
    assert list(loaded.names()) == list(run.names())
    # the S' components come from the file, not recomputed
    assert set(loaded.vectors_Sp) == set(run.names())
    for name in run.names():
        assert np.array_equal(loaded.vectors_Sp[name], run.in_Sp(name))


def test_round_trip_non_uniform_steps_and_scalars(spiral: Run, tmp_path: Path) -> None:
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(1e-4, 3e-2, spiral.n)) + 1e-7 * np.pi  # irregular, not on ns
    run = Run(t, spiral.R, spiral.vectors, spiral.meta,
              scalars={"energy": rng.normal(size=spiral.n), "tension": np.sin(t)})
    loaded = read_rrd(_write(run, tmp_path))
    assert loaded == run
    assert np.array_equal(loaded.t, t)
    assert set(loaded.scalars) == {"energy", "tension"}


def test_logged_Sp_components_round_trip_as_logged(spiral: Run, tmp_path: Path) -> None:
    """A run carrying its own (slightly off) S' components keeps them: the bases check
    must see what was logged, not R (a)."""
    bad = spiral.in_Sp("v_S").copy()
    bad[100, 1] += 1e-9
    run = Run(spiral.t, spiral.R, spiral.vectors, spiral.meta,
              vectors_Sp={"v_S": bad}, strict=False)
    loaded = read_rrd(_write(run, tmp_path))
    assert np.array_equal(loaded.in_Sp("v_S"), bad)
    assert not np.array_equal(loaded.in_Sp("v_S"), np.einsum("nij,nj->ni", run.R, run["v_S"]))


def test_multiple_blocks_and_progress(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 64)
    monkeypatch.setattr(rec_rrd, "DISPLAY_SAMPLES", 50)
    run = rotframes.simulate("turntable-ant", steps=300)
    calls: list[tuple[int, int]] = []
    path = tmp_path / "blocks.rrd"
    write_rrd(run, path, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(64, 300), (128, 300), (192, 300), (256, 300), (300, 300)]
    assert read_rrd(path) == run
    assert len(_chunks(path, f"{LAYOUT.vectors_S}/velocities/natural")) == 5


def test_windows_cover_the_run(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 70)
    run = rotframes.simulate("turntable-spiral", steps=250)
    path = _write(run, tmp_path)
    windows = list(iter_rrd_windows(path, 60))
    assert [w.n for w in windows] == [60, 60, 60, 60, 10]
    for k, w in enumerate(windows):
        assert w == run[60 * k:60 * (k + 1)]


# -- layout -------------------------------------------------------------------------------------
def test_rerun_rrd_verify_passes(spiral_file: Path) -> None:
    out = subprocess.run([RERUN, "rrd", "verify", str(spiral_file)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


def test_t_timeline_is_rounded_nanoseconds(tmp_path: Path) -> None:
    # 0.1234567896 s is 123456789.6 ns: rounding gives ...790, truncation ...789
    t = np.array([0.0, 0.1234567896, 0.2000000004, 1.0000000006])
    base = rotframes.simulate("turntable-rest", steps=4)
    run = Run(t, base.R, base.vectors, base.meta)
    path = _write(run, tmp_path)
    assert list(ns_from_seconds(t)) == [0, 123456790, 200000000, 1000000001]
    for entity in (LAYOUT.t, f"{LAYOUT.vectors_S}/positions", LAYOUT.frame_Sp):
        (rb,) = _chunks(path, entity)
        ns = rb.column("t").cast("int64").to_numpy()
        assert list(ns) == [0, 123456790, 200000000, 1000000001], entity
        assert list(rb.column("step").to_numpy()) == [0, 1, 2, 3]
    (rb,) = _chunks(path, LAYOUT.t)
    assert np.array_equal(rb.column("Scalars:scalars").flatten().to_numpy(), t)


def test_layout_entities_and_values(spiral: Run, spiral_file: Path) -> None:
    summary = RrdReader(spiral_file).store().summary()
    for entity in ("world", "world/Sp", "world/Sp/R", "meta/t", "split",
                   "world/vectors/frame", "world/vectors/positions",
                   "world/vectors/velocities/natural", "world/vectors/velocities/cross",
                   "world/vectors/accelerations/natural", "world/vectors/accelerations/cross",
                   "world/vectors/dynamics", "world/Sp/vectors/velocities/cross",
                   "world/arrows/v_S", "world/Sp/arrows/vp_Sp", "world/particle",
                   "world/Sp/particle", "world/path", "world/Sp/path"):
        assert f"/{entity} " in summary, entity
    assert "ViewCoordinates:xyz" in summary and "Transform3D:mat3x3" in summary
    (rb,) = _chunks(spiral_file, "world/vectors/velocities/cross")
    packed = rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 6)
    assert np.array_equal(packed[:, :3], spiral["v_Sp"])
    assert np.array_equal(packed[:, 3:], spiral["vp_S"])
    (rb,) = _chunks(spiral_file, "world/Sp/R")
    assert np.array_equal(rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 3, 3),
                          spiral.R)


def test_frame_transform_is_parent_from_child(spiral: Run, spiral_file: Path) -> None:
    """world/Sp maps S' components to S: (p) = Rᵀ (p)' + b (1.1.2, 6.1)."""
    (rb,) = _chunks(spiral_file, LAYOUT.frame_Sp)
    steps = rb.column("step").to_numpy()
    assert np.array_equal(steps, display_steps(spiral.n))
    mat = rb.column("Transform3D:mat3x3").flatten().flatten().to_numpy().reshape(-1, 3, 3)
    M = np.transpose(mat, (0, 2, 1))  # stored column-major
    b = rb.column("Transform3D:translation").flatten().flatten().to_numpy().reshape(-1, 3)
    rp_Sp = spiral.in_Sp("rp")[steps]
    r_S = np.einsum("nij,nj->ni", M, rp_Sp) + b
    assert np.allclose(r_S, spiral["r"][steps], atol=1e-5)


def test_acceleration_split_sums_to_a(spiral: Run, spiral_file: Path) -> None:
    (rb,) = _chunks(spiral_file, LAYOUT.split)
    terms = rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 6, 3)
    a, ap, euler, coriolis, centripetal, frame = np.moveaxis(terms, 1, 0)
    assert np.array_equal(a, spiral["a_SS"])
    assert np.array_equal(coriolis, 2 * cross(spiral["omega"], spiral["vp_Sp"]))
    assert np.allclose(ap + euler + coriolis + centripetal + frame, a, rtol=0, atol=1e-12)


def test_properties_meta_and_end_marker(spiral: Run, spiral_file: Path) -> None:
    header = read_rrd_header(spiral_file)
    assert header.rows == spiral.n and header.complete
    assert header.meta == spiral.meta
    props = {c.entity_path: c.to_record_batch() for c in RrdReader(spiral_file).store().stream()
             if c.entity_path.startswith("/__properties")}
    scen = props["/__properties/scenario"]
    assert scen.column("name")[0].as_py() == ["turntable-spiral"]
    assert scen.column("Omega")[0].as_py() == [spiral.meta["params"]["Omega"]]
    meta = json.loads(props["/__properties/rotframes"].column("meta_json")[0].as_py()[0])
    assert meta == spiral.meta


def test_blueprint_is_embedded(spiral_file: Path) -> None:
    reader = RrdReader(spiral_file)
    (bp,) = reader.blueprints()
    origins, names = set(), []
    for chunk in reader.stream(store=bp):
        cols = chunk.to_record_batch().to_pydict()
        for value in cols.get("ViewBlueprint:space_origin", []):
            origins.update(value or [])
        for value in cols.get("ViewBlueprint:display_name", []):
            names.extend(value or [])
    assert {"world", "world/Sp", "world/vectors/velocities/natural",
            "world/vectors/velocities/cross", "world/vectors/accelerations/natural",
            "world/vectors/accelerations/cross", "split"} <= origins
    text = " ".join(names)
    assert "a'_S'S" in text and "v'_S" in text  # catalogue labels in the view names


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


@pytest.fixture(scope="module")
def blocks_file(tmp_path_factory: pytest.TempPathFactory) -> tuple[Run, Path]:
    """A 2001-step recording in blocks of 200 rows (11 blocks), for cuts and flips."""
    run = rotframes.simulate("turntable-spiral", steps=2001)
    mp = pytest.MonkeyPatch()
    mp.setattr(rec_rrd, "BLOCK_ROWS", 200)
    try:
        path = _write(run, tmp_path_factory.mktemp("blocks"))
    finally:
        mp.undo()
    return run, path


# the first ~60% of this small file is display data, blueprint and paths (written first)
@pytest.mark.parametrize("fraction", [0.0005, 0.03, 0.5, 0.7, 0.8, 0.97, 0.999, 0.99999])
def test_file_cut_at_any_byte_recovers_whole_blocks(fraction: float,
                                                     blocks_file: tuple[Run, Path],
                                                     tmp_path: Path) -> None:
    run, full = blocks_file
    data = full.read_bytes()
    path = tmp_path / "cut.rrd"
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


def test_recovered_steps_grow_with_the_cut(blocks_file: tuple[Run, Path],
                                           tmp_path: Path) -> None:
    _, full = blocks_file
    data = full.read_bytes()
    got = []
    for fraction in (0.7, 0.8, 0.9, 0.99):
        path = tmp_path / f"cut{fraction}.rrd"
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
import rotframes.recorders.rrd as rrd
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


def _data_offsets(path: Path) -> list[tuple[int, int]]:
    """(start, end) byte ranges of the ArrowMsg payloads of a float64 data chunk."""
    import struct

    data = path.read_bytes()
    out, pos = [], 12
    while pos + 16 <= len(data):
        kind, length = struct.unpack_from("<QQ", data, pos)
        if kind == 0:
            break
        if kind == 2 and b"world/vectors/velocities" in data[pos + 16:pos + 16 + length]:
            out.append((pos + 16, pos + 16 + length))
        pos += 16 + length
    return out


# rerun's reader warns from native code on some corrupt chunks; under pytest's warning
# capture that native warning aborted the process (rerun-sdk 0.41), so ignore them here
@pytest.mark.filterwarnings("ignore")
def test_a_flipped_byte_is_an_error_not_a_wrong_value(blocks_file: tuple[Run, Path],
                                                      tmp_path: Path) -> None:
    run, full = blocks_file
    data = full.read_bytes()
    spans = _data_offsets(full)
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


def test_other_schema_version(monkeypatch: pytest.MonkeyPatch, spiral: Run,
                              tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "SCHEMA_VERSION", 99)
    path = _write(spiral, tmp_path)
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


def test_interrupted_recording_has_no_end_marker(monkeypatch: pytest.MonkeyPatch,
                                                 spiral: Run, tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 100)

    def boom(done: int, total: int) -> None:
        if done >= 200:
            raise KeyboardInterrupt

    path = tmp_path / "killed.rrd"
    with pytest.raises(KeyboardInterrupt):
        write_rrd(spiral, path, progress=boom)
    with pytest.raises(FileFormatError, match="unfinished recording"):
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
    assert read_rrd(_write(run, tmp_path)) == run
    single = Run(t[:1], R[:1], {}, {})
    assert read_rrd(_write(single, tmp_path, "one.rrd")) == single


def test_missing_block_is_named(monkeypatch: pytest.MonkeyPatch, spiral: Run,
                                tmp_path: Path) -> None:
    """A file whose R column lacks a block (a bad writer) is rejected, naming the entity."""
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 100)
    send = rec_rrd._Writer.send

    def lossy(self, path, index, columns):  # drop the second block of R
        if path == LAYOUT.R and index[1].as_arrow_array()[0].as_py() == 100:
            return
        send(self, path, index, columns)

    monkeypatch.setattr(rec_rrd._Writer, "send", lossy)
    path = _write(spiral, tmp_path)
    with pytest.raises(FileFormatError, match=r"world/Sp/R: 100 of 301 samples missing "
                                              r"\(first at step 100\)"):
        read_rrd(path)
    with pytest.raises(FileFormatError, match=r"world/Sp/R: samples missing from step 100"):
        list(iter_rrd_windows(path, 50))


def test_unwritable_path(spiral: Run, tmp_path: Path) -> None:
    from rotframes.errors import RecordError

    with pytest.raises(RecordError, match="does not exist"):
        write_rrd(spiral, tmp_path / "no" / "such" / "dir.rrd")
    with pytest.raises(RecordError, match="is a directory"):
        write_rrd(spiral, tmp_path)


def test_reader_crash_on_a_cut_file_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch,
                                                         blocks_file: tuple[Run, Path],
                                                         tmp_path: Path) -> None:
    """rerun's decoder aborted the process on some corrupt chunks of a cut file: the scan
    runs in a child first, and a crash there is a FileFormatError, not a dead interpreter."""
    from rotframes.replay import rrd as replay_rrd

    _, full = blocks_file
    path = tmp_path / "cut.rrd"
    path.write_bytes(full.read_bytes()[:int(full.stat().st_size * 0.9)])
    monkeypatch.setattr(replay_rrd, "_SCAN", "import os; os.abort()")
    with pytest.raises(FileFormatError, match="rerun's reader crashed scanning it"):
        load_file(path)
