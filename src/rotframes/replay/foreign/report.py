"""The measured check class over a mapped log: its lines, and the report of a foreign file."""

from __future__ import annotations

from rotframes.replay.checks.fixes import with_fixes
from rotframes.replay.checks.measured import BY_CONSTRUCTION, CLS, MAPPING, evidence
from rotframes.replay.checks.verdicts import CheckResult, Report

from .mapping import Mapped
from .measured import check_measured


def check(mp: Mapped) -> list[CheckResult]:
    """Every measured line of a mapped log, and a line for each stream that cannot be judged.

    Parameters
    ----------
    mp : Mapped
        The mapped log: its pose and its measured streams.

    Returns
    -------
    list of CheckResult
        How the pose was chosen (when it was not given), the
        :class:`~rotframes.replay.foreign.measured.MeasuredResult` of each measured vector (its
        evidence series in ``t``, ``residual``, ``tolerance``), the pose's stamp issues, then
        one ``skip`` line per stream left out and why.
    """
    out: list[CheckResult] = []
    if mp.chosen:
        out.append(CheckResult("pose", MAPPING, "pass", detail=mp.chosen))
    out.extend(with_fixes(list(check_measured(mp))))  # a failed line ends with what to type
    out.extend(CheckResult(source, CLS, "skip", detail=f"not judged: {why}")
               for source, why in mp.unjudged)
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
        Unused (the measured class runs once per log); kept for the engine's signature.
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


__all__ = ["check", "check_mapped"]
