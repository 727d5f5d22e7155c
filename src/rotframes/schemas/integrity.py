"""The checksum of a log's ``rotframes`` metadata, shared by the writers and the readers.

Entry ``crc32``: the CRC-32 of the canonical JSON of every other entry, 8 lower-case hex
digits (docs/formats.md).  A reader recomputes it, so a flipped byte is an error even in a
cut file; a log without the entry must hold only known keys.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterable, Mapping

#: Name of the checksum entry in the .mcap Metadata record and the .rrd property.
CRC_KEY = "crc32"


def canonical(entries: Mapping[str, object]) -> bytes:
    """The canonical bytes of ``entries``, the checksum entry left out.

    Parameters
    ----------
    entries : Mapping of str to object
        Flat metadata entries (strings and integers).

    Returns
    -------
    bytes
        UTF-8 of ``json.dumps(entries, sort_keys=True, separators=(",", ":"),
        ensure_ascii=False)``.
    """
    body = {k: v for k, v in entries.items() if k != CRC_KEY}
    return json.dumps(body, sort_keys=True, separators=(",", ":"),
                      ensure_ascii=False).encode("utf-8")


def metadata_crc32(entries: Mapping[str, object]) -> str:
    """The ``crc32`` entry of ``entries``.

    Parameters
    ----------
    entries : Mapping of str to object
        Flat metadata entries; a ``crc32`` entry among them is ignored.

    Returns
    -------
    str
        ``zlib.crc32`` of :func:`canonical`, 8 lower-case hex digits.
    """
    return f"{zlib.crc32(canonical(entries)):08x}"


def with_crc32(entries: Mapping[str, object]) -> dict[str, object]:
    """``entries`` and their checksum entry.

    Parameters
    ----------
    entries : Mapping of str to object
        Flat metadata entries.

    Returns
    -------
    dict of str to object
        A copy of ``entries`` with ``crc32`` set by :func:`metadata_crc32`.
    """
    out = dict(entries)
    out[CRC_KEY] = metadata_crc32(entries)
    return out


def metadata_problem(entries: Mapping[str, object], known: Iterable[str]) -> str | None:
    """Why ``entries`` (as read) cannot be trusted, or None.

    Parameters
    ----------
    entries : Mapping of str to object
        The metadata entries decoded from a file.
    known : iterable of str
        The keys a log without a checksum may hold.

    Returns
    -------
    str or None
        A checksum that disagrees, or, without a checksum, a key not in ``known``; None when
        the entries can be trusted.
    """
    if CRC_KEY in entries:
        stored = entries[CRC_KEY]
        if not isinstance(stored, str) or stored != metadata_crc32(entries):
            return "metadata checksum mismatch (corrupt file)"
        return None
    unknown = sorted(set(entries) - set(known))
    if unknown:
        return (f"metadata without a checksum holds unknown key {unknown[0][:40]!r} "
                "(corrupt file)")
    return None


__all__ = ["CRC_KEY", "canonical", "metadata_crc32", "metadata_problem", "with_crc32"]
