"""An .rrd's chunks decoded by rerun in a child process, handed back as Arrow record batches.

On some corrupt chunks rerun-sdk 0.41's decoder thread panics and aborts the whole process
(arrow-ipc "offset of the new Buffer cannot exceed the existing length"), which must end
in a one-line error, not in a dead interpreter (and, in ``check``, its workers).  So rerun
never decodes a chunk in the reading process: a child (:data:`_SCAN`) opens the file with
rerun's reader (the Rust core of ``rerun.chunk.RrdReader``, :data:`DECODER`), answers each
query (``stream().filter(content=..., is_static=...)``) with the record batches of the
chunks it selects, as Arrow IPC through a pipe, and the reader takes them with pyarrow.
The child's decoding is the only one, and it overlaps the reader's (the pipe is the
bounded queue between the two cores: memory stays flat however long the file); why and
what it costs: docs/performance.md, "Reading".

A crash of the child, or a query it does not finish in :data:`SCAN_TIMEOUT_S` s, is a
:class:`FileFormatError`; an error rerun raises in the child is raised here as the
``RuntimeError`` it was (the reader turns it into its one-line message).
"""

from __future__ import annotations

import fcntl
import json
import os
import select
import struct
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyarrow as pa

from rotframes.errors import FileFormatError
from rotframes.formats.paths import readable

#: The .rrd stream framing of rerun-sdk 0.41 (re_log_encoding): a 12-byte file header
#: (magic, version, options), then messages of a 16-byte header (kind u64, payload length
#: u64) and the payload; kind 0 ends the stream and is followed by a 32-byte trailer that
#: locates the footer (the chunk manifest ``store()`` needs).
_RRD_MAGIC, _FILE_HEADER, _MESSAGE_HEADER = b"RRF2", 12, 16
#: Longest the child may take over one query (or to open the file).
SCAN_TIMEOUT_S = 600
_KIND_END, _KINDS = 0, (1, 2, 3)  # SetStoreInfo, ArrowMsg, BlueprintActivationCommand
#: The trailer: footer offset u64, footer length u64, CRC u32, b"RRF2FOOT", version u32.
_TRAILER, _TRAILER_MAGIC = 32, b"RRF2FOOT"
#: The pipe's capacity (Linux ``F_SETPIPE_SZ``): a few chunks in flight between the cores.
PIPE_BYTES = 1 << 20
_F_SETPIPE_SZ = 1031
#: Receive buffers kept for reuse (a streamed read holds a few chunks per entity at once).
POOL_BUFFERS = 64

#: What the child decodes with: ``"bindings"``, the Rust reader under ``rerun.chunk``
#: (``rerun_bindings.RrdReaderInternal``, imported without the rest of the SDK), or
#: ``"sdk"``, ``rerun.chunk.RrdReader`` itself (the reference the tests hold it to).
DECODER = "bindings"

#: Frames from the child: kind u8, path length u32, payload length u64, path, payload.
_FRAME = struct.Struct("<BIQ")
_OK, _CHUNK, _END, _ERROR = 0, 1, 2, 3

#: The child: open the file as the reader would (by the footer, or scanning a cut file),
#: then answer queries read from stdin, one JSON line each.
_SCAN = """
import json, os, struct, sys, warnings
warnings.simplefilter("ignore")
out = os.fdopen(1, "wb", buffering=0)
frame = struct.Struct("<BIQ")
def send(kind, path=b"", payload=b""):
    out.write(frame.pack(kind, len(path), len(payload)) + path)
    if len(payload):
        view = memoryview(payload)
        while len(view):
            view = view[out.write(view):]
def error(exc):
    msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    send(3, payload=msg.encode("utf-8", "replace"))
try:
    import pyarrow as pa
    try:
        if sys.argv[3] != "bindings":
            raise ImportError
        # rerun.chunk's RrdReader is a thin wrapper of these; importing them alone spares
        # the SDK's ~0.8 CPU s of imports (the same decoder: tests/formats/rrd/test_child.py)
        from rerun_bindings import RrdReaderInternal as RrdReader
    except ImportError:
        from rerun.chunk import RrdReader
    reader = RrdReader(sys.argv[1])
    chunks = reader.store() if sys.argv[2] == "store" else reader
except Exception as exc:
    error(exc)
    sys.exit(0)
send(0)
buf = memoryview(bytearray(0))
for line in sys.stdin:
    query = json.loads(line)
    if isinstance(query.get("content"), str):
        query["content"] = [query["content"]]
    try:
        for chunk in chunks.stream().filter(**query):
            rb = chunk.to_record_batch()
            mock = pa.MockOutputStream()
            with pa.ipc.new_stream(mock, rb.schema) as w:
                w.write_batch(rb)
            n = mock.size()
            if n > len(buf):  # one buffer, reused: its pages stay in memory
                buf = memoryview(bytearray(max(n, 2 * len(buf))))
            with pa.ipc.new_stream(pa.FixedSizeBufferWriter(pa.py_buffer(buf)), rb.schema) as w:
                w.write_batch(rb)
            send(1, chunk.entity_path.encode(), buf[:n])
        send(2)
    except Exception as exc:
        error(exc)
"""


