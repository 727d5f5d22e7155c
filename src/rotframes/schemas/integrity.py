"""The checksum of a log's ``rotframes`` metadata, shared by the writers and the readers.

Both formats carry the metadata as flat key -> value entries: the .mcap ``rotframes``
Metadata record (string -> string) and the .rrd ``rotframes`` recording property (one
column per key: strings and integers).  The checksum entry ``crc32`` holds the CRC-32
(``zlib.crc32``) of the *canonical content* of every other entry, as 8 lower-case hex
digits: the UTF-8 bytes of ``json.dumps(entries, sort_keys=True, separators=(",", ":"),
ensure_ascii=False)``.  A reader recomputes it from the entries it decoded, so a flipped byte
in a key, a value or the checksum itself is an error, also in a cut file that has no
file-level CRC.

A log without the entry (written by rotframes before it was added, or by another program)
is read as before, under the same schema version; so that a flipped byte in the name
``crc32`` cannot pass for such a log, its metadata must then hold only known keys.
"""

from __future__ import annotations

import json
import zlib
from collections.abc import Iterable, Mapping

#: Name of the checksum entry in the .mcap Metadata record and the .rrd property.
CRC_KEY = "crc32"


def canonical(entries: Mapping[str, object]) -> bytes:
    """The canonical bytes of ``entries`` (the checksum entry left out)."""
    body = {k: v for k, v in entries.items() if k != CRC_KEY}
    return json.dumps(body, sort_keys=True, separators=(",", ":"),
                      ensure_ascii=False).encode("utf-8")


def metadata_crc32(entries: Mapping[str, object]) -> str:
    """The ``crc32`` entry of ``entries``: 8 lower-case hex digits."""
    return f"{zlib.crc32(canonical(entries)):08x}"


def with_crc32(entries: Mapping[str, object]) -> dict[str, object]:
    """``entries`` and their checksum entry."""
    out = dict(entries)
    out[CRC_KEY] = metadata_crc32(entries)
    return out


def metadata_problem(entries: Mapping[str, object], known: Iterable[str]) -> str | None:
    """Why ``entries`` (as read) cannot be trusted, or None: a checksum that disagrees, or,
    without a checksum, a key that is not one of ``known``."""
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
