"""file -> Run, for either format, with a one-line error for anything unreadable."""

from __future__ import annotations

import os
import stat
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from rotframes.errors import FileFormatError
from rotframes.run import Run


class RecoveredWarning(UserWarning):
    """A log without a summary (an interrupted recording) was read as far as it goes."""


@dataclass(frozen=True)
class Loaded:
    """A loaded run, and whether the file was complete."""

    run: Run
    complete: bool = True
    message: str = ""


def regular_file(path: str | os.PathLike[str]) -> Path:
    """``path`` if it names a regular file, else a one-line :class:`FileFormatError`: a
    named pipe would block the reader forever, a device (``/dev/zero``) never ends, a
    directory is no log.  The one path validation of every reader."""
    p = Path(path)
    try:
        mode = os.stat(p).st_mode
    except FileNotFoundError:
        raise FileFormatError(f"{p}: no such file") from None
    except OSError as exc:
        raise FileFormatError(f"{p}: cannot open ({exc.strerror})") from None
    if stat.S_ISDIR(mode):
        raise FileFormatError(f"{p}: is a directory, not a log file")
    if not stat.S_ISREG(mode):
        kind = ("a named pipe" if stat.S_ISFIFO(mode) else "a device"
                if stat.S_ISCHR(mode) or stat.S_ISBLK(mode) else "a socket"
                if stat.S_ISSOCK(mode) else "not a regular file")
        raise FileFormatError(f"{p}: is {kind}, not a regular file (a log must be a file)")
    return p


def _path(path: str | os.PathLike[str]) -> Path:
    p = regular_file(path)
    if p.suffix not in (".rrd", ".mcap") and not p.name.endswith((".rrd.part", ".mcap.part")):
        raise FileFormatError(f"{p}: unknown extension {p.suffix or '(none)'!r}; "
                              "expected .rrd or .mcap")
    return p


def _kind(p: Path) -> str:
    return "rrd" if p.name.endswith((".rrd", ".rrd.part")) else "mcap"


def load_file(path: str | os.PathLike[str]) -> Loaded:
    """Read a .rrd or .mcap log into a Run, saying whether the file was complete."""
    p = _path(path)
    if _kind(p) == "rrd":
        from rotframes.replay.rrd import read_rrd_report as read
    else:
        from rotframes.replay.mcap import read_mcap as read

    run, info = read(p)
    return Loaded(run, bool(info.get("complete", True)), str(info.get("message", "")))


def load(path: str | os.PathLike[str]) -> Run:
    """Read a log into a Run equal, bit for bit, to the one recorded (metadata included).

    An interrupted recording loads what its finished chunks hold, with a
    :class:`RecoveredWarning` saying how many steps were recovered.
    """
    loaded = load_file(path)
    if not loaded.complete:
        warnings.warn(f"{path}: {loaded.message}", RecoveredWarning, stacklevel=2)
    return loaded.run


def iter_chunks(path: str | os.PathLike[str], size: int) -> Iterator[Run]:
    """Consecutive chunks of about ``size`` samples, with bounded memory where the format
    allows it (MCAP streams chunk by chunk)."""
    p = _path(path)
    if _kind(p) == "rrd":
        from rotframes.replay import rrd

        reader = getattr(rrd, "iter_rrd_windows", None)
        if reader is not None:
            yield from reader(p, size)
            return
        run = rrd.read_rrd(p)
        for i in range(0, run.n, size):
            yield run[i:i + size]
        return
    from rotframes.replay.mcap import iter_mcap_windows

    yield from iter_mcap_windows(p, size)
