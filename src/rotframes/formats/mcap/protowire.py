"""Vectorised protobuf (and MCAP Message record) encoding of n messages at once.

A :class:`Pieces` is a row-wise concatenation of (n, w) uint8 blocks with (n, w) validity
masks, so varints sit in fixed-width padded columns; :meth:`Pieces.pack` drops the padding
with one boolean selection.  Used for the Foxglove messages (no per-message Python loop);
the fixed-layout KinematicState uses a structured dtype (:mod:`rotframes.formats.mcap.layout`).
"""

from __future__ import annotations

import struct

import numpy as np

from rotframes.formats.mcap.layout import (
    MESSAGE_HEADER_SIZE,
    WIRE_FIXED64,
    WIRE_LEN,
    WIRE_VARINT,
    Opcode,
    tag,
    varint,
)

_MAX_VARINT = 10


def varints(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Varint bytes of non-negative integers, padded to the longest.

    Parameters
    ----------
    values : (n,) integer
        Non-negative.

    Returns
    -------
    data : (n, w) uint8
        The varint bytes, padded.
    valid : (n, w) bool
        The mask of real bytes.
    counts : (n,) int
        Bytes per value.
    """
    v = np.asarray(values).astype(np.uint64)
    shifts = 7 * np.arange(_MAX_VARINT, dtype=np.uint64)
    nbytes = 1 + (v[:, None] >= (np.uint64(1) << shifts[1:])).sum(axis=1)
    width = int(nbytes.max()) if len(v) else 1
    groups = (v[:, None] >> shifts[:width]) & np.uint64(0x7F)
    cols = np.arange(width)
    more = cols[None, :] < (nbytes[:, None] - 1)
    out = (groups | (more.astype(np.uint64) << np.uint64(7))).astype(np.uint8)
    return out, cols[None, :] < nbytes[:, None], nbytes


class Pieces:
    """The bytes of n messages under construction, as padded columns with validity masks."""

    def __init__(self, n: int) -> None:
        self.n = n
        self._blocks: list[np.ndarray] = []
        self._masks: list[np.ndarray | None] = []
        # the bytes of each block that is one row repeated (``raw``), else None: neighbouring
        # ones are merged into one block, so nested messages carry a few wide blocks, not
        # hundreds of narrow ones (the same bytes, fewer pieces to concatenate)
        self._consts: list[bytes | None] = []
        self._fixed_len = 0  # bytes every message has from unmasked blocks
        self._var_len: np.ndarray | None = None  # (n,) bytes from masked blocks

    def _add(self, block: np.ndarray, mask: np.ndarray | None = None,
             counts: np.ndarray | None = None) -> Pieces:
        self._blocks.append(block)
        self._masks.append(mask)
        self._consts.append(None)
        if mask is None:
            self._fixed_len += block.shape[1]
        else:
            self._var_len = counts if self._var_len is None else self._var_len + counts
        return self

    # -- building -----------------------------------------------------------------------
    def raw(self, data: bytes) -> Pieces:
        """The same bytes in every message."""
        if data:
            if self._consts and self._consts[-1] is not None:
                data = self._consts[-1] + data
                self._fixed_len -= len(self._consts[-1])
                del self._blocks[-1], self._masks[-1], self._consts[-1]
            # the row repeated by a zero stride, as ``np.broadcast_to`` gives it but without
            # its ~10 us of Python per call (tens of thousands of calls per 10^6 steps)
            self._add(np.ndarray((self.n, len(data)), np.uint8, data, 0, (0, 1)))
            self._consts[-1] = data
        return self

    def fixed(self, values: np.ndarray, fmt: str) -> Pieces:
        """Little-endian fixed-width values, (n,) or (n, k), e.g. fmt '<f8', '<u8'."""
        arr = np.ascontiguousarray(np.asarray(values).astype(fmt, copy=False)
                                   .reshape(self.n, -1))
        return self._add(arr.view(np.uint8).reshape(self.n, -1))

    def varint(self, values: np.ndarray) -> Pieces:
        """Per-message varints of (n,) non-negative integers."""
        data, mask, counts = varints(values)
        if (counts == counts[0]).all():
            return self._add(data)
        return self._add(data, mask, counts)

    def extend(self, other: Pieces) -> Pieces:
        """Append another message body of the same n."""
        if other.n != self.n:
            raise ValueError(f"pieces of {other.n} messages appended to {self.n}")
        first = 0
        if other._consts and other._consts[0] is not None:
            self.raw(other._consts[0])  # merged with a constant block before it, if any
            first = 1
        self._blocks.extend(other._blocks[first:])
        self._masks.extend(other._masks[first:])
        self._consts.extend(other._consts[first:])
        self._fixed_len += other._fixed_len - (len(other._consts[0]) if first else 0)
        if other._var_len is not None:
            self._var_len = (other._var_len if self._var_len is None
                             else self._var_len + other._var_len)
        return self

    # -- protobuf fields (every field written, zeros included) --------------------------
    def double(self, number: int, values: np.ndarray) -> Pieces:
        """``double`` field ``number`` (n,)."""
        return self.raw(tag(number, WIRE_FIXED64)).fixed(values, "<f8")

    def double_value(self, number: int, value: float) -> Pieces:
        """``double`` field ``number`` with the same value in every message (the bytes of
        :meth:`double` of ``np.full(n, value)``, as one constant block)."""
        return self.raw(tag(number, WIRE_FIXED64) + struct.pack("<d", value))

    def uint_value(self, number: int, value: int) -> Pieces:
        """Varint field ``number`` with the same non-negative value in every message."""
        return self.raw(tag(number, WIRE_VARINT) + varint(value))

    def uint(self, number: int, values: np.ndarray) -> Pieces:
        """Varint field (int32/int64/uint, non-negative values) ``number`` (n,)."""
        return self.raw(tag(number, WIRE_VARINT)).varint(values)

    def string(self, number: int, text: str) -> Pieces:
        """A constant string field."""
        data = text.encode()
        return self.raw(tag(number, WIRE_LEN) + varint(len(data)) + data)

    def message(self, number: int, body: Pieces) -> Pieces:
        """A nested message field (its length prefix computed per message)."""
        lengths = body.lengths()
        if body._var_len is None or (lengths == lengths[0]).all():
            self.raw(tag(number, WIRE_LEN) + varint(int(lengths[0])))
        else:
            self.raw(tag(number, WIRE_LEN)).varint(lengths)
        return self.extend(body)

    # -- results ------------------------------------------------------------------------
    def lengths(self) -> np.ndarray:
        """(n,) byte length of each message."""
        if self._var_len is None:
            return np.full(self.n, self._fixed_len, dtype=np.int64)
        return self._fixed_len + self._var_len.astype(np.int64)

    def pack(self) -> tuple[np.ndarray, np.ndarray]:
        """The n messages back to back (flat uint8) and their (n,) lengths."""
        lengths = self.lengths()
        if not self._blocks:
            return np.zeros(0, np.uint8), lengths
        data = np.concatenate(self._blocks, axis=1)
        if self._var_len is None:
            return data.reshape(-1), lengths
        yes = np.ones(1, bool)
        mask = np.concatenate([np.ndarray(b.shape, bool, yes, 0, (0, 0)) if m is None else m
                               for b, m in zip(self._blocks, self._masks, strict=True)], axis=1)
        return data[mask], lengths


def message_records(channel_id: int, log_time: np.ndarray, sequence: np.ndarray,
                    payload: Pieces) -> Pieces:
    """MCAP Message records (opcode, length, channel, sequence, log/publish time, data).

    Parameters
    ----------
    channel_id : int
        The channel of every record.
    log_time : (n,) int64
        Log and publish time, ns.
    sequence : (n,) integer
        Sequence numbers (uint32).
    payload : Pieces
        The n message bodies.

    Returns
    -------
    Pieces
        n records.
    """
    n = payload.n
    rec = Pieces(n).raw(bytes([Opcode.MESSAGE]))
    rec.fixed(payload.lengths() + (MESSAGE_HEADER_SIZE - 9), "<u8")  # after opcode, length
    rec.raw(np.uint16(channel_id).tobytes())
    rec.fixed(sequence, "<u4").fixed(log_time, "<u8").fixed(log_time, "<u8")
    return rec.extend(payload)


__all__ = ["Pieces", "message_records", "varints"]
