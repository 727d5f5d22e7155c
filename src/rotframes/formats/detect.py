"""What kind of log a path is, from its content (the extension is not trusted).

:func:`detect` names the format (rotframes' own MCAP, .rrd, ROS 2 or Foxglove MCAP, rosbag2,
ROS 1 bag, EuRoC, TUM, or unknown); the readers of :mod:`.read` dispatch on it.
"""

from __future__ import annotations

import io
import os
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rotframes.errors import FileFormatError

MCAP_MAGIC = b"\x89MCAP0\r\n"
ROSBAG1_MAGIC = b"#ROSBAG V2.0"
SQLITE_MAGIC = b"SQLite format 3\x00"
RRD_MAGIC = b"RRF2"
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


def _records(path: Path, f: Any) -> Iterator[Any]:
    """The records of an MCAP stream, each chunk's decompressed (bounded).

    The records of an MCAP stream, those of each chunk decompressed into at most the chunk's
    declared size (the library's own reader would decompress without a bound).
    """
    from mcap.exceptions import EndOfFile
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    from rotframes.formats.mcap.scan import chunk_data

    for rec in StreamReader(f, emit_chunks=True).records:
        if isinstance(rec, Chunk):
            data = chunk_data(path, rec.compression, rec.data, rec.uncompressed_size)
            try:
                yield from StreamReader(io.BytesIO(data), skip_magic=True).records
            except EndOfFile:  # the end of the chunk's records
                pass
        else:
            yield rec


def _mcap_channels(path: Path) -> tuple[str, list[tuple[str, str, str]]]:
    """The profile and channels of an MCAP file.

    (profile, [(topic, message_encoding, schema name)]) from the summary, or from the first
    records when there is none (a truncated file).
    """
    from mcap.reader import make_reader
    from mcap.records import Channel, Header, Schema

    profile = ""
    chans: list[tuple[str, str, str]] = []
    with open(path, "rb") as f:
        try:
            summary = make_reader(f).get_summary()
            header = make_reader(f).get_header()
            profile = header.profile
        except Exception:  # noqa: BLE001 - no usable summary: scan from the start
            summary = None
        if summary is not None and summary.channels:
            for c in summary.channels.values():
                s = summary.schemas.get(c.schema_id)
                chans.append((c.topic, c.message_encoding, s.name if s else ""))
            return profile, chans
        f.seek(0)
        schemas: dict[int, str] = {}
        try:
            for k, rec in enumerate(_records(path, f)):
                if isinstance(rec, Header):
                    profile = rec.profile
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec.name
                elif isinstance(rec, Channel):
                    chans.append((rec.topic, rec.message_encoding, schemas.get(rec.schema_id, "")))
                if k >= _SCAN_RECORDS:
                    break
        except Exception:  # noqa: BLE001 - truncated or corrupt: decide from what was seen
            pass
    return profile, chans


def _detect_mcap(path: Path) -> str:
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
        return comment, s
    return comment, None


def _detect_text(head: bytes) -> str:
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
    return "unknown"


def detect(path: str | os.PathLike[str]) -> str:
    """The format of ``path``, from its content.

    Parameters
    ----------
    path : str or os.PathLike
        A file or folder.

    Returns
    -------
    str
        One of

        - ``"rotframes"``: an MCAP file with a ``/rotframes/state`` topic (rotframes' own log:
          the caller keeps its native reader), ``"rrd"``: a Rerun recording (``RRF2`` magic);
        - ``"ros2-mcap"``: MCAP with profile ``ros2`` or CDR channels; ``"foxglove-mcap"``:
          MCAP with ``foxglove.*`` schemas; ``"mcap"``: any other MCAP;
        - ``"rosbag2"``: a folder with ``metadata.yaml`` (sqlite3 ``.db3`` or ``.mcap``
          storage), or a ``.db3`` file inside one; ``"ros1-bag"``: ``#ROSBAG V2.0``;
        - ``"euroc"``: a EuRoC ``mav0`` folder (or its parent) (:func:`euroc_folder`);
          ``"euroc-groundtruth"``, ``"euroc-imu"``: one of its CSV files (by their header);
        - ``"tum"``: whitespace-separated lines of 8 numbers ``timestamp tx ty tz qx qy qz
          qw``, ``#`` comments;
        - ``"unknown"``: anything else.

    Raises
    ------
    FileFormatError
        A missing or unreadable path.
    """
    p = Path(path)
    if p.is_dir():
        if (p / "metadata.yaml").is_file():
            return "rosbag2"
        if euroc_folder(p) is not None:
            return "euroc"
        return "unknown"
    try:
        with open(p, "rb") as f:
            head = f.read(4096)
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None
    if head.startswith(MCAP_MAGIC):
        return _detect_mcap(p)
    if head.startswith(ROSBAG1_MAGIC):
        return "ros1-bag"
    if head.startswith(RRD_MAGIC) and len(head) >= 8:
        return "rrd"
    if head.startswith(SQLITE_MAGIC):
        return "rosbag2" if (p.parent / "metadata.yaml").is_file() else "unknown"
    if not head or b"\x00" in head:
        return "unknown"
    return _detect_text(head)


__all__ = ["detect", "euroc_folder"]
