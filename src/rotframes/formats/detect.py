"""What kind of log a path is, from its content (the extension is not trusted).

The content sniffs behind the registry's :func:`~rotframes.formats.registry.detect`, which
names the kind of log (rotframes' own MCAP, .rrd, ROS 2 or Foxglove MCAP, rosbag2, ROS 1
bag, EuRoC, TUM, or unknown) and its format.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROSBAG1_MAGIC = b"#ROSBAG V2.0"
SQLITE_MAGIC = b"SQLite format 3\x00"
RRD_MAGIC = b"RRF2"
ULOG_MAGIC = b"ULog\x01\x12\x35"
STATE_TOPIC = "/rotframes/state"
#: Records read from the start of an MCAP file that has no summary, to find its channels.
_SCAN_RECORDS = 256

_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")
EUROC_GT_COLUMNS = ("p_RS_R_x", "q_RS_w", "v_RS_R_x", "b_w_RS_S_x", "b_a_RS_S_x")
EUROC_IMU_COLUMNS = ("w_RS_S_x", "a_RS_S_x")


def euroc_folder(path: Path) -> Path | None:
    """The ``mav0`` folder of a EuRoC sequence given it or its parent.

    Parameters
    ----------
    path : Path
        A folder.

    Returns
    -------
    Path or None
        The ``mav0`` folder holding ``state_groundtruth_estimate0/data.csv`` and/or
        ``imu0/data.csv``, else None.
    """
    for cand in (path, path / "mav0"):
        if ((cand / "state_groundtruth_estimate0" / "data.csv").is_file()
                or (cand / "imu0" / "data.csv").is_file()):
            return cand
    return None


def _mcap_channels(path: Path) -> tuple[str, list[tuple[str, str, str]]]:
    """The profile and channels of an MCAP file.

    (profile, [(topic, message_encoding, schema name)]) from the summary, or from the first
    records when there is none (a truncated file), read by the one walk of
    :mod:`rotframes.formats.mcap.records` (chunks decompressed into at most their declared
    size).
    """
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


def detect_mcap(path: Path) -> str:
    """The kind of an MCAP file, from its channels.

    Parameters
    ----------
    path : Path
        A file starting with the MCAP magic.

    Returns
    -------
    str
        ``"rotframes"``, ``"ros2-mcap"``, ``"foxglove-mcap"`` or ``"mcap"``
        (:func:`~rotframes.formats.registry.detect`).
    """
    profile, chans = _mcap_channels(path)
    if any(topic == STATE_TOPIC for topic, _e, _s in chans):
        return "rotframes"
    if profile == "ros2" or any(enc == "cdr" for _t, enc, _s in chans):
        return "ros2-mcap"
    if any(name.startswith("foxglove.") for _t, _e, name in chans):
        return "foxglove-mcap"
    return "mcap"


def _first_data_line(text: str) -> tuple[str | None, str | None]:
    """(first comment line, first non-comment non-empty line) of ``text``."""
    comment = None
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            comment = comment or s
            continue
        data = s.split("#", 1)[0].strip()  # a trailing comment is a comment (textlines)
        if data:
            return comment, data
    return comment, None


def detect_text(head: bytes) -> str:
    """The kind of a text log from its first bytes.

    Parameters
    ----------
    head : bytes
        The file's first bytes.

    Returns
    -------
    str
        ``"euroc-groundtruth"``, ``"euroc-imu"``, ``"tum"`` or ``"unknown"``
        (:func:`~rotframes.formats.registry.detect`).
    """
    if not head or b"\x00" in head:
        return "unknown"
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        # the head may end mid-character
        try:
            text = head[:-3].decode("utf-8")
        except UnicodeDecodeError:
            return "unknown"
    comment, data = _first_data_line(text)
    header = comment or ""
    if data is not None and not comment and not _NUMBER.match(data.split(",")[0].strip()):
        header = data  # a header line without '#'
    if all(c in header for c in EUROC_GT_COLUMNS[:2]):
        return "euroc-groundtruth"
    if all(c in header for c in EUROC_IMU_COLUMNS):
        return "euroc-imu"
    if data is None:
        return "unknown"
    fields = [x.strip() for x in data.split(",")]
    if len(fields) > 1 and all(_NUMBER.match(x) for x in fields) and fields[0].isdigit():
        if len(fields) == 17:
            return "euroc-groundtruth"
        if len(fields) == 7:
            return "euroc-imu"
    words = data.split()
    if len(words) == 8 and all(_NUMBER.match(w) for w in words):
        return "tum"
    if len(words) == 12 and all(_NUMBER.match(w) for w in words):
        from rotframes.formats.kitti import looks_like_pose

        return "kitti" if looks_like_pose(words) else "unknown"
    return "unknown"


__all__ = ["detect_mcap", "detect_text", "euroc_folder"]
