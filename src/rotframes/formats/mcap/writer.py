"""Run -> MCAP log, the layout of docs/formats.md, ".mcap" (channels, times, metadata).

:class:`McapStreamWriter` writes a log from consecutive Runs (a recording larger than
memory); :func:`write_mcap` is that writer fed one Run.  This thread encodes with numpy, a
:class:`~rotframes.formats.mcap.pipeline.ChunkPipeline` thread compresses and writes
(docs/performance.md); the display sizes are decided from the first Run written.
"""

from __future__ import annotations

import json
import math
import os
import queue
import time
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from rotframes import display
from rotframes._version import __version__
from rotframes.errors import RecordError
from rotframes.formats.base import WriterOptions
from rotframes.formats.files import Progress
from rotframes.formats.mcap.file import ChunkedMcapWriter
from rotframes.formats.mcap.layout import (
    ARROWS_SCHEMA_NAME,
    ARROWS_TOPIC,
    METADATA_NAME,
    STATE_SCHEMA_NAME,
    STATE_TOPIC,
    TF_SCHEMA_NAME,
    TF_STATIC_TOPIC,
    TF_TOPIC,
    ARROWS_Sp_TOPIC,
    StateLayout,
    file_descriptor_set,
    state_layout,
)
from rotframes.formats.mcap.pipeline import ChunkPipeline
from rotframes.formats.mcap.plots import FOXGLOVE_SHAFT, foxglove_plots
from rotframes.formats.mcap.protowire import message_records
from rotframes.formats.mcap.records import crc32
from rotframes.formats.mcap.scene import (
    CHILD_FRAME,
    PARENT_FRAME,
    Arrow,
    frame_transforms,
    scene_updates,
    schema_data,
    up_transform,
)
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, SCHEMA_VERSION
from rotframes.schemas.integrity import with_crc32
from rotframes.schemas.time import ns_from_seconds

SCENE_HZ = 30.0
#: Steps per SceneUpdate at least, when the length of the log is not known in advance.
SCENE_MIN_STRIDE = 10
#: Most SceneUpdates per topic of a log of known length (the stride grows beyond it).
SCENE_MAX = 20_000
#: SceneUpdates encoded per call (~1 MiB of messages).
SCENE_BATCH = 1024
#: State chunks per encoding block: the unit of numpy encoding between two flushes.
BLOCK_CHUNKS = 64
#: State chunks filled at once: ~1 MiB, so the fill, lz4 and CRC all work in the L2 cache.
FILL_CHUNKS = 4
#: At least this often (wall time) the finished records go to the file, so that a killed
#: recorder leaves what it had encoded up to a second before.
FLUSH_SECONDS = 1.0
_MAX_LOG_TIME_S = (2**63 - 1) / 1e9

#: The arrows drawn in Foxglove, when their quantity is logged: (name, origin) per view.
ARROWS: dict[str, tuple[tuple[str, str | None], ...]] = {
    "S": (("r", None), ("b", None), ("rp", "b"), ("omega", "b"), ("v_S", "r"), ("vp_Sp", "r"),
          ("a_SS", "r"), ("ap_SpSp", "r"), ("F", "r")),
    "Sp": (("rp", None), ("omega", None), ("vp_Sp", "rp"), ("ap_SpSp", "rp"), ("F", "rp"),
           ("F_coriolis", "rp")),
}


