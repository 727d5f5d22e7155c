"""Recorders: a Run to a Rerun recording (.rrd) or an MCAP log (.mcap).

:func:`record` writes each path by its extension.  A recording is written to ``NAME.part``
and renamed when complete, so an interrupted recording never looks complete (a killed MCAP
recorder leaves a ``.part`` whose finished chunks can be read back).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from pathlib import Path

from rotframes.errors import RecordError
from rotframes.recorders.files import (
    EXTENSIONS,
    Progress,
    Recorded,
    finish_part,
    validate_paths,
)
from rotframes.run import Run

__all__ = ["EXTENSIONS", "Progress", "Recorded", "finish_part", "parse_frames", "record",
           "validate_paths"]


def _writer(path: Path) -> Callable[..., None]:
    # imported when used: rerun and the protobuf/mcap stack each take a while to import
    if path.suffix == ".rrd":
        from rotframes.recorders.rrd import write_rrd

        return write_rrd
    from rotframes.recorders.mcap import write_mcap

    return write_mcap


def parse_frames(text: str | None) -> tuple[str, str]:
    """The names of S and S' in the MCAP's /tf and arrows, from ``--frames``.

    Parameters
    ----------
    text : str or None
        ``"PARENT:CHILD"``, or None for the default.

    Returns
    -------
    tuple of str
        ``(parent, child)``, default ``("S", "Sp")``.

    Raises
    ------
    RecordError
        Anything but two different non-empty names around one colon.
    """
    if text is None:
        return ("S", "Sp")
    parent, sep, child = text.partition(":")
    parent, child = parent.strip(), child.strip()
    if not sep or not parent or not child or parent == child or ":" in child:
        raise RecordError(f"--frames {text!r}: expected PARENT:CHILD, two different names")
    return parent, child


def record(run: Run, *paths: str | os.PathLike[str], force: bool = False,
           progress: Callable[[Path], Progress | None] | None = None,
           frames: tuple[str, str] | None = None) -> list[Recorded]:
    """Write ``run`` to each path (.rrd or .mcap) via ``PATH.part`` and a rename.
    ``frames``: names of S and S' in the MCAP's /tf and arrows (default ``S``, ``Sp``)."""
    targets = validate_paths(paths, force)
    done = []
    for path in targets:
        part = path.with_name(path.name + ".part")
        start = time.perf_counter()
        extra = {"frames": frames} if frames is not None and path.suffix == ".mcap" else {}
        try:
            _writer(path)(run, part, progress=progress(path) if progress else None, **extra)
            done.append(finish_part(part, path, run.n, start))
        except OSError as exc:
            raise RecordError(f"{path}: {exc.strerror or exc}") from None
    return done
