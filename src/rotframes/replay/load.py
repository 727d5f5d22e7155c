"""File -> Run, for either format, with a one-line error for anything unreadable."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from rotframes.errors import FileFormatError, RecoveredWarning
from rotframes.formats.base import Detected, NativeReader
from rotframes.formats.loaded import Loaded
from rotframes.formats.paths import readable
from rotframes.formats.registry import EXTENSIONS, by_extension, detect, native_extension
from rotframes.formats.selection import Selection
from rotframes.run import Run

__all__ = ["Loaded", "RecoveredWarning", "is_foreign", "is_part", "iter_chunks", "load",
           "load_file", "open_log"]

#: a log named by its path, or what :func:`open_log` found it to be
Source = str | os.PathLike[str] | Detected


def open_log(source: Source) -> Detected:
    """The one look at a log before it is read: its format and kind, from its content.

    The registry's :func:`~rotframes.formats.registry.detect` refuses a named pipe, device
    or socket before anything opens the path (the only place that asks); the
    :class:`Detected` it returns is what the commands hand on to :func:`load_file`,
    :func:`rotframes.check` and the reader.

    Parameters
    ----------
    source : str, os.PathLike or Detected
        A log path (a Detected is returned as it is).

    Returns
    -------
    Detected
        No format for a path that does not exist (its reader says so, in its words).

    Raises
    ------
    FileFormatError
        A named pipe, a device, or a file that cannot be opened.
    """
    if isinstance(source, Detected):
        return source
    p = Path(source)
    return detect(p) if p.exists() else Detected(p, None, "unknown")


def is_foreign(found: Detected) -> bool:
    """Whether a log is read by the foreign readers (the one place that asks).

    Parameters
    ----------
    found : Detected
        What :func:`open_log` found.

    Returns
    -------
    bool
        True for a robot log, and for an existing file of no known format and no
        extension of rotframes' own (the foreign reader says what it is not); False for
        rotframes' own logs and for a path named like one (its native reader says what is
        wrong with it).
    """
    if found.foreign:
        return True
    return (found.format is None and found.path.exists()
            and native_extension(found.path) is None)


def is_part(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` names an interrupted recording.

    Parameters
    ----------
    path : str or os.PathLike
        A log path; the recorders write ``NAME.rrd.part`` / ``NAME.mcap.part`` and rename
        only a finished file.

    Returns
    -------
    bool
        True when the name ends in ``.part``.
    """
    return Path(path).name.endswith(".part")


def _native(found: Detected) -> tuple[Path, NativeReader]:
    """A rotframes log's path and its reader: by the content the registry detected where it
    names a rotframes log, else by the extension (whose reader then says what is wrong).

    Raises :class:`FileFormatError` for a path that is no readable regular file or has
    another extension than the registry's (``NAME.rrd``, ``NAME.mcap``, or ``.part``).
    """
    p = readable(found.path, "an .rrd or .mcap file")
    named = by_extension(p)
    if named is None or named.native is None:
        raise FileFormatError(f"{p}: unknown extension {p.suffix or '(none)'!r}; "
                              f"expected {' or '.join(EXTENSIONS)}")
    fmt = found.format if found.native and found.format is not None else named
    assert fmt.native is not None
    return p, fmt.native()


def _accept(p: Path, complete: bool, steps: int, expected: int | None, why: str,
            recover: bool | None) -> None:
    """Refuse a prefix read from a file not named ``.part`` (unless ``recover``).

    A file not named ``.part`` (unless ``recover``) that holds only a prefix of its recording is
    truncated or damaged: an error, never a shorter run.
    """
    if complete or (is_part(p) if recover is None else recover):
        return
    of = f" of {expected}" if expected is not None else ""
    raise FileFormatError(f"{p}: truncated or damaged file: only {steps}{of} steps readable "
                          f"({why or 'incomplete'}); an interrupted recording is read as a "
                          "prefix only under its .part name")


