"""Numpy fast path: many CDR messages of one fixed layout read at once.

A message whose frame-id strings do not change has the same byte layout in every message;
a :class:`Layout` from one reference payload reads them all with one numpy view, bit for bit
the library decoder's values.  Anything else returns None and the caller uses the library.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np
from numpy.lib.stride_tricks import as_strided

from rotframes.formats.ros.messages import TYPES, Part

CDR_LE = b"\x00\x01\x00\x00"
_SIZES = {"i4": 4, "u4": 4, "f8": 8}


@dataclass(frozen=True)
class Layout:
    """Byte layout of one topic's messages.

    Attributes
    ----------
    length : payload bytes of every message.
    const : (start, stop) byte ranges that must equal the reference (header, strings).
    reference : the reference payload.
    offsets : field path → (payload offset, float64 count), for the wanted fields.
    strings : field path → the decoded string (``header.frame_id``, ``child_frame_id``).

    Notes
    -----
    A ROS 2 message of a type in :data:`~.messages.TYPES` (Odometry, Imu, PoseStamped, …)
    whose frame-id strings do not change from message to message has the same byte layout in
    every message: same length, same string bytes, each float64 at the same offset.  A
    :class:`Layout` is computed from one reference payload (little-endian CDR: 4-byte
    encapsulation header ``00 01 00 00``, then each primitive aligned to its size relative to
    the end of that header, XCDR1 as every ROS 2 distribution writes it); a set of messages is
    read with it only after checking that every message has the reference's length and the
    reference's bytes in the encapsulation header and string region.  The float64 fields are
    then the bytes at fixed offsets of every message, viewed as ``<f8`` in one numpy
    operation, which gives the library decoder's values bit for bit (``struct``'s ``<d`` and
    numpy's ``<f8`` are the same IEEE-754 reinterpretation).  Anything else returns None and
    the caller decodes with the library.
    """

    length: int
    const: tuple[tuple[int, int], ...]
    reference: bytes
    offsets: dict[str, tuple[int, int]]
    strings: dict[str, str]


def layout_of(msgtype: str, ref: bytes) -> Layout | None:
    """The layout of ``msgtype`` messages like ``ref``.

    Parameters
    ----------
    msgtype : str
        A type of :data:`~.messages.TYPES`.
    ref : bytes
        One reference payload.

    Returns
    -------
    Layout or None
        None when ``ref`` is not little-endian CDR or not a well-formed message of that type.
    """
    if msgtype not in TYPES or ref[:4] != CDR_LE:
        return None
    order, _wanted = TYPES[msgtype]
    off = 0  # relative to the end of the encapsulation header
    offsets: dict[str, tuple[int, int]] = {}
    strings: dict[str, str] = {}
    const: list[tuple[int, int]] = [(0, 4)]
    n = len(ref) - 4
    for kind, path, count in order:
        if kind == "str":
            off += -off % 4
            if off + 4 > n:
                return None
            (ln,) = struct.unpack_from("<I", ref, 4 + off)
            if ln < 1 or off + 4 + ln > n or ref[4 + off + 4 + ln - 1] != 0:
                return None
            try:
                strings[path] = ref[4 + off + 4:4 + off + 4 + ln - 1].decode("utf-8")
            except UnicodeDecodeError:
                return None
            const.append((4 + off, 4 + off + 4 + ln))
            off += 4 + ln
        else:
            size = _SIZES[kind]
            off += -off % size
            offsets[path] = (4 + off, count)
            off += size * count
    if off != n:
        return None
    return Layout(len(ref), _merge(const), ref, offsets, strings)


def _merge(ranges: list[tuple[int, int]]) -> tuple[tuple[int, int], ...]:
    out: list[list[int]] = []
    for a, b in sorted(ranges):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return tuple((a, b) for a, b in out)


def _rows(buf: np.ndarray, start: np.ndarray, length: int) -> np.ndarray | None:
    """(k, length) uint8 view when the payloads lie at a constant stride, else None."""
    if len(start) == 1 or (len(start) > 1 and np.all(np.diff(start) == start[1] - start[0])):
        stride = int(start[1] - start[0]) if len(start) > 1 else length
        if stride >= length:
            base = buf[int(start[0]):]
            return as_strided(base, shape=(len(start), length), strides=(stride, 1),
                              writeable=False)
    return None


def _cols(buf: np.ndarray, rows: np.ndarray | None, start: np.ndarray, a: int,
          b: int) -> np.ndarray:
    """Bytes a:b of every payload, (k, b - a) uint8, C-contiguous."""
    if rows is not None:
        return np.ascontiguousarray(rows[:, a:b])
    return buf[start[:, None] + np.arange(a, b)]


def read_fixed(msgtype: str, layout: Layout, buf: bytes, start: np.ndarray,
               length: np.ndarray) -> Part | None:
    """Decode the payloads ``buf[start[i]:start[i] + length[i]]`` with ``layout``.

    Parameters
    ----------
    msgtype : str
        The messages' type.
    layout : Layout
        From :func:`layout_of`.
    buf : bytes
        A decompressed chunk.
    start, length : (M,) int64
        Where each of the M payloads lies in ``buf``, bytes.

    Returns
    -------
    Part or None
        The M messages' float64 fields, bit for bit the library decoder's values; None
        when any payload's length or constant bytes differ from the reference.
    """
    if not np.all(length == layout.length):
        return None
    data = np.frombuffer(buf, dtype=np.uint8)
    rows = _rows(data, start, layout.length)
    ref = np.frombuffer(layout.reference, dtype=np.uint8)
    for a, b in layout.const:
        if not np.array_equal(_cols(data, rows, start, a, b), np.broadcast_to(
                ref[a:b], (len(start), b - a))):
            return None
    arrays: dict[str, np.ndarray] = {}
    stamp = _cols(data, rows, start, 4, 12)
    sec = stamp[:, :4].copy().view("<i4")[:, 0].astype(np.int64)
    nsec = stamp[:, 4:].copy().view("<u4")[:, 0].astype(np.int64)
    arrays["t_ns"] = sec * 1_000_000_000 + nsec
    _order, wanted = TYPES[msgtype]
    for kind, path in wanted:
        o, count = layout.offsets[path]
        if kind == "first":
            count = 1
        vals = _cols(data, rows, start, o, o + 8 * count).view("<f8").astype(np.float64)
        arrays[path] = vals[:, 0] if kind == "first" else vals
    return Part(arrays, dict(layout.strings))
