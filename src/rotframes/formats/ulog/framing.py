"""A ULog file's own framing, validated before pyulog sees it.

pyulog stops silently at a message it cannot unpack (a zero-size data message, a 3-byte
dropout, a 1-byte logging message mid-log: its ``struct.error`` ends the read as if the file
ended there), recurses without bound into a format that contains itself, expands nested array
definitions into billions of fields, and walks a zeroed region one byte at a time.  The walk
here reads every message header once (``[uint16 size][uint8 type]`` after the 16-byte file
header, the ULog specification) and refuses, with the message's byte offset, anything pyulog
would not read to the end:

- a message cut by the end of the file (a truncation);
- a message whose size does not fit its type: a data message (``D``) not exactly its
  subscription's flattened size plus its 2-byte id, a dropout (``O``) not 2 bytes, a logging
  message (``L``) under 9 bytes, a tagged one (``C``) under 11, an info or parameter message
  whose value does not match its declared type, a subscription (``A``) under 4 bytes;
- a message of type 0, of size 0 or, for a type pyulog does not know, over 10 000 bytes, or
  holding the sync sequence (pyulog's own corruption rules, where it would skip bytes);
- a data message for a message id with no subscription, a message id subscribed twice (pyulog
  keeps only the second's samples);
- a format definition that is malformed, names an unknown type, contains itself, nests deeper
  than :data:`MAX_DEPTH`, or flattens to more bytes than a data message can hold
  (:data:`MAX_DATA`: a ULog message's size is 16 bits) or to more than :data:`MAX_NODES`
  nested instances; a subscribed format without a top-level ``uint64_t timestamp``.

The walk is linear in the number of messages and stops at the first bad one, so a zeroed tail
costs nothing.  The same topic and instance under two message ids (a logger that subscribed
twice) is legal: :func:`~rotframes.formats.ulog.read.read_ulog` merges their samples.
"""

from __future__ import annotations

import mmap
import os
import struct
from dataclasses import dataclass, field

from rotframes.errors import FileFormatError

ULOG_MAGIC = b"ULog\x01\x12\x35"
SYNC = b"\x2f\x73\x13\x20\x25\x0c\xbb\x12"
HEADER = 16
#: the largest payload a message can carry (its size field is 16 bits): a data message's
#: 2-byte id plus at most this many bytes of fields
MAX_DATA = 0xFFFF - 2
#: deepest nesting of format definitions (PX4's deepest is 2)
MAX_DEPTH = 8
#: most nested-type instances one subscribed format may flatten into (pyulog visits each)
MAX_NODES = 1 << 16
#: pyulog's limit for a message of a type it does not know (larger: corruption)
MAX_UNKNOWN = 10000

PRIMITIVE = {"int8_t": 1, "uint8_t": 1, "int16_t": 2, "uint16_t": 2, "int32_t": 4,
             "uint32_t": 4, "int64_t": 8, "uint64_t": 8, "float": 4, "double": 8, "bool": 1,
             "char": 1}
_HDR = struct.Struct("<HB")
_HDR5 = struct.Struct("<HBH")  # a data message's header and its message id
_U16 = struct.Struct("<H")
_U64 = struct.Struct("<Q")
F, D, INFO, MULTI, PARAM, PDEFAULT = (ord(c) for c in "FDIMPQ")
ADD, LOG, TAGGED, DROPOUT, SYNC_T, FLAGS, REMOVE = (ord(c) for c in "ALCOSBR")


@dataclass
class Framing:
    """What the walk found: the file is pyulog-readable to its end.

    Attributes
    ----------
    messages : number of messages after the file header.
    subscriptions : ``{msg_id: (name, instance)}``.
    data : ``{msg_id: number of data messages}``.
    appended : the appended-data offsets of the flag bits message (none in most logs).
    """

    messages: int = 0
    subscriptions: dict[int, tuple[str, int]] = field(default_factory=dict)
    data: dict[int, int] = field(default_factory=dict)
    appended: tuple[int, ...] = ()