def load_file(path: Source, *, recover: bool | None = None,
              selection: Selection | None = None, **options: Any) -> Loaded:
    """Read a .rrd or .mcap log into a Run, saying whether the file was complete.

    A foreign log (one of the registry's robot-log formats) is mapped onto the catalogue.  A
    file that holds only a prefix of its recording is read as that prefix when ``recover`` is
    True, or, by default, when it is a ``.part``; a prefix is never passed off as the whole run.

    Parameters
    ----------
    path : str, os.PathLike or Detected
        The log (or what :func:`open_log` found it to be).
    recover : bool, optional
        Accept a prefix (True), refuse it (False); None: accept it only from a ``.part``.
    selection : Selection, optional
        For a foreign log, what to map.
    **options
        The same as keywords, parsed once here (:meth:`Selection.of`): ``pose``, ``imu``,
        ``gravity``, ``lever_arm``, ``imu_frame``, ``imu_rotation``, ``rate``.

    Returns
    -------
    Loaded
        The Run with ``complete`` and ``message`` ("recovered k of N steps (why)").

    Raises
    ------
    FileFormatError
        Unreadable, damaged, or a refused prefix; one line naming the file.
    """
    from rotframes.replay.foreign.frontend import load_foreign

    found = open_log(path)  # a named pipe or a device: refused before anything opens it
    if is_foreign(found):
        return Loaded(load_foreign(found, Selection.of(selection, **options)))
    p, reader = _native(found)  # the readers are imported when used (rerun is slow to import)
    loaded = reader.read(p)
    _accept(p, loaded.complete, loaded.steps, loaded.expected_steps, loaded.why, recover)
    return loaded


def load(path: Source, selection: Selection | None = None, **options: Any) -> Run:
    """Read a log into a Run equal, bit for bit, to the one recorded (metadata included).

    An interrupted recording (a ``.part``) loads what its finished chunks hold, with a
    :class:`RecoveredWarning` saying how many steps were recovered.

    Parameters
    ----------
    path : str, os.PathLike or Detected
        A .rrd, .mcap or foreign log.
    selection : Selection, optional
        For a foreign log, what to map.
    **options
        The same as keywords: ``load(path, pose="/odom", imu="/imu", gravity=(0, 0, -9.81),
        lever_arm=(x, y, z), imu_frame="imu_link")``.

    Returns
    -------
    Run
        The recorded samples.

    Raises
    ------
    FileFormatError
        Any other file that holds less than its whole recording, or is unreadable.
    """
    loaded = load_file(path, selection=selection, **options)
    if not loaded.complete:
        warnings.warn(f"{path}: {loaded.message}", RecoveredWarning, stacklevel=2)
    return loaded.run


def iter_chunks(path: Source, size: int, report: dict[str, Any] | None = None,
                planes: bool = False) -> Iterator[Run]:
    """Consecutive chunks of about ``size`` samples, with bounded memory where the format allows.

    Parameters
    ----------
    path : str, os.PathLike or Detected
        A .rrd or .mcap log (MCAP streams chunk by chunk).
    size : int
        Samples per chunk, about.
    report : dict, optional
        Filled, once the chunks are exhausted, with the read's ``complete``, ``steps``,
        ``expected_steps``, ``why`` and ``message``; without it a prefix read of a ``.part``
        ends with a :class:`RecoveredWarning`.
    planes : bool, optional
        For the checks only: a chunk may be one that fills a window's planes itself
        (:func:`rotframes.replay.planes.fill_planes`; a rotframes .mcap's records), not a
        Run.

    Yields
    ------
    Run
        The next chunk.

    Raises
    ------
    FileFormatError
        After its chunks, when a file not named ``.part`` holds only a prefix.
    """
    p, reader = _native(open_log(path))
    info: dict[str, Any] = {}
    yield from reader.windows(p, size, report=info, planes=planes)
    _accept(p, info.get("complete", True), info.get("steps", 0), info.get("expected_steps"),
            info.get("why", ""), None)
    if report is not None:
        report.update(info)
    elif not info.get("complete", True):
        warnings.warn(f"{p}: {info.get('message', '')}", RecoveredWarning, stacklevel=2)
