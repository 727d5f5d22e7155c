"""The registry of file formats: the packages that declare them, nothing else.

Each format's package (or module) declares its formats in its own home, as ``FORMATS``: a
tuple of :class:`~rotframes.formats.base.Format` naming its content sniff, the extensions
rotframes writes it under (none for a log only read), its readers and writer (imported when
first used: rerun and the protobuf stack take a while to import), what it reads for
messages and its reader options.  :data:`PACKAGES` lists the packages, in the order their
sniffs are tried (binary magics before text); everything else here is derived from them.

:func:`detect` is called once per file (its answer is remembered for the file as it is: a
rewritten file is detected anew) and the :class:`Detected` it returns is passed on to the
reader.  A new format is one module or package in ``formats/`` with its ``FORMATS`` and one
name in :data:`PACKAGES`.
"""

from __future__ import annotations

import os
from pathlib import Path

from rotframes.errors import FileFormatError
from rotframes.formats import euroc, kitti, mcap, mcap_robot, ros, rrd, tum, ulog
from rotframes.formats.base import (
    Detected,
    ForeignReader,
    Format,
    NativeReader,
    Writer,
    WriterFactory,
    WriterOptions,
)
from rotframes.formats.paths import not_special

#: Every format's package, in the order their sniffs are tried (binary magics first, text
#: last; rotframes' own MCAP before the robot logs' MCAP).
PACKAGES = (rrd, mcap, mcap_robot, ros, euroc, tum, ulog, kitti)

#: Every format, in :data:`PACKAGES` order.
FORMATS: tuple[Format, ...] = tuple(f for p in PACKAGES for f in p.FORMATS)

#: The extensions rotframes writes (and reads its own logs from), in :data:`FORMATS` order.
EXTENSIONS: tuple[str, ...] = tuple(e for f in FORMATS for e in f.extensions)
#: An interrupted recording: ``NAME.<extension>.part``.
PART = ".part"


def natural_block() -> int:
    """The Recorder's natural block: the largest block a format's writer declares.

    Returns
    -------
    int
        Samples per block.
    """
    return max(f.block() for f in FORMATS if f.block is not None)


def by_name(name: str) -> Format:
    """The format called ``name``.

    Parameters
    ----------
    name : str
        e.g. ``"rrd"``, ``"mcap"``.

    Returns
    -------
    Format

    Raises
    ------
    KeyError
        No such format.
    """
    for f in FORMATS:
        if f.name == name:
            return f
    raise KeyError(name)


def native_extension(path: str | os.PathLike[str]) -> str | None:
    """The extension of a rotframes log's name (``.part`` stripped), or None.

    Parameters
    ----------
    path : str or os.PathLike
        A log path.

    Returns
    -------
    str or None
        One of :data:`EXTENSIONS`, or None for another name.
    """
    name = Path(path).name
    if name.endswith(PART):
        name = name[:-len(PART)]
    for ext in EXTENSIONS:
        if name.endswith(ext):
            return ext
    return None


def by_extension(path: str | os.PathLike[str]) -> Format | None:
    """The format a rotframes log is named for (``NAME.rrd``, ``NAME.mcap.part``), or None.

    Parameters
    ----------
    path : str or os.PathLike
        A log path.

    Returns
    -------
    Format or None
    """
    ext = native_extension(path)
    return None if ext is None else next(f for f in FORMATS if ext in f.extensions)


def output_format(path: str | os.PathLike[str]) -> Format | None:
    """The format to write ``path`` in, by its extension (None: rotframes writes no such file).

    Parameters
    ----------
    path : str or os.PathLike
        An output path.

    Returns
    -------
    Format or None
    """
    suffix = Path(path).suffix
    return next((f for f in FORMATS if suffix in f.extensions and f.writer is not None), None)


_SEEN: dict[tuple[str, int, int, int, int], Detected] = {}


