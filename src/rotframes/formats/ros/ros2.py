"""ROS 2 topics of an MCAP file (``cdr`` messages, ``ros2msg`` schemas) to streams.

Each supported topic is read by the numpy fast path (``cdr_layout``) when the file's own
``ros2msg`` definition of its type is the standard one field by field (:mod:`.ros2_schema`) and
the first message of every batch decodes to the same bits with ``mcap_ros2``, else message by
message by the library, which follows the file's definition (:class:`Ros2Topic`).
"""

from __future__ import annotations

import contextlib
import io
from collections.abc import Callable
from typing import Any

import numpy as np
from mcap.records import Channel, Schema
from mcap_ros2.decoder import DecoderFactory

from rotframes.errors import FileFormatError
from rotframes.formats.mcap.chunks import Batch
from rotframes.formats.ros.cdr_layout import Layout, layout_of, read_fixed
from rotframes.formats.ros.messages import (
    SUPPORTED,
    TWIST_CONVENTION,
    TYPES,
    Accumulator,
    Part,
    TopicStreams,
    normalise_type,
    part_from_objects,
    streams_of,
)
from rotframes.formats.ros.schema import Field, fast_path_allowed, schema_fields


def is_ros2_channel(message_encoding: str, schema: Schema | None) -> bool:
    """A channel this module reads: CDR messages with a ros2msg schema of a supported type.

    Parameters
    ----------
    message_encoding : str
        The channel's message encoding.
    schema : Schema or None
        Its schema record.

    Returns
    -------
    bool
    """
    return (message_encoding == "cdr" and schema is not None and schema.encoding == "ros2msg"
            and normalise_type(schema.name) in SUPPORTED)


def same_part(a: Part, b: Part) -> bool:
    """Bit-for-bit equality of two Parts (NaNs with equal payloads compare equal).

    Parameters
    ----------
    a, b : Part
        Per-message arrays keyed by field path, and frame ids.

    Returns
    -------
    bool
    """
    if a.arrays.keys() != b.arrays.keys() or len(a) != len(b):
        return False
    for k, x in a.arrays.items():
        y = b.arrays[k]
        if x.shape != y.shape or x.dtype != y.dtype or x.tobytes() != y.tobytes():
            return False
    sa = {k: [v] * len(a) if isinstance(v, str) else list(v) for k, v in a.strings.items()}
    sb = {k: [v] * len(b) if isinstance(v, str) else list(v) for k, v in b.strings.items()}
    return sa == sb


