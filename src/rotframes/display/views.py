"""What the viewers show of a Run: scales, view coordinates, story series and the blueprint.

Display only: nothing here is data.  Both recorders, ``rotframes view`` and
``rotframes foxglove-layout`` take their pictures from here (display scales per view, view
coordinates per frame, :func:`story_series`, :func:`top_views`, :func:`foxglove_plots`,
colours, units, the plots' ranges), so the two formats look alike; docs/viewer.md describes
them.  What a scenario shows of itself is declared with the scenario
(:class:`rotframes.scenarios.base.Display`) and read here from ``meta["view"]``: this module
knows no scenario by name.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotframes.formats.rrd.layout import LAYOUT, SPLIT_TERMS
from rotframes.kinematics import Array, acceleration_split
from rotframes.run import Run
from rotframes.schemas import ACCELERATIONS, CATALOGUE, FORCES, VELOCITIES

__all__ = [
    "ARROW_FRACTION",
    "COMPONENT_TABS",
    "COORDINATES",
    "EYE_DISTANCE",
    "FIRST_BLOCK",
    "FLOOR_FRACTION",
    "FOXGLOVE_AXIS",
    "FOXGLOVE_LABEL",
    "FOXGLOVE_SHAFT",
    "MAX_SERIES",
    "NEGLIGIBLE",
    "ROUNDOFF",
    "SCALE_RATIO",
    "TABS",
    "Series",
    "TopView",
    "ViewScale",
    "angle_shown",
    "arrow_rgb",
    "axis_rgb",
    "blueprint",
    "coordinates",
    "display_range",
    "eye_up",
    "foxglove_plots",
    "frame_label",
    "plot_title",
    "sample_indices",
    "scale_groups",
    "scaled_unit",
    "shown_arrows",
    "split_terms",
    "story_series",
    "story_values",
    "top_views",
    "unit",
    "view_scales",
    "view_title",
]

#: The recorders decide every display size (view scales, story plots and their scale groups,
#: top views, the blueprint's cameras) from the first samples they are given, at most this
#: many: the first natural block of :class:`rotframes.Recorder`, so that a recording streamed
#: in blocks of any size is the recording of the whole run (docs/viewer.md, "decided when").
FIRST_BLOCK = 20_000

#: Longest arrow of a family, as a fraction of its view's size.
ARROW_FRACTION = 0.35
#: Radii in UI points (Rerun takes negative radii as UI points).
ARROW_RADIUS_UI = 1.5
POINT_RADIUS_UI = 5.0
PATH_RADIUS_UI = 1.0
AXIS_RADIUS_UI = 1.2
#: The invisible point at an arrow's tip that carries its label.
TIP_RADIUS_UI = 0.5

#: Frame conventions -> the name of the Rerun view coordinates (``rr.ViewCoordinates.<name>``),
#: the up direction of the frame and its axis labels.
COORDINATES: dict[str, tuple[str, tuple[float, float, float], tuple[str, ...]]] = {
    "z-up": ("RIGHT_HAND_Z_UP", (0.0, 0.0, 1.0), ("x", "y", "z")),
    "ENU": ("RIGHT_HAND_Z_UP", (0.0, 0.0, 1.0), ("E", "N", "U")),
    "NED": ("FRD", (0.0, 0.0, -1.0), ("N", "E", "D")),
    # a body's forward-right-down axes (PX4), a camera's right-down-forward ones (KITTI)
    "FRD": ("FRD", (0.0, 0.0, -1.0), ("F", "R", "D")),
    "RDF": ("RDF", (0.0, -1.0, 0.0), ("R", "D", "F")),
}

_ROOT = "views"
_SCALARS = f"{_ROOT}/scalars"


# -- units, frames, colours ---------------------------------------------------------------------
_KIND_UNIT = {"position": "m", "velocity": "m/s", "acceleration": "m/s²", "momentum": "kg m²/s",
              "force": "N"}
_FRAME_UNIT = {"omega": "rad/s", "omega_dot": "rad/s²", "b": "m", "b_S": "m/s", "b_Sp": "m/s"}


def unit(name: str) -> str:
    """SI unit of a catalogue quantity.

    Parameters
    ----------
    name : str
        Catalogue name (``"a_SS"``).

    Returns
    -------
    str
        ``"m"``, ``"m/s"``, ``"m/s²"``, ``"rad/s"``, ``"rad/s²"``, ``"kg m²/s"`` or ``"N"``.
    """
    q = CATALOGUE[name]
    if q.kind == "frame":
        return _FRAME_UNIT.get(name, "m/s²")
    return _KIND_UNIT[q.kind]


def coordinates(run_or_meta: Run | Mapping[str, Any]) -> dict[str, str]:
    """The axes convention of S and of S', from ``meta["view"]["coordinates"]``.

    Parameters
    ----------
    run_or_meta : Run or mapping
        A Run, or its ``meta``.

    Returns
    -------
    dict of str to str
        ``{"S": ..., "Sp": ...}``, each ``"z-up"``, ``"ENU"``, ``"NED"``, ``"FRD"`` or
        ``"RDF"`` (z up where the scenario says nothing).
    """
    meta = run_or_meta.meta if isinstance(run_or_meta, Run) else run_or_meta
    given = ((meta.get("view") or {}).get("coordinates") or {})
    out = {"S": "z-up", "Sp": "z-up"}
    for frame in out:
        if given.get(frame) in COORDINATES:
            out[frame] = given[frame]
    return out


def eye_up(convention: str) -> tuple[float, float, float]:
    """The up direction of a frame convention, in that frame's components.

    Parameters
    ----------
    convention : str
        ``"z-up"``, ``"ENU"`` or ``"NED"``.

    Returns
    -------
    tuple of 3 float
        The unit up vector ((0, 0, −1) for NED).
    """
    return COORDINATES[convention][1]


def frame_label(frame: str, convention: str) -> list[str]:
    """Axis labels of S (``x y z``) or of S' (``x' y' z'``; ``N' E' D'`` for a NED lab).

    Parameters
    ----------
    frame : str
        ``"S"`` or ``"Sp"``.
    convention : str
        ``"z-up"``, ``"ENU"`` or ``"NED"``.

    Returns
    -------
    list of str
        Three labels.
    """
    prime = "'" if frame == "Sp" else ""
    return [f"{a}{prime}" for a in COORDINATES[convention][2]]


def axis_rgb(frame: str) -> list[tuple[int, int, int]]:
    """Axis colours of a frame's triad.

    Axis colours: S saturated red/green/blue, S' the pale orange/lime/cyan of its arrows, so
    that the two triads never look alike.

    Parameters
    ----------
    frame : str
        ``"S"`` or ``"Sp"``.

    Returns
    -------
    list of (int, int, int)
        RGB of the x, y, z axes.
    """
    if frame == "S":
        return [(230, 60, 60), (60, 200, 60), (70, 110, 255)]
    return [(255, 170, 90), (190, 255, 110), (110, 240, 255)]


# Natural in S: blue family; natural in S': orange family; cross: pale violet/teal, thinner.
_NATURAL_S = (60, 150, 255)
_NATURAL_Sp = (255, 150, 40)
_CROSS = ((190, 140, 255), (100, 220, 200), (255, 130, 200), (200, 200, 110),
          (150, 190, 255), (255, 200, 160))
_FORCE_RGB = {"F": (255, 230, 60), "F_frame": (170, 120, 255), "F_centrifugal": (255, 90, 60),
              "F_coriolis": (60, 220, 120), "F_euler": (0, 200, 230)}


def arrow_rgb(name: str) -> tuple[int, int, int]:
    """Colour of a quantity, the same in arrows and plots.

    Natural in S blue, natural in S' orange, cross derivatives pale; positions white (r) /
    orange (r'), b grey, ω violet.

    Parameters
    ----------
    name : str
        A catalogue name (``v_S``, ``a_SpSp``, ...).

    Returns
    -------
    tuple of (int, int, int)
        RGB.
    """
    fixed = {"r": (235, 235, 235), "rp": (255, 200, 80), "b": (150, 150, 150),
             "omega": (200, 110, 255), "omega_dot": (240, 160, 255), "L": (80, 220, 120),
             "Lp": (170, 255, 190), **_FORCE_RGB}
    if name in fixed:
        return fixed[name]
    q = CATALOGUE[name]
    if q.nature == "natural":
        return _NATURAL_Sp if name.endswith("Sp") and name.startswith(("vp", "ap")) else _NATURAL_S
    cross_names = [n for n in (*VELOCITIES, *ACCELERATIONS) if CATALOGUE[n].nature == "cross"]
    if name in cross_names:
        return _CROSS[cross_names.index(name) % len(_CROSS)]
    return (200, 200, 200)


# -- display scales per view -------------------------------------------------------------------
#: Arrows drawn at one scale per family and view (lengths r, r', b at true length).
ARROW_FAMILIES: tuple[tuple[str, ...], ...] = (
    ("b_S", "b_Sp", *VELOCITIES),
    ("b_SS", "b_SSp", "b_SpS", "b_SpSp", *ACCELERATIONS),
    ("omega",),
    ("omega_dot",),
    ("L", "Lp"),
    FORCES,
)


def _nice_floor(x: float) -> float:
    """The largest 1, 2 or 5 times a power of ten that is <= x (x > 0)."""
    exp = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10.0**exp <= x:
            return m * 10.0**exp
    return 10.0 ** (exp - 1) * 5.0


def _norm_max(v: Array) -> float:
    m = float(np.sqrt(np.einsum("ij,ij->i", v, v)).max()) if len(v) else 0.0
    return m if math.isfinite(m) else 0.0


def shown_arrows(run: Run, frame: str) -> list[str]:
    """The arrows a 3D view of ``frame`` shows.

    The arrows a 3D view shows: S: r, b, v, a (and ω, L for a rigid body); S': r', v', a', ω;
    only those logged and not identically zero are kept by the caller's data.

    Parameters
    ----------
    run : Run
        The samples.
    frame : str
        ``"S"`` or ``"Sp"``.

    Returns
    -------
    list of str
        Catalogue names.
    """
    rigid = run.meta.get("angular_momentum") == "I omega"
    if frame == "S":
        names = ["r", "b", "v_S", "a_SS", *(("omega", "L") if rigid else ())]
    else:
        names = ["rp", "vp_Sp", "ap_SpSp", "omega"]
    return [n for n in names if n in run]


@dataclass(frozen=True)
class ViewScale:
    """Display sizes of one 3D view, in metres of its frame.

    ``size``: radius of what the view shows (r and b for S; r' and O' for S');
    ``center``: (3,) centre of it, in the view frame's components; ``arrows``: display factor
    of each logged vector's arrow in this view (1 for r, r', b)."""

    size: float
    center: tuple[float, float, float]
    arrows: dict[str, float] = field(default_factory=dict)


def _extent(points: list[Array]) -> tuple[float, np.ndarray]:
    pts = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in points])
    pts = pts[np.isfinite(pts).all(axis=1)]
    if not len(pts):
        return 1.0, np.zeros(3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = 0.5 * (lo + hi)
    size = float(np.sqrt(((pts - center) ** 2).sum(axis=1)).max())
    return (size if size > 0 else 1.0), center


def _family_scales(vectors: Mapping[str, Array], shown: list[str], size: float
                   ) -> dict[str, float]:
    """One display factor per family of arrows.

    One factor per family, from the longest arrow of it that the view shows (every logged member
    of the family gets it, so arrows of one family stay comparable).
    """
    out = dict.fromkeys(vectors, 1.0)
    for family in ARROW_FAMILIES:
        logged = [n for n in family if n in vectors]
        measured = [n for n in logged if n in shown] or logged
        if not logged:
            continue
        longest = max(_norm_max(vectors[n]) for n in measured)
        if longest > 0:
            out.update(dict.fromkeys(logged, _nice_floor(ARROW_FRACTION * size / longest)))
    return out


def view_scales(run: Run, idx: np.ndarray | None = None) -> dict[str, ViewScale]:
    """Display sizes of the S and the S' 3D views, each from what it shows.

    Parameters
    ----------
    run : Run
        The run (N samples).
    idx : (M,) int array, optional
        The samples to size from (default all; the recorders pass their display samples).

    Returns
    -------
    dict of str to ViewScale
        ``"S"``: radius of the box around O, r and b (m), centred on it (about O, radius
        max |r|, |b|, when the scenario draws a globe), arrows scaled per family to
        :data:`ARROW_FRACTION` of it; ``"Sp"``: radius of the box around r' and O' (m),
        centred on it, arrows likewise from the S' components ``(a)' = R (a)`` (1.1.2).
    """
    sel = slice(None) if idx is None else idx
    zero = np.zeros((1, 3))
    R = run.R[sel]
    vec_S = {n: run[n][sel] for n in run.names()}
    vec_Sp = {n: np.einsum("nij,nj->ni", R, v) for n, v in vec_S.items()}  # (a)' = R (a)
    if (run.meta.get("view") or {}).get("globe"):  # the globe about O: the view is centred there
        size_S = max([_norm_max(vec_S[n]) for n in ("r", "b") if n in vec_S] or [1.0]) or 1.0
        center_S = np.zeros(3)
    else:  # the box around O, r and b, so that the scene fills the view
        size_S, center_S = _extent([zero, *(vec_S[n] for n in ("r", "b") if n in vec_S)])
    size_Sp, center_Sp = _extent([zero, *(vec_Sp[n] for n in ("rp",) if n in vec_Sp)])
    if "rp" in vec_Sp and _norm_max(vec_Sp["rp"]) == 0.0:
        size_Sp = size_S
    return {
        "S": ViewScale(size_S, tuple(float(c) for c in center_S),  # type: ignore[arg-type]
                       _family_scales(vec_S, shown_arrows(run, "S"), size_S)),
        "Sp": ViewScale(size_Sp, tuple(float(c) for c in center_Sp),  # type: ignore[arg-type]
                        _family_scales(vec_Sp, shown_arrows(run, "Sp"), size_Sp)),
    }


# -- story series --------------------------------------------------------------------------------
#: Least displayed range of a plot, as a fraction of the physical scale of what it shows (the
#: largest size of its family, or of its own values): a quantity that varies less than this is
#: drawn as constant (docs/viewer.md, "Ranges").
FLOOR_FRACTION = 1e-3
#: Least displayed range of a difference or a relative drift, as a fraction of the size of what
#: is compared: float64 round-off (1e-16) stays flat, an integrator's 1e-10 shows.
ROUNDOFF = 1e-12
#: Most series in one plot.
MAX_SERIES = 6
#: A size below this fraction of the largest of its family is zero to round-off (it joins the
#: last plot instead of getting a plot of its own).
NEGLIGIBLE = 1e-9


@dataclass(frozen=True)
class Series:
    """One plot's series.

    Entity path, title (with the unit), one name, colour and width per component, the (M, k)
    values at the display samples, the display ``unit``, the plot's ``floor`` (least displayed
    range, in the unit) and its ``tab`` (``story``, ``sizes``, ``scalars`` or a components
    family).
    """

    path: str
    title: str
    names: list[str]
    colors: list[tuple[int, int, int]]
    widths: list[float]
    values: Array
    unit: str = ""
    floor: float = 0.0
    tab: str = "sizes"

    def display_range(self) -> tuple[float, float] | None:
        """The y range the plot is given, or None for the viewer's own (the data's span).

        Returns
        -------
        tuple of 2 float or None
            When the values span less than :attr:`floor`: a range of height ``floor`` centred
            on them (a constant is drawn flat, mid-plot); otherwise None.
        """
        return display_range(self.values, self.floor)


def display_range(values: Array, floor: float) -> tuple[float, float] | None:
    """A y range at least ``floor`` tall around ``values``, or None if they span that already.

    Parameters
    ----------
    values : array of float64
        The plot's values (any shape; non-finite ignored).
    floor : float
        Least displayed range, in the values' unit (> 0).

    Returns
    -------
    tuple of 2 float or None
        ``(mid − floor/2, mid + floor/2)`` about the middle of the values when they span less
        than ``floor``, else None.
    """
    v = np.asarray(values, dtype=np.float64)
    v = v[np.isfinite(v)]
    if not v.size or not floor > 0:
        return None
    lo, hi = float(v.min()), float(v.max())
    if hi - lo >= floor:
        return None
    mid = 0.5 * (lo + hi)
    return (mid - 0.5 * floor, mid + 0.5 * floor)


def _scale(values: Array) -> float:
    """Largest finite |value| (1 if none is nonzero): a plot's own physical scale."""
    v = np.abs(np.asarray(values, dtype=np.float64))
    v = v[np.isfinite(v)]
    m = float(v.max()) if v.size else 0.0
    return m if m > 0 else 1.0