class _Formats:
    """Format definitions by name, with their flattened data size computed once, bounded."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.fields: dict[str, list[tuple[str, int, str]]] = {}
        self.at: dict[str, int] = {}
        self._size: dict[str, tuple[int, int]] = {}

    def add(self, data: bytes, at: int) -> None:
        text = data.decode("utf-8", "ignore")
        name, sep, body = text.partition(":")
        if not sep or not name:
            raise self.bad(at, "a format definition without 'name:'")
        fields: list[tuple[str, int, str]] = []
        seen: set[str] = set()
        for item in body.split(";"):
            if not item:
                continue
            parts = item.split(" ")
            if len(parts) < 2 or not parts[0] or not parts[1]:
                raise self.bad(at, f"format {name!r}: field {item!r} is not 'type name'")
            ty, fname = parts[0], parts[1]
            n = 0
            if "[" in ty:
                a, b = ty.find("["), ty.find("]")
                try:
                    n = int(ty[a + 1:b])
                except ValueError:
                    raise self.bad(at, f"format {name!r}: field {item!r} has no array "
                                       "size") from None
                if not 0 <= n <= 0xFFFF:
                    raise self.bad(at, f"format {name!r}: array size {n} of {fname!r}")
                ty = ty[:a]
            if fname in seen:
                raise self.bad(at, f"format {name!r}: field {fname!r} twice")
            seen.add(fname)
            fields.append((ty, n, fname))
        self.fields[name] = fields
        self.at[name] = at
        self._size.clear()

    def bad(self, at: int, what: str) -> FileFormatError:
        return FileFormatError(f"{self.path}: corrupt PX4 ULog ({what}, message at byte {at})")

    def size(self, name: str, at: int) -> int:
        """The flattened size, bytes, of a data message of ``name`` (trailing padding off).

        Raises FileFormatError (naming the message at ``at``) on an unknown type, a format
        containing itself, nesting deeper than MAX_DEPTH or flattening beyond MAX_DATA bytes
        or MAX_NODES instances.
        """
        if name not in self.fields:
            raise self.bad(at, f"a subscription to {name!r}, which no format defines")
        total, _ = self._flat(name, at, ())
        fields = self.fields[name]
        if not any(f == ("uint64_t", 0, "timestamp") for f in fields):
            raise self.bad(at, f"format {name!r} has no 'uint64_t timestamp' field")
        for ty, n, fname in reversed(fields):  # pyulog drops the trailing _padding fields
            if not fname.startswith("_padding"):
                break
            one = PRIMITIVE[ty] if ty in PRIMITIVE else self._flat(ty, at, (name,))[0]
            total -= one * max(n, 1)
        return total

    def _flat(self, name: str, at: int, stack: tuple[str, ...]) -> tuple[int, int]:
        """(bytes, nested instances) of one ``name``."""
        if name in self._size:
            return self._size[name]
        if name in stack:
            raise self.bad(at, f"format {name!r} contains itself "
                               f"({' > '.join((*stack, name))})")
        if len(stack) >= MAX_DEPTH:
            raise self.bad(at, f"formats nested deeper than {MAX_DEPTH} "
                               f"({' > '.join((*stack, name))})")
        if name not in self.fields:
            where = f" (in {stack[-1]!r})" if stack else ""
            raise self.bad(at, f"unknown type {name!r}{where}")
        size, nodes = 0, 1
        for ty, n, _ in self.fields[name]:
            k = max(n, 1)
            if ty in PRIMITIVE:
                size += PRIMITIVE[ty] * k
            else:
                s, m = self._flat(ty, at, (*stack, name))
                size += s * k
                nodes += m * k
            if size > MAX_DATA or nodes > MAX_NODES:
                raise self.bad(at, f"format {(stack or (name,))[0]!r} flattens to more than "
                                   f"{MAX_DATA} bytes or {MAX_NODES} nested fields")
        self._size[name] = (size, nodes)
        return size, nodes


def _info(fm: _Formats, data: bytes, at: int, skip: int) -> None:
    """An info / parameter message: key length, 'type key', a value of the type's size."""
    body = data[skip:]
    if not body:
        raise fm.bad(at, "an empty info or parameter message")
    klen = body[0]
    if 1 + klen > len(body):
        raise fm.bad(at, f"an info or parameter key of {klen} bytes in a message of "
                         f"{len(data)}")
    key = body[1:1 + klen].decode("utf-8", "ignore").split(" ")
    if len(key) < 2:
        raise fm.bad(at, f"an info or parameter key {'/'.join(key)!r} without its type")
    ty, vlen = key[0], len(body) - 1 - klen
    if ty in PRIMITIVE and vlen != PRIMITIVE[ty]:
        raise fm.bad(at, f"parameter or info {key[1]!r} of type {ty} holds {vlen} bytes")


def validate(path: str, topics: frozenset[str] | None = None) -> Framing:
    """Walk every message of the ULog at ``path``; raise on what pyulog would not read.

    Parameters
    ----------
    path : str
        A file that starts with the ULog magic.
    topics : frozenset of str, optional
        The topics that will be read: their data messages must have their subscription's
        size exactly (others only a message id); None: every topic.

    Returns
    -------
    Framing
        Counts of what the file holds.

    Raises
    ------
    FileFormatError
        One line naming the problem and its byte offset (module notes).
    """
    size = os.path.getsize(path)
    if size < HEADER:
        raise FileFormatError(f"{path}: truncated PX4 ULog (the file header is 16 bytes, the "
                              f"file {size})")
    with open(path, "rb") as f:
        head = f.read(HEADER)
        if head[:7] != ULOG_MAGIC:
            raise FileFormatError(f"{path}: not a PX4 ULog (no ULog magic)")
        if size == HEADER:
            raise FileFormatError(f"{path}: a PX4 ULog with no messages")
        with mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ) as mm:
            return _walk(path, mm, size, topics)


