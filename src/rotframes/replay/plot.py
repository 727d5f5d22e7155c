"""The path in S and in S' side by side, like the source's figures (15.1.22), (15.2.16), (15.3.9).

The particle's path, the S' origin's path in S, start and end marked, each panel projected
on the plane of its own motion (the two principal axes of its points: a path in the x-z
plane is drawn as a curve, not as a line); matplotlib is imported only when a plot is asked
for.
"""

from __future__ import annotations

import os
import textwrap

import numpy as np

from rotframes.run import Run

#: The origin is marked only where it lies within this many extents of the path (a drop of
#: 100 m seen with the Earth's centre 6.4e6 m away would be a dot).
ORIGIN_REACH = 3.0


def motion_plane(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The plane of a motion: its centre and its two principal axes.

    Parameters
    ----------
    points : (N, 3) float64
        The points (non-finite rows ignored).

    Returns
    -------
    centre : (3,) float64
        The mean of the points.
    axes : (2, 3) float64
        Orthonormal: the directions of the largest and the second largest spread (the
        right singular vectors of the centred points), each turned so that its largest
        component is positive; x and y where the points do not spread.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    p = p[np.isfinite(p).all(axis=1)]
    if len(p) < 2:
        return (p.mean(axis=0) if len(p) else np.zeros(3)), np.eye(3)[:2]
    c = p.mean(axis=0)
    _, s, vt = np.linalg.svd(p - c, full_matrices=False)
    if not s[0] > 0:
        return c, np.eye(3)[:2]
    axes = vt[:2].copy()
    if not s[1] > 1e-12 * s[0]:  # a straight line: its direction, and the most upright other
        e = np.eye(3)[int(np.argmin(np.abs(axes[0])))]
        axes[1] = e - (e @ axes[0]) * axes[0]
        axes[1] /= np.linalg.norm(axes[1])
    for k in range(2):
        if axes[k][np.argmax(np.abs(axes[k]))] < 0:
            axes[k] = -axes[k]
    return c, axes


def _axis_label(e: np.ndarray, names: tuple[str, str, str]) -> str:
    terms = [f"{v:+.2f} {n}" for v, n in zip(e, names, strict=True) if abs(v) >= 0.005]
    return " ".join(terms).lstrip("+") if terms else names[0]


def plot_paths(run: Run, path: str | os.PathLike[str]) -> None:
    """Write a PNG with the path in S (left) and in S' (right), each in its own plane.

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
    moving_b = bool(np.ptp(b, axis=0).max() > 0)
    for ax, pts, extra, names, frame in (
            (ax_s, r, [b] if moving_b else [], ("x", "y", "z"), "S"),
            (ax_sp, rp_Sp, [], ("x'", "y'", "z'"), "S'")):
        c, (e1, e2) = motion_plane(np.concatenate([pts, *extra]))
        u, v = (pts - c) @ e1, (pts - c) @ e2
        color, label = (("tab:blue", "particle r") if frame == "S"
                        else ("tab:purple", "particle r'"))
        ax.plot(u, v, lw=1.2, color=color, label=label)
        if extra:
            ax.plot((b - c) @ e1, (b - c) @ e2, lw=0.8, ls="--", color="tab:gray",
                    label="S' origin b")
        ax.plot(u[0], v[0], "o", color="tab:green", label="start")
        ax.plot(u[-1], v[-1], "s", color="tab:red", label="end")
        extent = float(max(np.ptp(u), np.ptp(v))) or 1.0
        o = -c
        if np.hypot(o @ e1 - u.mean(), o @ e2 - v.mean()) <= ORIGIN_REACH * extent:
            ax.plot(o @ e1, o @ e2, "+", color="k", ms=10, label=f"origin of {frame}")
        ax.set_title(f"path in {frame}, in the plane of its motion", fontsize=10)
        ax.set_xlabel(f"along {_axis_label(e1, names)} [m]")
        ax.set_ylabel(f"along {_axis_label(e2, names)} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, lw=0.3)
        ax.legend(loc="best", fontsize=8)
    meta = run.meta
    params = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                       for k, v in sorted((meta.get("params") or {}).items())
                       if not isinstance(v, (list, dict)))
    title = f"{meta.get('scenario', 'run')}: t = {run.t[0]:g}..{run.t[-1]:g} s"
    fig.suptitle("\n".join([title, *textwrap.wrap(params, 120)]), fontsize=9)
    fig.savefig(path, dpi=110, format="png")  # path may be a .part
    plt.close(fig)
