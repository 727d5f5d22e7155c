"""EuRoC MAV CSV files: ground truth (``state_groundtruth_estimate0``) and IMU (``imu0``).

Columns found by name (or the standard order without a header), every line validated,
stamps parsed exactly as int64 ns, never through a float (:func:`~.textlines.read_table`);
the columns and frames are in :func:`read_euroc`'s notes.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rotframes.errors import FileFormatError
from rotframes.formats.base import Format
from rotframes.formats.streams import ForeignLog, ImuStream, PoseStream, TwistStream
from rotframes.formats.texthead import head_lines, header, is_number
from rotframes.formats.textlines import read_table

if TYPE_CHECKING:
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection

PARENT, CHILD = "R", "S"
GT_COLUMNS = ("timestamp", "p_RS_R_x", "p_RS_R_y", "p_RS_R_z", "q_RS_w", "q_RS_x", "q_RS_y",
              "q_RS_z", "v_RS_R_x", "v_RS_R_y", "v_RS_R_z", "b_w_RS_S_x", "b_w_RS_S_y",
              "b_w_RS_S_z", "b_a_RS_S_x", "b_a_RS_S_y", "b_a_RS_S_z")
IMU_COLUMNS = ("timestamp", "w_RS_S_x", "w_RS_S_y", "w_RS_S_z", "a_RS_S_x", "a_RS_S_y",
               "a_RS_S_z")
#: header names that tell a ground-truth file, an IMU file (all of them in the header)
GT_HEADER = ("p_RS_R_x", "q_RS_w")
IMU_HEADER = ("w_RS_S_x", "a_RS_S_x")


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


def sniff(path: Path, head: bytes) -> str | None:
    """The kind of a EuRoC folder or CSV file.

    Parameters
    ----------
    path : Path
        A file or folder.
    head : bytes
        The file's first bytes (b"" for a folder).

    Returns
    -------
    str or None
        ``"euroc"`` (a ``mav0`` folder or its parent, :func:`euroc_folder`),
        ``"euroc-groundtruth"`` / ``"euroc-imu"`` (a CSV file, by its header's names or,
        without one, by its first line: 17 or 7 comma-separated numbers, an integer stamp
        first), else None.
    """
    if path.is_dir():
        return "euroc" if euroc_folder(path) is not None else None
    lines = head_lines(head)
    if lines is None:
        return None
    names = header(lines)
    if all(c in names for c in GT_HEADER):
        return "euroc-groundtruth"
    if all(c in names for c in IMU_HEADER):
        return "euroc-imu"
    data = lines[1]
    if data is None:
        return None
    fields = [x.strip() for x in data.split(",")]
    if len(fields) > 1 and all(is_number(x) for x in fields) and fields[0].isdigit():
        return {len(GT_COLUMNS): "euroc-groundtruth", len(IMU_COLUMNS): "euroc-imu"}.get(
            len(fields))
    return None


def _table(path: str, expected: tuple[str, ...]) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(t_ns (N,) int64, {column: (N,) float64}) of a EuRoC CSV file, every line validated."""
    table = read_table(path, "EuRoC CSV", comma=True, stamp="ns", header=True,
                       columns=None)
    names = table.names if table.names is not None else list(expected)
    if "timestamp" not in names[:1]:
        raise FileFormatError(f"{path}: EuRoC CSV whose first column is {names[0]!r}, "
                              f"not timestamp")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise FileFormatError(f"{path}: EuRoC CSV header names column(s) {', '.join(twice)} "
                              "twice: which one holds the values is not known")
    vals = table.values
    if vals.shape[1] != len(names) - 1:
        raise FileFormatError(f"{path}: EuRoC CSV lines have {vals.shape[1] + 1} columns, "
                              f"expected {len(names)} ({', '.join(names)})")
    assert table.t_ns is not None
    cols = {n: vals[:, k] for k, n in enumerate(names[1:])}
    return table.t_ns, cols


def _stack(path: str, cols: dict[str, np.ndarray], names: tuple[str, ...],
           required: bool = True) -> np.ndarray | None:
    missing = [n for n in names if n not in cols]
    if missing:
        if required:
            raise FileFormatError(f"{path}: EuRoC CSV without column(s) {', '.join(missing)}; "
                                  f"it has {', '.join(cols)}")
        return None
    return np.stack([cols[n] for n in names], axis=1)


def read_groundtruth(path: str) -> ForeignLog:
    """A ``state_groundtruth_estimate0/data.csv`` file: pose, v_RS_R, biases.

    Parameters
    ----------
    path : str
        The CSV file (columns found by name; without a header, the standard 17 columns).

    Returns
    -------
    ForeignLog
        The pose of S in R (positions (N, 3) float64, m; quaternions (N, 4) float64 x, y, z,
        w; stamps (N,) int64 ns), ``v_RS_R`` as a TwistStream with ``frame = "R"``, and the
        biases in ``extras``.
    """
    t, cols = _table(path, GT_COLUMNS)
    p = _stack(path, cols, ("p_RS_R_x", "p_RS_R_y", "p_RS_R_z"))
    q = _stack(path, cols, ("q_RS_x", "q_RS_y", "q_RS_z", "q_RS_w"))
    pose = PoseStream(f"{path} columns p_RS_R_x p_RS_R_y p_RS_R_z q_RS_x q_RS_y q_RS_z q_RS_w",
                      PARENT, CHILD, t, p, q)  # type: ignore[arg-type]
    twists = ()
    v = _stack(path, cols, ("v_RS_R_x", "v_RS_R_y", "v_RS_R_z"), required=False)
    if v is not None:
        field = f"{path} columns v_RS_R_x v_RS_R_y v_RS_R_z"
        twists = (TwistStream(field, PARENT, CHILD, PARENT, t, v, None, field, ""),)
    extras = {}
    for name in ("b_w_RS_S", "b_a_RS_S"):
        b = _stack(path, cols, tuple(f"{name}_{c}" for c in "xyz"), required=False)
        if b is not None:
            extras[name] = (t, b)
    return ForeignLog(path, "euroc-groundtruth", ((path, "EuRoC ground truth"),),
                      poses=(pose,), twists=twists, extras=extras)