def _walk(path: str, mm: mmap.mmap, end: int, topics: frozenset[str] | None) -> Framing:
    fm = _Formats(path)
    out = Framing()
    dsize: dict[int, int] = {}  # msg_id -> exact payload size (-1: any, a topic not read)
    counts = out.data
    defs = True
    bounds: list[int] = []
    pos = HEADER
    n = 0
    hdr, u16 = _HDR.unpack_from, _U16.unpack_from
    stop = end
    hdr5 = _HDR5.unpack_from
    while pos < end:
        # the fast path: a data message of a subscription, whole before the stop (most of a log)
        if pos + 5 <= stop:
            msize, mtype, mid = hdr5(mm, pos)
            if mtype == D and msize >= 2 and pos + 3 + msize <= stop:
                want = dsize.get(mid)
                if want is not None and (want < 0 or msize - 2 == want):
                    counts[mid] += 1
                    n += 1
                    pos += 3 + msize
                    continue
        if pos + 3 > stop:
            if stop < end:  # a message cut by an appended-data offset: pyulog jumps there
                pos, stop = stop, (bounds.pop(0) if bounds else end)
                continue
            raise FileFormatError(f"{path}: truncated PX4 ULog (a message header cut by the "
                                  f"end of the file at byte {end}, message at byte {pos})")
        msize, mtype = hdr(mm, pos)
        nxt = pos + 3 + msize
        if nxt > stop:
            if stop < end:
                pos, stop = stop, (bounds.pop(0) if bounds else end)
                continue
            raise FileFormatError(f"{path}: truncated PX4 ULog (its last message, of {msize} "
                                  f"bytes at byte {pos}, is cut by the end of the file at "
                                  f"byte {end})")
        n += 1
        if mtype == D:
            if msize < 2:
                raise fm.bad(pos, f"a data message of {msize} bytes")
            mid = u16(mm, pos + 3)[0]
            want = dsize.get(mid)
            if want is None:
                raise fm.bad(pos, f"a data message for message id {mid}, which nothing "
                                  "subscribed")
            if want >= 0 and msize - 2 != want:
                name, inst = out.subscriptions[mid]
                raise fm.bad(pos, f"a data message of {name} (instance {inst}) with "
                                  f"{msize - 2} bytes of fields, its format has {want}")
            counts[mid] += 1
        elif defs and mtype in (ADD, LOG, TAGGED):
            defs = False
            n -= 1
            continue  # the data section starts here: read it again there
        elif mtype == F:
            if defs:  # pyulog ignores a format defined in the data section
                fm.add(bytes(mm[pos + 3:nxt]), pos)
        elif mtype == ADD:
            if msize < 4:
                raise fm.bad(pos, f"a subscription of {msize} bytes")
            inst, mid = mm[pos + 3], u16(mm, pos + 4)[0]
            name = bytes(mm[pos + 6:nxt]).decode("utf-8", "ignore")
            if mid in out.subscriptions:
                raise fm.bad(pos, f"message id {mid} subscribed twice ({out.subscriptions[mid][0]}"
                                  f", then {name}): pyulog would keep only the second's samples")
            want = fm.size(name, pos)
            out.subscriptions[mid] = (name, inst)
            dsize[mid] = want if topics is None or name in topics else -1
            counts[mid] = 0
        elif mtype in (INFO, PARAM):
            _info(fm, bytes(mm[pos + 3:nxt]), pos, 0)
        elif mtype == MULTI:
            _info(fm, bytes(mm[pos + 3:nxt]), pos, 1)
        elif mtype == PDEFAULT:
            _info(fm, bytes(mm[pos + 3:nxt]), pos, 1)
        elif mtype == LOG and not defs:
            if msize < 9:
                raise fm.bad(pos, f"a logging message of {msize} bytes (at least 9)")
        elif mtype == TAGGED and not defs:
            if msize < 11:
                raise fm.bad(pos, f"a tagged logging message of {msize} bytes (at least 11)")
        elif mtype == DROPOUT and not defs:
            if msize != 2:
                raise fm.bad(pos, f"a dropout message of {msize} bytes (2)")
        elif mtype == FLAGS and defs:
            if pos != HEADER:
                raise fm.bad(pos, "a flag bits message that is not the first message")
            if msize < 40:
                raise fm.bad(pos, f"a flag bits message of {msize} bytes (at least 40)")
            incompat = bytes(mm[pos + 11:pos + 19])
            if incompat[0] & ~1 or any(incompat[1:]):
                raise FileFormatError(f"{path}: a PX4 ULog with incompatible flags this "
                                      "reader does not know (message at byte 16)")
            offs = [_U64.unpack_from(mm, pos + 19 + 8 * k)[0] for k in range(3)]
            while offs and offs[-1] == 0:
                offs.pop()
            if incompat[0] & 1 and offs:
                if any(o < nxt or o > end for o in offs) or offs != sorted(offs):
                    raise fm.bad(pos, f"appended-data offsets {offs} outside the file")
                out.appended = tuple(offs)
                bounds = list(offs)
                stop = bounds.pop(0)
        elif mtype == SYNC_T:
            pass
        elif mtype == 0 or msize == 0 or msize > MAX_UNKNOWN:
            raise fm.bad(pos, f"a message of type {mtype} and {msize} bytes")
        elif not defs and mm.find(SYNC, pos + 3, nxt) >= 0:
            raise fm.bad(pos, f"a message of unknown type {mtype} holding the sync sequence")
        pos = nxt
    out.messages = n
    return out
