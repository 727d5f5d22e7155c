"""The one walk over an MCAP file's records, for every reader of MCAP (native and foreign).

Read record by record from the start (no summary needed), with one policy for all:

- the data-section CRC (DataEnd), every Chunk CRC and the summary CRC (Footer) are checked;
- a record is never allocated beyond what the file still holds;
- a Chunk is decompressed into at most its declared uncompressed size, whatever the codec
  (lz4 bounded by ``max_length``, zstd read through a stream to at most that size: a zstd
  frame's own content size is never trusted), and a declared size more than
  :data:`MAX_RATIO` times the compressed bytes is refused before anything is allocated;
- a file that ends inside a record (a killed recorder) ends the walk there: the records
  before it are the prefix, :attr:`RecordWalk.ended` says where the file stopped, and
  :attr:`RecordWalk.complete` stays False.

:func:`index_chunk` lists the messages of one decompressed chunk (channel, payload offsets,
log times) as numpy arrays; :func:`read_summary` reads the summary section (channels,
schemas, Statistics) without the data section.
"""

from __future__ import annotations

import io
import os
import struct
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO

import numpy as np

from rotframes.errors import FileFormatError
from rotframes.formats.mcap.layout import MCAP0_MAGIC, Opcode

try:  # zlib-ng's CRC-32 (carry-less multiply): the same checksum as zlib's, ~10x faster
    from zlib_ng.zlib_ng import crc32
except ImportError:  # pragma: no cover - a platform without its wheel
    from zlib import crc32

#: Largest uncompressed / compressed size of a chunk: lz4 reaches ~255 on constant bytes,
#: zstd more; a chunk declaring more (beyond :data:`RATIO_SLACK` bytes) is corrupt, refused
#: before anything is allocated, so the bytes decompressed stay within ~1024x the file's size.
MAX_RATIO = 1024
#: Bytes any compressed chunk may declare whatever its ratio (a tiny chunk of few records).
RATIO_SLACK = 4096
#: The codecs MCAP names (``""`` is uncompressed).
CODECS = ("", "lz4", "zstd")

_HEAD = struct.Struct("<BQ")
_MSG = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time
_CHUNK = struct.Struct("<QQQI")  # start, end, uncompressed_size, uncompressed_crc
#: A Message record's bytes before its payload: opcode, length, then the fields of _MSG.
MESSAGE_OVERHEAD = 9 + _MSG.size


class TruncatedError(Exception):
    """The file ends inside a record (internal to the walk)."""


class UnsupportedCodecError(Exception):
    """A chunk in a codec MCAP names but the caller did not accept (``codecs=``)."""


def string(buf: bytes | memoryview, pos: int) -> tuple[str, int]:
    """An MCAP string (u32 length, UTF-8) at ``pos`` and the offset after it."""
    (n,) = struct.unpack_from("<I", buf, pos)
    if pos + 4 + n > len(buf):
        raise struct.error("string runs past its record")
    return bytes(buf[pos + 4:pos + 4 + n]).decode("utf-8"), pos + 4 + n


def string_map(buf: bytes | memoryview, pos: int) -> tuple[dict[str, str], int]:
    """An MCAP map<string, string> at ``pos`` and the offset after it."""
    (size,) = struct.unpack_from("<I", buf, pos)
    end, pos, out = pos + 4 + size, pos + 4, {}
    if end > len(buf):
        raise struct.error("map runs past its record")
    while pos < end:
        key, pos = string(buf, pos)
        out[key], pos = string(buf, pos)
    return out, pos


@dataclass
class ChannelInfo:
    """A Channel record: id, topic, encoding, schema id and metadata."""

    id: int
    topic: str
    message_encoding: str
    schema_id: int
    metadata: dict[str, str] = field(default_factory=dict)


@dataclass
class SchemaInfo:
    """A Schema record: id, name, encoding and data."""

    id: int
    name: str
    encoding: str
    data: bytes


def parse_channel(body: bytes | memoryview) -> ChannelInfo:
    """A Channel record's body."""
    cid, sid = struct.unpack_from("<HH", body, 0)
    topic, pos = string(body, 4)
    encoding, pos = string(body, pos)
    meta, _ = string_map(body, pos)
    return ChannelInfo(cid, topic, encoding, sid, meta)


def parse_schema(body: bytes | memoryview) -> SchemaInfo:
    """A Schema record's body."""
    (sid,) = struct.unpack_from("<H", body, 0)
    name, pos = string(body, 2)
    encoding, pos = string(body, pos)
    (n,) = struct.unpack_from("<I", body, pos)
    if pos + 4 + n > len(body):
        raise struct.error("schema data run past its record")
    return SchemaInfo(sid, name, encoding, bytes(body[pos + 4:pos + 4 + n]))


