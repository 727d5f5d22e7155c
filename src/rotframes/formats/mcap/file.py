"""A minimal MCAP writer that takes whole, pre-encoded chunks of Message records.

Not ``mcap.writer.Writer``: one Python call per message is too slow (docs/performance.md).
Chunk records are laid out by numpy; every other record is serialized by the ``mcap``
library's record classes.  Schema, Channel and Metadata records precede the first chunk, so
an interrupted file names its channels; each chunk holds one channel (docs/formats.md).
"""

from __future__ import annotations

import os
import struct
from collections import defaultdict
from typing import BinaryIO

import lz4.frame
import numpy as np
from mcap.data_stream import RecordBuilder
from mcap.records import (
    Channel,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)

from rotframes.formats.mcap.layout import MCAP0_MAGIC, Opcode
from rotframes.formats.mcap.records import crc32

_CHUNK_HEAD = struct.Struct("<BQQQQI")  # opcode, length, start, end, uncompressed size, crc
_INDEX_HEAD = struct.Struct("<BQHI")  # opcode, length, channel id, records length
_COMPRESSION = b"lz4"
#: Independent lz4 blocks: faster than linked blocks, same ratio on float data.
LZ4_OPTIONS = {"block_linked": False}


class ChunkedMcapWriter:
    """Writes an MCAP file from pre-encoded single-channel chunks (layout: docs/formats.md).

    The caller writes ``start()``, schemas, channels and metadata, then ``add_chunk`` in
    file order, then ``finish()`` (which flushes and fsyncs).  ``flush()`` pushes what has
    been written to the operating system.
    """

    def __init__(self, stream: BinaryIO, *, library: str) -> None:
        self._stream = stream
        self._library = library
        self._crc = 0
        self._pos = 0
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        self._metadata_indexes: list[MetadataIndex] = []
        self._counts: dict[int, int] = defaultdict(int)
        self._start_time: int | None = None
        self._end_time = 0

    # -- low level ----------------------------------------------------------------------
    def _write(self, *parts: bytes | memoryview) -> None:
        for part in parts:
            self._stream.write(part)
            self._crc = crc32(part, self._crc)
            self._pos += len(part)

    def _write_record(self, record: object) -> int:
        builder = RecordBuilder()
        record.write(builder)  # type: ignore[attr-defined]
        offset = self._pos
        self._write(builder.end())
        return offset

    # -- the data section ---------------------------------------------------------------
    def start(self) -> None:
        """Magic and Header."""
        self._write(MCAP0_MAGIC)
        self._write_record(Header(profile="", library=self._library))

    def add_schema(self, name: str, encoding: str, data: bytes) -> int:
        """Write a Schema record; returns its id (1, 2, ...).

        Parameters
        ----------
        name : str
            Schema name (``rotframes.KinematicState``, ``foxglove.FrameTransform``, ...).
        encoding : str
            Schema encoding (``protobuf``).
        data : bytes
            The serialized FileDescriptorSet.

        Returns
        -------
        int
        """
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._write_record(schema)
        return schema.id

    def add_channel(self, topic: str, message_encoding: str, schema_id: int,
                    metadata: dict[str, str] | None = None) -> int:
        """Write a Channel record; returns its id (1, 2, ...).

        Parameters
        ----------
        topic : str
            The topic name.
        message_encoding : str
            Message encoding (``protobuf``).
        schema_id : int
            From :meth:`add_schema`.
        metadata : dict of str to str, optional
            The channel's metadata.

        Returns
        -------
        int
        """
        channel = Channel(id=len(self._channels) + 1, topic=topic,
                          message_encoding=message_encoding, schema_id=schema_id,
                          metadata=dict(metadata or {}))
        self._channels.append(channel)
        self._write_record(channel)
        return channel.id

    def add_metadata(self, name: str, data: dict[str, str]) -> None:
        """Write a Metadata record (indexed in the summary).

        Parameters
        ----------
        name : str
            The record's name (``rotframes``).
        data : dict of str to str
            Its entries.
        """
        builder = RecordBuilder()
        Metadata(name=name, metadata=data).write(builder)
        offset = self._pos
        self._write(builder.end())
        self._metadata_indexes.append(MetadataIndex(offset=offset, length=self._pos - offset,
                                                    name=name))

    def add_chunk(self, channel_id: int, records: np.ndarray, log_time: np.ndarray,
                  offsets: np.ndarray, crc: int | None = None) -> None:
        """Write one lz4 Chunk of Message records and its MessageIndex.

        Parameters
        ----------
        channel_id : int
            The channel of every record.
        records : (B,) uint8
            Back-to-back Message records of ``channel_id``.
        log_time : (n,) int64
            Each record's log time, ns.
        offsets : (n,) int64
            Each record's start in ``records``, bytes.
        crc : int, optional
            ``crc32(records)``, when the caller has it.
        """
        data = memoryview(np.ascontiguousarray(records)).cast("B")
        if crc is None:
            crc = crc32(data)
        compressed = lz4.frame.compress(data, **LZ4_OPTIONS)
        log_time = np.asarray(log_time, dtype=np.uint64)
        start, end = int(log_time.min()), int(log_time.max())
        body = 8 * 3 + 4 + 4 + len(_COMPRESSION) + 8 + len(compressed)
        chunk_offset = self._pos
        self._write(_CHUNK_HEAD.pack(Opcode.CHUNK, body, start, end, len(data), crc),
                    struct.pack("<I", len(_COMPRESSION)), _COMPRESSION,
                    struct.pack("<Q", len(compressed)), compressed)
        chunk_length = self._pos - chunk_offset
        index_offset = self._pos
        pairs = np.empty((len(log_time), 2), dtype="<u8")
        pairs[:, 0] = log_time
        pairs[:, 1] = offsets
        self._write(_INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, 2 + 4 + pairs.nbytes, channel_id,
                                     pairs.nbytes), pairs.tobytes())
        self._chunk_indexes.append(ChunkIndex(
            message_start_time=start, message_end_time=end, chunk_start_offset=chunk_offset,
            chunk_length=chunk_length, message_index_offsets={channel_id: index_offset},
            message_index_length=self._pos - index_offset, compression=_COMPRESSION.decode(),
            compressed_size=len(compressed), uncompressed_size=len(data)))
        self._counts[channel_id] += len(log_time)
        self._start_time = start if self._start_time is None else min(self._start_time, start)
        self._end_time = max(self._end_time, end)

    def flush(self) -> None:
        """Push everything written so far to the operating system (survives a SIGKILL)."""
        self._stream.flush()

    # -- the summary --------------------------------------------------------------------
    def finish(self) -> None:
        """DataEnd, summary, Footer and magic; then flush and fsync."""
        self._write_record(DataEnd(data_section_crc=self._crc))
        summary_start = self._pos
        builder = RecordBuilder()
        offsets: list[SummaryOffset] = []

        def group(opcode: Opcode, records: list) -> None:
            begin = builder.count
            for record in records:
                record.write(builder)
            if records:
                offsets.append(SummaryOffset(group_opcode=opcode,
                                             group_start=summary_start + begin,
                                             group_length=builder.count - begin))

        stats = Statistics(
            message_count=sum(self._counts.values()), schema_count=len(self._schemas),
            channel_count=len(self._channels), attachment_count=0,
            metadata_count=len(self._metadata_indexes), chunk_count=len(self._chunk_indexes),
            message_start_time=self._start_time or 0, message_end_time=self._end_time,
            channel_message_counts=dict(self._counts))
        group(Opcode.SCHEMA, self._schemas)
        group(Opcode.CHANNEL, self._channels)
        group(Opcode.STATISTICS, [stats])
        group(Opcode.CHUNK_INDEX, self._chunk_indexes)
        group(Opcode.METADATA_INDEX, self._metadata_indexes)
        summary_offset_start = summary_start + builder.count
        for offset in offsets:
            offset.write(builder)
        summary = builder.end()
        crc = crc32(summary)
        crc = crc32(struct.pack("<BQQQ", Opcode.FOOTER, 20, summary_start,
                                     summary_offset_start), crc)
        self._stream.write(summary)
        footer = RecordBuilder()
        Footer(summary_start=summary_start, summary_offset_start=summary_offset_start,
               summary_crc=crc).write(footer)
        self._stream.write(footer.end())
        self._stream.write(MCAP0_MAGIC)
        self._stream.flush()
        os.fsync(self._stream.fileno())


__all__ = ["ChunkedMcapWriter"]
