"""Recorders: a Run to a Rerun recording (.rrd) or an MCAP log (.mcap).

:func:`record` writes each path by its extension.  A recording is written to ``NAME.part``
and renamed when complete, so an interrupted recording never looks complete (a killed MCAP
recorder leaves a ``.part`` whose finished chunks can be read back).
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rotframes.errors import RecordError
from rotframes.run import Run

Progress = Callable[[int, int], None]
EXTENSIONS = (".rrd", ".mcap")


@dataclass(frozen=True)
class Recorded:
    """What one recording wrote."""

    path: Path
    steps: int
    size: int
    seconds: float

    def line(self) -> str:
        return (f"{self.path}: {self.steps} steps, {self.size / 1e6:.2f} MB, "
                f"{self.seconds:.2f} s ({self.steps / max(self.seconds, 1e-9):,.0f} steps/s)")


def _writer(path: Path) -> Callable[..., None]:
    if path.suffix == ".rrd":
        from rotframes.recorders.rrd import write_rrd

        return write_rrd
    from rotframes.recorders.mcap import write_mcap

    return write_mcap


def validate_paths(paths: tuple[str | os.PathLike[str], ...], force: bool) -> list[Path]:
    """Check every output path before anything is written; RecordError naming it."""
    if not paths:
        raise RecordError("no output file given")
    out = []
    for p in paths:
        path = Path(p)
        if path.suffix not in EXTENSIONS:
            raise RecordError(f"{path}: unknown extension {path.suffix or '(none)'!r}; "
                              "use .rrd or .mcap")
        if path in out:
            raise RecordError(f"{path}: given twice")
        if path.exists() and not force:
            raise RecordError(f"{path}: exists (use --force to overwrite)")
        if path.is_dir():
            raise RecordError(f"{path}: is a directory")
        parent = path.parent if str(path.parent) else Path(".")
        if not parent.is_dir():
            raise RecordError(f"{path}: folder {parent} does not exist")
        if not os.access(parent, os.W_OK):
            raise RecordError(f"{path}: folder {parent} is not writable")
        out.append(path)
    return out


def finish_part(part: Path, path: Path, steps: int, start: float) -> Recorded:
    """Make a finished ``PATH.part`` durable and give it its final name: fsync the file,
    rename it over ``path``, fsync the folder (so the rename survives a power cut)."""
    with open(part, "rb") as f:
        os.fsync(f.fileno())
    os.replace(part, path)
    try:
        folder = os.open(path.parent if str(path.parent) else ".", os.O_RDONLY)
    except OSError:
        folder = None
    if folder is not None:
        try:
            os.fsync(folder)
        except OSError:
            pass
        finally:
            os.close(folder)
    return Recorded(path, steps, path.stat().st_size, time.perf_counter() - start)


def parse_frames(text: str | None) -> tuple[str, str]:
    """``"PARENT:CHILD"`` -> the names of S and S' in the MCAP's /tf and arrows (default
    ``("S", "Sp")``); RecordError on anything else."""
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
