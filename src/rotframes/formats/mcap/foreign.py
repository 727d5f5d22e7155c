"""An MCAP file (ROS 2 or Foxglove topics) to a :class:`ForeignLog`, in one pass.

Each chunk's messages are split by channel; a channel of a supported ROS 2 type goes to
a :class:`~.ros2.Ros2Topic`, a supported Foxglove one to a :class:`~.foxglove.FoxgloveTopic`,
any other is only listed in ``ForeignLog.topics``.
"""

from __future__ import annotations

import os

import numpy as np

from rotframes.formats.foxglove.reader import FoxgloveTopic, is_foxglove_channel
from rotframes.formats.mcap.chunks import Batch, McapContents, scan_mcap
from rotframes.formats.ros.messages import TopicStreams
from rotframes.formats.ros.ros2 import Ros2Topic, is_ros2_channel
from rotframes.formats.streams import ForeignLog


def message_counts(path: str) -> dict[int, int]:
    """Messages per channel id from the summary's Statistics record.

    Only used to size the result arrays in advance (a wrong count costs a copy, not a value).

    Parameters
    ----------
    path : str
        An MCAP file.

    Returns
    -------
    dict of int to int
        Channel id -> message count; {} without a Statistics record.
    """
    from mcap.reader import make_reader

    try:
        with open(path, "rb") as f:
            summary = make_reader(f).get_summary()
    except Exception:  # noqa: BLE001 - no usable summary (truncated file): no counts
        return {}
    if summary is None or summary.statistics is None:
        return {}
    return dict(summary.statistics.channel_message_counts)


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
        A damaged or truncated file (:func:`~.mcap_chunks.scan_mcap`).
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
        chans = batch.channel
        first = int(chans[0])
        if np.all(chans == first):
            groups = [(first, np.arange(len(chans)))]
        else:
            groups = [(int(c), np.flatnonzero(chans == c)) for c in np.unique(chans)]
        for ch, idx in groups:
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
    return ForeignLog(path, fmt, tuple(topics), tuple(found.poses), tuple(found.twists),
                      tuple(found.imus), tuple(found.tf), tuple(found.tf_static))
