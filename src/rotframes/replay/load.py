"""file -> Run, for either format, with a one-line error for anything unreadable."""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterator
from typing import Any

from rotframes.errors import RecoveredWarning
from rotframes.replay.loaded import Loaded
from rotframes.replay.paths import is_rrd, log_path
from rotframes.run import Run

__all__ = ["Loaded", "RecoveredWarning", "iter_chunks", "load", "load_file"]


def load_file(path: str | os.PathLike[str], **selection: Any) -> Loaded:
    """Read a .rrd or .mcap log into a Run, saying whether the file was complete; a foreign
    log (ROS 2 / Foxglove MCAP, bag, TUM, EuRoC) is mapped onto the catalogue, ``selection``
    (pose, imu, gravity, lever_arm, imu_frame) saying what to map."""
    from rotframes.replay.foreign.frontend import is_foreign, load_foreign

    if is_foreign(path):
        return Loaded(load_foreign(path, **selection))
    p = log_path(path)
    if is_rrd(p):  # the readers are imported when used: rerun takes a while to import
        from rotframes.replay.rrd import read_rrd_report as read
    else:
        from rotframes.replay.mcap import read_mcap as read

    return read(p)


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
    p = log_path(path)
    if is_rrd(p):
        from rotframes.replay.rrd import iter_rrd_windows

        yield from iter_rrd_windows(p, size)
        return
    from rotframes.replay.mcap import iter_mcap_windows

    yield from iter_mcap_windows(p, size)
