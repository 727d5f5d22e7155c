"""``rotframes.check``: a Run or a file path to a Report."""

from __future__ import annotations

import os
from typing import Any

from rotframes.replay.checks import DEFAULT_WINDOW, Report, check_chunks, check_run
from rotframes.replay.load import iter_chunks
from rotframes.run import Run


def check(source: Run | str | os.PathLike[str], *, window: int | None = None,
          keep_residuals: bool = False, jobs: int | None = None, **selection: Any) -> Report:
    """Run every check of docs/checks.md on a Run or a log file (streamed in windows of
    ``window`` samples, ``jobs`` windows at a time, default one per core: on forked
    processes where the platform allows it, else on threads).  A foreign log is mapped
    (``selection``: pose, imu, gravity, lever_arm, imu_frame) and its measured streams
    checked against its pose."""
    if isinstance(source, Run):
        return check_run(source, window=window, keep_residuals=keep_residuals,
                         jobs=jobs)
    from rotframes.replay.foreign.frontend import check_foreign, is_foreign
    from rotframes.replay.foreign.frontend import selection as sel

    if is_foreign(source):
        return check_foreign(source, sel(**selection), jobs)
    return check_chunks(iter_chunks(source, window or DEFAULT_WINDOW), str(source),
                        keep_residuals, jobs)
