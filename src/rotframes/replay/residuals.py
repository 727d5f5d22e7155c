"""Record a check's residual series to an .rrd, so a failure can be seen in Rerun."""

from __future__ import annotations

import os
import re

import numpy as np

from rotframes.replay.checks import Report


def _entity(key: str) -> str:
    return re.sub(r"[^A-Za-z0-9_]+", "_", key).strip("_")[:80] or "check"


def write_residuals(report: Report, path: str | os.PathLike[str]) -> None:
    """Per check: the residual, its tolerance and their ratio (> 1 fails) on timeline t."""
    import rerun as rr

    rec = rr.RecordingStream("rotframes_residuals")
    rec.save(str(path))
    by_cls: dict[str, int] = {}
    for res in report.results:
        series = report.residuals.get(res.name)
        if series is None or series[0].size == 0:
            continue
        t, resid, tol = series
        k = by_cls.get(res.cls, 0)
        by_cls[res.cls] = k + 1
        ent = f"checks/{res.cls}/{k:02d}_{_entity(res.name)}"
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(tol > 0, resid / tol, 0.0)
        ns = np.round(t * 1e9).astype(np.int64)
        cols = np.stack([resid, tol, ratio], axis=1)
        rec.send_columns(ent, indexes=[rr.TimeColumn("t", duration=ns.astype("timedelta64[ns]"))],
                         columns=rr.Scalars.columns(scalars=cols))
        rec.log(ent, rr.SeriesLines.from_fields(names=["residual", "tol", "ratio"]), static=True)
        rec.log(ent, rr.TextDocument(f"{res.status}: {res.line()}"), static=True)
    rec.flush()
    rec.disconnect()
