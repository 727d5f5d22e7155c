"""``read_foreign(path)``: any supported foreign log to a :class:`ForeignLog`.

The format comes from the registry's :func:`~rotframes.formats.registry.detect` (the
content, not the extension), its reader from the format's entry there.  Every
failure is a one-line :class:`FileFormatError` naming the file and what was found (its
topics and their types) — never a library traceback.
"""

from __future__ import annotations

import os
import warnings

from rotframes.errors import DataLossWarning, FileFormatError, RecoveredWarning, RotframesError
from rotframes.formats.base import Detected
from rotframes.formats.registry import detect, foreign_formats
from rotframes.formats.selection import Selection
from rotframes.formats.streams import ForeignLog, without_degenerate


def describe_topics(log: ForeignLog) -> str:
    """The topics of ``log`` with their types, for messages.

    Parameters
    ----------
    log : ForeignLog
        A read foreign log.

    Returns
    -------
    str
        ``/a (pkg/msg/A), /b (pkg/msg/B)`` or ``no topics``.
    """
    if not log.topics:
        return "no topics"
    return ", ".join(f"{t} ({ty})" for t, ty in log.topics)


def read_foreign(path: str | os.PathLike[str] | Detected, selection: Selection | None = None
                 ) -> ForeignLog:
    """Read every pose, twist, IMU and transform stream of ``path``.

    Parameters
    ----------
    path : str, os.PathLike or Detected
        A foreign log of one of the registry's formats
        (:func:`~rotframes.formats.registry.foreign_formats`), or what
        :func:`~rotframes.formats.registry.detect` found it to be.
    selection : Selection, optional
        The reader options among it (those a format declares, e.g. KITTI's ``rate``).

    Returns
    -------
    ForeignLog
        Its streams, float64 arrays with exact int64 ns stamps.

    Raises
    ------
    FileFormatError
        ``path`` is missing, of no supported format (a rotframes log: use the native
        reader), corrupt, empty, or holds nothing that maps onto a stream.  A file that
        ends early (a killed recorder) is read as the prefix before the cut, with a
        :class:`~rotframes.errors.RecoveredWarning` saying so ("incomplete recording:
        recovered ... (why)", as the native readers say it).  Samples no check can use are
        dropped (:func:`~rotframes.formats.streams.without_degenerate`), each stream's count
        a :class:`~rotframes.errors.DataLossWarning`.
    """
    if isinstance(path, Detected):
        found, path = path, os.fspath(path.path)
    else:
        path = os.fspath(path)
        if not os.path.exists(path):
            raise FileFormatError(f"{path}: no such file or folder")
        found = detect(path)
    fmt = found.kind
    if found.native:
        raise FileFormatError(f"{path}: a rotframes log, not a foreign one (read it with "
                              f"rotframes.load)")
    if not found.foreign or found.format is None or found.format.foreign is None:
        size = os.path.getsize(path) if os.path.isfile(path) else None
        what = "an empty file" if size == 0 else "not a recognised log"
        raise FileFormatError(f"{path}: {what} (expected {foreign_formats()})")
    try:
        log = found.format.foreign()(found, selection or Selection())
    except RotframesError:  # a reader's own one-line error (a file, or an option as --rate)
        raise
    except (RecursionError, MemoryError):
        raise
    except Exception as exc:  # noqa: BLE001 - any library failure is an unreadable file
        msg = str(exc).splitlines()[0] if str(exc) else ""
        raise FileFormatError(
            f"{path}: unreadable {fmt} ({type(exc).__name__}{': ' + msg if msg else ''})"
        ) from None
    log = without_degenerate(log)
    for line in log.dropped:
        warnings.warn(f"{path}: {line}", DataLossWarning, stacklevel=2)
    found = log.poses or log.twists or log.imus or log.tf or log.tf_static
    if not log.complete:
        if not found:
            raise FileFormatError(f"{path}: truncated {fmt}: nothing to recover ({log.why})")
        read = "" if log.messages is None else f" {log.messages} messages"
        warnings.warn(f"{path}: incomplete recording: recovered{read} ({log.why})",
                      RecoveredWarning, stacklevel=2)
    if not found:
        raise FileFormatError(
            f"{path}: {fmt} with no pose, twist, IMU or transform messages; found "
            f"{describe_topics(log)}")
    return log
