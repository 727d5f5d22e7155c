"""The path in S and in S' side by side, like the source's figures (15.1.22), (15.2.16), (15.3.9).

The particle's path, the S' origin's path in S, start and end marked; matplotlib is
imported only when a plot is asked for.
"""

from __future__ import annotations

import os

import numpy as np

from rotframes.run import Run


def plot_paths(run: Run, path: str | os.PathLike[str]) -> None:
    """Write a PNG with the path in S (left) and in S' (right), x-y projections.

    Parameters
    ----------
    run : Run
        Must log ``r``, ``rp`` and ``b``.
    path : str or os.PathLike
        The PNG to write.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    r, rp_Sp, b = run["r"], run.in_Sp("rp"), run["b"]
    fig, (ax_s, ax_sp) = plt.subplots(1, 2, figsize=(11, 5.4), constrained_layout=True)
    ax_s.plot(r[:, 0], r[:, 1], lw=1.2, color="tab:blue", label="particle r")
    if np.ptp(b[:, :2]) > 0:
        ax_s.plot(b[:, 0], b[:, 1], lw=0.8, ls="--", color="tab:gray", label="S' origin b")
    ax_s.plot(*r[0, :2], "o", color="tab:green", label="start")
    ax_s.plot(*r[-1, :2], "s", color="tab:red", label="end")
    ax_s.plot(0, 0, "+", color="k", ms=10)
    ax_s.set_title("path in S (x, y)")
    ax_sp.plot(rp_Sp[:, 0], rp_Sp[:, 1], lw=1.2, color="tab:purple", label="particle r'")
    ax_sp.plot(*rp_Sp[0, :2], "o", color="tab:green", label="start")
    ax_sp.plot(*rp_Sp[-1, :2], "s", color="tab:red", label="end")
    ax_sp.plot(0, 0, "+", color="k", ms=10)
    ax_sp.set_title("path in S' (x', y')")
    for ax, (xl, yl) in ((ax_s, ("x", "y")), (ax_sp, ("x'", "y'"))):
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.legend(loc="best", fontsize=8)
    meta = run.meta
    params = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in sorted((meta.get("params") or {}).items())
                       if not isinstance(v, (list, dict)))
    fig.suptitle(f"{meta.get('scenario', 'run')}: t = {run.t[0]:g}..{run.t[-1]:g} s\n{params}",
                 fontsize=10)
    fig.savefig(path, dpi=110, format="png")  # path may be a .part
    plt.close(fig)