def _mag(v: Array) -> Array:
    return np.sqrt(np.einsum("ij,ij->i", v, v))


def _palette(k: int) -> tuple[int, int, int]:
    pal = ((255, 150, 40), (60, 150, 255), (80, 220, 120), (255, 90, 60), (200, 110, 255),
           (255, 230, 60), (0, 210, 200), (255, 120, 200), (235, 235, 235))
    return pal[k % len(pal)]


def _swing_plane(rp: Array, t: Array, period: float) -> Array:
    """Azimuth of the swing plane from north toward east, (M,) rad, unwrapped.

    The principal axis of the horizontal positions (x north, y east) over half a swing period
    (one sweep from side to side) around each sample (running sums; a swing plane is a line, so
    the angle is taken mod π). Within half a period of the ends the window is cut short.
    """
    x, y = rp[:, 0], rp[:, 1]
    n = len(t)
    dt = float(np.median(np.diff(t))) if n > 1 else 1.0
    half = max(1, int(round(0.25 * period / dt))) if dt > 0 else 1
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)

    def window_sum(v: Array) -> Array:
        c = np.concatenate([[0.0], np.cumsum(v)])
        return c[hi] - c[lo]

    cnt = (hi - lo).astype(np.float64)
    mx, my = window_sum(x) / cnt, window_sum(y) / cnt
    sxx = window_sum(x * x) / cnt - mx * mx
    syy = window_sum(y * y) / cnt - my * my
    sxy = window_sum(x * y) / cnt - mx * my
    psi2 = np.unwrap(np.arctan2(2.0 * sxy, sxx - syy))
    return 0.5 * psi2


