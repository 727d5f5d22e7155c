"""Pictures from above, as the scenario declares them, and the titles of the 3D views.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotframes.display.declarations import applies, declared
from rotframes.display.sources import vector_in
from rotframes.display.style import arrow_rgb, coordinates, eye_up, unit
from rotframes.kinematics import Array
from rotframes.run import Run


# -- top views ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class TopView:
    """A picture seen from above, in the frame the story is told in.

    ``frame``: ``"S"`` or ``"Sp"`` (the 3D view's origin); ``entity``: the sub-path of that
    frame's entity where the trace is logged (a static strip, and a point at the display
    samples); ``points``: (M, 3) the trace at the display samples, that frame's components;
    ``up``: the frame's up; ``north``: the direction shown at the top of the picture;
    ``frames``: the triads of S and S' are shown with it."""

    frame: str
    entity: str
    title: str
    points: Array
    color: tuple[int, int, int]
    up: tuple[float, float, float]
    north: tuple[float, float, float]
    frames: bool = False

    def extent(self) -> tuple[np.ndarray, float]:
        """Centre (3,) and radius of the trace across the up direction."""
        u = np.asarray(self.up)
        pts = self.points
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        c = 0.5 * (lo + hi)
        flat = (pts - c) - np.outer((pts - c) @ u, u)
        r = float(np.sqrt((flat**2).sum(axis=1)).max()) if len(pts) else 0.0
        return c, (r if r > 0 else 1.0)


_TOP_RGB = {"r": (255, 200, 80), "e3": (200, 110, 255)}
_TOP_UNIT = {"e3": "1"}


def top_views(run: Run, idx: np.ndarray, *, moving_only: bool = True) -> list[TopView]:
    """Pictures from above, as the scenario declares them (``meta["view"]["tops"]``).

    Parameters
    ----------
    run : Run
        The run.
    idx : (M,) int array
        The display samples.
    moving_only : bool
        Leave out a trace that does not move over ``idx`` (a fixed point seen from above
        shows nothing).  The recorders decide the top views from their first block and then
        ask for the same ones, moving or not, block by block (``False``).

    Returns
    -------
    list of TopView
        One per declared top view whose vector is logged: e.g. the bob r' in the NED lab S'
        (north at the top), the tip of the body axis e'3 (row 3 of R by (1.1.8)) seen down
        the vertical of S, the path in S of a turntable problem; entities ``top/<k>``.
    """
    conv = coordinates(run)
    out = []
    for k, spec in enumerate(declared(run).get("tops", [])):
        if not applies(run, spec.get("when", "")):
            continue
        frame, (basis, _, name) = spec["frame"], spec["of"].partition(":")
        pts = vector_in(run, basis, name, idx)
        if pts is None or not len(pts):
            continue
        spread = float(np.abs(pts - pts[0]).max())
        if moving_only and not spread > 1e-9 * max(float(np.abs(pts).max()), 1e-300):
            continue  # a point that does not move: nothing to see from above
        rgb = _TOP_RGB.get(name) or arrow_rgb(name)
        u = _TOP_UNIT.get(name) or unit(name)
        out.append(TopView(frame, f"top/{k}", f"{spec['title']} [{u}]", pts, rgb,
                           eye_up(conv[frame]), tuple(spec.get("north") or (0.0, 1.0, 0.0)),
                           bool(spec.get("frames"))))
    return out

def view_title(run: Run, frame: str) -> str:
    """Title of the 3D view of ``frame``: ``S (inertial)``, ``S' (rotating, NED)``, ...

    Parameters
    ----------
    run : Run
        The samples (its ``meta["view"]`` and ``meta["inertial"]``).
    frame : str
        ``"S"`` or ``"Sp"``.

    Returns
    -------
    str
    """
    conv = coordinates(run)[frame]
    if frame == "S":
        kind = "inertial" if run.meta.get("inertial") else "reference"
        return f"S ({kind}{'' if conv == 'z-up' else ', ' + conv})"
    return f"S' (rotating{'' if conv == 'z-up' else ', ' + conv})"


