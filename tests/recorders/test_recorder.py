"""The streaming Recorder: samples appended in blocks of any size make the recording of the
concatenated Run (both formats, data bit for bit, metadata, display and blueprint);
bad blocks are one-line errors; an error or a SIGKILL leaves a readable ``.part``."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

import rotframes
import rotframes.formats.rrd.writer as rec_rrd
from rotframes import display
from rotframes.errors import RecordError, RotframesError, RunValidationError
from rotframes.formats.mcap.writer import McapStreamWriter
from rotframes.kinematics import FrameMotion, ParticleMotion
from rotframes.replay.load import load_file
from rotframes.rotations import Rz
from rotframes.run import Run
from rotframes.scenarios.base import build_run, make_meta

STEPS = 2_501


@pytest.fixture
def small_blocks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Natural blocks of 500 samples and display samples thinning out from step 300 on, so
    that a short run crosses several blocks and display doublings."""
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 500)
    monkeypatch.setattr(rec_rrd, "DISPLAY_DENSE", 300)


def _append_in(rec: rotframes.Recorder, run: Run, sizes: list[int]) -> None:
    i, k = 0, 0
    while i < run.n:
        m = sizes[k % len(sizes)]
        rec.append(run[i:i + m])
        i, k = i + m, k + 1


_SKIP = {"rerun.controls.RowId", "t", "step"}


def _content(path: Path) -> dict[tuple[str, str, bool], list[tuple[object, str]]]:
    """Every logged value of a .rrd except the properties: (entity, component, static) ->
    sorted (step, value) -- what a viewer shows, whatever the chunk bounds."""
    out: dict[tuple[str, str, bool], list[tuple[object, str]]] = {}
    for chunk in RrdReader(path).store().stream():
        if chunk.entity_path.startswith("/__properties"):
            continue
        rb = chunk.to_record_batch()
        steps = rb.column("step").to_pylist() if "step" in rb.schema.names else \
            [None] * rb.num_rows
        for name in rb.schema.names:
            if name in _SKIP or name.startswith("rerun."):
                continue
            for s, v in zip(steps, rb.column(name).to_pylist(), strict=True):
                if v is not None:
                    out.setdefault((chunk.entity_path, name, chunk.is_static), []).append(
                        (s, json.dumps(v)))
    return {k: sorted(v, key=lambda x: (x[0] is not None, x[0] or 0)) for k, v in out.items()}


def _blueprint(path: Path) -> tuple[list[str], list[str], list[str]]:
    """View names, origins and contents of the embedded blueprint (ids left out)."""
    reader = RrdReader(path)
    (bp,) = reader.blueprints()
    cols: dict[str, list[str]] = {"display_name": [], "space_origin": [], "query": []}
    for chunk in reader.stream(store=bp):
        for key, values in chunk.to_record_batch().to_pydict().items():
            for field in cols:
                if key.endswith(field):
                    cols[field].extend(json.dumps(v) for v in values if v is not None)
    return sorted(cols["display_name"]), sorted(cols["space_origin"]), sorted(cols["query"])


@pytest.fixture
def spiral() -> Run:
    return rotframes.simulate("turntable-spiral", steps=STEPS)


@pytest.mark.parametrize("sizes", [[1], [7], [1000], [1, 7, 1000, 3, 499, 501, 2]],
                         ids=["1", "7", "1000", "mixed"])
def test_any_block_sizes_make_the_recording_of_the_whole_run(small_blocks: None, spiral: Run,
                                                             sizes: list[int],
                                                             tmp_path: Path) -> None:
    whole = [tmp_path / "whole.rrd", tmp_path / "whole.mcap"]
    streamed = [tmp_path / "streamed.rrd", tmp_path / "streamed.mcap"]
    rotframes.record(spiral, *whole)
    with rotframes.Recorder(*streamed) as rec:
        _append_in(rec, spiral, sizes)
    assert [r.path for r in rec.recorded] == streamed and rec.recorded[0].steps == STEPS
    for a, b in zip(whole, streamed, strict=True):
        loaded = load_file(b)
        assert loaded.complete and loaded.run == spiral == load_file(a).run  # bit for bit
        assert loaded.run.meta == spiral.meta
        assert not b.with_name(b.name + ".part").exists()
    # the .rrd shows the same: display rows, running scales, path, blueprint
    assert _content(streamed[0]) == _content(whole[0])
    assert _blueprint(streamed[0]) == _blueprint(whole[0])