def _apsis_axis(r: Array, t: Array) -> Array | None:
    """Azimuth of the line of apsides of a path's x, y components, (M,) rad, unwrapped.

    The apsides are the local maxima of x² + y², each refined to the vertex of the parabola
    through its three samples; the azimuth there (interpolated between the samples) is taken
    mod π (an orbit about its centre has two opposite apocentres per turn) and drawn through
    them linearly, continued at the end rates before the first and after the last, the first
    within ±90°.  Fewer than two apsides: None (the line is left out).
    """
    if len(t) < 3:
        return None
    rho2 = r[:, 0] ** 2 + r[:, 1] ** 2
    az = np.unwrap(np.arctan2(r[:, 1], r[:, 0]))
    i = np.flatnonzero((rho2[1:-1] >= rho2[:-2]) & (rho2[1:-1] > rho2[2:])) + 1
    if i.size < 2:
        return None
    a, b, c = rho2[i - 1], rho2[i], rho2[i + 1]
    den = a - 2.0 * b + c
    d = np.where(den < 0, 0.5 * (a - c) / np.where(den < 0, den, -1.0), 0.0)  # in (−½, ½)
    j = np.where(d < 0, i - 1, i)
    f = np.where(d < 0, 1.0 + d, d)
    t_k = t[j] + f * (t[j + 1] - t[j])
    psi = 0.5 * np.unwrap(2.0 * (az[j] + f * (az[j + 1] - az[j])))
    psi = psi - math.pi * round(float(psi[0]) / math.pi)
    out = np.interp(t, t_k, psi)
    lo, hi = t < t_k[0], t > t_k[-1]
    out[lo] = psi[0] + (psi[1] - psi[0]) / (t_k[1] - t_k[0]) * (t[lo] - t_k[0])
    out[hi] = psi[-1] + (psi[-1] - psi[-2]) / (t_k[-1] - t_k[-2]) * (t[hi] - t_k[-1])
    return out


def _display(run: Run) -> dict[str, Any]:
    """The scenario's display declaration, ``meta["view"]`` (docs/viewer.md)."""
    return run.meta.get("view") or {}


def _applies(run: Run, when: str) -> bool:
    """``when`` is ``""`` or ``"PARAM=VALUE"`` of the run's parameters."""
    if not when:
        return True
    key, _, value = when.partition("=")
    return str((run.meta.get("params") or {}).get(key)) == value


def _continue(values: Array, state: dict[str, Any] | None, key: str, period: float) -> Array:
    """Shift an unwrapped angle by whole periods to continue the previous block's."""
    if state is not None and len(values):
        last = state.get(key)
        if last is not None:
            values = values + period * round((last - float(values[0])) / period)
        state[key] = float(values[-1])
    return values


