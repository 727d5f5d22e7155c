"""Foxglove topics of an MCAP file (protobuf or JSON encodings) to streams.

FrameTransform(s) give transform edges, PoseInFrame / PosesInFrame poses, stamped with the
message's own ``timestamp`` as exact int64 ns (details: :class:`FoxgloveTopic`).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
from mcap.records import Channel, Schema
from mcap_protobuf.decoder import DecoderFactory

from rotframes.errors import FileFormatError
from rotframes.formats.mcap.chunks import Batch
from rotframes.formats.ros.messages import POSE_STAMPED, TF_MESSAGE, Part, streams_of
from rotframes.formats.streams import TopicStreams

FRAME_TRANSFORM, FRAME_TRANSFORMS = "foxglove.FrameTransform", "foxglove.FrameTransforms"
POSE_IN_FRAME, POSES_IN_FRAME = "foxglove.PoseInFrame", "foxglove.PosesInFrame"
SUPPORTED = (FRAME_TRANSFORM, FRAME_TRANSFORMS, POSE_IN_FRAME, POSES_IN_FRAME)


def is_foxglove_channel(message_encoding: str, schema: Schema | None) -> bool:
    """A protobuf or JSON channel of one of the supported Foxglove schemas.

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
    if schema is None or schema.name not in SUPPORTED:
        return False
    return ((message_encoding == "protobuf" and schema.encoding == "protobuf")
            or (message_encoding == "json" and schema.encoding == "jsonschema"))


def _get(m: Any, name: str, default: Any = None) -> Any:
    if isinstance(m, dict):
        return m.get(name, default)
    return getattr(m, name)


def _stamp(m: Any, log_time: int) -> int:
    ts = _get(m, "timestamp")
    if isinstance(m, dict):
        if ts is None:
            return int(log_time)
        return int(ts.get("sec", 0)) * 1_000_000_000 + int(ts.get("nsec", 0))
    return int(ts.seconds) * 1_000_000_000 + int(ts.nanos)


def _vec(v: Any) -> tuple[float, float, float]:
    if v is None:
        return (0.0, 0.0, 0.0)
    return (float(_get(v, "x", 0.0)), float(_get(v, "y", 0.0)), float(_get(v, "z", 0.0)))


def _quat(q: Any) -> tuple[float, float, float, float]:
    if q is None:
        return (0.0, 0.0, 0.0, 1.0)
    return (float(_get(q, "x", 0.0)), float(_get(q, "y", 0.0)), float(_get(q, "z", 0.0)),
            float(_get(q, "w", 1.0 if isinstance(q, dict) else 0.0)))


class FoxgloveTopic:
    """Collects one Foxglove topic's messages as :class:`Part` s.

    Notes
    -----
    Types: ``foxglove.FrameTransform`` and ``foxglove.FrameTransforms`` (transform edges, like
    ``/tf``; on a topic named ``…tf_static`` fixed transforms), ``foxglove.PoseInFrame`` (a pose
    whose child is the topic name) and ``foxglove.PosesInFrame`` (the i-th pose's child is
    ``topic[i]``).  Protobuf messages are decoded by ``mcap_protobuf``'s decoder from the
    FileDescriptorSet in the file's schema; JSON messages by :func:`json.loads`.  Stamps are the
    message's ``timestamp`` (protobuf ``seconds``/``nanos``, JSON ``sec``/``nsec``) as exact
    int64 ns; only a JSON message without one falls back to the record's log time.
    """

    def __init__(self, path: str, topic: str, schema: Schema, message_encoding: str) -> None:
        self.path, self.topic, self.kind = path, topic, schema.name
        self.parts: list[Part] = []
        if message_encoding == "json":
            self.decode = json.loads
        else:
            try:
                self.decode = DecoderFactory().decoder_for("protobuf", schema)
            except Exception as exc:  # noqa: BLE001 - a descriptor set that does not load
                raise FileFormatError(
                    f"{path}: topic {topic}: schema {schema.name} does not load ({exc})"
                ) from None

    def feed(self, batch: Batch, idx: np.ndarray) -> None:
        """Decode the messages ``idx`` of ``batch`` (all on this topic)."""
        t: list[int] = []
        pos: list[tuple[float, ...]] = []
        rot: list[tuple[float, ...]] = []
        parent: list[str] = []
        child: list[str] = []
        tf = self.kind in (FRAME_TRANSFORM, FRAME_TRANSFORMS)
        try:
            for i in idx:
                m = self.decode(batch.payload(int(i)))
                lt = int(batch.log_time[int(i)])
                if tf:
                    trs = _get(m, "transforms", []) if self.kind == FRAME_TRANSFORMS else [m]
                    for tr in trs:
                        t.append(_stamp(tr, lt))
                        parent.append(str(_get(tr, "parent_frame_id", "")))
                        child.append(str(_get(tr, "child_frame_id", "")))
                        pos.append(_vec(_get(tr, "translation")))
                        rot.append(_quat(_get(tr, "rotation")))
                else:
                    stamp, frame = _stamp(m, lt), str(_get(m, "frame_id", ""))
                    poses = (_get(m, "poses", []) if self.kind == POSES_IN_FRAME
                             else [_get(m, "pose")])
                    for k, p in enumerate(poses):
                        t.append(stamp)
                        parent.append(frame)
                        child.append(self.topic if self.kind == POSE_IN_FRAME
                                     else f"{self.topic}[{k}]")
                        pos.append(_vec(None if p is None else _get(p, "position")))
                        rot.append(_quat(None if p is None else _get(p, "orientation")))
        except Exception as exc:  # noqa: BLE001 - a payload that does not decode
            raise FileFormatError(
                f"{self.path}: topic {self.topic} ({self.kind}): a message does not decode "
                f"({type(exc).__name__}: {exc})") from None
        names = (("transform.translation", "transform.rotation") if tf
                 else ("pose.position", "pose.orientation"))
        n = len(t)
        self.parts.append(Part(
            {"t_ns": np.array(t, dtype=np.int64),
             names[0]: np.array(pos, dtype=np.float64).reshape(n, 3),
             names[1]: np.array(rot, dtype=np.float64).reshape(n, 4)},
            {"header.frame_id": parent, "child_frame_id": child}))

    def streams(self) -> TopicStreams:
        """The topic's streams: transform edges, or poses (once: the parts are consumed)."""
        tf = self.kind in (FRAME_TRANSFORM, FRAME_TRANSFORMS)
        parts, self.parts = self.parts, []  # consumed
        return streams_of(self.topic, TF_MESSAGE if tf else POSE_STAMPED, parts)


class FoxgloveSchemas:
    """The Foxglove encodings plugged into the MCAP container
    (:class:`~rotframes.formats.mcap.decoding.Decoding`): protobuf and JSON channels of the
    supported schemas, each read by a :class:`FoxgloveTopic`."""

    twist_convention = ""

    def decoder_for(self, path: str, channel: Channel, schema: Schema | None,
                    expected: int | None) -> FoxgloveTopic | None:
        """A :class:`FoxgloveTopic` for a channel :func:`is_foxglove_channel` takes, else
        None."""
        if schema is None or not is_foxglove_channel(channel.message_encoding, schema):
            return None
        return FoxgloveTopic(path, channel.topic, schema, channel.message_encoding)


#: the Foxglove encodings, as :mod:`rotframes.formats.mcap_robot` plugs them in
FOXGLOVE = FoxgloveSchemas()
