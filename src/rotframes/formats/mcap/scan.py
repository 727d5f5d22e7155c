"""Fast path for reading rotframes' own MCAP files: one sequential pass, chunks as arrays.

Every Chunk, DataEnd and Footer CRC is checked, so a flipped byte is an error, not a wrong
value; a /rotframes/state chunk is viewed as a numpy structured array
(:class:`~rotframes.formats.mcap.layout.StateLayout`) once its constant bytes are checked.
Anything else raises :class:`NotFastLayoutError` and the caller uses the official decoder.
"""

from __future__ import annotations

import json
import queue
import struct
import threading
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, BinaryIO, TypeVar

import numpy as np

from rotframes.errors import FileFormatError
from rotframes.formats.mcap.layout import (
    METADATA_NAME,
    STATE_SCHEMA_NAME,
    STATE_TOPIC,
    Opcode,
    StateLayout,
    state_layout,
)
from rotframes.formats.mcap.records import RecordWalk, UnsupportedCodecError, string, string_map
from rotframes.schemas import NAMES, SCHEMA_VERSION
from rotframes.schemas.integrity import CRC_KEY, metadata_problem

#: Keys of the ``rotframes`` Metadata record (a log without ``crc32`` holds only these).
METADATA_KEYS = ("schema_version", "rotframes_version", "meta", "vectors", "scalars", "steps",
                 "state_topic", "frames", "view_coordinates", "view_sizes", CRC_KEY)
#: Decompressed chunks the reading thread may hold ahead of the consumer (bounded memory).
PREFETCH_DEPTH = 8

T = TypeVar("T")
_DONE = object()


def prefetched(items: Iterator[T], depth: int) -> Iterator[T]:
    """Iterate ``items`` on a worker thread, at most ``depth`` ahead of the caller.

    An exception raised by ``items`` is re-raised here at the point where it happened in
    the sequence; when the caller stops early (break, error, close) the worker is told to
    stop and joined before this generator returns, so the stream it reads can be closed.

    Parameters
    ----------
    items : iterator
        The sequence to run ahead.
    depth : int
        Items at most ahead of the caller.

    Yields
    ------
    object
        The items, in order.
    """
    q: queue.Queue[Any] = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def put(item: Any) -> bool:
        while not stop.is_set():
            try:
                q.put(item, timeout=0.1)
                return True
            except queue.Full:
                continue
        return False

    def work() -> None:
        try:
            for item in items:
                if not put((True, item)):
                    return
            put((False, _DONE))
        except BaseException as exc:  # re-raised in the caller
            put((False, exc))

    worker = threading.Thread(target=work, name="mcap-read", daemon=True)
    worker.start()
    try:
        while True:
            ok, item = q.get()
            if ok:
                yield item
            elif item is _DONE:
                return
            else:
                raise item
    finally:
        stop.set()
        worker.join()


