"""rosbag2 folders (sqlite3 ``.db3`` or ``.mcap`` storage) and ROS 1 ``.bag`` files.

Read with rosbags' :class:`~rosbags.highlevel.AnyReader`; rosbag2 CDR payloads take the
numpy fast path, ROS 1 payloads rosbags' decoder (details: :func:`read_rosbag`).
"""

from __future__ import annotations

import os
import tempfile
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rotframes.errors import DataLossWarning, FileFormatError
from rotframes.formats.mcap.chunks import Batch
from rotframes.formats.mcap.records import MESSAGE_OVERHEAD
from rotframes.formats.ros.db3 import is_loose, with_db3_name
from rotframes.formats.ros.messages import SUPPORTED, TWIST_CONVENTION, normalise_type
from rotframes.formats.ros.ros2 import Ros2Topic
from rotframes.formats.ros.schema import typestore_fields
from rotframes.formats.streams import ForeignLog, TopicStreams, in_stamp_order, plausible_counts

if TYPE_CHECKING:
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection

#: Messages of one connection decoded together.
BATCH = 4096


def _batch(payloads: list[bytes], stamps: list[int]) -> Batch:
    lengths = np.array([len(p) for p in payloads], dtype=np.int64)
    start = np.zeros(len(payloads), dtype=np.int64)
    np.cumsum(lengths[:-1], out=start[1:])
    return Batch(b"".join(payloads), np.zeros(len(payloads), dtype=np.int64), start, lengths,
                 np.array(stamps, dtype=np.int64))


def _storage_bytes(bag: Path) -> int:
    """Bytes of the bag's storage (the files of a rosbag2 folder, or the ROS 1 file)."""
    try:
        if bag.is_dir():
            return sum(p.stat().st_size for p in bag.iterdir() if p.is_file())
        return bag.resolve().stat().st_size
    except OSError:
        return 0


def _read(path: str, bag: Path, fmt: str) -> ForeignLog:
    """:func:`_read_bag`; an allocation the bag's record lengths ask for and the machine
    cannot give is a corrupt bag, named (rosbags sizes its reads by those lengths)."""
    try:
        return _read_bag(path, bag, fmt)
    except MemoryError:
        raise FileFormatError(f"{path}: a record length beyond what can be read (a corrupt "
                              f"or lying {fmt})") from None


def _read_bag(path: str, bag: Path, fmt: str) -> ForeignLog:
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    ros1 = fmt == "ros1-bag"
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_HUMBLE)) as reader:
        topics = tuple((c.topic, c.msgtype) for c in reader.connections)
        handlers: dict[int, Ros2Topic] = {}
        pending: dict[int, tuple[list[bytes], list[int]]] = {}
        # the announced counts size arrays only if the storage could hold that many messages
        counts = plausible_counts({c.id: c.msgcount or 0 for c in reader.connections},
                                  _storage_bytes(bag) // MESSAGE_OVERHEAD)
        for c in reader.connections:
            msgtype = normalise_type(c.msgtype)
            if msgtype in SUPPORTED:
                def decode(raw: bytes, typ: str = c.msgtype) -> object:
                    return reader.deserialize(raw, typ)

                fields = typestore_fields(c.msgtype, reader.typestore.fielddefs)
                handlers[c.id] = Ros2Topic(path, c.topic, msgtype, decode, fast=not ros1,
                                           expected=counts.get(c.id) or None, fields=fields)
                pending[c.id] = ([], [])
        wanted = [c for c in reader.connections if c.id in handlers]
        seen = dict.fromkeys(handlers, 0)
        for conn, stamp, raw in reader.messages(connections=wanted) if wanted else ():
            seen[conn.id] += 1
            payloads, stamps = pending[conn.id]
            payloads.append(bytes(raw))
            stamps.append(stamp)
            if len(payloads) >= BATCH:
                batch = _batch(payloads, stamps)
                payloads.clear()
                stamps.clear()
                handlers[conn.id].feed(batch, np.arange(len(batch.start)))
        for cid, (payloads, stamps) in pending.items():
            if payloads:
                batch = _batch(payloads, stamps)
                handlers[cid].feed(batch, np.arange(len(batch.start)))
        short = [(c.topic, seen[c.id], c.msgcount) for c in wanted
                 if c.msgcount and seen[c.id] < c.msgcount]
    for topic, got, announced in short:
        warnings.warn(f"{path}: topic {topic}: the storage holds {got} messages, the bag's "
                      f"metadata announces {announced} (a truncated or damaged bag?)",
                      DataLossWarning, stacklevel=3)
    found = TopicStreams()
    for h in handlers.values():
        found.extend(h.streams())
    log = ForeignLog(path, fmt, topics, tuple(found.poses), tuple(found.twists),
                     tuple(found.imus), tuple(found.tf), tuple(found.tf_static),
                     twist_convention=TWIST_CONVENTION)
    return in_stamp_order(log)  # file order need not be time order (a merge of recordings)


def read_rosbag(path: str | os.PathLike[str], fmt: str) -> ForeignLog:
    """Read a rosbag2 folder (or a ``.db3`` inside one) or a ROS 1 bag.

    Parameters
    ----------
    path : str or os.PathLike
        The folder or file.
    fmt : str
        ``"rosbag2"`` or ``"ros1-bag"``, from :func:`~rotframes.formats.registry.detect`.

    Returns
    -------
    ForeignLog
        The streams of the supported topics, stamps from ``header.stamp``.

    Raises
    ------
    FileFormatError
        Not a ROS bag.

    Notes
    -----
    Read with rosbags' :class:`~rosbags.highlevel.AnyReader`, which builds its typestore from
    the message definitions stored in the bag (a rosbag2 without them falls back to ROS 2
    Humble's).  Messages of the supported types (:data:`~.messages.SUPPORTED`) are
    collected per connection in batches; rosbag2 payloads are CDR, so they take the same numpy
    fast path as ROS 2 MCAP (checked against ``deserialize`` on the first message); ROS 1
    payloads are deserialised by rosbags message by message.  The streams are the same as for
    ROS 2 MCAP (:func:`~.messages.streams_of`), stamps from ``header.stamp``.
    """
    path = os.fspath(path)
    p = Path(path)
    if fmt == "rosbag2":
        if is_loose(p):  # a .db3 without its folder's metadata.yaml: rosbags reads it alone
            return with_db3_name(p, lambda db3: _read(path, db3, fmt))
        folder = p if p.is_dir() else p.parent
        return _read(path, folder, fmt)
    if fmt != "ros1-bag":
        raise FileFormatError(f"{path}: not a ROS bag")
    if p.suffix == ".bag":
        return _read(path, p, fmt)
    # rosbags tells ROS 1 from rosbag2 by the .bag suffix: give it one
    with tempfile.TemporaryDirectory(prefix="rotframes-bag-") as tmp:
        link = Path(tmp) / "log.bag"
        link.symlink_to(p.resolve())
        return _read(path, link, fmt)


def read(found: Detected, selection: Selection) -> ForeignLog:
    """The registry's reader (:class:`~rotframes.formats.base.ForeignReader`)."""
    return read_rosbag(found.path, found.kind)
