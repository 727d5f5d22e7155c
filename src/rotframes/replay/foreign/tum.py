"""TUM trajectories: ``timestamp tx ty tz qx qy qz qw`` per line, ``#`` comments.

Whitespace-separated; the timestamp is in seconds.  It is converted to int64 nanoseconds
from its decimal text (``1305031102.175304`` → ``1305031102175304000``), not through a
float, so stamps with up to 9 decimals are exact (more decimals are truncated; exponent
notation goes through float64 and is rounded to the nanosecond).  The pose is of the body
(``child = "body"``) in the world (``parent = "world"``); the quaternion is read as written
(x, y, z, w), not renormalised.
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from rotframes.errors import FileFormatError

from .streams import ForeignLog, PoseStream

COLUMNS = ("timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw")
PARENT, CHILD = "world", "body"


def seconds_text_to_ns(stamps: np.ndarray) -> np.ndarray:
    """(N,) decimal strings of seconds → (N,) int64 ns, exact to 9 decimals."""
    s = np.char.strip(stamps.astype(str))
    if np.any(np.char.find(np.char.lower(s), "e") >= 0):
        return np.round(s.astype(np.float64) * 1e9).astype(np.int64)
    neg = np.char.startswith(s, "-")
    s = np.char.lstrip(s, "+-")
    parts = np.char.partition(s, ".")
    whole = np.where(parts[:, 0] == "", "0", parts[:, 0]).astype(np.int64)
    # pad to 9 digits, then the cast to a 9-character dtype truncates longer fractions
    frac9 = np.char.ljust(parts[:, 2], 9, "0").astype("U9")
    ns = whole * 1_000_000_000 + frac9.astype(np.int64)
    return np.where(neg, -ns, ns)


def read_tum(path: str | os.PathLike[str]) -> ForeignLog:
    """Read a TUM trajectory file into one PoseStream (world → body)."""
    path = os.fspath(path)
    try:
        with warnings.catch_warnings():  # numpy's note on blank lines in str mode
            warnings.simplefilter("ignore", UserWarning)
            table = np.loadtxt(path, dtype=str, comments="#", ndmin=2)
    except ValueError as exc:
        raise FileFormatError(f"{path}: not a TUM trajectory ({exc})") from None
    if table.size == 0:
        raise FileFormatError(f"{path}: TUM trajectory with no samples")
    if table.shape[1] != 8:
        raise FileFormatError(f"{path}: TUM lines have {table.shape[1]} columns, expected 8 "
                              f"({' '.join(COLUMNS)})")
    try:
        t_ns = seconds_text_to_ns(table[:, 0])
        values = table[:, 1:].astype(np.float64)
    except ValueError as exc:
        raise FileFormatError(f"{path}: not a TUM trajectory ({exc})") from None
    pose = PoseStream(f"{path} columns {' '.join(COLUMNS[1:])}", PARENT, CHILD, t_ns,
                      np.ascontiguousarray(values[:, :3]), np.ascontiguousarray(values[:, 3:]))
    return ForeignLog(path, "tum", ((path, "TUM trajectory"),), poses=(pose,))
