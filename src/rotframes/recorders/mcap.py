"""Run -> MCAP log (DESIGN.md ".mcap layout").

Channels (message and schema encoding protobuf):

- ``/rotframes/state`` — ``rotframes.KinematicState``, one per step: t, step, R and every
  logged vector in both bases, plus the scalar extras; fixed layout, encoded with numpy
  (:mod:`~rotframes.recorders.mcap_schema`).
- ``/tf`` — ``foxglove.FrameTransform`` S → Sp, one per step: translation b, rotation the
  quaternion of Rᵀ (parent from child).
- ``/rotframes/arrows`` — ``foxglove.SceneUpdate`` for Foxglove's 3D panel, decimated to at
  most :data:`SCENE_HZ` per second of simulated time and at most one per
  :data:`SCENE_MIN_STRIDE` steps (so arrows add at most ~10% to the bytes of the state).

log_time = publish_time = round(t·1e9) ns; sequence = step mod 2³².  The Metadata record
``rotframes`` holds ``meta`` (the run's whole meta, JSON), ``vectors`` and ``scalars`` (JSON
lists, the logged names in file order), ``steps``, ``schema_version`` and
``rotframes_version``.  Chunks are lz4, ~``chunk_size`` bytes, one channel each, written and
flushed to the OS as soon as they are full, so a killed recorder leaves its finished chunks.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

import rotframes
from rotframes.errors import RecordError
from rotframes.recorders.mcap_file import ChunkedMcapWriter
from rotframes.recorders.mcap_foxglove import (
    Arrow,
    frame_transforms,
    scene_updates,
    schema_data,
)
from rotframes.recorders.mcap_pipeline import ChunkPipeline
from rotframes.recorders.mcap_protowire import message_records
from rotframes.recorders.mcap_schema import (
    STATE_SCHEMA_NAME,
    StateLayout,
    file_descriptor_set,
    state_layout,
)
from rotframes.run import Run
from rotframes.schemas import SCHEMA_VERSION

STATE_TOPIC, TF_TOPIC, ARROWS_TOPIC = "/rotframes/state", "/tf", "/rotframes/arrows"
METADATA_NAME = "rotframes"
SCENE_HZ = 30.0
SCENE_MIN_STRIDE = 10
#: State chunks per encoding block: the unit of numpy encoding between two flushes.
BLOCK_CHUNKS = 64
#: State chunks filled at once: ~1 MiB, so the fill, lz4 and CRC all work in the L2 cache.
FILL_CHUNKS = 4
_MAX_LOG_TIME_S = (2**63 - 1) / 1e9

#: The arrows drawn in Foxglove, when their quantity is logged: (name, origin, RGBA).
ARROWS: tuple[tuple[str, str | None, tuple[float, float, float, float]], ...] = (
    ("r", None, (0.9, 0.9, 0.9, 1.0)),
    ("b", None, (0.6, 0.6, 0.6, 1.0)),
    ("rp", "b", (1.0, 0.8, 0.2, 1.0)),
    ("omega", "b", (0.7, 0.3, 1.0, 1.0)),
    ("v_S", "r", (0.2, 0.6, 1.0, 1.0)),
    ("vp_Sp", "r", (0.2, 1.0, 1.0, 1.0)),
    ("a_SS", "r", (1.0, 0.2, 0.2, 1.0)),
    ("ap_SpSp", "r", (1.0, 0.5, 0.8, 1.0)),
    ("F", "r", (0.2, 1.0, 0.3, 1.0)),
)

Progress = Callable[[int, int], None]


def log_times(t: np.ndarray) -> np.ndarray:
    """round(t·1e9) as exact int64 nanoseconds (np.round: half to even)."""
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


def scene_indices(t: np.ndarray) -> np.ndarray:
    """Samples that get a SceneUpdate: the first of each 1/SCENE_HZ s of simulated time,
    thinned to at most one per SCENE_MIN_STRIDE steps."""
    bins = np.floor((t - t[0]) * SCENE_HZ)
    idx = np.flatnonzero(np.concatenate([[True], np.diff(bins) > 0]))
    stride = max(1, math.ceil(len(idx) * SCENE_MIN_STRIDE / len(t)))
    return idx[::stride]


def arrow_specs(run: Run) -> list[Arrow]:
    """Display arrows for the logged quantities; positions true length, every other kind
    scaled so its longest arrow is as long as the longest position vector."""
    logged = set(run.names())
    extent = max([float(np.linalg.norm(run[n], axis=1).max()) for n in ("r", "b", "rp")
                  if n in logged] or [1.0]) or 1.0
    specs = []
    for name, origin, color in ARROWS:
        if name not in logged:
            continue
        if name in ("r", "b", "rp"):
            scale = 1.0
        else:
            biggest = float(np.linalg.norm(run[name], axis=1).max())
            scale = extent / biggest if biggest > 0 else 1.0
        specs.append(Arrow(name, origin if origin in logged else None, color, scale))
    return specs


class _Pending:
    """Encoded records of one channel waiting to fill a chunk of ~chunk_size bytes."""

    def __init__(self, writer: ChunkPipeline, channel_id: int, chunk_size: int) -> None:
        self._writer, self._channel, self._size = writer, channel_id, chunk_size
        self._parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._bytes = 0

    def add(self, data: np.ndarray, lengths: np.ndarray, log_time: np.ndarray) -> None:
        """Queue back-to-back records and write every chunk that is full."""
        if len(lengths):
            self._parts.append((data, lengths, log_time))
            self._bytes += data.size
        if self._bytes >= self._size:
            self.write(force=False)

    def write(self, *, force: bool) -> None:
        """Write the full chunks (and, if ``force``, the partial last one)."""
        if not self._parts:
            return
        data = np.concatenate([p[0] for p in self._parts])
        lengths = np.concatenate([p[1] for p in self._parts])
        times = np.concatenate([p[2] for p in self._parts])
        ends = np.cumsum(lengths)
        i = 0
        while i < len(lengths):
            base = ends[i - 1] if i else 0
            j = max(int(np.searchsorted(ends, base + self._size, side="right")), i + 1)
            if j >= len(lengths) and ends[-1] - base < self._size and not force:
                break
            j = min(j, len(lengths))
            offsets = ends[i:j] - lengths[i:j] - base
            self._writer.add_chunk(self._channel, data[base:ends[j - 1]], times[i:j], offsets)
            i = j
        base = ends[i - 1] if i else 0
        self._parts = ([(data[base:], lengths[i:], times[i:])] if i < len(lengths) else [])
        self._bytes = int(data.size - base)


def _put3(rec: np.ndarray, field: str, values: np.ndarray) -> None:
    """rec[field] = values for an (n, 3) float64 field, copied as 24-byte items (faster)."""
    offset = rec.dtype.fields[field][1]
    dst = np.ndarray((len(rec),), dtype=_V24, buffer=rec, offset=offset,
                     strides=(rec.dtype.itemsize,))
    dst[...] = np.ascontiguousarray(values, dtype=np.float64).view(_V24).reshape(len(rec))


_V24 = np.dtype("V24")


def _encode_state(rec: np.ndarray, run: Run, layout: StateLayout, sl: slice,
                  t_ns: np.ndarray) -> np.ndarray:
    """Fill ``rec`` (template records, one per sample of ``sl``) with the samples ``sl``."""
    steps = np.arange(sl.start, sl.stop, dtype=np.uint64)
    rec["sequence"] = steps & np.uint64(0xFFFFFFFF)
    rec["log_time"] = t_ns[sl]
    rec["publish_time"] = t_ns[sl]
    rec["schema_version"] = SCHEMA_VERSION
    rec["step"] = steps
    rec["t"] = run.t[sl]
    rec["R"] = run.R[sl].reshape(-1, 9)
    for name in layout.names:
        _put3(rec, f"S.{name}", run[name][sl])
        _put3(rec, f"Sp.{name}", run.in_Sp(name)[sl])
    if layout.scalars:
        rec["scalars"] = np.stack([run.scalars[k][sl] for k in layout.scalars], axis=1)
    return rec


def _check_times(run: Run, path: Path) -> None:
    if run.t[0] < 0 or run.t[-1] >= _MAX_LOG_TIME_S:
        raise RecordError(f"{path}: MCAP log times are unsigned nanoseconds; t must lie in "
                          f"[0, {_MAX_LOG_TIME_S:.4g}) s, got {run.t[0]!r}..{run.t[-1]!r}")


def _metadata(run: Run) -> dict[str, str]:
    return {
        "schema_version": str(SCHEMA_VERSION),
        "rotframes_version": rotframes.__version__,
        "meta": json.dumps(run.meta, sort_keys=True, allow_nan=False),
        "vectors": json.dumps(list(run.names())),
        "scalars": json.dumps(list(run.scalars)),
        "steps": str(run.n),
        "state_topic": STATE_TOPIC,
    }


def write_mcap(run: Run, path: str | Path, *, progress: Progress | None = None,
               chunk_size: int = 256 * 1024) -> None:
    """Write ``run`` to the MCAP file ``path`` (exactly that path; the caller renames).

    ``progress(done_steps, total_steps)`` is called after each encoded block.  Raises
    :class:`~rotframes.errors.RecordError` when the file cannot be written or t < 0.
    """
    path = Path(path)
    _check_times(run, path)
    try:
        with open(path, "wb") as stream:
            _write(run, stream, progress, chunk_size)
    except OSError as exc:
        raise RecordError(f"{path}: cannot write MCAP: {exc.strerror or exc}") from None


def _write(run: Run, stream, progress: Progress | None, chunk_size: int) -> None:
    writer = ChunkedMcapWriter(stream, library=f"rotframes {rotframes.__version__}")
    writer.start()
    state_schema = writer.add_schema(STATE_SCHEMA_NAME, "protobuf", file_descriptor_set())
    tf_schema = writer.add_schema("foxglove.FrameTransform", "protobuf",
                                  schema_data("foxglove.FrameTransform"))
    scene_schema = writer.add_schema("foxglove.SceneUpdate", "protobuf",
                                     schema_data("foxglove.SceneUpdate"))
    arrows = arrow_specs(run)
    state_ch = writer.add_channel(STATE_TOPIC, "protobuf", state_schema,
                                  {"schema_version": str(SCHEMA_VERSION)})
    tf_ch = writer.add_channel(TF_TOPIC, "protobuf", tf_schema)
    scene_ch = writer.add_channel(ARROWS_TOPIC, "protobuf", scene_schema, {
        "max_rate_hz": str(SCENE_HZ),
        "arrow_scales": json.dumps({a.name: a.scale for a in arrows})})
    writer.add_metadata(METADATA_NAME, _metadata(run))
    writer.flush()

    pipeline = ChunkPipeline(writer)
    try:
        _write_chunks(run, pipeline, state_ch, tf_ch, scene_ch, arrows, progress, chunk_size)
    except BaseException:
        pipeline.close(finish=False)
        raise
    pipeline.close(finish=True)


def _write_chunks(run: Run, pipeline: ChunkPipeline, state_ch: int, tf_ch: int, scene_ch: int,
                  arrows: list[Arrow], progress: Progress | None, chunk_size: int) -> None:
    """Encode the three channels block by block and queue their chunks, in time order."""
    layout = state_layout(tuple(run.names()), tuple(run.scalars), state_ch)
    per_chunk = max(1, chunk_size // layout.record_size)
    block, fill = per_chunk * BLOCK_CHUNKS, per_chunk * FILL_CHUNKS
    t_ns = log_times(run.t)
    scenes = scene_indices(run.t)
    tf_pending = _Pending(pipeline, tf_ch, chunk_size)
    scene_pending = _Pending(pipeline, scene_ch, chunk_size)
    b = run["b"] if "b" in run else np.zeros((run.n, 3))
    last_flush = time.monotonic()
    for i0 in range(0, run.n, block):
        sl = slice(i0, min(run.n, i0 + block))
        for f0 in range(sl.start, sl.stop, fill):
            # a cache-sized group of chunks (a fresh buffer: the thread may still hold the last)
            f1 = min(sl.stop, f0 + fill)
            rec = _encode_state(layout.encode(f1 - f0), run, layout, slice(f0, f1), t_ns)
            raw = rec.view(np.uint8).reshape(len(rec), layout.record_size)
            for c0 in range(0, len(rec), per_chunk):
                part = raw[c0:c0 + per_chunk]
                pipeline.add_chunk(state_ch, part, t_ns[f0 + c0:f0 + c0 + len(part)],
                                   np.arange(len(part)) * layout.record_size)
        steps = np.arange(sl.start, sl.stop)
        tf = message_records(tf_ch, t_ns[sl], steps, frame_transforms(t_ns[sl], b[sl],
                                                                       run.R[sl]))
        tf_pending.add(*tf.pack(), t_ns[sl])
        idx = scenes[(scenes >= sl.start) & (scenes < sl.stop)]
        if len(idx):
            vecs = {name: run[name][idx] for name in run.names()}
            scene = message_records(scene_ch, t_ns[idx], idx,
                                    scene_updates(t_ns[idx], vecs, arrows))
            scene_pending.add(*scene.pack(), t_ns[idx])
        if time.monotonic() - last_flush >= 1.0:
            tf_pending.write(force=True)
            scene_pending.write(force=True)
            last_flush = time.monotonic()
        pipeline.flush()
        if progress is not None:
            progress(sl.stop, run.n)
    tf_pending.write(force=True)
    scene_pending.write(force=True)


__all__ = ["ARROWS_TOPIC", "METADATA_NAME", "STATE_TOPIC", "TF_TOPIC", "log_times",
           "write_mcap"]
