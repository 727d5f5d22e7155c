"""Record a check report's residual series to an .rrd, so a failure can be seen in Rerun.

Per check, log10(residual / tolerance) (above 0 fails), the residual and its tolerance on the
log's timeline (a measured check's at its stream's stamps, in its unit), with the report and
a blueprint that opens on the failed checks; the layout is in docs/checks.md,
"--residuals OUT.rrd".
"""

from __future__ import annotations

import os
import re
from typing import Any

import numpy as np

from rotframes.replay.checks.verdicts import CheckResult, Report, safe_ratio
from rotframes.schemas.time import ns_from_seconds

__all__ = ["LOG_RATIO_SHOWN", "viewer_text", "write_residuals"]

#: log10(ratio) is shown clipped to ± this (x/0 is +inf; an exact 0 residual is not drawn)
LOG_RATIO_SHOWN = 20.0
#: glyphs the viewer's font (Inter) lacks: rerun 0.41 aborts on them instead of drawing a
#: box (found with the headless viewer: "No glyph for ᵀ (U+1D40)" in the Ṙ Rᵀ check's name)
_NO_GLYPH = str.maketrans({"ᵀ": "^T"})


def viewer_text(text: str) -> str:
    """Spell in ASCII the glyphs of ``text`` that the viewer cannot draw."""
    return text.translate(_NO_GLYPH)


def _entity(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", key).strip("_")[:80] or "check"


def _markdown(report: Report) -> str:
    order = sorted(report.results, key=lambda r: r.status != "fail")
    head = (f"**{report.source}**: {report.n} samples, {len(report.results)} checks, "
            f"{len(report.failed)} failed → **{report.verdict.upper()}**")
    rows = ["| status | class | check | worst | tol | t | quantity |",
            "|---|---|---|---|---|---|---|"]
    for r in order:
        name = r.name.replace("|", "\\|")
        if r.status == "skip":
            rows.append(f"| skip | {r.cls} | {name} | {r.detail} | | | |")
            continue
        when = getattr(r, "t_worst", r.t)  # a measured line's t is its evidence series
        t = "" if when is None or isinstance(when, np.ndarray) else f"{when:.6g}"
        rows.append(f"| **{r.status}** | {r.cls} | {name} | {r.worst:.3g} | {r.tol:.3g} | {t} |"
                    f" {r.quantity} |")
    return head + "\n\n" + "\n".join(rows)


def _plot(**kwargs: Any) -> Any:
    """A time series view of the whole run (x axis and data range), legend top left."""
    import rerun.blueprint as rrb

    inf = rrb.TimeRangeBoundary.infinite
    return rrb.TimeSeriesView(
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.LeftTop),
        time_ranges=[rrb.VisibleTimeRange("t", start=inf(), end=inf())],
        axis_x=rrb.TimeAxis(view_range=rrb.TimeRange(start=inf(), end=inf())), **kwargs)


def _blueprint(failed: list[str], classes: list[str], source: str, verdict: str) -> Any:
    import rerun.blueprint as rrb

    tabs = []
    if failed:
        tabs.append(_plot(name="failed checks: log10(residual / tol), above 0 fails",
                          contents=[*(f"ratio/{e}" for e in failed), "limit"]))
    tabs += [_plot(name=f"{cls}: log10(residual / tol)", origin=f"ratio/{cls}",
                   contents=["$origin/**", "/limit"])
             for cls in classes]
    parts: list[Any] = [rrb.TextDocumentView(
        name=viewer_text(f"{source}: {verdict.upper()}"), origin="report")]
    shares = [2.0]
    if tabs:
        parts.append(rrb.Tabs(*tabs))
        shares.append(3.0)
    if failed:
        parts.append(_plot(name="failed checks: residual and tol",
                           contents=[f"detail/{e}" for e in failed]))
        shares.append(2.0)
    return rrb.Blueprint(rrb.Vertical(*parts, row_shares=shares),
                         rrb.TimePanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"),
                         rrb.BlueprintPanel(state="collapsed"))


def write_residuals(report: Report, path: str | os.PathLike[str]) -> None:
    """Write each judged check's residual, tolerance and their ratio on timeline t.

    Parameters
    ----------
    report : Report
        Made with ``keep_residuals=True``.
    path : str or os.PathLike
        The .rrd to write, with the report and a blueprint that opens on the failed checks.
    """
    import rerun as rr

    series: list[tuple[CheckResult, str, tuple[np.ndarray, np.ndarray, np.ndarray]]] = []
    by_cls: dict[str, int] = {}
    for res in report.results:
        s = report.residuals.get(res.name)
        if s is None or s[0].size == 0:
            continue
        k = by_cls.get(res.cls, 0)
        by_cls[res.cls] = k + 1
        series.append((res, f"{res.cls}/{k:02d}_{_entity(res.name)}", s))
    failed = [e for res, e, _ in series if res.status == "fail"]

    rec = rr.RecordingStream("rotframes_residuals")
    rec.save(str(path), default_blueprint=_blueprint(failed, list(by_cls), report.source,
                                                     report.verdict))
    rec.log("report", rr.TextDocument(viewer_text(_markdown(report)),
                                      media_type=rr.MediaType.MARKDOWN), static=True)
    t_lo, t_hi = np.inf, -np.inf
    for res, ent, (t, resid, tol) in series:
        order = np.argsort(t, kind="stable")  # merged windows are in order; kept series too
        t, resid, tol = t[order], resid[order], tol[order]
        t_lo, t_hi = min(t_lo, float(t[0])), max(t_hi, float(t[-1]))
        with np.errstate(divide="ignore"):
            shown = np.log10(safe_ratio(resid, tol))
        np.clip(shown, -LOG_RATIO_SHOWN, LOG_RATIO_SHOWN, out=shown)
        exact = resid == 0
        shown[exact] = np.nan  # an exact zero is not drawn (it was a −20/−2 sawtooth)
        index = [rr.TimeColumn("t", duration=ns_from_seconds(t).view("timedelta64[ns]"))]
        rec.send_columns(f"ratio/{ent}", indexes=index, columns=rr.Scalars.columns(scalars=shown))
        name = viewer_text(res.name)
        zeros = (f" (exactly 0 at {int(exact.sum())} of {exact.size}: not drawn)"
                 if exact.any() else "")
        rec.log(f"ratio/{ent}", rr.SeriesLines.from_fields(
            names=[f"{res.status}: {name}{zeros}"], aggregation_policy="MinMax"), static=True)
        rec.send_columns(f"detail/{ent}", indexes=index,
                         columns=rr.Scalars.columns(scalars=np.stack([resid, tol], axis=1)))
        unit = f" [{res.unit}]" if getattr(res, "unit", "") else ""
        rec.log(f"detail/{ent}", rr.SeriesLines.from_fields(
            names=[f"residual{unit}: {name}", f"tol{unit}"],
            colors=[(255, 90, 60) if res.status == "fail" else (60, 150, 255), (80, 220, 120)],
            aggregation_policy="MinMax"), static=True)
    if series:
        ends = ns_from_seconds(np.array([t_lo, t_hi])).view("timedelta64[ns]")
        rec.send_columns("limit", indexes=[rr.TimeColumn("t", duration=ends)],
                         columns=rr.Scalars.columns(scalars=np.zeros(2)))
        rec.log("limit", rr.SeriesLines.from_fields(names=["0: residual = tol"],
                                                    colors=[[255, 80, 80]]), static=True)
    rec.flush()
    rec.disconnect()