def test_display_rows_and_scales_follow_the_step_numbers(small_blocks: None, spiral: Run,
                                                         tmp_path: Path) -> None:
    path = tmp_path / "s.rrd"
    rotframes.record(spiral, path)
    content = _content(path)
    steps = [s for s, _ in content[("/world/particle", "Points3D:positions", False)]]
    assert steps == list(rec_rrd.display_steps(STEPS))
    assert steps[:300] == list(range(300)) and steps[300:303] == [300, 302, 304]
    assert steps[-1] == STEPS - 1  # the last pose, sent at close
    # the display sizes are decided from the first natural block (500 samples here), static

    first = spiral[:500]
    k = display.view_scales(first, np.arange(first.n))["S"].arrows["a_SS"]
    ((step, label),) = content[("/world/arrows/a_SS", "Arrows3D:labels", True)]
    assert step is None and json.loads(label) == [f"a ×{k:g}" if k != 1.0 else "a"]
    assert ("/world/arrows/a_SS", "Arrows3D:labels", False) not in content
    # the path, sent at close, is the particle at every display step
    ((_, strip),) = content[("/world/path", "LineStrips3D:strips", True)]
    assert len(json.loads(strip)[0]) == len(steps)


def _frame_and_motion(t: np.ndarray, Omega: float = 0.7, V: float = 0.3
                      ) -> tuple[FrameMotion, ParticleMotion]:
    """S' turning about z at Ω; the particle moving along x' at speed V (r' = V t e'_1)."""
    n = t.size
    zero = np.zeros((n, 3))
    omega = np.tile([0.0, 0.0, Omega], (n, 1))
    R = np.transpose(Rz(Omega * t), (0, 2, 1))  # rows: e'_n in S components
    e1 = R[:, 0, :]
    rp = V * t[:, None] * e1
    vp = V * e1  # ∂S' r', S components
    return FrameMotion(R, omega, zero, zero, zero, zero), ParticleMotion(rp, vp, zero)


def test_frame_and_particle_motion_blocks_and_single_samples(tmp_path: Path) -> None:
    t = np.linspace(0.0, 3.0, 1_201)
    frame, motion = _frame_and_motion(t)
    meta = make_meta({"Omega": 0.7, "V": 0.3}, mass=2.0, special_case=None,
                     inertial=False, scenario="bead")
    expected = build_run(t, frame, motion, dict(meta))
    path = tmp_path / "m.mcap"
    with rotframes.Recorder(path, tmp_path / "m.rrd", meta=meta) as rec:
        rec.append(t=t[:500], frame=FrameMotion(*(a[:500] for a in frame.__dict__.values())),
                   rp=ParticleMotion(*(a[:500] for a in motion.__dict__.values())))
        for i in range(500, t.size):  # single samples: no leading axis
            rec.append(t=float(t[i]), frame=FrameMotion(*(a[i] for a in frame.__dict__.values())),
                       rp=ParticleMotion(*(a[i] for a in motion.__dict__.values())))
    for p in (path, tmp_path / "m.rrd"):
        assert rotframes.load(p) == expected
    assert rotframes.check(path).ok


def test_samples_must_continue_the_time_axis(spiral: Run, tmp_path: Path) -> None:
    path = tmp_path / "t.rrd"
    with pytest.raises(RunValidationError) as err, rotframes.Recorder(path) as rec:
        rec.append(spiral[:10])
        rec.append(spiral[5:20])
    msg = str(err.value)
    assert "\n" not in msg and "sample 10 " in msg and "does not continue the time axis" in msg
    assert not path.exists()


def test_a_bad_single_sample_is_named_by_its_step(tmp_path: Path) -> None:
    t = np.linspace(0.0, 1.0, 50)
    frame, motion = _frame_and_motion(t)
    bad = motion.x.copy()
    bad[37, 1] = np.nan
    with pytest.raises(RunValidationError, match="rp: non-finite value at sample 37$"), \
            rotframes.Recorder(tmp_path / "x.mcap", meta={"mass": 1.0}) as rec:
        for i in range(t.size):
            rec.append(t=t[i], frame=FrameMotion(*(a[i] for a in frame.__dict__.values())),
                       rp=ParticleMotion(bad[i], motion.x_d[i], motion.x_dd[i]))