def angle_shown(values: Array, kind: str | None, state: dict[str, Any] | None = None,
                key: str = "") -> Array:
    """An angle series as the viewers show it, rad.

    Parameters
    ----------
    values : (M,) float64
        The angle, rad.
    kind : str or None
        ``spin``: wrapped to [−π, π); ``azimuth``: unwrapped; ``axial``: the direction of a
        line, unwrapped mod π; None: as it is.
    state : dict, optional
        Carried from block to block (the unwrapping continues across them).
    key : str
        This series' key in ``state``.

    Returns
    -------
    (M,) float64
    """
    v = np.asarray(values, dtype=np.float64)
    if kind == "spin":
        return (v + math.pi) % (2.0 * math.pi) - math.pi
    if kind == "azimuth":
        return _continue(np.unwrap(v), state, key, 2.0 * math.pi)
    if kind == "axial":
        return _continue(0.5 * np.unwrap(2.0 * v), state, key, math.pi)
    return v


def _vector(run: Run, frame: str, name: str, idx: np.ndarray) -> Array | None:
    """(M, 3) a logged vector in S or S' components at ``idx`` (``e3``: row 3 of R)."""
    if name == "e3":
        e3 = run.R[idx, 2, :]
        return e3 if frame == "S" else np.tile([0.0, 0.0, 1.0], (len(idx), 1))
    if name not in run:
        return None
    return run[name][idx] if frame == "S" else _in_Sp(run, name, idx)


def _in_Sp(run: Run, name: str, idx: np.ndarray) -> Array:
    """(M, 3) the S' components (a)' = R (a) (1.1.2) of a vector at the samples ``idx`` only."""
    return np.einsum("nij,nj->ni", run.R[idx], run[name][idx])


def _source(run: Run, idx: np.ndarray, of: str, state: dict[str, Any] | None, key: str
            ) -> Array | None:
    """(M,) the values of one declared line (:class:`rotframes.scenarios.base.Line`), SI."""
    kind, _, rest = of.partition(":")
    if kind == "scalar":
        if rest not in run.scalars:
            return None
        return angle_shown(run.scalars[rest][idx], _display(run).get("angles", {}).get(rest),
                           state, key)
    if kind in ("S", "Sp"):
        name, _, comp = rest.partition(":")
        v = _vector(run, kind, name, idx)
        if v is None:
            return None
        return _mag(v) if comp == "norm" else v[:, int(comp)]
    if kind in ("polar", "azimuth"):
        frame, _, name = rest.partition(":")
        v = _vector(run, frame, name, idx)
        if v is None:
            return None
        if kind == "polar":
            return np.arccos(np.clip(v[:, 2] / np.maximum(_mag(v), 1e-300), -1.0, 1.0))
        return _continue(np.unwrap(np.arctan2(v[:, 1], v[:, 0])), state, key, 2.0 * math.pi)
    full = None
    if of == "swing_plane" and "rp" in run:
        full = _swing_plane(run.in_Sp("rp"), run.t,
                            float(run.meta.get("swing_period") or 1.0))
    elif kind == "apsis":
        frame, _, name = rest.partition(":")
        if frame in ("S", "Sp") and name in run:
            full = _apsis_axis(run[name] if frame == "S" else run.in_Sp(name), run.t)
    if full is not None:
        if state is not None and len(full):  # continue the unwrapping (a line: mod π)
            if key in state:
                full = full + math.pi * round((state[key] - full[0]) / math.pi)
            state[key] = float(full[-1])
        return full[idx]
    return None


_PREFIX = {-18: "a", -15: "f", -12: "p", -9: "n", -6: "µ", -3: "m", 0: "", 3: "k", 6: "M",
           9: "G"}


def scaled_unit(size: float, unit_: str) -> tuple[float, str]:
    """A unit in which ``size`` reads as 1 to 1000 (a plot's tick labels stay short).

    Parameters
    ----------
    size : float
        The largest |value|, in ``unit_``.
    unit_ : str
        ``"N"``, ``"m"``, ``"deg"``, ...

    Returns
    -------
    tuple of (float, str)
        The factor k (values are divided by it) and the unit's name: an SI prefix
        (``"fN"``, k = 1e-15) for an SI unit, ``"1e-6 deg"`` for the others.
    """
    if not (size > 0 and math.isfinite(size)):
        return 1.0, unit_
    exp = 3 * math.floor(math.log10(size) / 3)
    exp = max(-18, min(9, exp))
    if exp == 0:
        return 1.0, unit_
    k = 10.0**exp
    if unit_ in ("m", "N", "J", "m/s", "m/s²", "s"):
        return k, f"{_PREFIX[exp]}{unit_}"
    return k, f"1e{exp} {unit_}".strip()


def _story_plots(run: Run, idx: np.ndarray, state: dict[str, Any] | None) -> list[Series]:
    """The scenario's declared story plots, and the difference plot of each comparison."""
    meta = run.meta
    t = run.t[idx]
    out: list[Series] = []
    for spec in _display(run).get("story", []):
        if not _applies(run, spec.get("when", "")) or not len(idx):
            continue
        key, unit_ = spec["key"], spec["unit"]
        lines: list[Array] = []
        for j, (_label, of, _width) in enumerate(spec["lines"]):
            if of.startswith("rate:"):
                rate = meta.get(of[5:])
                if not isinstance(rate, (int, float)) or not lines:
                    break
                v0, t0 = float(lines[0][0]), float(t[0])
                if state is not None:
                    v0, t0 = state.setdefault(f"{key}/rate", (v0, t0))
                lines.append(v0 + float(rate) * (t - t0))
                continue
            v = _source(run, idx, of, state, f"{key}/{j}")
            if v is None:
                break
            lines.append(np.asarray(v, dtype=np.float64))
        if len(lines) != len(spec["lines"]):
            continue
        values = np.stack(lines, axis=1)
        if unit_ == "deg":
            values = np.degrees(values)
        names = [ln[0] for ln in spec["lines"]]
        floor = float(spec.get("floor") or 0.0) or FLOOR_FRACTION * _scale(values)
        out.append(Series(f"{_ROOT}/story/{key}", f"{spec['title']} [{unit_}]", names,
                          [_palette(k) for k in range(len(names))],
                          [float(ln[2]) for ln in spec["lines"]], values, unit_, floor,
                          "story"))
        if spec.get("compare") and values.shape[1] >= 2:
            diff = values[:, 0] - values[:, 1]
            worst = float(np.nanmax(np.abs(diff))) if diff.size else 0.0
            k, shown = scaled_unit(worst, unit_)
            if state is not None:  # the unit of the plot, once
                k, shown = state.setdefault(f"{key}/diff_unit", (k, shown))
            out.append(Series(
                f"{_ROOT}/story/{key}_diff",
                f"difference: {names[0]} minus ({names[1]}), at most {worst:.2g} {unit_} "
                f"[{shown}]",
                ["difference"], [(235, 235, 235)], [2.0], diff[:, None] / k, shown,
                ROUNDOFF * _scale(values) / k, "story"))
    return out


#: Titles of the scalar plots, by unit.
_GROUP_TITLE = {"deg": "angles", "rad/s": "angular rates", "N": "forces", "J": "energy",
                "m": "lengths", "m/s²": "accelerations", "1": "scalars"}
