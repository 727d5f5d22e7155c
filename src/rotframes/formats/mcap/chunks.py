"""One sequential pass over any MCAP file, delivering its messages a chunk at a time.

The records come from the one walk of :mod:`.records` (every CRC checked, every chunk
decompressed into at most its declared size, a ratio bound, a truncated file read as the
prefix before the cut: :attr:`McapContents.complete` and ``ended`` say so).  Each chunk is a
:class:`Batch` of where its payloads lie, for numpy (``cdr_layout``) or a library decoder.
Not ``mcap.reader``: too slow (docs/performance.md).
"""

from __future__ import annotations

import os
import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from io import BytesIO

import numpy as np
from mcap.data_stream import ReadDataStream
from mcap.records import Channel, Header, Metadata, Schema

from rotframes.errors import FileFormatError
from rotframes.formats.mcap.layout import Opcode
from rotframes.formats.mcap.records import index_chunk, open_walk

#: Top-level (unchunked) messages delivered together.
LOOSE_BATCH = 4096

_MSG = struct.Struct("<HIQQ")  # channel_id, sequence, log_time, publish_time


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
    """What the pass saw besides the messages.

    ``complete`` is False when the file ends before its summary (a killed recorder):
    ``ended`` then says where, and the messages delivered are those before the cut.
    """

    profile: str = ""
    library: str = ""
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata_names: list[str] = field(default_factory=list)
    n_messages: int = 0
    complete: bool = True
    ended: str = ""


def _parse(cls: type, body: bytes | memoryview):  # noqa: ANN202 - an mcap record
    return cls.read(ReadDataStream(BytesIO(bytes(body))))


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
    messages).  A file cut inside a record (or before its summary) delivers the messages
    before the cut and returns with ``complete`` False and ``ended`` saying where.

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    on_batch : callable
        ``on_batch(batch, contents)``, once per chunk, in file order.

    Returns
    -------
    McapContents
        Every schema and channel of the file, and whether it was complete.

    Raises
    ------
    FileFormatError
        Wrong magic, a chunk that does not decompress into its declared size or declares
        more than the ratio bound, a CRC that differs (chunk, data section, summary), a
        malformed record.
    """
    path = os.fspath(path)
    contents = McapContents()
    f, walk = open_walk(path)
    loose: list[tuple[int, int, bytes]] = []

    def flush() -> None:
        if loose:
            batch = _loose_batch(loose)
            contents.n_messages += len(loose)
            loose.clear()
            on_batch(batch, contents)

    def on_record(op: int, body: memoryview | bytes) -> None:
        if op == Opcode.SCHEMA:
            s = _parse(Schema, body)
            contents.schemas[s.id] = s
        elif op == Opcode.CHANNEL:
            c = _parse(Channel, body)
            contents.channels[c.id] = c

    with f:
        try:
            for op, body, at in walk.records():
                if op == Opcode.MESSAGE:
                    if len(body) < _MSG.size:
                        raise FileFormatError(f"{path}: corrupt MCAP: short message at {at}")
                    ch, _seq, lt, _pt = _MSG.unpack_from(body, 0)
                    loose.append((ch, lt, body[_MSG.size:]))
                    if len(loose) >= LOOSE_BATCH:
                        flush()
                    continue
                flush()
                if op == Opcode.CHUNK:
                    buf = walk.decompress(body, at)
                    batch = Batch(buf, *index_chunk(path, at, buf, on_record))
                    contents.n_messages += len(batch.start)
                    if len(batch.start):
                        on_batch(batch, contents)
                elif op == Opcode.HEADER:
                    h = _parse(Header, body)
                    contents.profile, contents.library = h.profile, h.library
                elif op == Opcode.METADATA:
                    contents.metadata_names.append(_parse(Metadata, body).name)
                else:
                    on_record(op, body)
        except (struct.error, UnicodeDecodeError, EOFError) as exc:
            raise FileFormatError(f"{path}: corrupt MCAP: malformed record ({exc})") from None
        flush()
    contents.complete, contents.ended = walk.complete, walk.ended
    return contents
