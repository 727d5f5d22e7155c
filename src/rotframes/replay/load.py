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


def is_part(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names an interrupted recording (``NAME.rrd.part``/``NAME.mcap.part``:
    recorders write there and rename only a finished file)."""
    return Path(path).name.endswith(".part")


def _prefix_error(p: Path, info: dict) -> FileFormatError:
    """A file named as complete that holds only a prefix: truncated or damaged."""
    expected = info.get("expected_steps")
    of = f" of {expected}" if expected is not None else ""
    why = info.get("why") or "incomplete"
    return FileFormatError(f"{p}: truncated or damaged file: only {info.get('steps')}{of} "
                           f"steps readable ({why}); an interrupted recording is read as a "
                           "prefix only under its .part name")


def _accept(p: Path, info: dict, recover: bool | None) -> None:
    if not info.get("complete", True) and not (is_part(p) if recover is None else recover):
        raise _prefix_error(p, info)


def load_file(path: str | os.PathLike[str], *, recover: bool | None = None) -> Loaded:
    """Read a .rrd or .mcap log into a Run, saying whether the file was complete.

    A file that holds only a prefix of its recording is read as that prefix (``complete``
    False, ``message`` "recovered k of N steps (why)") when ``recover`` is True, or, by
    default, when it is a ``.part`` (an interrupted recording); otherwise it is a
    :class:`FileFormatError`: a prefix is never passed off as the whole run."""
    p = _path(path)
    if _kind(p) == "rrd":
        from rotframes.replay.rrd import read_rrd_report as read
    else:
        from rotframes.replay.mcap import read_mcap as read

    run, info = read(p)
    _accept(p, info, recover)
    return Loaded(run, bool(info.get("complete", True)), str(info.get("message", "")))


def load(path: str | os.PathLike[str]) -> Run:
    """Read a log into a Run equal, bit for bit, to the one recorded (metadata included).

    An interrupted recording (a ``.part``) loads what its finished chunks hold, with a
    :class:`RecoveredWarning` saying how many steps were recovered; any other file that
    holds less than its whole recording is a :class:`FileFormatError`.
    """
    loaded = load_file(path)
    if not loaded.complete:
        warnings.warn(f"{path}: {loaded.message}", RecoveredWarning, stacklevel=2)
    return loaded.run


def iter_chunks(path: str | os.PathLike[str], size: int,
                report: dict | None = None) -> Iterator[Run]:
    """Consecutive chunks of about ``size`` samples, with bounded memory where the format
    allows it (MCAP streams chunk by chunk).

    When the windows are exhausted, ``report`` (if given) holds the read's info
    (``complete``, ``steps``, ``expected_steps``, ``message``); else a prefix read of a
    ``.part`` ends with a :class:`RecoveredWarning`.  A file not named ``.part`` that turns
    out to hold only a prefix ends with a :class:`FileFormatError` after its windows."""
    p = _path(path)
    info: dict = {}
    if _kind(p) == "rrd":
        from rotframes.replay.rrd import iter_rrd_windows as reader
    else:
        from rotframes.replay.mcap import iter_mcap_windows as reader
    yield from reader(p, size, report=info)
    _accept(p, info, None)
    if report is not None:
        report.update(info)
    elif not info.get("complete", True):
        warnings.warn(f"{path}: {info.get('message', '')}", RecoveredWarning, stacklevel=2)
