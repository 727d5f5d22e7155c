"""The input side's path validation, one place for every reader.

Every refusal is a one-line :class:`~rotframes.errors.FileFormatError` naming the file.
"""

from __future__ import annotations

import os
import stat
from pathlib import Path

from rotframes.errors import FileFormatError


def readable(path: str | os.PathLike[str], what: str = "a log file") -> Path:
    """``path`` as a Path if it names an existing regular file.

    A named pipe would block the reader forever, a device (``/dev/zero``) never ends, a
    directory is no log file.

    Parameters
    ----------
    path : str or os.PathLike
        The file to read.
    what : str, optional
        What it should be, for the message ("a log file").

    Returns
    -------
    Path
        ``path`` as a Path.

    Raises
    ------
    FileFormatError
        Missing, unopenable, a directory, or not a regular file.
    """
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise FileFormatError(f"{p}: no such file") from None
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None
    if stat.S_ISDIR(mode):
        raise FileFormatError(f"{p}: is a directory, not {what}")
    if not stat.S_ISREG(mode):
        kind = ("a named pipe" if stat.S_ISFIFO(mode) else "a device"
                if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket"
                if stat.S_ISSOCK(mode) else "not a regular file")
        raise FileFormatError(f"{p}: is {kind}, not a regular file (a log must be a file)")
    return p


def not_special(path: str | os.PathLike[str]) -> None:
    """Refuse a named pipe, device or socket before anything opens ``path``.

    Parameters
    ----------
    path : str or os.PathLike
        A log path; a missing path or a folder is left to the caller (a foreign log may be a
        folder).

    Raises
    ------
    FileFormatError
        When ``path`` exists and is neither a folder nor a regular file.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        readable(p)


def open_binary(path: str | os.PathLike[str], what: str) -> object:
    """The readable file ``path`` opened for binary reading (a context manager).

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    what : str
        What it should be, for the message.

    Returns
    -------
    BinaryIO
        The open file.

    Raises
    ------
    FileFormatError
        Not a readable regular file, or it cannot be opened.
    """
    p = readable(path, what)
    try:
        return open(p, "rb")
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None


__all__ = ["not_special", "open_binary", "readable"]
