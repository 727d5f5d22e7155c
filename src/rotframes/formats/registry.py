"""The registry of file formats: the one list of them, their extensions and their readers.

Each format declares its name, the extensions rotframes writes it under (none for a log it
only reads), a content sniff, and where they exist its native reader (a rotframes log, read
bit for bit into a Run), its foreign reader (a robot log, read into a
:class:`~rotframes.formats.streams.ForeignLog`) and its streaming writer.  The readers and
writers are imported when first used (rerun and the protobuf stack take a while to import).

:func:`detect` is called once per file (its answer is remembered for the file as it is: a
rewritten file is detected anew) and the :class:`Detected` it returns is passed on to the
reader.  A new format is one module or package in ``formats/`` and one line in
:data:`FORMATS`: e.g. a robot log ``formats/ulog.py`` with ``sniff(path, head)`` (a magic)
and ``read_ulog(path, kind) -> ForeignLog`` joins as
``Format("ulog", _sniff_ulog, foreign=_ulog)``, its two loaders three-line deferred imports
like :func:`_sniff_ros1` and :func:`_euroc` below; binary magics are tried before text.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rotframes.errors import FileFormatError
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

if TYPE_CHECKING:
    from rotframes.formats.loaded import Loaded
    from rotframes.run import Run


# the declarations of the formats below (their modules are imported when used)
def _sniff_rrd(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import RRD_MAGIC

    return "rrd" if head.startswith(RRD_MAGIC) and len(head) >= 8 else None


def _sniff_mcap(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import MCAP_MAGIC, detect_mcap

    return detect_mcap(path) if head.startswith(MCAP_MAGIC) else None


def _sniff_rosbag2(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import SQLITE_MAGIC

    if path.is_dir():
        return "rosbag2" if (path / "metadata.yaml").is_file() else None
    if head.startswith(SQLITE_MAGIC) and (path.parent / "metadata.yaml").is_file():
        return "rosbag2"
    from rotframes.formats.ros.db3 import sniff_db3  # a loose .db3: by its tables

    return "rosbag2" if sniff_db3(path, head) else None


def _sniff_ros1(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import ROSBAG1_MAGIC

    return "ros1-bag" if head.startswith(ROSBAG1_MAGIC) else None


def _sniff_euroc(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import detect_text, euroc_folder

    if path.is_dir():
        return "euroc" if euroc_folder(path) is not None else None
    kind = detect_text(head)
    return kind if kind.startswith("euroc") else None


def _sniff_tum(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import detect_text

    return "tum" if not path.is_dir() and detect_text(head) == "tum" else None


def _sniff_ulog(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import ULOG_MAGIC

    return "px4-ulog" if head.startswith(ULOG_MAGIC) else None


def _sniff_kitti(path: Path, head: bytes) -> str | None:
    from rotframes.formats.detect import detect_text

    return "kitti" if not path.is_dir() and detect_text(head) == "kitti" else None


class _RrdReader:
    def read(self, path: Path) -> Loaded:
        from rotframes.formats.rrd.reader import read_rrd_report

        return read_rrd_report(path)

    def windows(self, path: Path, size: int, report: dict[str, Any] | None = None
                ) -> Iterator[Run]:
        from rotframes.formats.rrd.reader import iter_rrd_windows

        return iter_rrd_windows(path, size, report=report)


class _McapReader:
    def read(self, path: Path) -> Loaded:
        from rotframes.formats.mcap.reader import read_mcap

        return read_mcap(path)

    def windows(self, path: Path, size: int, report: dict[str, Any] | None = None
                ) -> Iterator[Run]:
        from rotframes.formats.mcap.reader import iter_mcap_windows

        return iter_mcap_windows(path, size, report=report)


def _rrd_writer() -> WriterFactory:
    from rotframes.formats.rrd.writer import open_writer

    return open_writer


def _rrd_block() -> int:
    from rotframes.formats.rrd.writer import BLOCK_ROWS

    return BLOCK_ROWS


def _mcap_writer() -> WriterFactory:
    from rotframes.formats.mcap.writer import open_writer

    return open_writer


def _mcap_foreign() -> ForeignReader:
    from rotframes.formats.mcap.foreign import read_mcap

    return read_mcap


def _rosbag() -> ForeignReader:
    from rotframes.formats.ros.rosbag import read_rosbag

    return read_rosbag


def _tum() -> ForeignReader:
    from rotframes.formats.tum import read_tum

    return lambda path, kind: read_tum(path)


def _ulog() -> ForeignReader:
    from rotframes.formats.ulog import read_ulog

    return lambda path, kind: read_ulog(path)


def _kitti() -> ForeignReader:
    from rotframes.formats.kitti import read_kitti

    return lambda path, kind, rate=None: read_kitti(path, rate)


def _euroc() -> ForeignReader:
    from rotframes.formats.euroc import read_euroc

    return read_euroc


#: Every format, in the order their sniffs are tried (binary magics first, text last).
FORMATS: tuple[Format, ...] = (
    Format("rrd", _sniff_rrd, (".rrd",), ("rrd",), native=_RrdReader, writer=_rrd_writer,
           block=_rrd_block, viewers=True),
    Format("mcap", _sniff_mcap, (".mcap",), ("rotframes",), native=_McapReader,
           foreign=_mcap_foreign, writer=_mcap_writer),
    Format("rosbag2", _sniff_rosbag2, foreign=_rosbag),
    Format("ros1-bag", _sniff_ros1, foreign=_rosbag),
    Format("euroc", _sniff_euroc, foreign=_euroc),
    Format("tum", _sniff_tum, foreign=_tum),
    Format("px4-ulog", _sniff_ulog, foreign=_ulog),
    Format("kitti", _sniff_kitti, foreign=_kitti),
)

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
          (:func:`~rotframes.formats.detect.euroc_folder`); ``"euroc-groundtruth"``,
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
    if p.is_dir():
        if (p / "metadata.yaml").is_file():  # a storage file that is a pipe would block
            for f in p.iterdir():
                not_special(f)
    else:
        not_special(p)  # a named pipe would block open() and read() forever
        if (p.parent / "metadata.yaml").is_file() and p.suffix in (".db3", ".mcap"):
            for f in p.parent.iterdir():
                not_special(f)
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


__all__ = ["EXTENSIONS", "FORMATS", "PART", "Detected", "ForeignReader", "Format",
           "NativeReader", "Writer", "WriterFactory", "WriterOptions", "by_extension",
           "by_name", "detect", "native_extension", "natural_block", "output_format"]