def _identity(p: Path) -> tuple[str, int, int, int, int] | None:
    try:
        st = p.stat()
    except OSError:
        return None
    return (str(p.resolve()), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


def detect(path: str | os.PathLike[str]) -> Detected:
    """The format of ``path`` and the kind of log it holds, from its content.

    Each format's sniff is tried in :data:`FORMATS` order on the file's first bytes; the
    answer is remembered for this file as it is (same inode, size and modification time),
    so the readers that follow do not detect it again.

    Parameters
    ----------
    path : str or os.PathLike
        A file or folder.

    Returns
    -------
    Detected
        Its format (None when no format knows it) and ``kind``, one of

        - ``"rotframes"``: an MCAP file with a ``/rotframes/state`` topic (rotframes' own log,
          read natively), ``"rrd"``: a Rerun recording (``RRF2`` magic);
        - ``"ros2-mcap"``: MCAP with profile ``ros2`` or CDR channels; ``"foxglove-mcap"``:
          MCAP with ``foxglove.*`` schemas; ``"mcap"``: any other MCAP;
        - ``"rosbag2"``: a folder with ``metadata.yaml`` (sqlite3 ``.db3`` or ``.mcap``
          storage), or a ``.db3`` file inside one; ``"ros1-bag"``: ``#ROSBAG V2.0``;
        - ``"euroc"``: a EuRoC ``mav0`` folder (or its parent)
          (:func:`~rotframes.formats.euroc.euroc_folder`); ``"euroc-groundtruth"``,
          ``"euroc-imu"``: one of its CSV files (by their header);
        - ``"tum"``: whitespace-separated lines of 8 numbers ``timestamp tx ty tz qx qy qz
          qw``, ``#`` comments;
        - ``"px4-ulog"``: a PX4 ULog (``ULog`` magic); ``"kitti"``: lines of 12 numbers, a 3×4
          pose ``[R | t]`` whose first R is a rotation (KITTI odometry poses);
        - ``"unknown"``: anything else.

    Raises
    ------
    FileFormatError
        An existing file that cannot be opened.
    """
    p = Path(path)
    key = _identity(p)
    if key is not None and key in _SEEN:
        return _SEEN[key]
    head = b""
    if not p.is_dir():
        not_special(p)  # a named pipe would block open() and read() forever
        try:
            with open(p, "rb") as f:
                head = f.read(4096)
        except OSError as exc:
            raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None
    found = Detected(p, None, "unknown")
    for fmt in FORMATS:
        kind = fmt.sniff(p, head)
        if kind is not None:
            found = Detected(p, fmt, kind)
            break
    if key is not None:
        if len(_SEEN) > 256:
            _SEEN.clear()
        _SEEN[key] = found
    return found


def foreign_formats() -> str:
    """What the foreign readers read, for messages and help: ``"ROS 2 / Foxglove MCAP,
    rosbag2 folder, ..."`` from each format's :attr:`~Format.reads`.

    Returns
    -------
    str
    """
    return ", ".join(f.reads for f in FORMATS if f.foreign is not None and f.reads)


def kind_name(kind: str) -> str:
    """What a kind of log is called in reports, as its format declares it (else the kind).

    Parameters
    ----------
    kind : str
        A kind a sniff names (``"ros2-mcap"``).

    Returns
    -------
    str
        ``"ROS 2 MCAP"``.
    """
    return next((name for f in FORMATS for k, name in f.kinds if k == kind), kind)


def taking(option: str) -> str:
    """The formats whose reader takes the selection's ``option`` (``"rate"``), for help.

    Parameters
    ----------
    option : str
        A field of :class:`~rotframes.formats.selection.Selection`.

    Returns
    -------
    str
        ``"KITTI poses"``, or "" when no format takes it.
    """
    return ", ".join(f.reads for f in FORMATS if option in f.options)


__all__ = ["EXTENSIONS", "FORMATS", "PACKAGES", "PART", "Detected", "ForeignReader", "Format",
           "NativeReader", "Writer", "WriterFactory", "WriterOptions", "by_extension",
           "by_name", "detect", "foreign_formats", "kind_name", "native_extension", "natural_block",
           "output_format", "taking"]
