"""TUM trajectories: ``timestamp tx ty tz qx qy qz qw`` per line, ``#`` comments.

The pose is of ``"body"`` in ``"world"``, the quaternion read as written (not renormalised),
the stamps converted from their decimal text (:func:`seconds_text_to_ns`).
"""

from __future__ import annotations

import os
import warnings

import numpy as np

from rotframes.errors import FileFormatError
from rotframes.formats.streams import ForeignLog, PoseStream

COLUMNS = ("timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw")
PARENT, CHILD = "world", "body"


def seconds_text_to_ns(stamps: np.ndarray) -> np.ndarray:
    """Decimal strings of seconds to exact integer nanoseconds, not through a float.

    Parameters
    ----------
    stamps : (N,) str
        Seconds as written (``1305031102.175304``); up to 9 decimals are exact, more are
        truncated, exponent notation goes through float64 and is rounded to the nanosecond.

    Returns
    -------
    (N,) int64
        The stamps, ns.
    """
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
    """Read a TUM trajectory file into one PoseStream (world → body).

    Parameters
    ----------
    path : str or os.PathLike
        Lines ``timestamp tx ty tz qx qy qz qw``, whitespace-separated, ``#`` comments.

    Returns
    -------
    ForeignLog
        One pose of ``"body"`` in ``"world"``: positions (N, 3) float64, m, quaternions
        (N, 4) float64 (x, y, z, w) as written, stamps (N,) int64 ns.

    Raises
    ------
    FileFormatError
        Not a TUM trajectory, no samples, or lines of other than 8 columns.
    """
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
