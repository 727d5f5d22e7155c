"""Measured checks (class 6): a robot log's measured streams held to its pose.

A check class like the others, over a mapped log (:class:`~rotframes.replay.foreign.mapping.
Mapped`) rather than one window's planes: the smoothing splines, the noise levels and the
nuisance estimates are fitted over whole segments, so the class runs once per log, beside the
windowed classes, into the same :class:`Report` (docs/checks.md, "6. measured").
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.fixes import with_fixes
from rotframes.replay.checks.verdicts import CheckResult, Report

if TYPE_CHECKING:
    from rotframes.replay.foreign.mapping import Mapped

#: the class name of every measured line
CLS = check_class("measured", 6, windowed=False)
#: the class of the lines about the mapping itself (the pose chosen, its stamps)
MAPPING = check_class("mapping", 6, windowed=False)
#: why the windowed classes are not run on a mapped log: its vectors are the file's b and R
#: and what rotframes.kinematics.forward derives from them and their smoothed derivatives,
#: so the identities hold by construction, and the derivative checks would compare the
#: file's noisy samples with smoothing-spline fits, which only a noise tolerance can judge
BY_CONSTRUCTION = ("by construction (b and R the file's, the rest smoothing-spline "
                   "derivatives and kinematics.forward of them)")


def check(mp: Mapped) -> list[CheckResult]:
    """Every measured line of a mapped log, and a line for each stream that cannot be judged.

    Parameters
    ----------
    mp : Mapped
        The mapped log: its pose's fits and its measured streams.

    Returns
    -------
    list of CheckResult
        The :class:`~rotframes.replay.foreign.measured.MeasuredResult` of each measured vector
        (its evidence series in ``t``, ``residual``, ``tolerance``), the streams' time offsets,
        the pose's stamp issues, then one ``skip`` line per stream left out and why.
    """
    from rotframes.replay.foreign.measured import check_measured

    out: list[CheckResult] = []
    if mp.chosen:
        out.append(CheckResult("pose", MAPPING, "pass", detail=mp.chosen))
    lines: list[CheckResult] = list(check_measured(mp))
    if mp.log.frame_mixups:  # PX4's: a(NED) and the NED/ENU, FRD/FLU mix-ups by name
        from rotframes.replay.foreign.px4 import px4_lines

        lines = px4_lines(mp, lines)
    out.extend(with_fixes(lines))  # a failed line ends with what to type (checks/fixes.py)
    out.extend(CheckResult(source, CLS, "skip", detail=f"not judged: {why}")
               for source, why in mp.unjudged)
    return out


def evidence(results: list[CheckResult]) -> dict[str, tuple[Any, Any, Any]]:
    """The residual series of each measured line that has one.

    Parameters
    ----------
    results : list of CheckResult
        A report's lines.

    Returns
    -------
    dict of str to ((n,), (n,), (n,)) float64
        Check name -> (t s, residual, tolerance), in the line's unit.
    """
    out: dict[str, tuple[Any, Any, Any]] = {}
    for r in results:
        t = getattr(r, "t", None)
        if r.cls == CLS and isinstance(t, np.ndarray) and t.size:
            out[r.name] = (t, np.asarray(r.residual), np.asarray(r.tolerance))
    return out


def check_mapped(mp: Mapped, source: str, *, jobs: int | None = None,
                 keep_residuals: bool = False) -> Report:
    """The report of a mapped log: the check classes that judge it, in one :class:`Report`.

    Parameters
    ----------
    mp : Mapped
        The mapped log.
    source : str
        Its name, for the report.
    jobs : int, optional
        Windows checked at a time, for the windowed classes.
    keep_residuals : bool, optional
        Keep each measured line's residual series in ``Report.residuals``.

    Returns
    -------
    Report
        ``judged_by = ("measured",)``: its verdict is ``nothing to check`` unless a measured
        stream was judged.
    """
    results: list[CheckResult] = [CheckResult("identities and derivatives", MAPPING, "skip",
                                              detail=BY_CONSTRUCTION)]
    results.extend(check(mp))
    rep = Report(source, mp.n, results, judged_by=(CLS,))
    if keep_residuals:
        rep.residuals.update(evidence(results))
    return rep


__all__ = ["BY_CONSTRUCTION", "CLS", "check", "check_mapped", "evidence"]