_KIND_TITLE = {"spin": "spin angles (wrapped)", "azimuth": "azimuths (unwrapped)",
               "axial": "line directions (unwrapped mod 180°)"}


def _scalar_groups(run: Run, idx: np.ndarray, state: dict[str, Any] | None) -> list[Series]:
    """The run's scalars: conserved ones as their relative drift, the others one plot per
    unit and angle kind, split by size and at most :data:`MAX_SERIES` a plot."""
    view = _display(run)
    units, angles = view.get("units", {}), view.get("angles", {})
    conserved = [n for n in view.get("conserved", []) if n in run.scalars]
    out: list[Series] = []
    for name in conserved:
        v = np.asarray(run.scalars[name][idx], dtype=np.float64)
        if not v.size:
            continue
        x0 = float(v[0])
        if state is not None:
            x0 = state.setdefault(f"drift/{name}", x0)
        ref = abs(x0) if x0 != 0 else _scale(v)
        drift = (v - x0) / ref
        worst = float(np.nanmax(np.abs(drift)))
        u = units.get(name, "1")
        out.append(Series(
            f"{_SCALARS}/drift/{name}",
            f"{name} (conserved): relative drift ({name} − {name}0)/|{name}0|, {name}0 = "
            f"{x0:.7g} {u}, largest {worst:.1e} [1]",
            [f"Δ{name}/|{name}0|"], [_palette(0)], [2.0], drift[:, None], "1", ROUNDOFF,
            "scalars"))
    groups: dict[tuple[str, str], list[str]] = {}
    for name in run.scalars:
        if name in conserved:
            continue
        u = units.get(name, "1")
        kind = angles.get(name, "") if u == "rad" else ""
        groups.setdefault(("deg" if u == "rad" else u, kind), []).append(name)
    for (u, kind), names in groups.items():
        vals = {n: np.asarray(angle_shown(run.scalars[n][idx], kind or None, state,
                                          f"scalar/{n}"), dtype=np.float64) for n in names}
        if u == "deg":
            vals = {n: np.degrees(v) for n, v in vals.items()}
        sizes = {n: float(np.nanmax(np.abs(v))) if v.size else 0.0 for n, v in vals.items()}
        base = _KIND_TITLE.get(kind) or _GROUP_TITLE.get(u, "scalars")
        key = (u + (f"_{kind}" if kind else "")).replace("/", "_per_").replace("²", "2")
        chunks = [g[i:i + MAX_SERIES] for g in scale_groups(sizes)
                  for i in range(0, len(g), MAX_SERIES)]
        for k, group in enumerate(chunks):
            group.sort(key=names.index)
            values = np.stack([vals[n] for n in group], axis=1)
            out.append(Series(
                f"{_SCALARS}/{key}" + (f"/{k}" if len(chunks) > 1 else ""),
                f"{base}: {', '.join(group)} [{u}]", group,
                [_palette(names.index(n)) for n in group], [2.0] * len(group), values, u,
                FLOOR_FRACTION * _scale(values), "scalars"))
    return out


#: Largest ratio of sizes within one plot: beyond it the small series would lie flat on the
#: axis (Foucault: |v| ≈ 300 m/s of the Earth's turning against |v'| ≈ 0.3 m/s).
SCALE_RATIO = 30.0


def scale_groups(sizes: Mapping[str, float], ratio: float = SCALE_RATIO, most: int = 2
                 ) -> list[list[str]]:
    """Group series so that none lies flat on the axis of its plot.

    Parameters
    ----------
    sizes : mapping of str to float
        The largest value of each series (>= 0).
    ratio : float
        Largest ratio of sizes within a group.
    most : int
        Most groups (plots); the smaller groups beyond are merged into the last one.

    Returns
    -------
    list of list of str
        Groups, largest first, sizes descending within each; within a group the largest is
        at most ``ratio`` times the smallest nonzero one (but in the last of ``most``);
        series of size 0, or below :data:`NEGLIGIBLE` times the largest (zero to
        round-off), join the last.
    """
    top = max([s for s in sizes.values() if s > 0] or [0.0])
    nonzero = sorted((n for n in sizes if sizes[n] > NEGLIGIBLE * top and sizes[n] > 0),
                     key=lambda n: -sizes[n])
    groups: list[list[str]] = []
    for n in nonzero:
        if groups and sizes[groups[-1][0]] <= ratio * sizes[n]:
            groups[-1].append(n)
        else:
            groups.append([n])
    if len(groups) > most:  # beyond the second plot: the negligible ones, shown with it
        groups[most - 1:] = [[n for g in groups[most - 1:] for n in g]]
    zeros = [n for n in sizes if n not in nonzero]
    if zeros:
        (groups[-1] if groups else groups.append([]) or groups[-1]).extend(zeros)
    return groups


def _mag_label(name: str) -> str:
    return f"|{CATALOGUE[name].label}|"


def _magnitudes(run: Run, idx: np.ndarray, names: list[str], path: str, title: str,
                unit_: str) -> list[Series]:
    """Sizes of ``names`` (natural thick, cross thin), one plot per scale group.

    Each plot's floor is :data:`FLOOR_FRACTION` of the largest size of the whole family, so a
    size that is zero to round-off is drawn as zero, not as noise.
    """
    logged = [n for n in names if n in run]
    if not logged:
        return []
    mags = {n: _mag(run[n][idx]) for n in logged}
    sizes = {n: float(np.nanmax(m)) if len(m) else 0.0 for n, m in mags.items()}
    floor = FLOOR_FRACTION * (max(sizes.values()) or 1.0)
    groups = scale_groups(sizes)
    out = []
    for k, group in enumerate(groups):
        group.sort(key=logged.index)
        suffix = "" if len(groups) == 1 else f" ({'larger' if k == 0 else 'smaller'})"
        out.append(Series(
            f"{path}/{k}" if len(groups) > 1 else path, f"{title}{suffix} [{unit_}]",
            [_mag_label(n) for n in group],
            [arrow_rgb(n) for n in group],
            [2.5 if CATALOGUE[n].nature == "natural" or n == "F" else 1.2 for n in group],
            np.stack([mags[n] for n in group], axis=1), unit_, floor, "sizes"))
    return out


_SPLIT_RGB = ((60, 150, 255), (255, 150, 40), (0, 200, 230), (60, 220, 120), (255, 90, 60),
              (170, 120, 255))


def split_terms(vectors: Mapping[str, Array], sl: slice | np.ndarray = slice(None)
                ) -> dict[str, Array] | None:
    """The terms of (7.6a), S components: ``a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S``.

    Named as :data:`~rotframes.formats.rrd.layout.SPLIT_TERMS`, computed by
    :func:`~rotframes.kinematics.acceleration_split`.

    Parameters
    ----------
    vectors : Mapping of str to (N, 3) float64
        The logged vectors, S components.
    sl : slice or ndarray, optional
        The samples to take (an index array or mask into N).

    Returns
    -------
    dict of str to (M, 3) float64, or None
        Each term, m/s²; None if a needed vector is not logged.
    """
    needs = ("a_SS", "ap_SpSp", "omega", "omega_dot", "rp", "vp_Sp", "b_SS")
    if not all(n in vectors for n in needs):
        return None
    return {"a": vectors["a_SS"][sl], "ap": vectors["ap_SpSp"][sl],
            **acceleration_split(vectors["omega"][sl], vectors["omega_dot"][sl],
                                 vectors["rp"][sl], vectors["vp_Sp"][sl], vectors["b_SS"][sl])}


