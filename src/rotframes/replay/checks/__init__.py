"""Consistency checks of a log (docs/checks.md): pure check definitions, a merger, an engine.

The classes :mod:`.structure`, :mod:`.bases`, :mod:`.identities`, :mod:`.derivatives` and
:mod:`.dynamics` are functions of one window's planes (:mod:`rotframes.replay.planes`);
:class:`~.merge.Checker` merges their reductions in window order and :mod:`.engine` runs
the windows, so a log larger than memory is checked in bounded memory, as in one pass.
"""

from __future__ import annotations

from collections.abc import Iterable

from rotframes.replay.checks import (
    bases,
    derivatives,
    dynamics,
    engine,
    identities,
    sensors,
    structure,
)
from rotframes.replay.checks.engine import default_jobs
from rotframes.replay.checks.identities import IDENTITIES, Identity
from rotframes.replay.checks.merge import Checker
from rotframes.replay.checks.verdicts import CheckResult, Item, Report
from rotframes.replay.planes import OVERLAP, Planes, Window, run_windows, windows
from rotframes.run import Run

__all__ = ["DEFAULT_WINDOW", "IDENTITIES", "OVERLAP", "CheckResult", "Checker", "Identity",
           "Report", "check_chunks", "check_planes", "check_run", "check_window",
           "check_windows", "default_jobs", "windows"]

#: samples per window: 2^14 keeps the working set of a window (~40 planes) in the L2 cache
DEFAULT_WINDOW = 16_384


def check_planes(p: Planes, keep: bool = False) -> tuple[int, list[Item]]:
    """Every check over the core of one window's planes.

    Parameters
    ----------
    p : Planes
        One window's component-major planes; only its core is judged.
    keep : bool, optional
        Keep the per-sample residuals in the items.

    Returns
    -------
    samples : int
        Samples judged (the core's length).
    items : list of Item
        The reductions of every check, in report order.
    """
    t = p.t[p.core]
    items: list[Item] = []
    items += structure.check(p, t, keep)
    items += bases.check(p, t, keep)
    found, lift = identities.check(p, t, keep)
    items += found
    items += identities.special_case(p, t, keep)
    items += identities.momentum(p, t, keep)
    items += identities.euler_angles(p, t, keep)
    items += derivatives.check(p, t, lift, keep)
    items += dynamics.check(p, t, keep)
    items += sensors.check(p, t, keep)
    return int(t.shape[0]), items


def check_window(w: Window, keep: bool = False) -> tuple[int, list[Item]]:
    """Every check over one window's core.

    Parameters
    ----------
    w : Window
        The window; its planes are built here.
    keep : bool, optional
        Keep the per-sample residuals.

    Returns
    -------
    tuple of (int, list of Item)
        As :func:`check_planes`.
    """
    return check_planes(w.planes(), keep)


def check_windows(wins: Iterable[Window], source: str, keep_residuals: bool = False,
                  jobs: int | None = None) -> Report:
    """Check a log given as windows, ``jobs`` at a time (:func:`.engine.run_stream`).

    Parameters
    ----------
    wins : iterable of Window
        Consecutive windows of the log.
    source : str
        The log's name, for the report.
    keep_residuals : bool, optional
        Keep the per-sample residuals in the Report.
    jobs : int, optional
        Windows checked at a time, default one per core.

    Returns
    -------
    Report
        The merged verdicts, as of one pass.
    """
    checker = Checker(source, keep_residuals)
    engine.run_stream(wins, checker, check_planes, keep_residuals, jobs)
    return checker.report()


def check_chunks(chunks: Iterable[Run], source: str, keep_residuals: bool = False,
                 jobs: int | None = None) -> Report:
    """Check a log given as consecutive chunks of samples, ``jobs`` windows at a time.

    Parameters
    ----------
    chunks : iterable of Run
        Consecutive chunks of the log (any sizes); joined into windows here.
    source : str
        The log's name, for the report.
    keep_residuals : bool, optional
        Keep the per-sample residuals in the Report.
    jobs : int, optional
        Windows checked at a time, default one per core.

    Returns
    -------
    Report
        The merged verdicts.
    """
    return check_windows(windows(chunks), source, keep_residuals, jobs)


def check_run(run: Run, source: str = "<run>", *, window: int | None = None,
              keep_residuals: bool = False, jobs: int | None = None) -> Report:
    """Check an in-memory Run in windows, ``jobs`` at once (:func:`.engine.run_in_memory`).

    Parameters
    ----------
    run : Run
        The N samples.
    source : str, optional
        Its name, for the report.
    window : int, optional
        Samples per window, default :data:`DEFAULT_WINDOW`.
    keep_residuals : bool, optional
        Keep the per-sample residuals in the Report.
    jobs : int, optional
        Windows checked at a time, default one per core.

    Returns
    -------
    Report
        The merged verdicts.
    """
    checker = Checker(source, keep_residuals)
    wins = list(run_windows(run, window or DEFAULT_WINDOW))
    engine.run_in_memory(run, wins, checker, check_planes, keep_residuals, jobs)
    return checker.report()
