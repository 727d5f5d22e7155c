"""The output side's file handling: path validation, the ``.part`` + fsync + rename
discipline and what a recording wrote.  Shared by every recorder."""

from __future__ import annotations

import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from rotframes.errors import RecordError

#: ``progress(done_steps, total_steps)``, called by a recorder after each block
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
        out.append(writable(path))
    return out


def writable(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path if a file can be written there (not a directory, in an existing,
    writable folder); RecordError naming it otherwise."""
    path = Path(path)
    if path.is_dir():
        raise RecordError(f"{path}: is a directory")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise RecordError(f"{path}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise RecordError(f"{path}: folder {parent} is not writable")
    return path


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


__all__ = ["EXTENSIONS", "Progress", "Recorded", "finish_part", "validate_paths", "writable"]