def read_imu(path: str) -> ForeignLog:
    """An ``imu0/data.csv`` file: gyro and accelerometer in S axes.

    Parameters
    ----------
    path : str
        The CSV file (columns ``w_RS_S_*``, ``a_RS_S_*``; without a header, the standard 7).

    Returns
    -------
    ForeignLog
        One ImuStream with ``frame = "S"``: ω (N, 3) float64, rad/s, specific force (N, 3)
        float64, m/s², stamps (N,) int64 ns.
    """
    t, cols = _table(path, IMU_COLUMNS)
    w = _stack(path, cols, ("w_RS_S_x", "w_RS_S_y", "w_RS_S_z"))
    a = _stack(path, cols, ("a_RS_S_x", "a_RS_S_y", "a_RS_S_z"))
    imu = ImuStream(path, CHILD, t, w, a, f"{path} columns w_RS_S_x w_RS_S_y w_RS_S_z",
                    f"{path} columns a_RS_S_x a_RS_S_y a_RS_S_z")
    return ForeignLog(path, "euroc-imu", ((path, "EuRoC IMU"),), imus=(imu,))


def read_euroc(path: str | os.PathLike[str], fmt: str) -> ForeignLog:
    """A EuRoC CSV file or a ``mav0`` folder.

    Parameters
    ----------
    path : str or os.PathLike
        The file or folder.
    fmt : str
        ``"euroc-groundtruth"`` or ``"euroc-imu"`` (one file), or ``"euroc"`` (a folder: both
        files, whichever exist), as :func:`~rotframes.formats.registry.detect` named it.

    Returns
    -------
    ForeignLog
        The streams of :func:`read_groundtruth` and/or :func:`read_imu`.

    Notes
    -----
    Ground truth columns (any order, found by name; units in brackets are ignored)::

        #timestamp, p_RS_R_x, p_RS_R_y, p_RS_R_z, q_RS_w, q_RS_x, q_RS_y, q_RS_z,
        v_RS_R_x, v_RS_R_y, v_RS_R_z, b_w_RS_S_x, …, b_a_RS_S_x, …

    ``p_RS_R`` is the body/sensor frame S's origin in the reference frame R (b in S = R
    components), ``q_RS`` (scalar first in the file, reordered to x, y, z, w) rotates S
    components into R components, ``v_RS_R`` is ∂R b in R components (a TwistStream with
    ``frame = "R"``, no angular part), the biases ``b_w_RS_S``, ``b_a_RS_S`` go to
    ``ForeignLog.extras``.  IMU columns ``w_RS_S_*`` (rad/s) and ``a_RS_S_*`` (m/s², specific
    force) are in S axes: an ImuStream with ``frame = "S"``.  Stamps are integer nanoseconds,
    parsed as int64 (never through a float).  A file without a header line is read in the
    standard column order (17 or 7 columns).
    """
    path = os.fspath(path)
    if fmt == "euroc-groundtruth":
        return read_groundtruth(path)
    if fmt == "euroc-imu":
        return read_imu(path)
    mav0 = euroc_folder(Path(path))
    if mav0 is None:
        raise FileFormatError(f"{path}: no EuRoC mav0 folder (state_groundtruth_estimate0/"
                              f"data.csv or imu0/data.csv)")
    gt_path = mav0 / "state_groundtruth_estimate0" / "data.csv"
    imu_path = mav0 / "imu0" / "data.csv"
    gt = read_groundtruth(str(gt_path)) if gt_path.is_file() else None
    imu = read_imu(str(imu_path)) if imu_path.is_file() else None
    parts = [x for x in (gt, imu) if x is not None]
    return ForeignLog(
        path, "euroc", tuple(t for x in parts for t in x.topics),
        poses=gt.poses if gt else (), twists=gt.twists if gt else (),
        imus=imu.imus if imu else (), extras=gt.extras if gt else {})


def read(found: Detected, selection: Selection) -> ForeignLog:
    """The registry's reader (:class:`~rotframes.formats.base.ForeignReader`)."""
    return read_euroc(found.path, found.kind)


#: the format's declaration (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("euroc", sniff, foreign=lambda: read, reads="EuRoC CSV or mav0 folder",
                  kinds=(("euroc", "EuRoC mav0 folder"),
                         ("euroc-groundtruth", "EuRoC ground-truth CSV"),
                         ("euroc-imu", "EuRoC IMU CSV"))),)
