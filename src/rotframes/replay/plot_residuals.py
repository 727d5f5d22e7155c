"""The evidence of the measured checks as a figure: one panel per measured check.

Each panel: the residual ``|measured − derived|`` of the claimed reading against time, in
the line's unit, over the tolerance band (0 .. tolerance); the title gives the verdict and
the cause.  matplotlib is imported only when a plot is asked for.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from rotframes.errors import ParameterError
from rotframes.replay.checks.measured import CLS
from rotframes.replay.checks.verdicts import Report

#: most points drawn per panel (a longer series is decimated keeping each bin's largest)
MAX_POINTS = 20_000


def measured_lines(report: Report) -> list[Any]:
    """The measured lines of a report that carry an evidence series, in report order.

    Parameters
    ----------
    report : Report
        A report of :func:`rotframes.check`.

    Returns
    -------
    list of MeasuredResult
    """
    out = []
    for r in report.results:
        t = getattr(r, "t", None)
        if r.cls == CLS and isinstance(t, np.ndarray) and t.size:
            out.append(r)
    return out


def _decimate(t: np.ndarray, y: np.ndarray, tol: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """At most :data:`MAX_POINTS` points: each bin's largest residual (its spikes kept)."""
    n = t.shape[0]
    if n <= MAX_POINTS:
        return t, y, tol
    k = -(-n // MAX_POINTS)
    m = n // k * k
    idx = (np.argmax(y[:m].reshape(-1, k), axis=1) + np.arange(0, m, k))
    return t[idx], y[idx], tol[idx]


def plot_residuals(report: Report, path: str | os.PathLike[str]) -> int:
    """Write a PNG of each measured check's residual and tolerance against time.

    Parameters
    ----------
    report : Report
        A report of a robot log (or of a file imported from one).
    path : str or os.PathLike
        The PNG to write.

    Returns
    -------
    int
        Panels drawn.

    Raises
    ------
    ParameterError
        The report has no measured check with samples to draw.
    """
    lines = measured_lines(report)
    if not lines:
        raise ParameterError(f"{report.source}: no measured check to plot (verdict: "
                             f"{report.verdict}); the residuals of the exact-log checks are "
                             "recorded by `rotframes check --residuals OUT.rrd`")
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(lines)
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.2 + 2.1 * n), squeeze=False,
                             constrained_layout=True)
    for ax, r in zip(axes[:, 0], lines, strict=True):
        t, y, tol = _decimate(np.asarray(r.t), np.asarray(r.residual),
                              np.asarray(r.tolerance))
        ok = r.status != "fail"
        ax.fill_between(t, 0.0, tol, color="tab:green", alpha=0.18, lw=0,
                        label="tolerance", step="mid")
        ax.plot(t, tol, color="tab:green", lw=0.8)
        ax.plot(t, y, color="tab:blue" if ok else "tab:red", lw=0.7,
                label="|measured − derived|")
        why = f", cause: {r.cause}" if getattr(r, "cause", None) else ""
        ax.set_title(f"{r.status.upper()}  {r.name}{why}", fontsize=9, loc="left")
        ax.set_ylabel(f"residual [{r.unit}]" if r.unit else "residual")
        ax.set_ylim(bottom=0.0)
        ax.grid(True, lw=0.3)
        ax.legend(loc="upper right", fontsize=7)
    axes[-1, 0].set_xlabel("t [s] (since the pose's first stamp)")
    fig.suptitle(f"{report.source}: {report.verdict.upper()} — measured checks", fontsize=10)
    fig.savefig(path, dpi=110, format="png")  # path may be a .part
    plt.close(fig)
    return n


__all__ = ["MAX_POINTS", "measured_lines", "plot_residuals"]
