"""One sequential pass over any MCAP file, delivering its messages a chunk at a time.

Read record by record from the start (no summary needed; a truncated file is an error at the
byte where it stops), every Chunk decompressed (zstd, lz4 or none) and CRC-checked, the data
section CRC too.  Each chunk is a :class:`Batch` of where its payloads lie, for numpy
(``cdr_layout``) or a library decoder.  Not ``mcap.reader``: too slow (docs/performance.md).
"""

from __future__ import annotations

import os
import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from io import BytesIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Header, Metadata, Schema

from rotframes.errors import FileFormatError

MAGIC = b"\x89MCAP0\r\n"
OP_HEADER, OP_FOOTER, OP_SCHEMA, OP_CHANNEL, OP_MESSAGE = 0x01, 0x02, 0x03, 0x04, 0x05
OP_CHUNK, OP_METADATA, OP_DATA_END = 0x06, 0x0C, 0x0F
#: Largest decompressed chunk accepted (a corrupt size field must not allocate the machine).
MAX_CHUNK = 1 << 30
#: Top-level (unchunked) messages delivered together.
LOOSE_BATCH = 4096

_REC = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed_size, uncompressed_crc


@dataclass
class Batch:
    """Messages of one chunk (or a run of top-level messages), in file order.

    Attributes
    ----------
    buf : the decompressed records (bytes).
    channel : (M,) int64 channel id of each message.
    start : (M,) int64 offset of each payload in ``buf``.
    length : (M,) int64 payload length, bytes.
    log_time : (M,) int64 log time, ns (used only for messages without a header stamp).
    """

    buf: bytes
    channel: np.ndarray
    start: np.ndarray
    length: np.ndarray
    log_time: np.ndarray

    def payload(self, i: int) -> bytes:
        """The payload of message ``i`` (a copy)."""
        s = int(self.start[i])
        return self.buf[s:s + int(self.length[i])]


@dataclass
class McapContents:
    """What the pass saw besides the messages."""

    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata_names: list[str] = field(default_factory=list)
    n_messages: int = 0


def _parse(cls: type, body: bytes | memoryview):  # noqa: ANN202 - an mcap record
    return cls.read(ReadDataStream(BytesIO(bytes(body))))


def _decompress(path: str, at: int, compression: str, data: memoryview, size: int) -> bytes:
    if size > MAX_CHUNK:
        raise FileFormatError(f"{path}: corrupt MCAP: chunk at byte {at} claims {size} bytes")
    try:
        if compression == "":
            out = bytes(data)
        elif compression == "zstd":
            import zstandard

            out = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        elif compression == "lz4":
            import lz4.frame

            out = lz4.frame.decompress(data)
        else:
            raise FileFormatError(
                f"{path}: MCAP chunk at byte {at} uses unknown compression {compression!r}")
    except FileFormatError:
        raise
    except Exception as exc:  # noqa: BLE001 - any decompressor failure is a corrupt chunk
        raise FileFormatError(
            f"{path}: corrupt MCAP: chunk at byte {at} does not decompress ({exc})") from None
    if len(out) != size:
        raise FileFormatError(
            f"{path}: corrupt MCAP: chunk at byte {at} holds {len(out)} bytes, not {size}")
    return out


def _walk_chunk(path: str, at: int, buf: bytes, contents: McapContents) -> Batch:
    """Index the records of one decompressed chunk (schemas and channels are kept)."""
    unpack, unmsg = _REC.unpack_from, _MSG.unpack_from
    n = len(buf)
    chans: list[int] = []
    starts: list[int] = []
    ends: list[int] = []
    logs: list[int] = []
    off = 0
    while off < n:
        if off + 9 > n:
            raise FileFormatError(f"{path}: corrupt MCAP: chunk at byte {at} ends mid-record")
        op, ln = unpack(buf, off)
        body = off + 9
        end = body + ln
        if end > n:
            raise FileFormatError(f"{path}: corrupt MCAP: chunk at byte {at} ends mid-record")
        if op == OP_MESSAGE:
            if ln < 22:
                raise FileFormatError(f"{path}: corrupt MCAP: short message in chunk at {at}")
            ch, _seq, lt, _pt = unmsg(buf, body)
            chans.append(ch)
            starts.append(body + 22)
            ends.append(end)
            logs.append(lt)
        elif op == OP_SCHEMA:
            s = _parse(Schema, buf[body:end])
            contents.schemas[s.id] = s
        elif op == OP_CHANNEL:
            c = _parse(Channel, buf[body:end])
            contents.channels[c.id] = c
        off = end
    start = np.array(starts, dtype=np.int64)
    return Batch(buf, np.array(chans, dtype=np.int64), start,
                 np.array(ends, dtype=np.int64) - start, np.array(logs, dtype=np.int64))