class Ros2Topic:
    """Collects one ROS topic's messages as :class:`Part` s.

    ``decode`` turns one payload into a message object (``mcap_ros2``'s decoder, or
    rosbags' ``deserialize``); ``fast`` allows the numpy path (CDR payloads only).

    Notes
    -----
    Each topic of a supported type (:data:`~.messages.SUPPORTED`) gets a :class:`Ros2Topic`
    that is fed the topic's messages chunk by chunk.  Messages of one fixed layout are read by
    the numpy fast path (``cdr_layout``) only when ``fields``, the file's own definition of the
    type flattened (:func:`~.ros2_schema.schema_fields`), equals the standard definition field
    by field; the first message of every batch is also decoded by the library and must give
    the same bits, else the topic is read by the library from then on.  Everything
    else (TFMessage, frame ids that change, a layout the fast path does not know) is decoded
    message by message by ``mcap_ros2``'s decoder.
    """

    def __init__(self, path: str, topic: str, msgtype: str, decode: Callable[[bytes], Any],
                 fast: bool = True, expected: int | None = None,
                 fields: tuple[Field, ...] | None = None) -> None:
        self.path, self.topic = path, topic
        self.msgtype = normalise_type(msgtype)
        self.decode = decode
        self.parts: list[Part] = []
        self.joined = Accumulator(expected if self.msgtype in TYPES else None)
        self.layout: Layout | None = None
        # the fast path reads the standard layout: only for a file whose own definition of
        # the type is the standard one, field by field
        self.fast = fast and self.msgtype in TYPES and fast_path_allowed(self.msgtype, fields)
        self.fast_count = 0
        #: keep each fed Part in ``parts`` too (tests compare the two paths part by part)
        self.keep_parts = False

    @classmethod
    def from_schema(cls, path: str, topic: str, schema: Schema,
                    expected: int | None = None) -> Ros2Topic:
        """A topic decoded by ``mcap_ros2`` from the MCAP schema's ros2msg definition.

        Parameters
        ----------
        path : str
            The file, for messages.
        topic : str
            The topic name.
        schema : Schema
            The channel's schema record.
        expected : int, optional
            Messages expected, to size arrays
            (:func:`rotframes.formats.mcap.decoding.message_counts`).

        Returns
        -------
        Ros2Topic
        """
        try:
            with contextlib.redirect_stderr(io.StringIO()):  # the parser's own prints
                decode = DecoderFactory().decoder_for("cdr", schema)
        except Exception as exc:  # noqa: BLE001 - a schema the library cannot parse
            why = str(exc).splitlines()[0][:200] if str(exc) else type(exc).__name__
            raise FileFormatError(
                f"{path}: topic {topic}: schema {schema.name} does not parse ({why})") from None
        if decode is None:
            raise FileFormatError(f"{path}: topic {topic}: schema {schema.name} not decodable")
        try:
            text = schema.data.decode("utf-8")
        except UnicodeDecodeError:
            text = None
        fields = None if text is None else schema_fields(schema.name, text)
        return cls(path, topic, schema.name, decode, expected=expected, fields=fields)

    def _library(self, batch: Batch, idx: np.ndarray) -> Part:
        try:
            msgs = [self.decode(batch.payload(int(i))) for i in idx]
            return part_from_objects(self.msgtype, msgs)
        except Exception as exc:  # noqa: BLE001 - a payload the decoder rejects
            raise FileFormatError(
                f"{self.path}: topic {self.topic} ({self.msgtype}): a message does not "
                f"decode ({type(exc).__name__}: {exc})") from None

    def feed(self, batch: Batch, idx: np.ndarray) -> None:
        """Decode the messages ``idx`` of ``batch`` (all on this topic)."""
        part = None
        if self.fast:
            first = idx[:1]
            if self.layout is None:
                self.layout = layout_of(self.msgtype, batch.payload(int(first[0])))
            # every batch: its first message decoded by the library must give the same bits
            check = None if self.layout is None else read_fixed(
                self.msgtype, self.layout, batch.buf, batch.start[first], batch.length[first])
            if check is None or not same_part(check, self._library(batch, first)):
                self.fast, self.layout = False, None
            if self.layout is not None:
                part = read_fixed(self.msgtype, self.layout, batch.buf, batch.start[idx],
                                  batch.length[idx])
        if part is None:
            part = self._library(batch, idx)
        else:
            self.fast_count += len(part)
        if self.keep_parts:
            self.parts.append(part)
        self.joined.add(part)

    def streams(self) -> TopicStreams:
        """The topic's streams (once: the parts are consumed)."""
        return streams_of(self.topic, self.msgtype, self.joined.take())


class Ros2Cdr:
    """The ROS 2 encoding plugged into the MCAP container
    (:class:`~rotframes.formats.mcap.decoding.Decoding`): CDR channels of a supported type,
    each read by a :class:`Ros2Topic`; their Odometry twists follow REP 105."""

    twist_convention = TWIST_CONVENTION

    def decoder_for(self, path: str, channel: Channel, schema: Schema | None,
                    expected: int | None) -> Ros2Topic | None:
        """A :class:`Ros2Topic` for a channel :func:`is_ros2_channel` takes, else None."""
        if schema is None or not is_ros2_channel(channel.message_encoding, schema):
            return None
        return Ros2Topic.from_schema(path, channel.topic, schema, expected)


#: the ROS 2 encoding, as :mod:`rotframes.formats.mcap_robot` plugs it in
ROS2_CDR = Ros2Cdr()