class RecordWalk:
    """One sequential pass over an MCAP stream's records (the module's policy).

    Parameters
    ----------
    path : Path
        The file, for messages.
    stream : BinaryIO
        It, open at its start.

    Attributes
    ----------
    complete : bool
        After :meth:`records` is exhausted: DataEnd, the summary and the Footer were read
        and their CRCs hold.
    ended : str
        How a file that is not complete ends ("" while the walk goes on or when complete).
    pos : int
        Bytes read so far.
    """

    def __init__(self, path: Path, stream: BinaryIO | None) -> None:
        self.path = path
        self._f = stream
        self.size = os.fstat(stream.fileno()).st_size if stream is not None else 0
        self.crc = 0
        self.pos = 0
        self.complete = False
        self.ended = ""

    def fail(self, problem: str) -> FileFormatError:
        """A one-line error naming the file."""
        return FileFormatError(f"{self.path}: {problem}")

    def _read(self, n: int) -> bytes:
        assert self._f is not None
        data = self._f.read(n)
        if len(data) < n:
            raise TruncatedError
        self.crc = crc32(data, self.crc)
        self.pos += n
        return data

    def records(self) -> Iterator[tuple[int, bytes, int]]:
        """(opcode, body, offset) of every data-section record up to and including DataEnd.

        Then the summary and Footer are checked (:attr:`complete`).  A file cut inside a
        record ends the iteration there with :attr:`ended` set; a wrong magic, a CRC that
        differs or a malformed summary raise :class:`FileFormatError`.

        Yields
        ------
        tuple of (int, bytes, int)
            The opcode, the record's body and the byte offset of the record.
        """
        assert self._f is not None
        if self._f.read(8) != MCAP0_MAGIC:
            raise self.fail("not an MCAP file (bad magic)")
        self.crc, self.pos = crc32(MCAP0_MAGIC), 8
        try:
            while True:
                offset = self.pos
                crc_before = self.crc
                head = self._read(9)
                opcode, length = _HEAD.unpack(head)
                if length > self.size - self.pos:  # never allocate more than the file holds
                    raise TruncatedError
                body = self._read(length)
                if opcode == Opcode.DATA_END:
                    if len(body) < 4:
                        raise self.fail("malformed DataEnd record")
                    (crc,) = struct.unpack_from("<I", body, 0)
                    if crc and crc != crc_before:
                        raise self.fail("data section CRC mismatch (corrupt file)")
                    yield opcode, body, offset
                    break
                yield opcode, body, offset
        except TruncatedError:
            self.ended = f"file ends inside a record after byte {self.pos}"
            return
        self._check_summary()

    def _check_summary(self) -> None:
        """After DataEnd: the summary and Footer, CRC-checked; sets :attr:`complete`."""
        assert self._f is not None
        summary_start = self.pos
        rest = self._f.read()
        footer_at = len(rest) - 8 - 29
        if footer_at < 0 or rest[-8:] != MCAP0_MAGIC or rest[footer_at] != Opcode.FOOTER:
            self.ended = "the summary is missing or cut short"
            return
        s_start, _s_off, s_crc = struct.unpack_from("<QQI", rest, footer_at + 9)
        if s_crc:
            crc = crc32(rest[:footer_at]) if s_start else 0
            crc = crc32(rest[footer_at:footer_at + 9 + 16], crc)
            if crc != s_crc or (s_start and s_start != summary_start):
                raise self.fail("summary CRC mismatch (corrupt file)")
        self.complete = True

    def decompress(self, body: bytes | memoryview, offset: int,
                   codecs: tuple[str, ...] = CODECS) -> bytes:
        """A Chunk record's records, decompressed into at most the declared size, CRC-checked.

        Parameters
        ----------
        body : bytes
            The Chunk record's body.
        offset : int
            Its byte offset, for messages.
        codecs : tuple of str, optional
            The codecs the caller reads; another one MCAP names raises
            :class:`UnsupportedCodecError` (the native fast path leaves zstd to the library).

        Returns
        -------
        bytes
            Exactly the declared uncompressed size.

        Raises
        ------
        FileFormatError
            An unknown codec, a size beyond :data:`MAX_RATIO`, data that do not
            decompress to exactly the declared size, a CRC that differs.
        """
        try:
            _start, _end, size, crc = _CHUNK.unpack_from(body, 0)
            compression, pos = string(body, 28)
            (n,) = struct.unpack_from("<Q", body, pos)
        except (struct.error, UnicodeDecodeError):
            raise self.fail(f"chunk at byte {offset}: malformed chunk record") from None
        data = body[pos + 8:pos + 8 + n]
        if len(data) != n:
            raise self.fail(f"chunk at byte {offset}: shorter than its declared "
                            f"{n} compressed bytes (corrupt file)")
        if compression not in CODECS:
            raise self.fail(f"chunk at byte {offset}: unknown compression {compression[:20]!r}")
        if compression not in codecs:
            raise UnsupportedCodecError(compression)
        if compression == "" and size != n:
            raise self.fail(f"chunk at byte {offset}: holds {n} bytes, declares {size} "
                            "(corrupt file)")
        if compression and size > MAX_RATIO * len(data) + RATIO_SLACK:
            raise self.fail(f"chunk at byte {offset}: declares {size} uncompressed bytes "
                            f"from {len(data)} compressed (corrupt file)")
        if compression == "lz4":
            out = self._lz4(data, size, offset)
        elif compression == "zstd":
            out = self._zstd(data, size, offset)
        else:
            out = bytes(data)
        if len(out) != size or (crc and crc32(out) != crc):
            raise self.fail(f"chunk at byte {offset}: CRC mismatch (corrupt file)")
        return out

    def _lz4(self, data: bytes | memoryview, size: int, offset: int) -> bytes:
        """lz4 frame ``data`` into at most ``size`` bytes, which must end the frame."""
        import lz4.frame

        d = lz4.frame.LZ4FrameDecompressor()
        try:
            out = d.decompress(data, max_length=size)
        except RuntimeError:
            raise self.fail(f"chunk at byte {offset}: lz4 data corrupt") from None
        if not d.eof or d.unused_data or len(out) != size:
            raise self.fail(f"chunk at byte {offset}: lz4 data do not end at the declared "
                            f"size {size} (corrupt file)")
        return out

    def _zstd(self, data: bytes | memoryview, size: int, offset: int) -> bytes:
        """zstd ``data`` into at most ``size`` bytes, read as a stream.

        ``ZstdDecompressor.decompress`` would allocate whatever the frame header declares;
        a stream reader asked for ``size + 1`` bytes allocates no more than that.
        """
        try:
            import zstandard
        except ImportError:
            raise self.fail(f"chunk at byte {offset}: zstd chunks need the zstandard "
                            "package") from None
        try:
            declared = zstandard.frame_content_size(data)
            if declared not in (-1, size):
                raise self.fail(f"chunk at byte {offset}: zstd frame declares {declared} "
                                f"bytes, the chunk {size} (corrupt file)")
            with zstandard.ZstdDecompressor().stream_reader(
                    io.BytesIO(data), read_across_frames=True) as reader:
                out = reader.read(size + 1) if size else b""
                while len(out) <= size:  # a stream may return less than asked
                    more = reader.read(size + 1 - len(out))
                    if not more:
                        break
                    out += more
        except zstandard.ZstdError:
            raise self.fail(f"chunk at byte {offset}: zstd data corrupt") from None
        if len(out) != size:
            raise self.fail(f"chunk at byte {offset}: zstd data do not end at the declared "
                            f"size {size} (corrupt file)")
        return out


