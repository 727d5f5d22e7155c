"""Recorders: a Run to a Rerun recording (.rrd) or an MCAP log (.mcap).

:func:`record` writes each path by its extension, through the streaming
:class:`~rotframes.recorders.stream.Recorder` (the one writing path).  A recording is
written to ``NAME.part`` and renamed when complete, so an interrupted recording never looks
complete (a killed recorder leaves a ``.part`` whose finished blocks can be read back).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

from rotframes.errors import RecordError
from rotframes.formats import files
from rotframes.formats.files import Progress, Recorded, finish_part
from rotframes.formats.registry import EXTENSIONS
from rotframes.run import Run

__all__ = ["EXTENSIONS", "Progress", "Recorded", "finish_part", "parse_frames", "record",
           "validate_paths", "write_mcap", "write_rrd"]


def validate_paths(paths: tuple[str | os.PathLike[str], ...], force: bool,
                   inputs: Sequence[str | os.PathLike[str]] = ()) -> list[Path]:
    """Check every output path before anything is written (one of :data:`EXTENSIONS` each).

    Parameters
    ----------
    paths : tuple of str or os.PathLike
        The output files.
    force : bool
        Allow overwriting a file that exists.
    inputs : sequence of str or os.PathLike, optional
        The files the command reads: never an output (:func:`~rotframes.formats.files.
        output_path`).

    Returns
    -------
    list of Path
        The paths, in the order given.

    Raises
    ------
    RecordError
        As :func:`rotframes.formats.files.validate_paths`.
    """
    return files.validate_paths(paths, force, EXTENSIONS, inputs)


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
           frames: tuple[str, str] | None = None, spawn: bool = False,
           connect: str | None = None) -> list[Recorded]:
    """Write ``run`` to each path, by its extension, via ``PATH.part`` and a rename.

    The :class:`~rotframes.recorders.stream.Recorder` is fed the whole Run, which it writes in
    its natural blocks, to every path at once, and to a live viewer with ``spawn`` / ``connect``.

    Parameters
    ----------
    run : Run
        The N samples to write.
    *paths : str or os.PathLike
        Output files, ``.rrd`` or ``.mcap``.
    force : bool, optional
        Overwrite files that exist.
    progress : callable, optional
        ``progress(path)`` returns a :data:`~rotframes.formats.files.Progress` callback for
        that path, or None.
    frames : tuple of str, optional
        Names of S and S' in the MCAP's /tf and arrows, default ``("S", "Sp")``.
    spawn : bool, optional
        Also stream to a newly spawned Rerun viewer.
    connect : str, optional
        Also stream to the Rerun viewer at this gRPC address.

    Returns
    -------
    list of Recorded
        What each path received, in the order given.

    Raises
    ------
    RecordError
        A bad output path (checked before anything is written) or a failed write.
    """
    # imported when used: rerun and the protobuf/mcap stack each take a while to import
    from rotframes.recorders.stream import Recorder

    with Recorder(*paths, force=force, progress=progress, meta=run.meta, steps=run.n,
                  spawn=spawn, connect=connect, frame_names=frames) as rec:
        rec.append(run)
    return rec.recorded


def write_rrd(run: Run, path: str | os.PathLike[str], *,
              progress: Callable[[int, int], None] | None = None) -> None:
    """:func:`rotframes.formats.rrd.writer.write_rrd` (its display from :mod:`rotframes.display`).

    Writes exactly ``path`` (no ``.part``; :func:`record` adds it).

    Parameters
    ----------
    run : Run
        The N samples.
    path : str or os.PathLike
        The output file.
    progress : callable, optional
        ``progress(done, total)``.
    """
    from rotframes.formats.rrd import writer

    writer.write_rrd(run, path, progress=progress)


def write_mcap(run: Run, path: str | os.PathLike[str], *, progress: Progress | None = None,
               chunk_size: int = 256 * 1024, frames: tuple[str, str] = ("S", "Sp")) -> None:
    """:func:`rotframes.formats.mcap.writer.write_mcap` (its display from :mod:`rotframes.display`).

    Writes exactly ``path`` (no ``.part``; :func:`record` adds it).

    Parameters
    ----------
    run : Run
        The N samples.
    path : str or os.PathLike
        The output file.
    progress : callable, optional
        ``progress(done_steps, total_steps)``.
    chunk_size : int, optional
        Bytes per chunk, about.
    frames : tuple of str, optional
        Names of S and S' in /tf and the arrows.
    """
    from rotframes.formats.mcap import writer

    writer.write_mcap(run, Path(path), progress=progress, chunk_size=chunk_size, frames=frames)
