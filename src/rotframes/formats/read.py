"""``read_foreign(path)``: any supported foreign log to a :class:`ForeignLog`.

The format comes from :func:`~.detect.detect` (the content, not the extension).  Every
failure is a one-line :class:`FileFormatError` naming the file and what was found (its
topics and their types) — never a library traceback.
"""

from __future__ import annotations

import os

from rotframes.errors import FileFormatError
from rotframes.formats.detect import detect
from rotframes.formats.streams import ForeignLog

FORMATS = ("ros2-mcap", "foxglove-mcap", "mcap", "rosbag2", "ros1-bag", "tum",
           "euroc-groundtruth", "euroc-imu", "euroc")


def describe_topics(log: ForeignLog) -> str:
    """The topics of ``log`` with their types, for messages.

    Parameters
    ----------
    log : ForeignLog
        A read foreign log.

    Returns
    -------
    str
        ``/a (pkg/msg/A), /b (pkg/msg/B)`` or ``no topics``.
    """
    if not log.topics:
        return "no topics"
    return ", ".join(f"{t} ({ty})" for t, ty in log.topics)


def _dispatch(path: str, fmt: str) -> ForeignLog:
    if fmt in ("ros2-mcap", "foxglove-mcap", "mcap"):
        from rotframes.formats.mcap.foreign import read_mcap

        return read_mcap(path, fmt)
    if fmt in ("rosbag2", "ros1-bag"):
        from rotframes.formats.ros.rosbag import read_rosbag

        return read_rosbag(path, fmt)
    if fmt == "tum":
        from rotframes.formats.tum import read_tum

        return read_tum(path)
    from rotframes.formats.euroc import read_euroc

    return read_euroc(path, fmt)


def read_foreign(path: str | os.PathLike[str]) -> ForeignLog:
    """Read every pose, twist, IMU and transform stream of ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        A foreign log: ROS 2 or Foxglove MCAP, rosbag2, ROS 1 bag, TUM or EuRoC.

    Returns
    -------
    ForeignLog
        Its streams, float64 arrays with exact int64 ns stamps.

    Raises
    ------
    FileFormatError
        ``path`` is missing, of no supported format (a rotframes log: use the native
        reader), corrupt, truncated, empty, or holds nothing that maps onto a stream.
    """
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileFormatError(f"{path}: no such file or folder")
    fmt = detect(path)
    if fmt in ("rotframes", "rrd"):
        raise FileFormatError(f"{path}: a rotframes log, not a foreign one (read it with "
                              f"rotframes.load)")
    if fmt not in FORMATS:
        size = os.path.getsize(path) if os.path.isfile(path) else None
        what = "an empty file" if size == 0 else "not a recognised log"
        raise FileFormatError(
            f"{path}: {what} (expected ROS 2 / Foxglove MCAP, rosbag2 folder, ROS 1 .bag, "
            f"TUM trajectory, EuRoC CSV or mav0 folder)")
    try:
        log = _dispatch(path, fmt)
    except FileFormatError:
        raise
    except (RecursionError, MemoryError):
        raise
    except Exception as exc:  # noqa: BLE001 - any library failure is an unreadable file
        msg = str(exc).splitlines()[0] if str(exc) else ""
        raise FileFormatError(
            f"{path}: unreadable {fmt} ({type(exc).__name__}{': ' + msg if msg else ''})"
        ) from None
    if not (log.poses or log.twists or log.imus or log.tf or log.tf_static):
        raise FileFormatError(
            f"{path}: {fmt} with no pose, twist, IMU or transform messages; found "
            f"{describe_topics(log)}")
    return log