#: The components tabs: one plot per vector (its S and S' components, 6 series, one unit).
COMPONENT_TABS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("velocities", (*VELOCITIES, "b_S", "b_Sp")),
    ("accelerations", (*ACCELERATIONS, "b_SS", "b_SSp", "b_SpS", "b_SpSp")),
    ("positions and frame", ("r", "rp", "b", "omega", "omega_dot")),
    ("L and forces", ("L", "Lp", *FORCES)),
)


def _components(run: Run, idx: np.ndarray) -> list[Series]:
    """Each logged vector's S components x y z and S' components x' y' z', one plot each.

    A vector that is exactly zero at every sample gets no plot.  A plot's floor is
    :data:`FLOOR_FRACTION` of the largest size of the vectors of its tab in its unit.
    """
    out = []
    for tab, names in COMPONENT_TABS:
        in_S = {n: run[n][idx] for n in names if n in run}
        logged = [n for n, v in in_S.items() if v.any()]
        sizes = {n: _scale(_mag(in_S[n])) for n in logged}
        for name in logged:
            v_S, v_Sp = in_S[name], _in_Sp(run, name, idx)
            label, u = CATALOGUE[name].label, unit(name)
            family = max(sizes[n] for n in logged if unit(n) == u)
            out.append(Series(
                f"{_ROOT}/components/{name}",
                f"{label}: S components x y z (solid), S' components x' y' z' (thin) [{u}]",
                ["x", "y", "z", "x'", "y'", "z'"], [*axis_rgb("S"), *axis_rgb("Sp")],
                [2.0, 2.0, 2.0, 1.2, 1.2, 1.2], np.concatenate([v_S, v_Sp], axis=1), u,
                FLOOR_FRACTION * family, tab))
    return out


def story_series(run: Run, idx: np.ndarray, state: dict[str, Any] | None = None
                 ) -> list[Series]:
    """Every plot series the blueprint shows.

    Parameters
    ----------
    run : Run
        The run.
    idx : (M,) int array
        The display samples the series are taken at.
    state : dict, optional
        Carried from block to block by a streaming writer (unwrapped angles, the start of a
        rate line, the first value of a conserved quantity).

    Returns
    -------
    list of Series
        The scenario's declared story plots (``meta["view"]["story"]``) and the difference of
        each comparison; the sizes of the four velocities (1.8.4) and of the eight
        accelerations (1.8.5-6) natural against cross (one plot per differentiated vector), of
        the forces (8.1.8) and of the terms of (7.6a), each split by :func:`scale_groups`;
        the run's scalars (:func:`_scalar_groups`); each logged vector's components.  Values
        (M, k) float64.
    """
    out = _story_plots(run, idx, state)
    # natural against cross, one plot per differentiated vector (four series at most):
    # r: v = ∂S r vs v_S' = ∂S' r, a = ∂S∂S r vs a_SS', a_S'S, a_S'; r': the primed ones
    for path, title, unit_, names in (
        ("speeds/r", "velocities of r: v natural vs v_S' cross", "m/s", ["v_S", "v_Sp"]),
        ("speeds/rp", "velocities of r': v' natural vs v'_S cross", "m/s", ["vp_Sp", "vp_S"]),
        ("accelerations/r", "accelerations of r: a natural vs a_SS', a_S'S, a_S' cross",
         "m/s²", ["a_SS", "a_SSp", "a_SpS", "a_SpSp"]),
        ("accelerations/rp", "accelerations of r': a' natural vs a'_S, a'_SS', a'_S'S cross",
         "m/s²", ["ap_SpSp", "ap_SS", "ap_SSp", "ap_SpS"]),
    ):
        out += _magnitudes(run, idx, names, f"{_ROOT}/{path}", title, unit_)
    out += _magnitudes(run, idx, list(FORCES), f"{_ROOT}/forces",
                       "forces (8.1.8): F and the fictitious ones", "N")
    terms = split_terms(run.vectors, idx)
    if terms is not None:
        mags = {k: _mag(terms[k]) for k, _ in SPLIT_TERMS}
        sizes = {k: float(m.max()) if len(m) else 0.0 for k, m in mags.items()}
        floor = FLOOR_FRACTION * (max(sizes.values()) or 1.0)
        groups = scale_groups(sizes)
        order = [k for k, _ in SPLIT_TERMS]
        labels = dict(SPLIT_TERMS)
        for g, group in enumerate(groups):
            group.sort(key=order.index)
            suffix = "" if len(groups) == 1 else f" ({'larger' if g == 0 else 'smaller'})"
            out.append(Series(
                f"{_ROOT}/split" + (f"/{g}" if len(groups) > 1 else ""),
                f"(7.6a) a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S: sizes{suffix} [m/s²]",
                [f"|{labels[k]}|" for k in group], [_SPLIT_RGB[order.index(k)] for k in group],
                [2.5 if k in ("a", "ap") else 1.5 for k in group],
                np.stack([mags[k] for k in group], axis=1), "m/s²", floor, "sizes"))
    return out + _scalar_groups(run, idx, state) + _components(run, idx)


def _base(path: str) -> str:
    """A series' path without the scale group's ``/k``."""
    head, _, tail = path.rpartition("/")
    return head if tail.isdigit() else path


def story_values(run: Run, idx: np.ndarray, plan: list[Series],
                 state: dict[str, Any] | None = None) -> list[Array]:
    """The values of the series ``plan`` at the samples ``idx`` of a later block.

    The values of the series ``plan`` (decided once, from the first block) at the samples
    ``idx`` of a later block: the same plots, series and scale groups.

    Parameters
    ----------
    run : Run
        A block of samples.
    idx : (M,) int array
        Its display samples.
    plan : list of Series
        :func:`story_series` of the first block.
    state : dict, optional
        Carried from block to block (see :func:`story_series`).

    Returns
    -------
    list of (M, k) float64 arrays
        One per series of ``plan``, its components in its order.
    """
    columns: dict[tuple[str, str], Array] = {}
    for s in story_series(run, idx, state):
        for j, name in enumerate(s.names):
            columns[(_base(s.path), name)] = s.values[:, j]
    nan = np.full(len(idx), np.nan)
    return [np.stack([columns.get((_base(s.path), n), nan) for n in s.names], axis=1)
            for s in plan]