class SceneClock:
    """Which samples get a SceneUpdate, decided chunk by chunk (so a stream can use it).

    A sample is a candidate when it is the first of its 1/SCENE_HZ s bin of simulated time
    (counted from the first sample of the recording), and a candidate is taken unless the
    previous candidate lies in the same block of SCENE_MIN_STRIDE step numbers (steps
    k·SCENE_MIN_STRIDE ... (k+1)·SCENE_MIN_STRIDE − 1): at most one SceneUpdate per time
    bin and per such block.
    """

    def __init__(self, stride: int = SCENE_MIN_STRIDE) -> None:
        self._t0: float | None = None
        self._last_bin = -1.0
        self._last_candidate = -1
        self.stride = max(1, int(stride))

    def pick(self, t: np.ndarray, step0: int) -> np.ndarray:
        """Global step numbers of the samples of ``t`` (steps step0, step0+1, ...) that get one.

        Parameters
        ----------
        t : (N,) float64
            Times of consecutive samples, s.
        step0 : int
            The step of ``t[0]``.

        Returns
        -------
        (M,) int64
            Global step numbers.
        """
        if self._t0 is None:
            self._t0 = float(t[0])
        bins = np.floor((t - self._t0) * SCENE_HZ)
        new = np.flatnonzero(np.diff(bins, prepend=self._last_bin) > 0) + step0
        self._last_bin = float(bins[-1])
        previous = np.concatenate([[self._last_candidate], new[:-1]])
        if len(new):
            self._last_candidate = int(new[-1])
        keep = (previous < 0) | (previous // self.stride != new // self.stride)
        return new[keep]


def scene_stride(steps: int | None) -> int:
    """Steps per SceneUpdate at least.

    Parameters
    ----------
    steps : int or None
        The log's length, if known.

    Returns
    -------
    int
        1 (the rate of /tf, up to :data:`SCENE_HZ`) for a log of up to :data:`SCENE_MAX`
        steps, more for a longer one, :data:`SCENE_MIN_STRIDE` when the length is not known.
    """
    if steps is None:
        return SCENE_MIN_STRIDE
    return max(1, math.ceil(steps / SCENE_MAX))


def scene_indices(t: np.ndarray) -> np.ndarray:
    """Samples of a whole series that get a SceneUpdate (see :class:`SceneClock`).

    Parameters
    ----------
    t : (N,) float64
        The times of the whole series, s.

    Returns
    -------
    (M,) int64
        Indices of the samples with a SceneUpdate.
    """
    t = np.asarray(t, dtype=np.float64)
    return SceneClock(scene_stride(len(t))).pick(t, 0)


def arrow_specs(run: Run, view: str = "S",
                scales: dict[str, Any] | None = None) -> list[Arrow]:
    """Display arrows of one view for the logged quantities, at that view's scale.

    Parameters
    ----------
    run : Run
        The samples.
    view : str, optional
        ``"S"`` or ``"Sp"``.
    scales : dict of str to ViewScale, optional
        Default :func:`rotframes.display.view_scales` of ``run``: r, r', b true
        length, every other family so that its longest arrow is a fraction of the view's size.

    Returns
    -------
    list of Arrow
    """
    logged = set(run.names())
    if scales is None:
        scales = display.view_scales(run, display.sample_indices(run.n))
    factors = scales[view].arrows
    specs = []
    for name, origin in ARROWS[view]:
        if name not in logged or name in scales[view].hidden:  # zero to round-off: not drawn
            continue
        rgb = display.arrow_rgb(name)
        k = factors.get(name, 1.0)
        label = CATALOGUE[name].label + ("" if k == 1.0 else f" ×{k:g}")
        specs.append(Arrow(name, origin if origin in logged else None,
                           (rgb[0] / 255, rgb[1] / 255, rgb[2] / 255, 1.0), k, label,
                           FOXGLOVE_SHAFT * scales[view].size))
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


_V24 = np.dtype("V24")


def _encode_state(rec: np.ndarray, run: Run, layout: StateLayout, sl: slice,
                  t_ns: np.ndarray, step0: int) -> np.ndarray:
    """Fill ``rec`` with the samples ``sl`` (steps ``step0 + sl``).

    Fill ``rec`` (records whose constant bytes and schema version are already set, one per
    sample of ``sl``) with the samples ``sl``, which are steps ``step0 + sl``.
    """
    steps = np.arange(step0 + sl.start, step0 + sl.stop, dtype=np.uint64)
    rec["sequence"] = steps & np.uint64(0xFFFFFFFF)
    rec["log_time"] = t_ns[sl]
    rec["publish_time"] = t_ns[sl]
    rec["step"] = steps
    rec["t"] = run.t[sl]
    rec["R"] = run.R[sl].reshape(-1, 9)
    n, size = len(rec), layout.record_size
    stack = np.empty((len(layout.names), n, 3))
    for basis, get in (("S", run.__getitem__), ("Sp", run.in_Sp)):
        for i, name in enumerate(layout.names):
            stack[i] = get(name)[sl]
        for first, count, spacing, offset in layout.vector_runs[basis]:
            dst = np.ndarray((n, count), dtype=_V24, buffer=rec, offset=offset,
                             strides=(size, spacing))
            dst[...] = stack[first:first + count].view(_V24)[..., 0].T
    if layout.scalars:
        rec["scalars"] = np.stack([run.scalars[k][sl] for k in layout.scalars], axis=1)
    return rec


class _RecordBuffers:
    """A few reusable state record buffers of ``size`` records.

    Handed back by the writer thread once the chunks that view them are written.

    Each buffer gets its constant bytes (and the schema version) once; refilling only the
    values then saves rewriting the template and faulting in fresh pages for every chunk.
    """

    def __init__(self, pipeline: ChunkPipeline, layout: StateLayout, size: int,
                 count: int = 3) -> None:
        self._pipeline = pipeline
        self._free: queue.SimpleQueue[np.ndarray] = queue.SimpleQueue()
        for _ in range(count):
            rec = layout.encode(size)
            rec["schema_version"] = SCHEMA_VERSION
            self._free.put(rec)

    def get(self) -> np.ndarray:
        """A free buffer (waits for the writer thread; re-raises its error)."""
        while True:
            try:
                return self._free.get(timeout=0.1)
            except queue.Empty:
                self._pipeline.check()

    def put_after_queued(self, rec: np.ndarray) -> None:
        """Hand ``rec`` back after the writer has done everything queued so far."""
        self._pipeline.call(self._free.put, rec)


def _check_times(t: np.ndarray, path: Path) -> None:
    if t[0] < 0 or t[-1] >= _MAX_LOG_TIME_S:
        raise RecordError(f"{path}: MCAP log times are unsigned nanoseconds; t must lie in "
                          f"[0, {_MAX_LOG_TIME_S:.4g}) s, got {t[0]!r}..{t[-1]!r}")


def _metadata(run: Run, steps: int | None, frames: tuple[str, str] = (PARENT_FRAME, CHILD_FRAME),
              sizes: dict[str, float] | None = None) -> dict[str, str]:
    """The ``rotframes`` Metadata record; ``steps`` omitted when not known in advance."""
    few = display.sample_indices(run.n)
    if sizes is None:
        sizes = {k: v.size for k, v in display.view_scales(run, few).items()}
    md = {
        "frames": json.dumps({"S": frames[0], "Sp": frames[1]}),
        "view_coordinates": json.dumps(display.coordinates(run)),
        "view_sizes": json.dumps(sizes),
        "plots": json.dumps(foxglove_plots(run, few), allow_nan=False),
        "schema_version": str(SCHEMA_VERSION),
        "rotframes_version": __version__,
        "meta": json.dumps(run.meta, sort_keys=True, allow_nan=False),
        "vectors": json.dumps(list(run.names())),
        "scalars": json.dumps(list(run.scalars)),
        "steps": str(steps),
        "state_topic": STATE_TOPIC,
    }
    if steps is None:
        del md["steps"]
    return {k: str(v) for k, v in with_crc32(md).items()}


class McapStreamWriter:
    """Writes one MCAP log from consecutive Runs (chunks of one recording), in bounded memory.

    The first Run fixes the layout (logged vectors, scalars, meta) and the arrow scales
    (:func:`arrow_specs` of that Run); every later Run must log the same quantities with the
    same meta and continue the time series (t strictly increasing across chunks).  State
    records fill the same 256 KiB chunks whatever the Run boundaries, so the state channel
    is the same as :func:`write_mcap` of the concatenated Run.  ``steps``, when given, is
    written to the Metadata record (readers use it to report "recovered k of N") and
    checked at :meth:`close`.

    Writes exactly ``path`` (no rename; :func:`write_mcap_chunks` adds the ``.part``
    discipline).  Use as a context manager: an exception inside the block leaves the file
    without a summary (it reads as an interrupted recording), never as a complete one.
    """

    #: takes whole natural blocks only (no live viewers)
    live = False

    def __init__(self, path: str | Path, *, steps: int | None = None,
                 progress: Progress | None = None, chunk_size: int = 256 * 1024,
                 frames: tuple[str, str] = (PARENT_FRAME, CHILD_FRAME)) -> None:
        self.path = Path(path)
        self.frames = frames
        self._steps_hint = steps
        self._progress = progress
        self._chunk_size = chunk_size
        self.steps = 0
        self._stream: BinaryIO | None = None
        self._pipeline: ChunkPipeline | None = None
        self._first: Run | None = None
        self._closed = False

    # -- setup (at the first Run) ---------------------------------------------------------
    def _fail(self, problem: str) -> RecordError:
        return RecordError(f"{self.path}: {problem}")

    def _start(self, run: Run) -> None:
        try:  # never through a symlink (the Recorder creates the .part exclusively first)
            fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC
                         | getattr(os, "O_NOFOLLOW", 0), 0o644)
            self._stream = os.fdopen(fd, "wb")
        except OSError as exc:
            raise self._fail(f"cannot write MCAP: {exc.strerror or exc}") from None
        writer = ChunkedMcapWriter(self._stream, library=f"rotframes {__version__}")
        writer.start()
        state_schema = writer.add_schema(STATE_SCHEMA_NAME, "protobuf", file_descriptor_set())
        tf_schema = writer.add_schema(TF_SCHEMA_NAME, "protobuf", schema_data(TF_SCHEMA_NAME))
        scene_schema = writer.add_schema(ARROWS_SCHEMA_NAME, "protobuf",
                                         schema_data(ARROWS_SCHEMA_NAME))
        # display sizes, once, from the first block (display.FIRST_BLOCK samples at most), so
        # the same however the samples are appended
        head = run[:display.FIRST_BLOCK]
        scales = display.view_scales(head, display.sample_indices(head.n))
        self._arrows = {view: arrow_specs(head, view, scales)
                        for view in ("S", "Sp")}
        state_ch = writer.add_channel(STATE_TOPIC, "protobuf", state_schema,
                                      {"schema_version": str(SCHEMA_VERSION)})
        self._tf_ch = writer.add_channel(TF_TOPIC, "protobuf", tf_schema)
        self._scene_chs = {view: writer.add_channel(topic, "protobuf", scene_schema, {
            "max_rate_hz": str(SCENE_HZ), "frame_id": frame,
            "arrow_scales": json.dumps({a.name: a.scale for a in self._arrows[view]})})
            for view, topic, frame in (("S", ARROWS_TOPIC, self.frames[0]),
                                       ("Sp", ARROWS_Sp_TOPIC, self.frames[1]))}
        self._scene_ch = self._scene_chs["S"]
        static_ch = writer.add_channel(TF_STATIC_TOPIC, "protobuf", tf_schema)
        writer.add_metadata(METADATA_NAME, _metadata(head, self._steps_hint, self.frames,
                                                     {k: v.size for k, v in scales.items()}))
        t0 = int(ns_from_seconds(run.t[:1])[0])
        up = message_records(static_ch, np.array([t0]), np.array([0]), up_transform(
            t0, self.frames[1], display.coordinates(run)["Sp"]))
        data, lengths = up.pack()
        self._up = (static_ch, data, lengths, t0)
        writer.flush()

        self._pipeline = pipeline = ChunkPipeline(writer)
        self._first = run
        self._layout = layout = state_layout(tuple(run.names()), tuple(run.scalars), state_ch)
        self._state_ch = state_ch
        self._per_chunk = max(1, self._chunk_size // layout.record_size)
        self._fill = self._per_chunk * FILL_CHUNKS
        self._offsets = np.arange(self._per_chunk, dtype=np.uint64) * np.uint64(
            layout.record_size)
        self._buffers = _RecordBuffers(pipeline, layout, self._fill)
        self._buf: np.ndarray | None = None
        self._used = self._sent = 0
        self._buf_t_ns = np.empty(self._fill, dtype=np.int64)
        self._tf = _Pending(pipeline, self._tf_ch, self._chunk_size)
        self._scenes = {view: _Pending(pipeline, ch, self._chunk_size)
                        for view, ch in self._scene_chs.items()}
        static = _Pending(pipeline, self._up[0], self._chunk_size)
        static.add(self._up[1], self._up[2], np.array([self._up[3]], dtype=np.int64))
        static.write(force=True)
        self._scene_clock = SceneClock(scene_stride(self._steps_hint))
        self._t_last = -math.inf
        self._last_flush = time.monotonic()

    def _check_chunk(self, run: Run) -> None:
        first = self._first
        assert first is not None
        if tuple(run.names()) != tuple(first.names()) or \
                tuple(run.scalars) != tuple(first.scalars):
            raise self._fail(f"chunk at step {self.steps} logs different quantities "
                             "than the first chunk")
        if run.meta != first.meta:
            raise self._fail(f"chunk at step {self.steps} has different meta than the first")
        if not run.t[0] > self._t_last:
            raise self._fail(f"chunk at step {self.steps} starts at t={run.t[0]!r}, not "
                             f"after the previous chunk's t={self._t_last!r}")

    # -- writing --------------------------------------------------------------------------
    def write(self, run: Run) -> None:
        """Append the samples of ``run`` (the next chunk of the recording).

        Parameters
        ----------
        run : Run
            The next M samples of the recording.
        """
        if self._closed:
            raise self._fail("write() after close()")
        _check_times(run.t, self.path)
        if self._pipeline is None:
            self._start(run)
        else:
            self._check_chunk(run)
        try:
            self._write_run(run)
        except OSError as exc:
            raise self._fail(f"cannot write MCAP: {exc.strerror or exc}") from None
        self._t_last = float(run.t[-1])

    def _write_run(self, run: Run) -> None:
        """Encode the three channels block by block and queue their chunks."""
        pipeline = self._pipeline
        assert pipeline is not None
        t_ns = ns_from_seconds(run.t)
        b = run["b"] if "b" in run else np.zeros((run.n, 3))
        scenes = self._scene_clock.pick(run.t, self.steps) - self.steps
        block = self._per_chunk * BLOCK_CHUNKS
        scenes_done = 0
        for i0 in range(0, run.n, block):
            sl = slice(i0, min(run.n, i0 + block))
            # every SceneUpdate of this block, up to SCENE_BATCH per encoding call (a few
            # hundred a call: per-call costs dominate below that, docs/performance.md)
            in_block = int(np.searchsorted(scenes, sl.stop))
            while scenes_done < in_block:
                idx = scenes[scenes_done:min(in_block, scenes_done + SCENE_BATCH)]
                scenes_done += len(idx)
                for view, frame, comps in (("S", self.frames[0], run.__getitem__),
                                           ("Sp", self.frames[1], run.in_Sp)):
                    vecs = {a.name: comps(a.name)[idx] for a in self._arrows[view]}
                    vecs.update({a.origin: comps(a.origin)[idx] for a in self._arrows[view]
                                 if a.origin is not None})
                    scene = message_records(self._scene_chs[view], t_ns[idx], idx + self.steps,
                                            scene_updates(t_ns[idx], vecs, self._arrows[view],
                                                          frame, view))
                    self._scenes[view].add(*scene.pack(), t_ns[idx])
            self._state(run, sl, t_ns)
            steps = np.arange(sl.start, sl.stop) + self.steps
            tf = message_records(self._tf_ch, t_ns[sl], steps,
                                 frame_transforms(t_ns[sl], b[sl], run.R[sl], *self.frames))
            self._tf.add(*tf.pack(), t_ns[sl])
            if time.monotonic() - self._last_flush >= FLUSH_SECONDS:
                self._send_partial()
                self._tf.write(force=True)
                for pending in self._scenes.values():
                    pending.write(force=True)
                self._last_flush = time.monotonic()
            pipeline.flush()
            if self._progress is not None:
                self._progress(self.steps + sl.stop, self._steps_hint or 0)
        self.steps += run.n

    def _state(self, run: Run, sl: slice, t_ns: np.ndarray) -> None:
        """Encode samples ``sl`` into record buffers and queue every full chunk."""
        i = sl.start
        while i < sl.stop:
            if self._buf is None:
                self._buf = self._buffers.get()
                self._used = self._sent = 0
            k = min(sl.stop - i, self._fill - self._used)
            _encode_state(self._buf[self._used:self._used + k], run, self._layout,
                          slice(i, i + k), t_ns, self.steps)
            self._buf_t_ns[self._used:self._used + k] = t_ns[i:i + k]
            self._used += k
            i += k
            while self._used - self._sent >= self._per_chunk:
                self._send(self._sent + self._per_chunk)
            if self._used == self._fill:
                self._send_partial()  # after a timed flush the chunks are not aligned
                self._buffers.put_after_queued(self._buf)
                self._buf = None

    def _send(self, stop: int) -> None:
        """Queue records ``_sent:stop`` of the current buffer as one state chunk."""
        assert self._buf is not None and self._pipeline is not None
        start, size = self._sent, self._layout.record_size
        raw = self._buf.view(np.uint8).reshape(-1, size)[start:stop]
        # the CRC here, while the records are in this core's cache, balances the two threads
        # (lz4 on the writer thread costs about as much as the encoding does here)
        self._pipeline.add_chunk(self._state_ch, raw, self._buf_t_ns[start:stop].copy(),
                                 self._offsets[:stop - start], crc32(raw))
        self._sent = stop

    def _send_partial(self) -> None:
        if self._buf is not None and self._used > self._sent:
            self._send(self._used)

    # -- finishing ------------------------------------------------------------------------
    def close(self) -> None:
        """Write the last partial chunks, the summary and the Footer; flush and fsync."""
        if self._closed:
            return
        if self._pipeline is None:
            self._closed = True
            raise self._fail("no samples written")
        try:
            if self._steps_hint is not None and self.steps != self._steps_hint:
                raise self._fail(f"{self.steps} steps written, {self._steps_hint} announced")
            self._send_partial()
            self._tf.write(force=True)
            for pending in self._scenes.values():
                pending.write(force=True)
        except BaseException:
            self.abort()
            raise
        self._closed = True
        try:
            self._pipeline.close(finish=True)
        except OSError as exc:
            raise self._fail(f"cannot write MCAP: {exc.strerror or exc}") from None
        finally:
            assert self._stream is not None
            self._stream.close()

    def flush(self) -> None:
        """Nothing to push: whole chunks go to the file as they fill (at :meth:`close`, the
        rest)."""

    def abort(self) -> None:
        """Stop without a summary: the file reads as an interrupted recording."""
        if self._closed:
            return
        self._closed = True
        if self._pipeline is not None:
            try:  # every sample written so far in whole chunks: all of them recoverable
                self._send_partial()
            except Exception:  # noqa: BLE001 - the caller's error is the one to report
                pass
            try:
                self._pipeline.close(finish=False)
            except Exception:  # noqa: BLE001 - the caller's error is the one to report
                pass
        if self._stream is not None:
            self._stream.close()

    def __enter__(self) -> McapStreamWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, *_: object) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def open_writer(path: Path | None, options: WriterOptions) -> McapStreamWriter:
    """The registry's writer factory for .mcap (:class:`~rotframes.formats.registry.Writer`).

    Parameters
    ----------
    path : Path
        The file.
    options : WriterOptions
        Steps, progress, the names of S and S'.

    Returns
    -------
    McapStreamWriter
    """
    if path is None:
        raise RecordError("an MCAP writer needs a file")
    return McapStreamWriter(path, steps=options.steps, progress=options.progress,
                            frames=options.frame_names)


def write_mcap(run: Run, path: str | Path, *, progress: Progress | None = None,
               chunk_size: int = 256 * 1024,
               frames: tuple[str, str] = (PARENT_FRAME, CHILD_FRAME)) -> None:
    """Write ``run`` to the MCAP file ``path`` (exactly that path; the caller renames).

    ``progress(done_steps, total_steps)`` is called after each encoded block.  Raises
    :class:`~rotframes.errors.RecordError` when the file cannot be written or t < 0.

    Parameters
    ----------
    run : Run
        The N samples.
    path : str or Path
        The output file.
    progress : callable, optional
        ``progress(done_steps, total_steps)``.
    chunk_size : int, optional
        Bytes per chunk, about.
    frames : tuple of str, optional
        Names of S and S' in /tf and the arrows.
    """
    path = Path(path)
    _check_times(run.t, path)
    with McapStreamWriter(path, steps=run.n, progress=progress, chunk_size=chunk_size,
                          frames=frames) as writer:
        writer.write(run)


__all__ = ["McapStreamWriter", "open_writer", "scene_indices", "scene_stride", "write_mcap"]