def index_chunk(path: Path | str, at: int, buf: bytes,
                on_record: Callable[[int, memoryview], None]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The Message records of one decompressed chunk, as arrays; other records to a callback.

    Parameters
    ----------
    path : Path or str
        The file, for messages.
    at : int
        The chunk's byte offset, for messages.
    buf : bytes
        The chunk's records (:meth:`RecordWalk.decompress`).
    on_record : callable
        ``on_record(opcode, body)`` for every record that is not a Message (Schema,
        Channel, ...).

    Returns
    -------
    tuple of four (M,) int64 arrays
        Channel id, payload start (offset in ``buf``), payload length and log time of each
        message, in file order.

    Raises
    ------
    FileFormatError
        A record that runs past the chunk, or a Message record shorter than its fields.
    """
    # the hot loop (one pass per message): locals only, no enum or attribute lookups
    unpack, unmsg = _HEAD.unpack_from, _MSG.unpack_from
    message, fields = int(Opcode.MESSAGE), _MSG.size
    n = len(buf)
    view = memoryview(buf)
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
        if op == message:
            if ln < fields:
                raise FileFormatError(f"{path}: corrupt MCAP: short message in chunk at {at}")
            ch, _seq, lt, _pt = unmsg(buf, body)
            chans.append(ch)
            starts.append(body + fields)
            ends.append(end)
            logs.append(lt)
        else:
            on_record(op, view[body:end])
        off = end
    start = np.array(starts, dtype=np.int64)
    return (np.array(chans, dtype=np.int64), start, np.array(ends, dtype=np.int64) - start,
            np.array(logs, dtype=np.int64))


@dataclass
class Summary:
    """What an MCAP file's summary section says (channels, schemas, message counts)."""

    profile: str = ""
    channels: dict[int, ChannelInfo] = field(default_factory=dict)
    schemas: dict[int, SchemaInfo] = field(default_factory=dict)
    #: channel id -> messages, from the Statistics record ({} without one)
    message_counts: dict[int, int] = field(default_factory=dict)


def read_header(stream: BinaryIO) -> str:
    """The profile of an MCAP stream's Header record ("" if it has none), from its start.

    Parameters
    ----------
    stream : BinaryIO
        The file, open at its start.

    Returns
    -------
    str
    """
    head = stream.read(8 + 9)
    if len(head) < 17 or head[:8] != MCAP0_MAGIC or head[8] != Opcode.HEADER:
        return ""
    (length,) = struct.unpack_from("<Q", head, 9)
    body = stream.read(min(length, 1 << 16))
    try:
        return string(body, 0)[0]
    except (struct.error, UnicodeDecodeError):
        return ""


def read_summary(stream: BinaryIO) -> Summary | None:
    """The summary section of an MCAP stream, read from its Footer (bounded by the file).

    Parameters
    ----------
    stream : BinaryIO
        The file (any position; it is left at an unspecified one).

    Returns
    -------
    Summary or None
        None when the file has no intact Footer and summary (a truncated file), or its
        summary does not parse.
    """
    size = os.fstat(stream.fileno()).st_size
    if size < 8 + 8 + 9 + 20 + 8:
        return None
    stream.seek(size - 8 - 29)
    tail = stream.read(29 + 8)
    if tail[-8:] != MCAP0_MAGIC or tail[0] != Opcode.FOOTER:
        return None
    s_start, _s_off, _crc = struct.unpack_from("<QQI", tail, 9)
    footer_at = size - 8 - 29
    if s_start == 0 or not 8 <= s_start <= footer_at:
        return None
    stream.seek(0)
    summary = Summary(profile=read_header(stream))
    stream.seek(s_start)
    buf = stream.read(footer_at - s_start)
    pos = 0
    try:
        while pos + 9 <= len(buf):
            op, ln = _HEAD.unpack_from(buf, pos)
            body = memoryview(buf)[pos + 9:pos + 9 + ln]
            if len(body) != ln:
                return None
            if op == Opcode.CHANNEL:
                c = parse_channel(body)
                summary.channels[c.id] = c
            elif op == Opcode.SCHEMA:
                s = parse_schema(body)
                summary.schemas[s.id] = s
            elif op == Opcode.STATISTICS:
                summary.message_counts = _channel_counts(body)
            pos += 9 + ln
    except (struct.error, UnicodeDecodeError):
        return None
    return summary


def _channel_counts(body: memoryview) -> dict[int, int]:
    """The channel_message_counts of a Statistics record."""
    # message_count u64, schema_count u16, channel_count u32, attachment_count u32,
    # metadata_count u32, chunk_count u32, message_start_time u64, message_end_time u64
    pos = 8 + 2 + 4 + 4 + 4 + 4 + 8 + 8
    (size,) = struct.unpack_from("<I", body, pos)
    end = pos + 4 + size
    if end > len(body) or size % 10:
        raise struct.error("Statistics counts run past the record")
    pairs = np.frombuffer(body[pos + 4:end], dtype=np.dtype([("id", "<u2"), ("n", "<u8")]))
    return {int(i): int(k) for i, k in zip(pairs["id"], pairs["n"], strict=True)}


def open_walk(path: str | os.PathLike[str]) -> tuple[BinaryIO, RecordWalk]:
    """The file ``path`` opened for reading and a walk over it.

    Parameters
    ----------
    path : str or os.PathLike
        An MCAP file.

    Returns
    -------
    tuple of (BinaryIO, RecordWalk)
        Close the stream when done.

    Raises
    ------
    FileFormatError
        It cannot be opened.
    """
    p = Path(path)
    try:
        f = open(p, "rb")  # noqa: SIM115 - the caller closes it
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None
    return f, RecordWalk(p, f)


__all__ = ["CODECS", "MAX_RATIO", "MESSAGE_OVERHEAD", "ChannelInfo", "RecordWalk", "SchemaInfo",
           "Summary", "UnsupportedCodecError", "index_chunk", "open_walk", "parse_channel",
           "parse_schema", "read_header", "read_summary", "string", "string_map"]