def _fail(path: str, problem: str) -> FileFormatError:
    return FileFormatError(f"{path}: {problem}")


@dataclass(frozen=True)
class _Frames:
    """What the message framing says.

    ``end`` = the byte after the last whole message, ``ended`` = whether the stream has its end
    message, ``size`` = the file size.
    """

    end: int
    ended: bool
    size: int


def _scan_frames(path: str) -> _Frames:
    """Walk the message headers (not the payloads) of an .rrd file."""
    size = os.path.getsize(path)
    with open(path, "rb") as f:
        head = f.read(_FILE_HEADER)
        if len(head) < _FILE_HEADER or head[:4] != _RRD_MAGIC:
            raise _fail(path, "not a Rerun .rrd file")
        pos = _FILE_HEADER
        while pos + _MESSAGE_HEADER <= size:
            f.seek(pos)
            kind, length = struct.unpack("<QQ", f.read(_MESSAGE_HEADER))
            if kind == _KIND_END:
                whole = pos + _MESSAGE_HEADER + length + _TRAILER <= size
                if whole:
                    f.seek(size - 12)
                    whole = f.read(8) == _TRAILER_MAGIC
                return _Frames(pos, whole, size)
            if kind not in _KINDS:
                raise _fail(path, f"corrupt .rrd file (bad message header at byte {pos})")
            if pos + _MESSAGE_HEADER + length > size:
                break
            pos += _MESSAGE_HEADER + length
        return _Frames(pos, False, size)


def _copy_prefix(src: str, dst: str, end: int) -> None:
    """Copy bytes [0, end) of ``src`` to ``dst`` in 16 MiB pieces."""
    with open(src, "rb") as fin, open(dst, "wb") as fout:
        left = end
        while left:
            piece = fin.read(min(left, 16 << 20))
            fout.write(piece)
            left -= len(piece)


class Chunk:
    """One chunk as the child sent it: its entity path and its record batch (Arrow IPC)."""

    __slots__ = ("_payload", "entity_path")

    def __init__(self, entity_path: str, payload: np.ndarray) -> None:
        self.entity_path = entity_path
        self._payload = payload

    def to_record_batch(self) -> pa.RecordBatch:
        """The chunk's record batch (zero-copy over the bytes received)."""
        return pa.ipc.open_stream(pa.py_buffer(self._payload)).read_next_batch()


