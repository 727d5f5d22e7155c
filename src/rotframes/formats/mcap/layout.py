"""The MCAP log layout, defined once for the writer and the readers (docs/formats.md).

Topics, the Metadata record, the rotframes.KinematicState schema and, in :class:`StateLayout`,
its fixed byte layout on /rotframes/state as a numpy structured dtype.  The shipped
``kinematic_state.proto`` is parsed here (one package, flat messages), so neither a generated
``_pb2`` module nor protoc is needed; a test checks the parse against protoc's.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from functools import cache, cached_property
from importlib.resources import files
from typing import Any

import numpy as np
from google.protobuf import descriptor_pb2, descriptor_pool, message_factory
from mcap.opcode import Opcode
from mcap.writer import MCAP0_MAGIC

from rotframes.schemas.catalogue import NAMES

#: The channels: the float64 data, the Foxglove frame transform S -> S', the display arrows.
STATE_TOPIC, TF_TOPIC, ARROWS_TOPIC = "/rotframes/state", "/tf", "/rotframes/arrows"
#: The S' view's arrows (frame Sp) and the fixed display frame Sp -> Sp_up (display only).
ARROWS_Sp_TOPIC, TF_STATIC_TOPIC = "/rotframes/arrows_Sp", "/tf_static"
#: Name of the Metadata record (keys: meta, vectors, scalars, steps, schema_version,
#: rotframes_version, state_topic).
METADATA_NAME = "rotframes"
#: Name of the state message, its package-qualified schema name, and its .proto file name.
STATE_SCHEMA_NAME = "rotframes.KinematicState"
PROTO_FILE_NAME = "rotframes/kinematic_state.proto"
#: Schema names of the Foxglove messages on /tf and /rotframes/arrows.
TF_SCHEMA_NAME, ARROWS_SCHEMA_NAME = "foxglove.FrameTransform", "foxglove.SceneUpdate"

#: MCAP Message record header: opcode u8, length u64, channel u16, sequence u32,
#: log_time u64, publish_time u64 (MCAP spec, "Message").
MESSAGE_HEADER_SIZE = 1 + 8 + 2 + 4 + 8 + 8

#: Protobuf wire types.
WIRE_VARINT, WIRE_FIXED64, WIRE_LEN, WIRE_FIXED32 = 0, 1, 2, 5
_FDP = descriptor_pb2.FieldDescriptorProto
_SCALAR_TYPES = {"double": _FDP.TYPE_DOUBLE, "fixed32": _FDP.TYPE_FIXED32,
                 "fixed64": _FDP.TYPE_FIXED64}
_FIELD_RE = re.compile(r"^(repeated\s+)?(\w+)\s+(\w+)\s*=\s*(\d+)\s*;$")
_MESSAGE_RE = re.compile(r"message\s+(\w+)\s*\{([^{}]*)\}", re.S)


@cache
def varint(value: int) -> bytes:
    """Encode a non-negative int as a protobuf base-128 varint (cached: the same few keys and
    lengths are encoded tens of thousands of times per recording)."""
    out = bytearray()
    while True:
        byte = value & 0x7F
        value >>= 7
        if value:
            out.append(byte | 0x80)
        else:
            out.append(byte)
            return bytes(out)


@cache
def tag(field_number: int, wire_type: int) -> bytes:
    """Encode a protobuf field key: the varint of ``field_number << 3 | wire_type``."""
    return varint(field_number << 3 | wire_type)


def _json_name(name: str) -> str:
    """Return protoc's default json_name: drop each '_', upper-case the letter after it."""
    out, upper = [], False
    for ch in name:
        if ch == "_":
            upper = True
        else:
            out.append(ch.upper() if upper else ch)
            upper = False
    return "".join(out)


def proto_text() -> str:
    """Return the text of ``formats/mcap/kinematic_state.proto``."""
    return files("rotframes.formats.mcap").joinpath("kinematic_state.proto").read_text("utf-8")


