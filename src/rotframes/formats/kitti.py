"""KITTI odometry poses: 12 numbers a line, the camera's pose ``[R | t]`` in the first camera.

Each line is the 3×4 matrix ``[R | t]`` row by row that takes a point's coordinates in the
camera at frame i to the first camera's (frame 0) coordinates, ``p_0 = R p_i + t``: t is the
camera's origin in the first camera's frame (b in S components) and R rotates camera
components into first-camera ones (KITTI's devkit, ``poses/XX.txt``).  Camera axes: x right,
y down, z forward.  The stamps come from ``times.txt`` beside the file (or in
``../sequences/XX/``, the odometry dataset's layout), one time in seconds a line, or from a
sample rate.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.errors import FileFormatError, ParameterError
from rotframes.formats.base import Format
from rotframes.formats.streams import ForeignLog, PoseStream
from rotframes.formats.texthead import numeric_words
from rotframes.formats.textlines import read_table

if TYPE_CHECKING:
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection

PARENT, CHILD = "cam0", "camera"
#: a first line whose 3×3 block is this far from a rotation is not a KITTI pose
ROTATION_TOL = 1e-2
#: ``--rate`` bounds, Hz: above 1 GHz the stamps (whole ns) would repeat
MIN_RATE, MAX_RATE = 1e-6, 1e9
#: the longest span of stamps from a rate, ns (2^62: its sums and differences stay int64)
MAX_SPAN_NS = float(2**62)


def looks_like_pose(words: Sequence[str]) -> bool:
    """Whether 12 numbers read as a 3×4 ``[R | t]`` whose R is a rotation.

    Parameters
    ----------
    words : sequence of str
        The numbers of one line.

    Returns
    -------
    bool
    """
    try:
        m = np.array([float(w) for w in words], dtype=np.float64).reshape(3, 4)
    except ValueError:
        return False
    R = m[:, :3]
    return bool(np.all(np.isfinite(m)) and np.abs(R @ R.T - np.eye(3)).max() < ROTATION_TOL
                and abs(np.linalg.det(R) - 1.0) < ROTATION_TOL)


def times_file(path: Path) -> Path | None:
    """The ``times.txt`` of a pose file: beside it, or ``../sequences/<stem>/times.txt``."""
    for cand in (path.with_name("times.txt"),
                 path.parent.parent / "sequences" / path.stem / "times.txt"):
        if cand.is_file():
            return cand
    return None


def read_kitti(path: str | os.PathLike[str], rate: float | None = None) -> ForeignLog:
    """Read a KITTI pose file into one PoseStream (``cam0`` → ``camera``).

    Parameters
    ----------
    path : str or os.PathLike
        ``poses/XX.txt``: lines of 12 numbers.
    rate : float, optional
        Sample rate, Hz, when there is no ``times.txt`` (:func:`times_file`); stamps ``k/rate``
        s rounded to the nanosecond.  A ``times.txt`` wins over it.

    Returns
    -------
    ForeignLog
        Format ``"kitti"``: positions (N, 3) float64 m, quaternions (N, 4) x, y, z, w from R
        (camera → first camera), stamps (N,) int64 ns; no measured streams.

    Raises
    ------
    FileFormatError
        A line of other than 12 numbers or not numbers (its line named), an R that is no
        rotation, no stamps (no ``times.txt`` and no rate), or as many stamps as poses not.
    """
    path = os.fspath(path)
    # every line validated, a malformed number named with its line (formats/textlines.py)
    table = read_table(path, "KITTI pose file", columns=12, stamp=None)
    m = table.values.reshape(-1, 3, 4)
    R, t = m[:, :, :3], np.ascontiguousarray(m[:, :, 3])
    if not np.isfinite(m).all():
        k = int(np.flatnonzero(~np.isfinite(m).reshape(len(m), -1).all(axis=1))[0])
        raise FileFormatError(f"{path}: KITTI pose {k + 1}: not finite")
    err = np.abs(R @ R.transpose(0, 2, 1) - np.eye(3)).max(axis=(1, 2))
    det = np.linalg.det(R)
    bad = np.flatnonzero((err > ROTATION_TOL) | (np.abs(det - 1.0) > ROTATION_TOL))
    if bad.size:
        k = int(bad[0])
        raise FileFormatError(f"{path}: KITTI pose {k + 1}: its 3×3 block is not a rotation "
                              f"(|R Rᵀ − I| = {err[k]:.2g}, det {det[k]:.6g})")
    tf = times_file(Path(path))
    if tf is not None:
        times = read_table(tf, "KITTI times.txt", columns=1, stamp="s")  # exact stamps
        assert times.t_ns is not None
        t_ns = times.t_ns
        if t_ns.shape[0] != m.shape[0]:
            raise FileFormatError(f"{tf}: {t_ns.shape[0]} times for {m.shape[0]} poses in "
                                  f"{path}")
        stamps = f"{tf} (seconds)"
    elif rate is not None:
        hz = float(rate)
        span = (m.shape[0] - 1) * 1e9 / hz if np.isfinite(hz) and hz > 0 else np.inf
        if not (np.isfinite(hz) and MIN_RATE <= hz <= MAX_RATE and span <= MAX_SPAN_NS):
            raise ParameterError(
                f"--rate {rate!r}: expected {MIN_RATE:g} to {MAX_RATE:g} Hz, with the "
                f"{m.shape[0]} poses of {path} spanning at most {MAX_SPAN_NS * 1e-9:.3g} s "
                "(int64 ns stamps)")
        t_ns = np.round(np.arange(m.shape[0]) * (1e9 / hz)).astype(np.int64)
        stamps = f"--rate {float(rate):g} Hz"
    else:
        raise FileFormatError(f"{path}: KITTI poses without a times.txt beside them: give "
                              "--rate HZ (10 for the odometry sequences)")
    q = Rotation.from_matrix(R).as_quat()
    pose = PoseStream(f"{path} [R | t] rows, stamps from {stamps}", PARENT, CHILD, t_ns, t, q)
    return ForeignLog(path, "kitti", ((path, "KITTI poses"),), poses=(pose,),
                      coordinates={"S": "RDF", "Sp": "RDF"})


def sniff(path: Path, head: bytes) -> str | None:
    """``"kitti"`` for a file whose first data line is 12 numbers, a 3×4 ``[R | t]`` whose R
    is a rotation (:func:`looks_like_pose`).

    Parameters
    ----------
    path : Path
        The file (a folder is no pose file).
    head : bytes
        Its first bytes.

    Returns
    -------
    str or None
    """
    words = numeric_words(path, head)
    return "kitti" if words is not None and len(words) == 12 and looks_like_pose(words) else None


def read(found: Detected, selection: Selection) -> ForeignLog:
    """The registry's reader (:class:`~rotframes.formats.base.ForeignReader`): its reader
    option is the selection's ``rate``."""
    return read_kitti(found.path, selection.rate)


#: the format's declaration (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("kitti", sniff, foreign=lambda: read, reads="KITTI poses",
                  options=("rate",), kinds=(("kitti", "KITTI poses"),)),)