class _Child:
    """The child process and its pipes."""

    def __init__(self, path: str, source: str, how: str) -> None:
        self.path = path
        self.proc = subprocess.Popen([sys.executable, "-c", _SCAN, source, how, DECODER],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, bufsize=0)
        assert self.proc.stdout is not None
        self._out = self.proc.stdout
        try:
            fcntl.fcntl(self._out.fileno(), _F_SETPIPE_SZ, PIPE_BYTES)
        except OSError:
            pass
        self._deadline = 0.0
        self._pool: list[np.ndarray] = []

    def _buffer(self, n: int) -> np.ndarray:
        """``n`` bytes of a pooled buffer that nothing else references any more.

        The batches handed out view their frame's bytes (zero-copy); a buffer comes back to
        the pool when the last view of it is gone, so its pages stay faulted in.
        """
        for buf in self._pool:
            if buf.size >= n and sys.getrefcount(buf) <= 3:  # the pool, buf, the argument
                return buf[:n]
        buf = np.empty(max(n, 1 << 16), np.uint8)
        if len(self._pool) < POOL_BUFFERS:
            self._pool.append(buf)
        return buf[:n]

    def _read(self, n: int) -> np.ndarray:
        """Exactly ``n`` bytes from the child, within the deadline; a crash is an error."""
        buf = self._buffer(n) if n > 64 else np.empty(n, np.uint8)
        view, got = memoryview(buf), 0
        while got < n:
            left = self._deadline - time.monotonic()
            if left <= 0 or not select.select([self._out], [], [], left)[0]:
                self.close()
                raise _fail(self.path, f"corrupt .rrd file (rerun's reader did not finish "
                                       f"scanning it in {SCAN_TIMEOUT_S} s)")
            k = self._out.readinto(view[got:])
            if not k:
                self.close()
                raise _fail(self.path, "corrupt .rrd file (rerun's reader crashed scanning it)")
            got += k
        return buf

    def frame(self) -> tuple[int, str, np.ndarray]:
        """The next frame: (kind, path, payload)."""
        kind, plen, n = _FRAME.unpack(self._read(_FRAME.size).tobytes())
        path = self._read(plen).tobytes().decode() if plen else ""
        return kind, path, self._read(n) if n else np.empty(0, np.uint8)

    def start(self) -> None:
        """Wait for the child to have opened the file; rerun's error is a RuntimeError."""
        self._deadline = time.monotonic() + SCAN_TIMEOUT_S
        kind, _, payload = self.frame()
        if kind == _ERROR:
            raise RuntimeError(payload.tobytes().decode("utf-8", "replace"))

    def query(self, **query: Any) -> Iterator[Chunk]:
        """The chunks ``stream().filter(**query)`` selects, as the child decoded them."""
        assert self.proc.stdin is not None
        try:
            self.proc.stdin.write((json.dumps(query) + "\n").encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            self.close()
            raise _fail(self.path, "corrupt .rrd file (rerun's reader crashed scanning it)"
                        ) from None
        self._deadline = time.monotonic() + SCAN_TIMEOUT_S
        done = False
        try:
            while True:
                kind, path, payload = self.frame()
                if kind == _END:
                    done = True
                    return
                if kind == _ERROR:
                    done = True
                    raise RuntimeError(payload.tobytes().decode("utf-8", "replace"))
                yield Chunk(path, payload)
        finally:
            if not done:  # abandoned mid-answer: the pipe is out of step, end the child
                self.close()

    def close(self) -> None:
        """End the child (at once: nothing it holds is needed any more)."""
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()
        for pipe in (self.proc.stdin, self.proc.stdout):
            if pipe is not None:
                pipe.close()


class _Stream:
    """``stream()``: what ``filter`` selects, decoded by the child."""

    def __init__(self, child: _Child) -> None:
        self._child = child

    def filter(self, *, content: str | list[str], is_static: bool | None = None
               ) -> Iterator[Chunk]:
        """The chunks of ``content`` (entity path expressions), static or not if given."""
        query: dict[str, Any] = {"content": content}
        if is_static is not None:
            query["is_static"] = is_static
        return self._child.query(**query)


class Source:
    """An .rrd opened for reading chunks, also when the recorder was killed mid-write.

    A whole file is read through its footer (``RrdReader(path).store()``).  rerun's reader
    refuses a file that ends inside a message ("exceeds file size"), so for a cut file the
    whole messages before the cut are copied to a temporary file, which rerun then scans
    message by message (``RrdReader(copy).stream()``, its path for files without a footer).
    ``cut`` says why the file is short, or is "" for a whole stream.  Every chunk is decoded
    by the child (see the module doc); close the source (``with``) to end it.
    """

    def __init__(self, path: str) -> None:
        readable(path, "an .rrd file")
        self.path = path
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self._child: _Child | None = None
        frames = _scan_frames(path)
        source = path
        self.cut = ""
        if not frames.ended:
            if frames.end < frames.size:
                self.cut = f"file ends inside a message after byte {frames.end}"
                self._tmp = tempfile.TemporaryDirectory(prefix="rotframes-rrd-")
                source = os.path.join(self._tmp.name, "prefix.rrd")
                _copy_prefix(path, source, frames.end)
            else:
                self.cut = "the stream has no end (the recorder was stopped)"
        try:
            self._child = _Child(path, source, "store" if frames.ended else "stream")
            self._child.start()
        except RuntimeError as exc:
            self.close()
            msg = str(exc)
            if "Not an RRD file" in msg or "FourCC" in msg:
                raise _fail(path, "not a Rerun .rrd file") from None
            if "No recording store" in msg:
                raise _fail(path, "truncated .rrd file (no recording in it)") from None
            raise _fail(path, f"unreadable .rrd file: {msg}") from None
        except BaseException:
            self.close()
            raise

    def stream(self) -> _Stream:
        """A lazy stream of every chunk (``filter`` it)."""
        assert self._child is not None
        return _Stream(self._child)

    def survives(self, content: list[str]) -> None:
        """Let the child decode ``content`` (discarded): a crash is the FileFormatError."""
        if self._child is None or self._child.proc.poll() is not None:
            return
        try:
            for _ in self._child.query(content=content, is_static=False):
                pass
        except RuntimeError:  # rerun's own error: not a crash
            pass

    def close(self) -> None:
        if self._child is not None:
            self._child.close()
            self._child = None
        if self._tmp is not None:
            self._tmp.cleanup()
            self._tmp = None

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *_: object) -> None:
        self.close()


__all__ = ["DECODER", "PIPE_BYTES", "SCAN_TIMEOUT_S", "Chunk", "Source"]