class _ConstantBytes:
    """The layout's constant bytes checked over whole chunks, 8 bytes at a time.

    ``(chunk ^ template) & mask == 0`` over 64-bit words, the template and mask tiled once
    per chunk length (all chunks but the last have the same): three numpy passes, not a
    gather of the constant bytes of each record (docs/performance.md).
    """

    def __init__(self, layout: StateLayout) -> None:
        self.layout, self.size = layout, layout.record_size
        self._tiles: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def _tiled(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """Template and mask of ``n`` records, as uint64 words (zero-padded)."""
        have = self._tiles.get(n)
        if have is None:
            words = -(-n * self.size // 8)
            tmpl, mask = np.zeros(8 * words, np.uint8), np.zeros(8 * words, np.uint8)
            tmpl[:n * self.size] = np.tile(self.layout.template, n)
            mask[:n * self.size] = np.tile(self.layout.constant.astype(np.uint8) * 255, n)
            if len(self._tiles) > 4:
                self._tiles.clear()
            have = self._tiles[n] = (tmpl.view(np.uint64), mask.view(np.uint64))
        return have

    def match(self, raw: np.ndarray) -> bool:
        """Whether the (n * record_size,) uint8 records carry the layout's constant bytes."""
        n = len(raw) // self.size
        tmpl, mask = self._tiled(n)
        full = len(raw) // 8
        words = raw[:8 * full].view(np.uint64)
        diff = np.bitwise_xor(words, tmpl[:full])
        np.bitwise_and(diff, mask[:full], out=diff)
        if diff.any():
            return False
        tail = raw[8 * full:]
        return not ((tail ^ tmpl.view(np.uint8)[8 * full:len(raw)])
                    & mask.view(np.uint8)[8 * full:len(raw)]).any()


class NotFastLayoutError(Exception):
    """The file is valid so far but not in the layout the fast path reads."""


@dataclass
class ScanState:
    """What the pass has learned: metadata, layout, and how the file ended."""

    path: Path
    meta: dict = field(default_factory=dict)
    expected_steps: int | None = None
    layout: StateLayout | None = None
    complete: bool = False
    ended: str = ""
    steps: int = 0
    chunks: int = 0


class FastScan:
    """One sequential pass over ``path``; iterate :meth:`blocks` for state record arrays."""

    def __init__(self, path: Path, stream: BinaryIO | None) -> None:
        self.state = ScanState(path)
        self._f = stream
        self._walk = RecordWalk(path, stream)
        self._schemas: dict[int, str] = {}
        self._channels: dict[int, tuple[str, int, dict[str, str]]] = {}
        self._state_channel: int | None = None
        self._rot_meta: dict[str, str] | None = None
        self._last_log_time = 0

    def _fail(self, problem: str) -> FileFormatError:
        return FileFormatError(f"{self.state.path}: {problem}")

    def _decompress(self, body: bytes, offset: int) -> bytes:
        """A chunk's records (:meth:`RecordWalk.decompress`); zstd is left to the library."""
        try:
            return self._walk.decompress(body, offset, codecs=("", "lz4"))
        except UnsupportedCodecError as exc:
            raise NotFastLayoutError(f"compression {exc.args[0]!r}") from None

    def _on_record(self, opcode: int, body: bytes) -> None:
        if opcode == Opcode.SCHEMA:
            (sid,) = struct.unpack_from("<H", body, 0)
            self._schemas[sid], _ = string(body, 2)
        elif opcode == Opcode.CHANNEL:
            cid, sid = struct.unpack_from("<HH", body, 0)
            topic, pos = string(body, 4)
            _encoding, pos = string(body, pos)
            meta, _ = string_map(body, pos)
            self._channels[cid] = (topic, sid, meta)
            if topic == STATE_TOPIC:
                if self._schemas.get(sid) != STATE_SCHEMA_NAME:
                    raise NotFastLayoutError("state channel schema")
                self._state_channel = cid
        elif opcode == Opcode.METADATA:
            name, pos = string(body, 0)
            if name == METADATA_NAME:
                self._rot_meta, _ = string_map(body, pos)

    def _make_layout(self) -> StateLayout:
        if self._rot_meta is None or self._state_channel is None:
            raise NotFastLayoutError("no rotframes metadata before the first chunk")
        md = self._rot_meta
        problem = metadata_problem(md, METADATA_KEYS)
        if problem:
            raise self._fail(f"Metadata 'rotframes': {problem}")
        version = md.get("schema_version", "?")
        if version != str(SCHEMA_VERSION):
            raise self._fail(f"unknown schema version {version} (this rotframes reads "
                             f"{SCHEMA_VERSION})")
        try:
            self.state.meta = json.loads(md["meta"])
            names = tuple(json.loads(md["vectors"]))
            scalars = tuple(json.loads(md["scalars"]))
            # a streamed recording of unknown length has no "steps"
            self.state.expected_steps = int(md["steps"]) if "steps" in md else None
        except (KeyError, ValueError) as exc:
            raise self._fail(f"Metadata 'rotframes' malformed ({str(exc)[:80]})") from None
        if self.state.expected_steps is not None and self.state.expected_steps < 0:
            raise self._fail("Metadata 'rotframes' malformed (negative steps)")
        unknown = [n for n in names if n not in NAMES]
        if unknown:
            raise self._fail(f"unknown quantities {unknown} in Metadata 'rotframes'")
        return state_layout(names, scalars, self._state_channel)

    def _is_state(self, data: bytes, offset: int) -> bool:
        """Whether a chunk holds /rotframes/state records (whole ones).

        Else another channel's messages; anything else is not the fast layout.
        """
        if len(data) < 11:
            return False
        (cid,) = struct.unpack_from("<H", data, 9)
        if cid != self._state_channel:
            if cid not in self._channels:
                raise NotFastLayoutError(f"chunk at byte {offset}: unknown channel {cid}")
            return False
        layout = self.state.layout
        assert layout is not None
        if len(data) % layout.record_size:
            raise NotFastLayoutError(f"chunk at byte {offset}: not whole fixed-size records")
        return True

    def chunks(self) -> Iterator[bytes]:
        """Decompressed, CRC-checked /rotframes/state chunks in file order.

        Decompressed, CRC-checked /rotframes/state chunks in file order (the whole sequential
        pass: records, CRCs, summary); sets ``state.layout`` before the first.
        """
        try:
            for opcode, body, offset in self._walk.records():
                if opcode == Opcode.CHUNK:
                    if self.state.layout is None:
                        self.state.layout = self._make_layout()
                    data = self._decompress(body, offset)
                    self.state.chunks += 1
                    if self._is_state(data, offset):
                        yield data
                elif opcode == Opcode.MESSAGE:
                    raise NotFastLayoutError("message outside chunks")
                else:
                    self._on_record(opcode, body)
        except (struct.error, UnicodeDecodeError) as exc:
            raise self._fail(f"malformed record ({exc})") from None
        self.state.complete, self.state.ended = self._walk.complete, self._walk.ended
        if self.state.layout is None:
            if self._state_channel is None and self._rot_meta is None:
                raise NotFastLayoutError("no state channel")
            self.state.layout = self._make_layout()

    def _checked(self) -> Iterator[np.ndarray]:
        """On the reading thread: :meth:`chunks` as uint8 arrays, their constant bytes checked.

        A chunk whose bytes differ from the layout raises :class:`NotFastLayoutError` here, in
        sequence, after the chunks before it.
        """
        constant: _ConstantBytes | None = None
        records = 0
        for data in self.chunks():
            raw = np.frombuffer(data, np.uint8)
            if constant is None:
                assert self.state.layout is not None
                constant = _ConstantBytes(self.state.layout)
            if not constant.match(raw):
                raise NotFastLayoutError(f"chunk near step {records}: bytes differ from "
                                         "the layout")
            records += len(data) // constant.size
            yield raw

    def blocks(self) -> Iterator[np.ndarray]:
        """Structured arrays of consecutive /rotframes/state records (see the module doc).

        A bounded pipeline over the two cores: the sequential pass (:meth:`chunks`: reads,
        CRCs, lz4) and the check of each chunk's constant bytes run on a worker thread
        (the reads, CRCs, lz4 and numpy's loops release the GIL), at most
        :data:`PREFETCH_DEPTH` chunks ahead, while the caller checks the step sequence and
        copies the previous chunk's values out.  A block is one chunk's records, viewing
        its decompressed bytes (read-only), straight from the decompressor: the caller's
        copy is the only one.

        Yields
        ------
        (n,) structured ndarray
            Consecutive state records, read-only.
        """
        chunks = prefetched(self._checked(), PREFETCH_DEPTH)
        try:  # the reading thread stops (and lets go of the stream) however this ends
            for raw in chunks:
                yield self._emit(raw)
        finally:
            chunks.close()

    def _emit(self, raw: np.ndarray) -> np.ndarray:
        """View a group's records (layout checked by the reader) and check their step sequence,
        log times and schema version."""
        layout = self.state.layout
        assert layout is not None
        rec = raw.view(layout.dtype)
        steps = rec["step"]
        first = self.state.steps
        if steps[0] != first or steps[-1] != first + len(rec) - 1 or (
                len(rec) > 1 and (np.diff(steps) != 1).any()):
            expected = np.arange(first, first + len(rec), dtype=np.uint64)
            i = int(np.flatnonzero(steps != expected)[0])
            raise self._fail(f"state messages out of order at step {int(steps[i])} "
                             f"(expected {int(expected[i])})")
        expected_steps = self.state.expected_steps
        if expected_steps is not None and first + len(rec) > expected_steps:
            raise self._fail(f"more state messages than the {expected_steps} steps the "
                             "metadata announces")
        log_time = rec["log_time"]
        if log_time[0] < self._last_log_time or (log_time[1:] < log_time[:-1]).any():
            back = np.flatnonzero(np.diff(np.r_[np.uint64(self._last_log_time), log_time])
                                  .view(np.int64) < 0)
            raise self._fail(f"log_time decreases at step {first + int(back[0])}")
        self._last_log_time = int(log_time[-1])
        version = rec["schema_version"]
        if (version != SCHEMA_VERSION).any():
            bad = int(version[version != SCHEMA_VERSION][0])
            raise self._fail(f"unknown schema version {bad} in a state message")
        self.state.steps += len(rec)
        return rec

def chunk_data(path: Path, compression: str, data: bytes, size: int) -> bytes:
    """The records of a Chunk, decompressed into at most its declared ``size``.

    As the mcap library's ``Chunk`` record gives them (the library's own ``breakup_chunk``
    decompresses without a bound); :class:`FileFormatError` when they do not fit.

    Parameters
    ----------
    path : Path
        The file, for the message.
    compression : str
        ``""``, ``"lz4"`` or ``"zstd"``.
    data : bytes
        The compressed records.
    size : int
        Their declared uncompressed size, bytes.

    Returns
    -------
    bytes
    """
    body = struct.pack("<QQQI", 0, 0, size, 0) + struct.pack("<I", len(compression)) + \
        compression.encode() + struct.pack("<Q", len(data)) + data
    return RecordWalk(path, None).decompress(body, 0)


def validate_file(path: Path, stream: BinaryIO) -> ScanState:
    """Validate every record of an MCAP file for the generic path, before the library reads it.

    Every chunk decompressed into at most its declared size (the library
    would decompress without a bound) and CRC-checked, the data section CRC in DataEnd and
    the summary CRC checked.  Returns a state whose ``complete`` says whether the file has
    its summary and ``ended`` how a cut file ends; raises :class:`FileFormatError`.

    Parameters
    ----------
    path : Path
        The file, for the message.
    stream : BinaryIO
        It, open at its start.

    Returns
    -------
    ScanState
    """
    walk = RecordWalk(path, stream)
    for opcode, body, offset in walk.records():
        if opcode == Opcode.CHUNK:
            walk.decompress(body, offset)
    return ScanState(path, complete=walk.complete, ended=walk.ended)


__all__ = ["FastScan", "NotFastLayoutError", "ScanState", "chunk_data", "validate_file"]
