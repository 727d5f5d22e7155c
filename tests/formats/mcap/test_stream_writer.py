"""The streaming MCAP writer: a log written chunk by chunk is the log of the whole run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

import rotframes
from rotframes.errors import FileFormatError, RecordError, RotframesError
from rotframes.formats.mcap.reader import read_mcap
from rotframes.formats.mcap.writer import (
    McapStreamWriter,
    SceneClock,
    scene_indices,
)
from rotframes.recorders import write_mcap
from rotframes.recorders.stream import write_mcap_chunks
from rotframes.replay.load import load_file
from rotframes.run import Run
from rotframes.scenarios.base import get, resolve_params, time_grid


def _spiral_chunks(steps: int, cuts: list[int]) -> tuple[Run, list[Run]]:
    """The whole turntable-spiral and the same samples simulated slice by slice."""
    scenario = get("turntable-spiral")
    values = resolve_params(scenario, {})
    t = time_grid(float(scenario.default_t_end(values)), steps)
    whole = scenario.func(t, **values)
    edges = [0, *cuts, steps]
    pairs = zip(edges[:-1], edges[1:], strict=True)
    return whole, [scenario.func(t[a:b], **values) for a, b in pairs]


def _raw_messages(path: Path, topic: str) -> list[tuple[int, int, bytes]]:
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        return [(m.log_time, m.sequence, m.data)
                for _s, _c, m in reader.iter_messages(topics=[topic])]


@pytest.fixture(scope="module")
def chunked(tmp_path_factory: pytest.TempPathFactory) -> tuple[Run, Path, Path]:
    # cuts not aligned to the 180-record state chunks, one chunk shorter than a state chunk
    whole, chunks = _spiral_chunks(3001, [700, 777])
    assert sum(c.n for c in chunks) == whole.n
    out = tmp_path_factory.mktemp("stream")
    write_mcap(whole, out / "whole.mcap")
    write_mcap_chunks(iter(chunks), out / "chunks.mcap", steps_hint=whole.n)
    return whole, out / "whole.mcap", out / "chunks.mcap"


def test_three_chunks_load_equal_to_the_whole_run(chunked: tuple[Run, Path, Path]) -> None:
    whole, whole_path, chunks_path = chunked
    loaded = rotframes.load(chunks_path)
    assert loaded == whole
    assert loaded == rotframes.load(whole_path)


def test_state_and_tf_messages_are_byte_identical(chunked: tuple[Run, Path, Path]) -> None:
    _, whole_path, chunks_path = chunked
    for topic in ("/rotframes/state", "/tf", "/rotframes/arrows"):
        streamed = _raw_messages(chunks_path, topic)
        assert len(streamed) > 0
        if topic == "/rotframes/arrows":  # arrow scales come from the first chunk
            assert [m[:2] for m in streamed] == [m[:2] for m in _raw_messages(whole_path,
                                                                                topic)]
        else:
            assert streamed == _raw_messages(whole_path, topic)


def test_scene_selection_does_not_depend_on_the_chunking() -> None:
    t = np.sort(np.random.default_rng(3).uniform(0, 7, 5000))
    clock = SceneClock()
    edges = [0, 1, 999, 1000, 3333, 5000]
    parts = [clock.pick(t[a:b], a) for a, b in zip(edges[:-1], edges[1:], strict=True)]
    whole = scene_indices(t)
    assert np.array_equal(np.concatenate(parts), whole)
    bins = np.floor((t[whole] - t[0]) * 30.0)
    assert len(np.unique(bins)) == len(bins)  # at most one per 1/30 s
    assert len(np.unique(whole // 10)) == len(whole)  # at most one per 10 steps


def test_no_steps_hint_reads_complete(tmp_path: Path) -> None:
    whole, chunks = _spiral_chunks(1000, [400])
    path = tmp_path / "nohint.mcap"
    rec = write_mcap_chunks(chunks, path)
    assert rec.steps == 1000 and rec.path == path and not path.with_suffix(".mcap.part").exists()
    loaded = load_file(path)
    assert loaded.complete and loaded.run == whole
    info = read_mcap(path)
    assert info.expected_steps is None and info.message == "complete: 1000 steps"


def test_wrong_steps_hint_never_looks_complete(tmp_path: Path) -> None:
    _, chunks = _spiral_chunks(1000, [400])
    path = tmp_path / "wrong.mcap"
    with pytest.raises(RecordError, match="1000 steps written, 1200 announced"):
        write_mcap_chunks(chunks, path, steps_hint=1200)
    assert not path.exists()


@pytest.mark.parametrize("change", ["names", "meta", "time"])
def test_inconsistent_chunk_is_refused(change: str, tmp_path: Path) -> None:
    whole, (a, b) = _spiral_chunks(1000, [500])
    if change == "names":
        b = Run(b.t, b.R, {k: v for k, v in b.vectors.items() if k != "L"}, b.meta)
    elif change == "meta":
        b = Run(b.t, b.R, b.vectors, {**b.meta, "mass": 2.0})
    else:
        b = Run(b.t - 1.0, b.R, b.vectors, b.meta)
    path = tmp_path / "bad.mcap"
    with pytest.raises(RotframesError, match="sample 500"):
        write_mcap_chunks([a, b], path)
    assert not path.exists()
    # what was written before the bad chunk is an interrupted recording, never complete
    part = path.with_name("bad.mcap.part")
    assert not part.exists() or not load_file(part).complete


def test_existing_file_needs_force(tmp_path: Path) -> None:
    _, chunks = _spiral_chunks(500, [250])
    path = tmp_path / "x.mcap"
    path.write_bytes(b"old")
    with pytest.raises(RecordError, match="exists"):
        write_mcap_chunks(chunks, path)
    write_mcap_chunks(chunks, path, force=True)
    assert load_file(path).complete


def test_no_chunks_is_an_error(tmp_path: Path) -> None:
    with pytest.raises(RecordError, match="no samples"):
        write_mcap_chunks([], tmp_path / "empty.mcap")
    with pytest.raises(RecordError, match="unknown extension"):
        write_mcap_chunks([], tmp_path / "empty.rrd.x")


def test_stream_writer_as_context_manager(tmp_path: Path) -> None:
    whole, chunks = _spiral_chunks(900, [300, 600])
    path = tmp_path / "ctx.mcap"
    with McapStreamWriter(path, steps=whole.n) as writer:
        for chunk in chunks:
            writer.write(chunk)
    assert rotframes.load(path) == whole
    with (pytest.raises(RuntimeError),
          McapStreamWriter(tmp_path / "boom.mcap") as writer):
        writer.write(chunks[0])
        raise RuntimeError("simulation failed")
    # abort writes the partial chunk too: every sample written is recoverable
    with pytest.raises(FileFormatError, match="boom.mcap: truncated or damaged file: "
                                              "only 300 steps readable"):
        load_file(tmp_path / "boom.mcap")  # a prefix, not named .part: never the whole run
    part = load_file(tmp_path / "boom.mcap", recover=True)
    assert not part.complete and part.run == chunks[0]


@pytest.mark.parametrize("whole", [True, False], ids=["whole", "streamed"])
def test_every_arrow_topic_lasts_to_the_end_of_the_run(whole: bool, tmp_path: Path) -> None:
    """More SceneUpdates than one encoding call takes (1024) in one encoding block: every one
    is written, so each arrow topic's last update is at the run's last 1/30 s (read with
    the mcap library), and there is one update per 1/30 s of the run."""
    from rotframes.formats.mcap.writer import SCENE_HZ

    run = rotframes.simulate("rigid-body", steps=2400, t_end=80.0)
    path = tmp_path / "r.mcap"
    if whole:
        write_mcap(run, path)
    else:
        write_mcap_chunks(iter([run[:1000], run[1000:]]), path, steps_hint=run.n)
    end_ns = round(float(run.t[-1]) * 1e9)
    for topic in ("/rotframes/arrows", "/rotframes/arrows_Sp"):
        times = [t for t, _, _ in _raw_messages(path, topic)]
        assert len(times) > 2 * 1024
        assert end_ns - times[-1] <= 1e9 / SCENE_HZ + 1, topic
        assert len(times) == pytest.approx(float(run.t[-1] - run.t[0]) * SCENE_HZ, abs=2)