# -- top views ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class TopView:
    """A picture seen from above, in the frame the story is told in.

    ``frame``: ``"S"`` or ``"Sp"`` (the 3D view's origin); ``entity``: the sub-path of that
    frame's entity where the trace is logged (a static strip, and a point at the display
    samples); ``points``: (M, 3) the trace at the display samples, that frame's components;
    ``up``: the frame's up; ``north``: the direction shown at the top of the picture."""

    frame: str
    entity: str
    title: str
    points: Array
    color: tuple[int, int, int]
    up: tuple[float, float, float]
    north: tuple[float, float, float]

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
    for k, spec in enumerate(_display(run).get("tops", [])):
        if not _applies(run, spec.get("when", "")):
            continue
        frame, (basis, _, name) = spec["frame"], spec["of"].partition(":")
        pts = _vector(run, basis, name, idx)
        if pts is None or not len(pts):
            continue
        spread = float(np.abs(pts - pts[0]).max())
        if moving_only and not spread > 1e-9 * max(float(np.abs(pts).max()), 1e-300):
            continue  # a point that does not move: nothing to see from above
        rgb = _TOP_RGB.get(name) or arrow_rgb(name)
        u = _TOP_UNIT.get(name) or unit(name)
        out.append(TopView(frame, f"top/{k}", f"{spec['title']} [{u}]", pts, rgb,
                           eye_up(conv[frame]), tuple(spec.get("north") or (0.0, 1.0, 0.0))))
    return out


# -- blueprint -----------------------------------------------------------------------------------
def _plot(title: str, origin: str, contents: str | list[str] = "$origin",
          y_range: tuple[float, float] | None = None) -> Any:
    """A plot of the whole run (x axis and data range), legend in the top right corner.

    ``y_range``: the plot's y range (:meth:`Series.display_range`), or None for the data's.
    """
    import rerun.blueprint as rrb

    inf = rrb.TimeRangeBoundary.infinite
    axis_y = None if y_range is None else rrb.ScalarAxis(range=y_range, zoom_lock=False)
    return rrb.TimeSeriesView(
        name=title, origin=origin, contents=contents,
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop),
        time_ranges=[rrb.VisibleTimeRange("t", start=inf(), end=inf())],
        axis_x=rrb.TimeAxis(view_range=rrb.TimeRange(start=inf(), end=inf())),
        axis_y=axis_y)


def plot_title(s: Series) -> str:
    """The title of a plot in the viewer: the series' title, and the value of a quantity that
    is constant to round-off (it varies by less than 10⁻⁶ of itself), so that a flat line
    says what it is.

    Parameters
    ----------
    s : Series
        The plot.

    Returns
    -------
    str
        ``"... — constant: 0.0285303 [m]"`` or ``s.title``.
    """
    v = s.values[np.isfinite(s.values)]
    if s.values.shape[1] != 1 or not v.size or s.display_range() is None:
        return s.title
    lo, hi = float(v.min()), float(v.max())
    if hi - lo > 1e-6 * max(abs(lo), abs(hi)) or hi == 0.0:
        return s.title
    head, sep, tail = s.title.rpartition(" [")
    return f"{head} — constant: {0.5 * (lo + hi):.6g}{sep}{tail}"


#: Distance of a 3D view's camera, in radii of what the view shows (the scene fills it).
EYE_DISTANCE = 2.4


def _eye(center: Any, size: float, up: tuple[float, float, float]) -> Any:
    """An orbital camera on a sphere of radius ``size`` about ``center``.

    An orbital camera that sees a sphere of radius ``size`` about ``center`` from above and to
    the side (``up`` in the view frame's components).
    """
    import rerun.blueprint as rrb

    u = np.asarray(up, dtype=np.float64)
    side = np.array([0.55, -0.85, 0.0]) if abs(u[2]) > 0.5 else np.array([0.0, -0.85, 0.55])
    direction = side + 0.6 * u
    direction /= np.linalg.norm(direction)
    c = np.asarray(center, dtype=np.float64)
    pos = c + EYE_DISTANCE * size * direction
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=pos.tolist(),
                             look_target=c.tolist(), eye_up=list(up))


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


#: The tabs of the plots, in order (the story first).
TABS = ("story", "sizes", "scalars", *(tab for tab, _ in COMPONENT_TABS))


def _columns(tab: str, n: int) -> int:
    """Columns of a tab's grid: the story's few plots full width; three columns beyond six
    plots, so that each plot keeps the height its legend of six entries needs."""
    if tab == "story" and n <= 3:
        return 1
    return 3 if n > 6 else 2


def blueprint(run: Run, *, layout: Any = None, frames: tuple[str, ...] = ("S", "Sp"),
              active_tab: int = 0) -> Any:
    """The default Rerun blueprint of a rotframes recording.

    Parameters
    ----------
    run : Run
        The run the recording holds.
    layout : Layout, optional
        Entity paths (default :data:`rotframes.formats.rrd.layout.LAYOUT`).
    frames : tuple of str
        The frames whose 3D views are shown (``"S"``, ``"Sp"``).
    active_tab : int
        The tab shown (0: the story).

    Returns
    -------
    rerun.blueprint.Blueprint
        Left: 3D views of S (origin ``world``, sized from r and b) and of S' (origin
        ``world/Sp``, following the frame, sized from r'), the scenario's top views.  Right,
        the tabs of :data:`TABS`: the scenario's story plots first, then the sizes, the
        scalars, and one tab per family of vectors.  Every plot shows the whole run, has its
        unit in the title, at most :data:`MAX_SERIES` series, and a y range no smaller than
        its floor (:meth:`Series.display_range`).
    """
    import rerun.blueprint as rrb

    L = layout or LAYOUT
    conv = coordinates(run)
    idx = sample_indices(run.n)  # the display samples of the recorders: the same plots, split alike
    scales = view_scales(run, idx)
    s_S, s_Sp = scales["S"], scales["Sp"]
    shown_S, shown_Sp = shown_arrows(run, "S"), shown_arrows(run, "Sp")
    view_S = rrb.Spatial3DView(
        name=view_title(run, "S"),
        origin=L.world,
        eye_controls=_eye(s_S.center, s_S.size, eye_up(conv["S"])),
        contents=["+ $origin/**", f"- {L.arrows_S}/**", f"- {L.arrows_Sp}/**",
                  f"- {L.particle_Sp}", f"- {L.world}/top/**",
                  f"- {L.frame_Sp}/top/**",
                  *(f"+ {L.arrows_S}/{n}" for n in shown_S),
                  *(f"+ {L.arrows_S}/{n}/tip" for n in shown_S)],
    )
    view_Sp = rrb.Spatial3DView(
        name=view_title(run, "Sp"), origin=L.frame_Sp,
        eye_controls=_eye(s_Sp.center, s_Sp.size, eye_up(conv["Sp"])),
        contents=["+ $origin/**", f"- {L.arrows_Sp}/**", f"- {L.frame_Sp}/globe",
                  f"- {L.frame_Sp}/top/**",
                  *(f"+ {L.arrows_Sp}/{n}" for n in shown_Sp),
                  *(f"+ {L.arrows_Sp}/{n}/tip" for n in shown_Sp)],
    )
    left: list[Any] = [v for f, v in (("S", view_S), ("Sp", view_Sp)) if f in frames]
    tops: list[Any] = []
    for top in top_views(run, idx):
        origin = L.world if top.frame == "S" else L.frame_Sp
        center, radius = top.extent()
        pos = center + 2.4 * radius * np.asarray(top.up)
        tops.append(rrb.Spatial3DView(
            name=top.title, origin=origin, contents=[f"+ $origin/{top.entity}/**"],
            eye_controls=rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=pos.tolist(),
                                           look_target=center.tolist(),
                                           eye_up=list(top.north)),
            line_grid=False))
    if tops:  # the pictures from above side by side, below the 3D views
        left.append(tops[0] if len(tops) == 1 else rrb.Horizontal(*tops))

    by_tab: dict[str, list[Any]] = {tab: [] for tab in TABS}
    for s in story_series(run, idx):
        by_tab[s.tab].append(_plot(plot_title(s), s.path, y_range=s.display_range()))
    tabs = [rrb.Grid(*plots, grid_columns=_columns(tab, len(plots)), name=tab)
            for tab, plots in by_tab.items() if plots]
    root = (rrb.Horizontal(rrb.Vertical(*left),
                           rrb.Tabs(*tabs, active_tab=min(active_tab, len(tabs) - 1)),
                           column_shares=[2, 3])
            if tabs else rrb.Vertical(*left))  # a run of no vectors and no scalars: no plot
    return rrb.Blueprint(
        root,
        rrb.TimePanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


def sample_indices(n: int, most: int = 20_000) -> np.ndarray:
    """At most ``most`` evenly spread sample indices, the last included (display sizing).

    Parameters
    ----------
    n : int
        Samples of the run, n >= 1.
    most : int, optional
        The most indices to return (plus the last one).

    Returns
    -------
    (K,) int64 ndarray
        Increasing indices in [0, n), K <= most + 1, ending at n - 1.
    """
    stride = max(1, math.ceil(n / most))
    idx = np.arange(0, n, stride, dtype=np.int64)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)


