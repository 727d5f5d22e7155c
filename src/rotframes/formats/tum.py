"""TUM trajectories: ``timestamp tx ty tz qx qy qz qw`` per line, ``#`` comments.

The pose is of ``"body"`` in ``"world"``, the quaternion read as written (not renormalised),
every line validated and the stamps converted exactly from their decimal text, whatever the
notation (:func:`~.textlines.read_table`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rotframes.formats.base import Format
from rotframes.formats.streams import ForeignLog, PoseStream
from rotframes.formats.texthead import numeric_words
from rotframes.formats.textlines import read_table

if TYPE_CHECKING:
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection

COLUMNS = ("timestamp", "tx", "ty", "tz", "qx", "qy", "qz", "qw")
PARENT, CHILD = "world", "body"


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
        Not a TUM trajectory, no samples, a line of other than 8 columns, a malformed number
        or a stamp out of the int64 ns range (the line is named).
    """
    path = os.fspath(path)
    table = read_table(path, "TUM trajectory", columns=len(COLUMNS),
                       stamp="s")
    t_ns, values = table.t_ns, table.values
    assert t_ns is not None
    pose = PoseStream(f"{path} columns {' '.join(COLUMNS[1:])}", PARENT, CHILD, t_ns,
                      np.ascontiguousarray(values[:, :3]), np.ascontiguousarray(values[:, 3:]))
    return ForeignLog(path, "tum", ((path, "TUM trajectory"),), poses=(pose,))


def sniff(path: Path, head: bytes) -> str | None:
    """``"tum"`` for a file whose first data line is 8 whitespace-separated numbers.

    Parameters
    ----------
    path : Path
        The file (a folder is no TUM trajectory).
    head : bytes
        Its first bytes.

    Returns
    -------
    str or None
    """
    words = numeric_words(path, head)
    return "tum" if words is not None and len(words) == 8 else None


def read(found: Detected, selection: Selection) -> ForeignLog:
    """The registry's reader (:class:`~rotframes.formats.base.ForeignReader`)."""
    return read_tum(found.path)


#: the format's declaration (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("tum", sniff, foreign=lambda: read, reads="TUM trajectory",
                  kinds=(("tum", "TUM trajectory"),)),)
