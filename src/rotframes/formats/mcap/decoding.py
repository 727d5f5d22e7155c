"""The MCAP container's one interface to the message encodings, and its robot-log reader.

The container knows no encoding (the mcap library's shape, its ``DecoderFactory``): an
encoding plugs in as a :class:`Decoding`, which is offered each channel and returns a
:class:`ChannelDecoder` for the channels it reads (ROS 2 CDR:
:data:`rotframes.formats.ros.ros2.ROS2_CDR`; Foxglove protobuf / JSON:
:data:`rotframes.formats.foxglove.reader.FOXGLOVE`).  :func:`read_channels` reads an MCAP
file in one pass: each chunk's messages are split by channel and fed to their channel's
decoder; a channel no decoding takes is only listed in ``ForeignLog.topics``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Protocol

import numpy as np
from mcap.records import Channel, Schema

from rotframes.formats.mcap.chunks import Batch, McapContents, scan_mcap
from rotframes.formats.mcap.records import MESSAGE_OVERHEAD, read_summary
from rotframes.formats.streams import ForeignLog, TopicStreams, in_stamp_order, plausible_counts


class ChannelDecoder(Protocol):
    """Decodes one channel's messages, fed chunk by chunk, into streams."""

    def feed(self, batch: Batch, idx: np.ndarray) -> None:
        """Decode the messages ``idx`` of ``batch`` (all on this channel)."""
        ...

    def streams(self) -> TopicStreams:
        """The channel's streams (once, at the end)."""
        ...


class Decoding(Protocol):
    """A message encoding plugged into the container.

    Attributes
    ----------
    twist_convention : str
        The convention a twist in the pose's child frame follows under this encoding, named
        in its measured line (``"REP 105"`` for ROS), or "".
    """

    twist_convention: str

    def decoder_for(self, path: str, channel: Channel, schema: Schema | None,
                    expected: int | None) -> ChannelDecoder | None:
        """The decoder of ``channel`` (None: not one this encoding reads).

        ``expected`` is the channel's message count where the summary holds a plausible one
        (to size arrays in advance).
        """
        ...


def message_counts(path: str) -> dict[int, int]:
    """Messages per channel id from the summary's Statistics record, if the file can hold them.

    Only used to size the result arrays in advance (a wrong count costs a copy, not a value),
    so a Statistics record claiming more messages than the file's bytes could hold as Message
    records (:func:`~rotframes.formats.streams.plausible_counts`) is ignored: the
    arrays are never sized beyond the file.

    Parameters
    ----------
    path : str
        An MCAP file.

    Returns
    -------
    dict of int to int
        Channel id -> message count; {} without a (plausible) Statistics record.
    """
    try:
        with open(path, "rb") as f:
            summary = read_summary(f)
            size = os.fstat(f.fileno()).st_size
    except OSError:
        return {}
    if summary is None:
        return {}
    return plausible_counts(summary.message_counts, size // MESSAGE_OVERHEAD)


def by_channel(channel: np.ndarray) -> list[tuple[int, np.ndarray]]:
    """The message indices of each channel of a batch, in file order within each.

    One stable sort, O(M log M) whatever the number of channels (not one pass per channel).

    Parameters
    ----------
    channel : (M,) int64
        The channel id of each message.

    Returns
    -------
    list of (int, ndarray)
        (channel id, (k,) int64 indices), channels ascending.
    """
    if not len(channel):
        return []
    first = int(channel[0])
    if np.all(channel == first):
        return [(first, np.arange(len(channel)))]
    order = np.argsort(channel, kind="stable")
    sorted_ch = channel[order]
    cuts = np.flatnonzero(sorted_ch[1:] != sorted_ch[:-1]) + 1
    starts = np.r_[0, cuts]
    return [(int(sorted_ch[s]), idx) for s, idx in zip(starts, np.split(order, cuts),
                                                         strict=True)]


def read_channels(path: str | os.PathLike[str], fmt: str, decodings: Sequence[Decoding]
                  ) -> ForeignLog:
    """Read every channel of the MCAP file ``path`` that one of ``decodings`` takes.

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    fmt : str
        The label of the log, ``"ros2-mcap"`` or ``"foxglove-mcap"``.
    decodings : sequence of Decoding
        The encodings read, each channel going to the first that takes it.

    Returns
    -------
    ForeignLog
        The streams of its channels; ``twist_convention`` that of the encoding whose
        channels gave twists.

    Raises
    ------
    FileFormatError
        A damaged file (:func:`~rotframes.formats.mcap.chunks.scan_mcap`); a truncated
        one is read as its prefix (``complete`` False).
    """
    path = os.fspath(path)
    handlers: dict[int, tuple[ChannelDecoder, Decoding] | None] = {}
    counts = message_counts(path)

    def handler(ch: int, contents: McapContents) -> ChannelDecoder | None:
        if ch not in handlers:
            channel = contents.channels.get(ch)
            schema = None if channel is None else contents.schemas.get(channel.schema_id)
            handlers[ch] = None
            for d in decodings if channel is not None else ():
                h = d.decoder_for(path, channel, schema, counts.get(ch))  # type: ignore[arg-type]
                if h is not None:
                    handlers[ch] = (h, d)
                    break
        found = handlers[ch]
        return None if found is None else found[0]

    def on_batch(batch: Batch, contents: McapContents) -> None:
        for ch, idx in by_channel(batch.channel):
            h = handler(ch, contents)
            if h is not None:
                h.feed(batch, idx)

    contents = scan_mcap(path, on_batch)
    found = TopicStreams()
    convention = ""
    for entry in handlers.values():
        if entry is not None:
            streams = entry[0].streams()
            if streams.twists and entry[1].twist_convention:
                convention = entry[1].twist_convention
            found.extend(streams)
    topics = []
    for ch in sorted(contents.channels):
        c = contents.channels[ch]
        s = contents.schemas.get(c.schema_id)
        topics.append((c.topic, s.name if s is not None else c.message_encoding))
    log = ForeignLog(path, fmt, tuple(topics), tuple(found.poses), tuple(found.twists),
                     tuple(found.imus), tuple(found.tf), tuple(found.tf_static),
                     complete=contents.complete, why=contents.ended,
                     messages=contents.n_messages, twist_convention=convention)
    return in_stamp_order(log)  # file order need not be time order (a merge of recordings)