@cache
def file_descriptor() -> descriptor_pb2.FileDescriptorProto:
    """Parse the shipped ``kinematic_state.proto`` into a FileDescriptorProto.

    Raises
    ------
    RuntimeError
        The file uses more of the language than this parser knows (a packaging bug).
    """
    text = re.sub(r"//[^\n]*", "", proto_text())
    package = re.search(r"\bpackage\s+([\w.]+)\s*;", text)
    if package is None or 'syntax = "proto3";' not in text:
        raise RuntimeError(f"{PROTO_FILE_NAME}: expected proto3 with a package statement")
    fdp = descriptor_pb2.FileDescriptorProto(name=PROTO_FILE_NAME, package=package.group(1),
                                             syntax="proto3")
    for msg_name, body in _MESSAGE_RE.findall(text):
        msg = fdp.message_type.add(name=msg_name)
        for stmt in filter(None, (s.strip() for s in body.replace(";", ";\n").splitlines())):
            m = _FIELD_RE.match(stmt)
            if m is None:
                raise RuntimeError(f"{PROTO_FILE_NAME}: cannot parse field {stmt!r}")
            repeated, type_name, name, number = m.groups()
            field = msg.field.add(name=name, number=int(number), json_name=_json_name(name),
                                  label=_FDP.LABEL_REPEATED if repeated else _FDP.LABEL_OPTIONAL)
            if type_name in _SCALAR_TYPES:
                field.type = _SCALAR_TYPES[type_name]
            else:
                field.type = _FDP.TYPE_MESSAGE
                field.type_name = f".{fdp.package}.{type_name}"
    return fdp


@cache
def file_descriptor_set() -> bytes:
    """Return the serialized FileDescriptorSet: the MCAP Schema data of /rotframes/state."""
    fds = descriptor_pb2.FileDescriptorSet()
    fds.file.add().CopyFrom(file_descriptor())
    return fds.SerializeToString()


@cache
def state_message_class() -> Any:
    """Build the official protobuf class of rotframes.KinematicState (the generic path)."""
    pool = descriptor_pool.DescriptorPool()
    pool.Add(file_descriptor())
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(STATE_SCHEMA_NAME))


@cache
def vector_field_numbers() -> dict[str, int]:
    """Map each catalogue name to its field number in rotframes.Vectors.

    Raises
    ------
    RuntimeError
        The .proto lacks a catalogue name (a packaging bug).
    """
    vectors = next(m for m in file_descriptor().message_type if m.name == "Vectors")
    numbers = {f.name: f.number for f in vectors.field}
    missing = [n for n in NAMES if n not in numbers]
    if missing:
        raise RuntimeError(f"{PROTO_FILE_NAME}: Vectors lacks catalogue names {missing}")
    return numbers


@dataclass(frozen=True)
class StateLayout:
    """The byte layout of one file's /rotframes/state Message records.

    Attributes
    ----------
    names, scalars : tuple of str
        The logged vectors (field-number order) and scalar series.
    channel_id : int
        The MCAP channel of /rotframes/state.
    dtype : numpy.dtype
        Structured dtype over a whole MCAP Message record (header + payload), fields
        ``log_time``, ``publish_time`` (uint64 ns), ``sequence``, ``schema_version``,
        ``step``, ``t`` (float64 s), ``R`` (9,), ``S.<name>`` and ``Sp.<name>`` (3,) and
        ``scalars`` (k,), all float64 but the integers.
    template : (itemsize,) uint8
        Every constant byte (opcode, record length, channel id, protobuf keys and length
        prefixes), zeros elsewhere.
    constant : (itemsize,) bool
        True at the constant bytes.
    """

    names: tuple[str, ...]
    scalars: tuple[str, ...]
    channel_id: int
    dtype: np.dtype
    template: np.ndarray
    constant: np.ndarray

    @property
    def record_size(self) -> int:
        """Size of one Message record (header + payload), bytes."""
        return int(self.dtype.itemsize)

    def encode(self, n: int) -> np.ndarray:
        """Return an ``(n,)`` record array with every constant byte set and every value zero."""
        rec = np.empty(n, dtype=self.dtype)
        rec.view(np.uint8).reshape(n, self.record_size)[:] = self.template
        return rec

    @cached_property
    def vector_runs(self) -> dict[str, list[tuple[int, int, int, int]]]:
        """Per basis ("S", "Sp"), the vector fields as maximal evenly spaced runs.

        Each run is (index of the first name, count, spacing in bytes, byte offset of the
        first): one strided ``(n, count)`` view of the records, moved with one numpy call
        (why: docs/performance.md).
        """
        fields = self.dtype.fields
        assert fields is not None
        runs = {}
        for basis in ("S", "Sp"):
            offsets = [int(fields[f"{basis}.{name}"][1]) for name in self.names]
            out: list[tuple[int, int, int, int]] = []
            i = 0
            while i < len(offsets):
                spacing, j = ((offsets[i + 1] - offsets[i], i + 1) if i + 1 < len(offsets)
                              else (0, i))
                while j + 1 < len(offsets) and offsets[j + 1] - offsets[j] == spacing:
                    j += 1
                out.append((i, j - i + 1, spacing, offsets[i]))
                i = j + 1
            runs[basis] = out
        return runs

    def matches(self, raw: np.ndarray) -> bool:
        """Tell whether ``(n, record_size)`` uint8 records carry this layout's constant bytes."""
        return bool((raw[:, self.constant] == self.template[self.constant]).all())