@pytest.mark.parametrize("change", ["names", "meta", "kind"])
def test_a_block_unlike_the_first_is_refused(change: str, spiral: Run, tmp_path: Path) -> None:
    b = spiral[100:200]
    with pytest.raises(RotframesError, match="sample 100"), \
            rotframes.Recorder(tmp_path / "x.rrd") as rec:
        rec.append(spiral[:100])
        if change == "names":
            rec.append(Run(b.t, b.R, {k: v for k, v in b.vectors.items() if k != "L"}, b.meta))
        elif change == "meta":
            rec.append(Run(b.t, b.R, b.vectors, {**b.meta, "mass": 2.0}))
        else:
            frame, motion = _frame_and_motion(b.t)
            rec.append(t=b.t, frame=frame, rp=motion)


def test_an_error_inside_the_block_keeps_the_part(small_blocks: None, spiral: Run,
                                                  tmp_path: Path) -> None:
    paths = [tmp_path / "x.rrd", tmp_path / "x.mcap"]
    with pytest.raises(ZeroDivisionError) as err, rotframes.Recorder(*paths) as rec:
        _append_in(rec, spiral[:1_700], [33])
        1 / 0  # noqa: B018 - the user's simulation fails
    note = " ".join(getattr(err.value, "__notes__", []))
    assert "x.rrd.part" in note and "x.mcap.part" in note and "1500 samples" in note
    for p in paths:
        assert not p.exists()
        loaded = load_file(p.with_name(p.name + ".part"))
        assert not loaded.complete and loaded.run == spiral[:loaded.run.n]
    assert load_file(tmp_path / "x.rrd.part").run.n == 1_500  # its finished blocks


def test_usage_errors(spiral: Run, tmp_path: Path) -> None:
    with pytest.raises(RecordError, match="no output file"):
        rotframes.Recorder()
    with pytest.raises(RecordError, match="frames="):
        rotframes.Recorder(tmp_path / "a.rrd", frames=("S", "T"))
    with pytest.raises(RecordError, match="not a Rerun gRPC URL"):
        rotframes.Recorder(connect="http://localhost:9876")
    with pytest.raises(RecordError, match="no Rerun viewer there"):
        rotframes.Recorder(connect=f"rerun+http://127.0.0.1:{_closed_port()}/proxy")
    with pytest.raises(RecordError, match="no samples appended"), \
            rotframes.Recorder(tmp_path / "a.rrd"):
        pass
    (tmp_path / "b.mcap").write_bytes(b"old")
    with pytest.raises(RecordError, match="exists"):
        rotframes.Recorder(tmp_path / "b.mcap")
    with pytest.raises(RecordError, match="2501 steps written, 3000 announced"), \
            rotframes.Recorder(tmp_path / "c.mcap", steps=3000) as rec:
        rec.append(spiral)
    assert not (tmp_path / "c.mcap").exists()
    rec = rotframes.Recorder(tmp_path / "d.rrd")
    rec.append(spiral)
    rec.close()
    with pytest.raises(RecordError, match="after the recorder was closed"):
        rec.append(spiral)


def _closed_port() -> int:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])  # nothing listens there once closed


def test_only_S_view(spiral: Run, tmp_path: Path) -> None:
    path = tmp_path / "s.rrd"
    with rotframes.Recorder(path, frames=("S",)) as rec:
        rec.append(spiral)
    names = " ".join(_blueprint(path)[0])
    assert "S (" in names and "rotating" not in names


def test_memory_is_one_block_whatever_the_length(tmp_path: Path) -> None:
    """Blocks of 10 samples: the recorder holds one natural block, not the run."""
    import tracemalloc

    one = rotframes.simulate("turntable-spiral", steps=10)
    peaks = []
    for n in (30_000, 120_000):
        dt = float(one.t[1])
        tracemalloc.start()
        with rotframes.Recorder(tmp_path / f"{n}.mcap") as rec:
            for i in range(0, n, 5_000):
                t = np.arange(i, i + 5_000) * dt
                rec.append(Run(t, np.broadcast_to(one.R[:1], (5_000, 3, 3)),
                               {k: np.broadcast_to(v[:1], (5_000, 3)) for k, v in
                                one.vectors.items()}, one.meta, strict=False))
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
    assert peaks[1] < 1.3 * peaks[0], peaks


