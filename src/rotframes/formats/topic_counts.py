"""Messages per topic from a container's own index, without decoding a message.

What ``rotframes info`` lists beside the streams the readers decode: an MCAP file's summary
(its Statistics record, per channel), a rosbag2's ``messages`` table or a ROS 1 bag's
connection index (through rosbags).  Formats without an index (text, ULog) answer ``{}``:
their streams' own lengths are the counts.
"""

from __future__ import annotations

from pathlib import Path

from rotframes.formats.base import Detected


def _mcap_counts(path: Path) -> dict[str, int]:
    from rotframes.formats.mcap.records import read_summary

    with open(path, "rb") as f:
        summary = read_summary(f)
    if summary is None or not summary.message_counts:
        return {}
    out: dict[str, int] = {}
    for cid, n in summary.message_counts.items():
        ch = summary.channels.get(cid)
        if ch is not None:
            out[ch.topic] = out.get(ch.topic, 0) + int(n)
    return out


def _bag_counts(path: Path, kind: str) -> dict[str, int]:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    from rotframes.formats.ros.db3 import is_loose, with_db3_name

    def count(p: Path) -> dict[str, int]:
        out: dict[str, int] = {}
        with AnyReader([p], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
            for c in reader.connections:
                out[c.topic] = out.get(c.topic, 0) + int(c.msgcount or 0)
        return out

    if kind == "rosbag2":
        if is_loose(path):
            return with_db3_name(path, count)
        return count(path if path.is_dir() else path.parent)
    if path.suffix == ".bag":
        return count(path)
    return {}  # a ROS 1 bag under another name: the decoded streams' counts


def topic_counts(found: Detected) -> dict[str, int]:
    """Messages per topic, from the container's index, or ``{}`` when it has none.

    Parameters
    ----------
    found : Detected
        What :func:`~rotframes.formats.registry.detect` found.

    Returns
    -------
    dict of str to int
        Topic -> messages the file's index announces (a damaged index may announce more
        than the storage holds: the readers say so when they read it).  ``{}`` for formats
        without an index, and for an index that cannot be read.
    """
    name = found.format.name if found.format is not None else ""
    try:
        if name in ("mcap", "robot-mcap"):
            return _mcap_counts(found.path)
        if name in ("rosbag2", "ros1-bag"):
            return _bag_counts(found.path, found.kind)
    except Exception:  # noqa: BLE001 - counts are an aside: the reader names a damaged file
        return {}
    return {}


__all__ = ["topic_counts"]