@cache
def state_layout(names: tuple[str, ...], scalars: tuple[str, ...], channel_id: int
                 ) -> StateLayout:
    """Build the fixed record layout of a file logging ``names`` and ``scalars``.

    Parameters
    ----------
    names : tuple of str
        Logged catalogue vectors, in field-number order.
    scalars : tuple of str
        Logged scalar series.
    channel_id : int
        The MCAP channel of /rotframes/state.

    Returns
    -------
    StateLayout

    Raises
    ------
    ValueError
        ``names`` is not in field-number order.
    """
    numbers = vector_field_numbers()
    order = sorted(names, key=lambda n: numbers[n])
    if list(order) != list(names):
        raise ValueError(f"vector names must be in field-number order: {names}")
    # (constant prefix bytes, field name or None, numpy format, shape)
    parts: list[tuple[bytes, str | None, str, tuple[int, ...]]] = []
    vec_key = {name: tag(numbers[name], WIRE_LEN) + varint(24) for name in names}
    vec_len = sum(len(k) + 24 for k in vec_key.values())
    parts.append((tag(1, WIRE_FIXED32), "schema_version", "<u4", ()))
    parts.append((tag(2, WIRE_FIXED64), "step", "<u8", ()))
    parts.append((tag(3, WIRE_FIXED64), "t", "<f8", ()))
    parts.append((tag(4, WIRE_LEN) + varint(72), "R", "<f8", (9,)))
    for basis, number in (("S", 5), ("Sp", 6)):
        prefix = tag(number, WIRE_LEN) + varint(vec_len)
        if not names:
            parts.append((prefix, None, "", ()))
        for i, name in enumerate(names):
            parts.append(((prefix if i == 0 else b"") + vec_key[name], f"{basis}.{name}",
                          "<f8", (3,)))
    if scalars:
        parts.append((tag(7, WIRE_LEN) + varint(8 * len(scalars)), "scalars", "<f8",
                      (len(scalars),)))

    size = MESSAGE_HEADER_SIZE + sum(
        len(p) + (np.dtype((fmt, shape)).itemsize if f else 0) for p, f, fmt, shape in parts)
    template = np.zeros(size, dtype=np.uint8)
    constant = np.zeros(size, dtype=bool)
    template[0] = Opcode.MESSAGE
    template[1:9] = np.frombuffer(np.uint64(size - 9).tobytes(), np.uint8)
    template[9:11] = np.frombuffer(np.uint16(channel_id).tobytes(), np.uint8)
    constant[:11] = True
    fields: dict[str, tuple[Any, int]] = {
        "sequence": ("<u4", 11), "log_time": ("<u8", 15), "publish_time": ("<u8", 23)}
    pos = MESSAGE_HEADER_SIZE
    for prefix, field, fmt, shape in parts:
        template[pos:pos + len(prefix)] = np.frombuffer(prefix, np.uint8)
        constant[pos:pos + len(prefix)] = True
        pos += len(prefix)
        if field is None:
            continue
        fields[field] = ((fmt, shape) if shape else fmt, pos)
        pos += np.dtype((fmt, shape)).itemsize
    assert pos == size
    dtype = np.dtype({"names": list(fields), "formats": [f for f, _ in fields.values()],
                      "offsets": [o for _, o in fields.values()], "itemsize": size})
    template.flags.writeable = False
    constant.flags.writeable = False
    return StateLayout(tuple(names), tuple(scalars), channel_id, dtype, template, constant)


__all__ = ["ARROWS_SCHEMA_NAME", "ARROWS_Sp_TOPIC", "ARROWS_TOPIC", "MCAP0_MAGIC",
           "MESSAGE_HEADER_SIZE", "TF_STATIC_TOPIC",
           "METADATA_NAME", "PROTO_FILE_NAME", "STATE_SCHEMA_NAME", "STATE_TOPIC",
           "TF_SCHEMA_NAME", "TF_TOPIC", "WIRE_FIXED32", "WIRE_FIXED64", "WIRE_LEN",
           "WIRE_VARINT", "Opcode", "StateLayout", "file_descriptor", "file_descriptor_set",
           "state_layout", "state_message_class", "tag", "varint", "vector_field_numbers"]
