"""file -> Run, for either format, with a one-line error for anything unreadable."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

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


def _path(path: str | os.PathLike[str]) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileFormatError(f"{p}: no such file")
    if p.is_dir():
        raise FileFormatError(f"{p}: is a directory")
    if p.suffix not in (".rrd", ".mcap") and not p.name.endswith((".rrd.part", ".mcap.part")):
        raise FileFormatError(f"{p}: unknown extension {p.suffix or '(none)'!r}; "
                              "expected .rrd or .mcap")
    return p


def _kind(p: Path) -> str:
    return "rrd" if p.name.endswith((".rrd", ".rrd.part")) else "mcap"


def load_file(path: str | os.PathLike[str], **selection: Any) -> Loaded:
    """Read a .rrd or .mcap log into a Run, saying whether the file was complete; a foreign
    log (ROS 2 / Foxglove MCAP, bag, TUM, EuRoC) is mapped onto the catalogue, ``selection``
    (pose, imu, gravity, lever_arm, imu_frame) saying what to map."""
    from rotframes.replay.foreign.commands import is_foreign, load_foreign

    if is_foreign(path):
        return Loaded(load_foreign(path, **selection))
    p = _path(path)
    if _kind(p) == "rrd":
        from rotframes.replay.rrd import read_rrd_report as read
    else:
        from rotframes.replay.mcap import read_mcap as read

    run, info = read(p)
    return Loaded(run, bool(info.get("complete", True)), str(info.get("message", "")))


def load(path: str | os.PathLike[str], **selection: Any) -> Run:
    """Read a log into a Run equal, bit for bit, to the one recorded (metadata included).

    An interrupted recording loads what its finished chunks hold, with a
    :class:`RecoveredWarning` saying how many steps were recovered.  A foreign log is
    mapped onto the catalogue: ``load(path, pose="/odom", imu="/imu", gravity=(0, 0, -9.81),
    lever_arm=(x, y, z), imu_frame="imu_link")``.
    """
    loaded = load_file(path, **selection)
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