# -- Foxglove plots ------------------------------------------------------------------------------
#: Shaft diameter of a Foxglove arrow, as a fraction of its view's size (the head is 3 times
#: as wide); frame-axis length and label size likewise (the S' triad of the Rerun view is
#: half the view's size).
FOXGLOVE_SHAFT = 0.006
FOXGLOVE_AXIS = 0.5
FOXGLOVE_LABEL = 0.04


def _hex(rgb: tuple[int, int, int]) -> str:
    return "#{:02x}{:02x}{:02x}".format(*rgb)


def foxglove_plots(run: Run, idx: np.ndarray) -> list[dict[str, Any]]:
    """The plots of a Foxglove layout, made from the logged fields alone.

    Foxglove plots message fields as they are, so a line is a logged field: ``["S", name, k]``
    or ``["Sp", name, k]`` (component k of a vector in S or S' components) or
    ``["scalar", name]``.  The MCAP recorder writes this list into its ``rotframes`` metadata
    (``plots``) from the first block, and :mod:`rotframes.display.foxglove_layout` makes the
    panels of it.

    Parameters
    ----------
    run : Run
        The first block.
    idx : (M,) int array
        Its display samples.

    Returns
    -------
    list of dict
        ``{"title", "tab", "lines": [{"label", "of", "color", "width"}], "range"}``; ``tab``:
        ``story``, ``scalars`` or a components family; ``range``: ``[min, max]`` of the y axis
        when the values span less than the plot's floor (:func:`display_range`), else None.
        The scenario's story plots whose lines are all logged fields (in the logged unit:
        angles in rad), the horizontal components of each top view's vector, one plot per
        logged vector (6 series), the scalars one unit a plot.
    """
    view = _display(run)
    out: list[dict[str, Any]] = []

    def add(title: str, tab: str, lines: list[dict[str, Any]], values: Array,
            floor: float) -> None:
        rng = display_range(values, floor)
        out.append({"title": title, "tab": tab, "lines": lines,
                    "range": None if rng is None else [rng[0], rng[1]]})

    for spec in view.get("story", []):
        if not _applies(run, spec.get("when", "")):
            continue
        lines, cols = [], []
        for k, (label, of, width) in enumerate(spec["lines"]):
            kind, _, rest = of.partition(":")
            name, _, comp = rest.partition(":")
            if kind == "scalar" and rest in run.scalars:
                field_ = ["scalar", rest]
                cols.append(run.scalars[rest][idx])
            elif kind in ("S", "Sp") and name in run and comp in ("0", "1", "2"):
                field_ = [kind, name, int(comp)]
                cols.append((run[name] if kind == "S" else run.in_Sp(name))[idx, int(comp)])
            else:
                break
            lines.append({"label": label, "of": field_, "color": _hex(_palette(k)),
                          "width": float(width)})
        if len(lines) != len(spec["lines"]):
            continue
        u = "rad" if spec["unit"] == "deg" else spec["unit"]
        values = np.stack(cols, axis=1)
        floor = float(spec.get("floor") or 0.0) if u == spec["unit"] else 0.0
        add(f"{spec['title']} [{u}]", "story", lines, values,
            floor or FLOOR_FRACTION * _scale(values))
    # the pictures from above, which Foxglove's 3D panel does not show: their two horizontal
    # components against time (Foucault: the bob's north and east in the lab)
    conv = coordinates(run)
    for spec in view.get("tops", []):
        frame, (basis, _, name) = spec["frame"], spec["of"].partition(":")
        if not _applies(run, spec.get("when", "")) or name not in run:
            continue
        up = np.abs(np.asarray(eye_up(conv[frame])))
        axes = [k for k in range(3) if up[k] < 0.5]
        labels = frame_label(frame, conv[frame])
        lines = [{"label": f"{CATALOGUE[name].label} {labels[k]}", "of": [basis, name, k],
                  "color": _hex(axis_rgb(frame)[k]), "width": 2.0} for k in axes]
        values = _vector(run, basis, name, idx)[:, axes]
        add(f"{spec['title']}: its horizontal components [{unit(name)}]", "story", lines,
            values, FLOOR_FRACTION * _scale(values))
    for s in _components(run, idx):
        name = s.path.rpartition("/")[2]
        lines = [{"label": f"{CATALOGUE[name].label} {c}", "of": [basis, name, k],
                  "color": _hex(rgb), "width": w}
                 for (basis, k, c), rgb, w in zip(
                     [("S", k, c) for k, c in enumerate("xyz")]
                     + [("Sp", k, c + "'") for k, c in enumerate("xyz")],
                     s.colors, s.widths, strict=True)]
        add(s.title, s.tab, lines, s.values, s.floor)
    units = view.get("units", {})
    groups: dict[str, list[str]] = {}
    for name in run.scalars:
        groups.setdefault(units.get(name, "1"), []).append(name)
    for u, names in groups.items():
        vals = {n: np.asarray(run.scalars[n][idx], dtype=np.float64) for n in names}
        sizes = {n: float(np.nanmax(np.abs(v))) if v.size else 0.0 for n, v in vals.items()}
        for group in scale_groups(sizes):
            group.sort(key=names.index)
            for i in range(0, len(group), MAX_SERIES):
                part = group[i:i + MAX_SERIES]
                values = np.stack([vals[n] for n in part], axis=1)
                add(f"{', '.join(part)} [{u}]", "scalars",
                    [{"label": n, "of": ["scalar", n], "color": _hex(_palette(names.index(n))),
                      "width": 2.0} for n in part], values, FLOOR_FRACTION * _scale(values))
    return out
