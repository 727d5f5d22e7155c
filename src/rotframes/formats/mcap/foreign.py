"""An MCAP file (ROS 2 or Foxglove topics) to a :class:`ForeignLog`, in one pass.

Each chunk's messages are split by channel; a channel of a supported ROS 2 type goes to
a :class:`~rotframes.formats.ros.ros2.Ros2Topic`, a supported Foxglove one to a
:class:`~rotframes.formats.foxglove.reader.FoxgloveTopic`, any other is only listed in
``ForeignLog.topics``.
"""

from __future__ import annotations

import os

import numpy as np

from rotframes.formats.foxglove.reader import FoxgloveTopic, is_foxglove_channel
from rotframes.formats.mcap.chunks import Batch, McapContents, scan_mcap
from rotframes.formats.mcap.records import MESSAGE_OVERHEAD, read_summary
from rotframes.formats.ros.messages import TopicStreams, plausible_counts
from rotframes.formats.ros.ros2 import Ros2Topic, is_ros2_channel
from rotframes.formats.streams import ForeignLog, in_stamp_order


def message_counts(path: str) -> dict[int, int]:
    """Messages per channel id from the summary's Statistics record, if the file can hold them.

    Only used to size the result arrays in advance (a wrong count costs a copy, not a value),
    so a Statistics record claiming more messages than the file's bytes could hold as Message
    records (:func:`~rotframes.formats.ros.messages.plausible_counts`) is ignored: the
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


def read_mcap(path: str | os.PathLike[str], fmt: str) -> ForeignLog:
    """Read every supported topic of the MCAP file ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        The MCAP file.
    fmt : str
        The label of the log, ``"ros2-mcap"`` or ``"foxglove-mcap"``.

    Returns
    -------
    ForeignLog
        The streams of its ROS 2 and Foxglove topics.

    Raises
    ------
    FileFormatError
        A damaged file (:func:`~rotframes.formats.mcap.chunks.scan_mcap`); a truncated
        one is read as its prefix (``complete`` False).
    """
    path = os.fspath(path)
    handlers: dict[int, Ros2Topic | FoxgloveTopic | None] = {}
    counts = message_counts(path)

    def handler(ch: int, contents: McapContents) -> Ros2Topic | FoxgloveTopic | None:
        if ch not in handlers:
            channel = contents.channels.get(ch)
            schema = None if channel is None else contents.schemas.get(channel.schema_id)
            h: Ros2Topic | FoxgloveTopic | None = None
            if channel is not None and is_ros2_channel(channel.message_encoding, schema):
                h = Ros2Topic.from_schema(path, channel.topic, schema,  # type: ignore[arg-type]
                                          counts.get(ch))
            elif channel is not None and is_foxglove_channel(channel.message_encoding, schema):
                h = FoxgloveTopic(path, channel.topic, schema,  # type: ignore[arg-type]
                                  channel.message_encoding)
            handlers[ch] = h
        return handlers[ch]

    def on_batch(batch: Batch, contents: McapContents) -> None:
        for ch, idx in by_channel(batch.channel):
            h = handler(ch, contents)
            if h is not None:
                h.feed(batch, idx)

    contents = scan_mcap(path, on_batch)
    found = TopicStreams()
    for h in handlers.values():
        if h is not None:
            found.extend(h.streams())
    topics = []
    for ch in sorted(contents.channels):
        c = contents.channels[ch]
        s = contents.schemas.get(c.schema_id)
        topics.append((c.topic, s.name if s is not None else c.message_encoding))
    log = ForeignLog(path, fmt, tuple(topics), tuple(found.poses), tuple(found.twists),
                     tuple(found.imus), tuple(found.tf), tuple(found.tf_static),
                     complete=contents.complete, why=contents.ended,
                     messages=contents.n_messages)
    return in_stamp_order(log)  # file order need not be time order (a merge of recordings)
