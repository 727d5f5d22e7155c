"""``rotframes.check``: a Run or a file path to a Report."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from typing import Any

from rotframes.errors import ParameterError
from rotframes.formats.base import Detected
from rotframes.formats.selection import Selection
from rotframes.replay.checks import DEFAULT_WINDOW, Report, check_chunks, check_run
from rotframes.replay.load import is_foreign, iter_chunks, open_log
from rotframes.run import Run

#: Largest window (samples; a window's planes take ~250 bytes a sample) and job count.
MAX_WINDOW = 1 << 24
MAX_JOBS = 256


def validate_window_jobs(window: int | None, jobs: int | None) -> None:
    """Check the ``window`` and ``jobs`` arguments of :func:`check`.

    Parameters
    ----------
    window : int or None
        Samples per window, 1 to :data:`MAX_WINDOW`, or None for the default.
    jobs : int or None
        Windows checked at a time, 1 to :data:`MAX_JOBS`, or None for one per core.

    Raises
    ------
    ParameterError
        A value out of range or not a whole number (a bool included).
    """
    for name, value, top in (("window", window, MAX_WINDOW), ("jobs", jobs, MAX_JOBS)):
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= top:
            raise ParameterError(f"{name} = {value!r}: must be >= 1 and <= {top} (a whole number)")


def check(source: Run | str | os.PathLike[str] | Detected, *, window: int | None = None,
          keep_residuals: bool = False, jobs: int | None = None,
          selection: Selection | None = None,
          progress: Callable[[int], None] | None = None, **options: Any) -> Report:
    """Run every check of docs/checks.md on a Run or a log file.

    A file is streamed in windows, ``jobs`` windows at a time, on forked processes where the
    platform allows it, else on threads.  A foreign log is mapped onto the catalogue and its
    measured streams checked against its pose; a file ``rotframes import`` wrote of one gets
    the same measured lines (from the streams it carries) beside the windowed checks.

    Parameters
    ----------
    source : Run, str, os.PathLike or Detected
        The samples, or a .rrd, .mcap or foreign log (or what the registry's ``detect``
        found it to be).
    window : int, optional
        Samples per window, default :data:`~rotframes.replay.checks.DEFAULT_WINDOW`.
    keep_residuals : bool, optional
        Keep the per-sample residuals in the Report.
    jobs : int, optional
        Windows checked at a time, default one per core.
    selection : Selection, optional
        For a foreign log (or a file imported from one), what to map.
    progress : callable, optional
        ``progress(samples)``: the samples of a rotframes log handed to the checks so far,
        after each window.
    **options
        The same as keywords, parsed once here (:meth:`Selection.of`): ``pose``, ``imu``,
        ``gravity``, ``lever_arm``, ``imu_frame``, ``imu_rotation``, ``rate``.

    Returns
    -------
    Report
        Every check's verdict and the log's (``verdict``: pass, fail or nothing to check);
        ``recovered`` set for an interrupted recording (a ``.part``).

    Raises
    ------
    ParameterError
        A bad ``window`` or ``jobs``.
    FileFormatError
        An unreadable or damaged file.
    """
    validate_window_jobs(window, jobs)
    if isinstance(source, Run):
        return check_run(source, window=window, keep_residuals=keep_residuals,
                         jobs=jobs)
    from rotframes.replay.foreign.frontend import check_foreign

    sel = Selection.of(selection, **options)
    found = open_log(source)  # a named pipe or a device: refused before anything opens it
    if is_foreign(found):
        return check_foreign(found, sel, jobs, keep_residuals)
    info: dict[str, Any] = {}
    first: list[dict[str, Any]] = []
    done = [0]

    def chunks() -> Iterator[Run]:
        for chunk in iter_chunks(found, window or DEFAULT_WINDOW, report=info, planes=True):
            if not first:
                first.append(chunk.meta)
            yield chunk
            done[0] += chunk.n
            if progress is not None:
                progress(done[0])

    report = check_chunks(chunks(), str(found), keep_residuals, jobs)
    if first and first[0].get("scenario") == "foreign":  # written by `rotframes import`
        from rotframes.replay.foreign.frontend import check_carried

        check_carried(report, first[0], found, keep_residuals, sel)
    if info and not info.get("complete", True):  # an interrupted recording (a .part)
        report.recovered = {"steps": info.get("steps"), "expected": info.get("expected_steps"),
                            "why": info.get("why", "")}
    return report