_KILLED_RECORDER = """
import sys, time, rotframes
import rotframes.formats.rrd.writer as rrd
rrd.BLOCK_ROWS = 2000
run = rotframes.simulate("turntable-spiral", steps=60_000)
def slow(path):
    def report(done, total):
        print(path.suffix, done, flush=True)
        time.sleep(0.05)
    return report
with rotframes.Recorder(sys.argv[1], sys.argv[2], progress=slow) as rec:
    for i in range(0, run.n, 7):
        rec.append(run[i:i + 7])
"""


def test_sigkill_leaves_parts_whose_finished_blocks_load(tmp_path: Path,
                                                         sigkill_when_ready) -> None:
    paths = [tmp_path / "K.rrd", tmp_path / "K.mcap"]
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_RECORDER, *map(str, paths)],
                            stdout=subprocess.PIPE, text=True)

    def ready() -> None:
        assert proc.stdout is not None
        seen = {".rrd": 0, ".mcap": 0}
        for line in proc.stdout:
            suffix, done = line.split()
            seen[suffix] = int(done)
            if min(seen.values()) >= 20_000:
                break
        time.sleep(1.5)  # the SDK's file sink and the MCAP timed flush

    sigkill_when_ready(proc, ready)
    full = rotframes.simulate("turntable-spiral", steps=60_000)
    for p in paths:
        part = p.with_name(p.name + ".part")
        assert part.exists() and not p.exists()
        loaded = load_file(part)
        assert not loaded.complete and 20_000 <= loaded.run.n < 60_000, loaded.message
        assert loaded.run == full[:loaded.run.n]  # bit for bit
    assert load_file(tmp_path / "K.rrd.part").run.n % 2000 == 0


def test_mcap_stream_writer_is_still_usable_alone(tmp_path: Path) -> None:
    run = rotframes.simulate("turntable-spiral", steps=900)
    with McapStreamWriter(tmp_path / "w.mcap", steps=900) as w:
        w.write(run[:400])
        w.write(run[400:])
    assert rotframes.load(tmp_path / "w.mcap") == run


def test_strided_arrays_record_their_own_S_prime_components(tmp_path: Path) -> None:
    """A Run over strided (Fortran-order) arrays: the files hold run.in_Sp exactly, in any
    block sizes (numpy's R (a) of a strided array may differ in the last bit from that of
    a contiguous copy)."""
    base = rotframes.simulate("turntable-flying-ant", steps=3001)
    run = Run(base.t, np.asfortranarray(base.R),
              {k: np.asfortranarray(v) for k, v in base.vectors.items()}, base.meta)
    rotframes.record(run, tmp_path / "a.mcap")
    with rotframes.Recorder(tmp_path / "b.mcap", tmp_path / "b.rrd") as rec:
        _append_in(rec, run, [7, 1000, 1])
    for p in ("a.mcap", "b.mcap", "b.rrd"):
        assert rotframes.load(tmp_path / p) == run, p


def test_recording_an_mcap_does_not_import_rerun(tmp_path: Path) -> None:
    """The Recorder's natural block comes from the rerun-free layout (rerun's ~0.8 CPU s of
    imports are for .rrd files only), and it is the .rrd writer's block."""
    code = ("import sys, rotframes\n"
            "rotframes.record(rotframes.simulate('turntable-spiral', steps=300), sys.argv[1])\n"
            "assert 'rerun' not in sys.modules, 'rerun imported'\n"
            "from rotframes.formats.registry import natural_block\n"
            "import rotframes.formats.rrd.writer as w\n"
            "assert natural_block() == w.BLOCK_ROWS\n")
    subprocess.run([sys.executable, "-c", code, str(tmp_path / "a.mcap")], check=True,
                   timeout=120)
    assert rotframes.load(tmp_path / "a.mcap").n == 300
