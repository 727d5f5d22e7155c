"""What kind of MCAP a file is, from its channels (the MCAP format's content sniff).

The channels come from the summary, or from the first records of a file without one (a
truncated file), read by the one walk of :mod:`.records`.  The answer is remembered for the
file as it is, since both the MCAP format's sniff (rotframes' own log) and the robot-log
MCAP's (:mod:`rotframes.formats.mcap_robot`) ask.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

#: the file's first bytes (``mcap.writer.MCAP0_MAGIC``, here without importing the protobuf
#: stack of :mod:`.layout` for every file detected)
MCAP_MAGIC = b"\x89MCAP0\r\n"
#: the channel of rotframes' own log (named first in its file): ``layout.STATE_TOPIC``, here
#: for the same reason (a test holds the two equal)
STATE_TOPIC = "/rotframes/state"
#: Records read from the start of an MCAP file that has no summary, to find its channels.
_SCAN_RECORDS = 256

_KINDS: dict[tuple[str, int, int, int, int], str] = {}


def _channels(path: Path) -> tuple[str, list[tuple[str, str, str]]]:
    """(profile, [(topic, message_encoding, schema name)]) of an MCAP file."""
    from rotframes.formats.mcap.layout import Opcode
    from rotframes.formats.mcap.records import (
        RecordWalk,
        index_chunk,
        parse_channel,
        parse_schema,
        read_summary,
        string,
    )

    profile = ""
    chans: list[tuple[str, str, str]] = []
    with open(path, "rb") as f:
        summary = read_summary(f)
        if summary is not None and summary.channels:
            for c in summary.channels.values():
                s = summary.schemas.get(c.schema_id)
                chans.append((c.topic, c.message_encoding, s.name if s else ""))
            return summary.profile, chans
        f.seek(0)
        schemas: dict[int, str] = {}

        def on_record(op: int, body: Any) -> None:
            if op == Opcode.SCHEMA:
                s = parse_schema(body)
                schemas[s.id] = s.name
            elif op == Opcode.CHANNEL:
                c = parse_channel(body)
                chans.append((c.topic, c.message_encoding, schemas.get(c.schema_id, "")))

        walk = RecordWalk(path, f)
        try:
            for k, (op, body, at) in enumerate(walk.records()):
                if op == Opcode.HEADER:
                    profile = string(body, 0)[0]
                elif op == Opcode.CHUNK:
                    index_chunk(path, at, walk.decompress(body, at), on_record)
                else:
                    on_record(op, body)
                if k >= _SCAN_RECORDS or any(c[0] == STATE_TOPIC for c in chans):
                    break  # enough seen (a rotframes log names its state channel first)
        except Exception:  # noqa: BLE001 - corrupt: decide from what was seen
            pass
    return profile, chans


def mcap_kind(path: Path) -> str:
    """The kind of an MCAP file, from its channels.

    Parameters
    ----------
    path : Path
        A file starting with the MCAP magic.

    Returns
    -------
    str
        ``"rotframes"`` (a ``/rotframes/state`` channel), ``"ros2-mcap"`` (profile ``ros2``
        or a CDR channel), ``"foxglove-mcap"`` (``foxglove.*`` schemas) or ``"mcap"``.
    """
    st = os.stat(path)
    key = (str(Path(path).resolve()), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)
    if key in _KINDS:
        return _KINDS[key]
    profile, chans = _channels(path)
    if any(topic == STATE_TOPIC for topic, _e, _s in chans):
        kind = "rotframes"
    elif profile == "ros2" or any(enc == "cdr" for _t, enc, _s in chans):
        kind = "ros2-mcap"
    elif any(name.startswith("foxglove.") for _t, _e, name in chans):
        kind = "foxglove-mcap"
    else:
        kind = "mcap"
    if len(_KINDS) > 64:
        _KINDS.clear()
    _KINDS[key] = kind
    return kind


__all__ = ["MCAP_MAGIC", "STATE_TOPIC", "mcap_kind"]
