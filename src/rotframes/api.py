"""``rotframes.check``: a Run or a file path to a Report."""

from __future__ import annotations

import os
from typing import Any

from rotframes.errors import ParameterError
from rotframes.replay.checks import DEFAULT_WINDOW, Report, check_chunks, check_run
from rotframes.replay.load import iter_chunks
from rotframes.run import Run

#: Largest window (samples; a window's planes take ~250 bytes a sample) and job count.
MAX_WINDOW = 1 << 24
MAX_JOBS = 256


def validate_window_jobs(window: int | None, jobs: int | None) -> None:
    """ParameterError unless ``window`` and ``jobs`` are None or whole numbers in range."""
    for name, value, top in (("window", window, MAX_WINDOW), ("jobs", jobs, MAX_JOBS)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
            raise ParameterError(f"{name} = {value!r}: must be >= 1 and <= {top} (a whole number)")


def check(source: Run | str | os.PathLike[str], *, window: int | None = None,
          keep_residuals: bool = False, jobs: int | None = None, **selection: Any) -> Report:
    """Run every check of docs/checks.md on a Run or a log file (streamed in windows of
    ``window`` samples, ``jobs`` windows at a time, default one per core: on forked
    processes where the platform allows it, else on threads).  A foreign log is mapped
    (``selection``: pose, imu, gravity, lever_arm, imu_frame) and its measured streams
    checked against its pose."""
    validate_window_jobs(window, jobs)
    if isinstance(source, Run):
        return check_run(source, window=window, keep_residuals=keep_residuals,
                         jobs=jobs)
    from rotframes.replay.foreign.frontend import check_foreign, is_foreign
    from rotframes.replay.foreign.frontend import selection as sel
    from rotframes.replay.paths import not_special

    not_special(source)  # a named pipe or a device: refused before anything opens it
    if is_foreign(source):
        return check_foreign(source, sel(**selection), jobs)
    info: dict[str, Any] = {}
    report = check_chunks(iter_chunks(source, window or DEFAULT_WINDOW, report=info),
                          str(source), keep_residuals, jobs)
    if info and not info.get("complete", True):  # an interrupted recording (a .part)
        report.recovered = {"steps": info.get("steps"), "expected": info.get("expected_steps"),
                            "why": info.get("why", "")}
    return report