def _loose_batch(msgs: list[tuple[int, int, bytes]]) -> Batch:
    """A Batch of top-level Message records (channel, log_time, payload)."""
    lengths = np.array([len(m[2]) for m in msgs], dtype=np.int64)
    start = np.zeros(len(msgs), dtype=np.int64)
    np.cumsum(lengths[:-1], out=start[1:])
    return Batch(b"".join(m[2] for m in msgs), np.array([m[0] for m in msgs], dtype=np.int64),
                 start, lengths, np.array([m[1] for m in msgs], dtype=np.int64))


def scan_mcap(path: str | os.PathLike[str], on_batch: Callable[[Batch, McapContents], None],
              ) -> McapContents:
    """Read ``path`` once, calling ``on_batch(batch, contents)`` for each chunk's messages.

    ``contents`` holds every schema and channel seen so far (a channel always precedes its
    messages).  Raises :class:`FileFormatError` on anything that is not a complete, intact
    MCAP file: wrong magic, truncation, a record longer than the file, a chunk that does
    not decompress or whose CRC differs, a data-section CRC mismatch.

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    on_batch : callable
        ``on_batch(batch, contents)``, once per chunk, in file order.

    Returns
    -------
    McapContents
        Every schema and channel of the file.
    """
    path = os.fspath(path)
    contents = McapContents()
    try:
        f = open(path, "rb")  # noqa: SIM115 - closed below
    except OSError as exc:
        raise FileFormatError(f"{path}: cannot open ({exc.strerror})") from None
    with f:
        size = os.fstat(f.fileno()).st_size
        if f.read(8) != MAGIC:
            raise FileFormatError(f"{path}: not an MCAP file (no MCAP magic)")
        crc = zlib.crc32(MAGIC)
        pos = 8
        loose: list[tuple[int, int, bytes]] = []

        def flush() -> None:
            if loose:
                batch = _loose_batch(loose)
                contents.n_messages += len(loose)
                loose.clear()
                on_batch(batch, contents)

        while True:
            head = f.read(9)
            if len(head) < 9:
                raise FileFormatError(
                    f"{path}: truncated MCAP: ends at byte {size} inside the data section "
                    f"(no footer)")
            op, ln = _REC.unpack(head)
            if ln > size - pos - 9:
                raise FileFormatError(
                    f"{path}: truncated or corrupt MCAP: record at byte {pos} claims {ln} "
                    f"bytes, the file has {size - pos - 9} left")
            body = f.read(ln)
            if op == OP_DATA_END:
                (want,) = struct.unpack_from("<I", body, 0)
                if want and want != crc:
                    raise FileFormatError(f"{path}: corrupt MCAP: data section CRC mismatch")
            crc = zlib.crc32(body, zlib.crc32(head, crc))
            at, pos = pos, pos + 9 + ln
            if op == OP_MESSAGE:
                ch, _seq, lt, _pt = _MSG.unpack_from(body, 0)
                loose.append((ch, lt, body[22:]))
                if len(loose) >= LOOSE_BATCH:
                    flush()
                continue
            flush()
            if op == OP_CHUNK:
                mv = memoryview(body)
                _s, _e, usize, ucrc = _CHUNK.unpack_from(mv, 0)
                (clen,) = struct.unpack_from("<I", mv, 28)
                compression = bytes(mv[32:32 + clen]).decode("utf-8", "replace")
                (rlen,) = struct.unpack_from("<Q", mv, 32 + clen)
                data = mv[40 + clen:40 + clen + rlen]
                if len(data) != rlen:
                    raise FileFormatError(f"{path}: corrupt MCAP: chunk at byte {at} is short")
                buf = _decompress(path, at, compression, data, usize)
                if ucrc and zlib.crc32(buf) != ucrc:
                    raise FileFormatError(f"{path}: corrupt MCAP: chunk at byte {at} CRC mismatch")
                batch = _walk_chunk(path, at, buf, contents)
                contents.n_messages += len(batch.start)
                if len(batch.start):
                    on_batch(batch, contents)
            elif op == OP_HEADER:
                h = _parse(Header, body)
                contents.profile, contents.library = h.profile, h.library
            elif op == OP_SCHEMA:
                s = _parse(Schema, body)
                contents.schemas[s.id] = s
            elif op == OP_CHANNEL:
                c = _parse(Channel, body)
                contents.channels[c.id] = c
            elif op == OP_METADATA:
                contents.metadata_names.append(_parse(Metadata, body).name)
            elif op == OP_FOOTER:
                if f.read(8) != MAGIC:
                    raise FileFormatError(f"{path}: truncated MCAP: no closing magic")
                return contents
