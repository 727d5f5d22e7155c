"""The input side's path validation, one place for every reader: a one-line
:class:`~rotframes.errors.FileFormatError` naming the file."""

from __future__ import annotations

import os
from pathlib import Path

from rotframes.errors import FileFormatError

#: what the readers read (a ``.part`` is an interrupted recording)
EXTENSIONS = (".rrd", ".mcap")


def readable(path: str | os.PathLike[str], what: str = "a log file") -> Path:
    """``path`` as a Path if it names an existing file; FileFormatError otherwise."""
    p = Path(path)
    if not p.exists():
        raise FileFormatError(f"{p}: no such file")
    if p.is_dir():
        raise FileFormatError(f"{p}: is a directory, not {what}")
    return p


def log_path(path: str | os.PathLike[str]) -> Path:
    """A readable ``.rrd`` / ``.mcap`` (or ``.rrd.part`` / ``.mcap.part``) file."""
    p = readable(path, "an .rrd or .mcap file")
    if p.suffix not in EXTENSIONS and not p.name.endswith(tuple(e + ".part" for e in EXTENSIONS)):
        raise FileFormatError(f"{p}: unknown extension {p.suffix or '(none)'!r}; "
                              "expected .rrd or .mcap")
    return p


def open_binary(path: str | os.PathLike[str], what: str) -> object:
    """The readable file ``path`` opened for binary reading (a context manager)."""
    p = readable(path, what)
    try:
        return open(p, "rb")
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None


def is_rrd(path: Path) -> bool:
    """Whether a log path names a Rerun recording (else an MCAP log)."""
    return path.name.endswith((".rrd", ".rrd.part"))


__all__ = ["EXTENSIONS", "is_rrd", "log_path", "open_binary", "readable"]
