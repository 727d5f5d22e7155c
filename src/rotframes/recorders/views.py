"""What the viewers show of a Run: scales, view coordinates, story series and the blueprint.

Display only: nothing here is data.  Both recorders, ``rotframes view`` and
``rotframes foxglove-layout`` take their pictures from here (display scales per view, view
coordinates per frame, :func:`story_series`, :func:`top_views`, colours, units), so the two
formats look alike; docs/viewer.md describes them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotframes.formats.rrd.layout import LAYOUT, SPLIT_TERMS, group_columns
from rotframes.kinematics import Array, acceleration_split
from rotframes.run import Run
from rotframes.schemas import ACCELERATIONS, CATALOGUE, FORCES, VELOCITIES

__all__ = [
    "ARROW_FRACTION",
    "COORDINATES",
    "FIRST_BLOCK",
    "Series",
    "TopView",
    "ViewScale",
    "arrow_rgb",
    "axis_rgb",
    "blueprint",
    "view_title",
    "coordinates",
    "eye_up",
    "frame_label",
    "SCALE_RATIO",
    "scale_groups",
    "split_terms",
    "shown_arrows",
    "story_series",
    "story_values",
    "top_views",
    "unit",
    "view_scales",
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
        ``"S"``: radius max |r|, |b| about O (m), arrows scaled per family to
        :data:`ARROW_FRACTION` of it; ``"Sp"``: radius of the box around r' and O' (m),
        centred on it, arrows likewise from the S' components ``(a)' = R (a)`` (1.1.2).
    """
    sel = slice(None) if idx is None else idx
    zero = np.zeros((1, 3))
    R = run.R[sel]
    vec_S = {n: run[n][sel] for n in run.names()}
    vec_Sp = {n: np.einsum("nij,nj->ni", R, v) for n, v in vec_S.items()}  # (a)' = R (a)
    size_S = max([_norm_max(vec_S[n]) for n in ("r", "b") if n in vec_S] or [1.0]) or 1.0
    size_Sp, center_Sp = _extent([zero, *(vec_Sp[n] for n in ("rp",) if n in vec_Sp)])
    if "rp" in vec_Sp and _norm_max(vec_Sp["rp"]) == 0.0:
        size_Sp = size_S
    return {
        "S": ViewScale(size_S, (0.0, 0.0, 0.0),
                       _family_scales(vec_S, shown_arrows(run, "S"), size_S)),
        "Sp": ViewScale(size_Sp, tuple(float(c) for c in center_Sp),  # type: ignore[arg-type]
                        _family_scales(vec_Sp, shown_arrows(run, "Sp"), size_Sp)),
    }


# -- story series --------------------------------------------------------------------------------
@dataclass(frozen=True)
class Series:
    """One plot's series.

    Entity path, title (with the unit), one name, colour and width per component, and the (M, k)
    values at the display samples.
    """

    path: str
    title: str
    names: list[str]
    colors: list[tuple[int, int, int]]
    widths: list[float]
    values: Array


_ANGLES = {"theta", "phi", "psi", "azimuth", "pitch", "roll", "lambda_axis", "delta"}
_SCALAR_UNITS = {
    "phi_dot": "rad/s", "theta_dot": "rad/s", "psi_dot": "rad/s", "orbit_rate": "rad/s",
    "tension": "N", "tension_linear": "N", "f1": "N", "f2": "N",
    "energy": "J", "E": "J", "T": "J", "jacobi": "J",
    "east": "m", "north": "m", "height": "m", "east_estimate": "m", "r_cog": "m",
    "dr_cog": "m", "cms_accel_defect": "m/s²",
}
_GROUP_TITLE = {"deg": "angles", "rad/s": "angular rates", "N": "tension and forces",
                "J": "energy", "m": "lengths", "m/s²": "accelerations", "": "scalars"}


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


def _scenario_series(run: Run, idx: np.ndarray, state: dict[str, Any] | None = None
                     ) -> list[Series]:
    """The scenario's own story plots.

    The scenario's own story plots (beyond its scalars, which :func:`story_series` plots grouped
    by unit). ``state``: carried from block to block by a streaming writer (the swing plane's
    unwrapping and its starting azimuth).
    """
    meta, name = run.meta, str(run.meta.get("scenario", ""))
    t = run.t[idx]
    out: list[Series] = []
    if name == "foucault" and "rp" in run:
        rp = run.in_Sp("rp")
        period = float(meta.get("swing_period") or 1.0)
        full = _swing_plane(rp, run.t, period)
        if state is not None:
            if "psi_last" in state:  # continue the unwrapping (the plane is a line: mod π)
                full = full + math.pi * round((state["psi_last"] - full[0]) / math.pi)
            if len(full):
                state["psi_last"] = float(full[-1])
        psi = full[idx]
        rate = float(meta.get("foucault_rate") or 0.0)
        psi0, t0 = (float(psi[0]), float(t[0])) if len(idx) else (0.0, 0.0)
        if state is not None:
            psi0, t0 = state.setdefault("psi0_t0", (psi0, t0))
        expected = psi0 + rate * (t - t0)
        out.append(Series(
            f"{_ROOT}/story/swing_plane", "swing-plane azimuth [deg] vs ω sin(latitude) t",
            ["azimuth of the swing plane (N→E)", "ψ0 + ω sin(latitude) t"],
            [(255, 150, 40), (60, 150, 255)], [2.5, 1.5], np.degrees(np.stack([psi, expected], 1))))
    if name == "earth-surface" and "east" in run.scalars and "east_estimate" in run.scalars:
        out.append(Series(
            f"{_ROOT}/story/deflection", "eastward deflection [m] vs ω g t³ cos(latitude)/3",
            ["east of the drop point", "ω g t³ cos(latitude)/3 (8.5.7)"],
            [(255, 150, 40), (60, 150, 255)], [2.5, 1.5],
            np.stack([run.scalars["east"][idx], run.scalars["east_estimate"][idx]], 1)))
    if name == "heavy-top" and "theta" in run.scalars:
        out.append(Series(
            f"{_ROOT}/story/nutation", "nutation: tilt θ of the symmetry axis [deg]",
            ["θ (nutation)"], [(255, 150, 40)], [2.0],
            np.degrees(run.scalars["theta"][idx])[:, None]))
    if name == "dumbbell-satellite" and "pitch" in run.scalars:
        out.append(Series(
            f"{_ROOT}/story/libration", "libration angles of the dumbbell [deg]",
            ["pitch (in the orbit plane)", "roll (toward the orbit normal)"],
            [(255, 150, 40), (60, 150, 255)], [2.0, 2.0],
            np.degrees(np.stack([run.scalars["pitch"][idx], run.scalars["roll"][idx]], 1))))
    sc = run.scalars
    if name == "simple-pendulum" and "theta" in sc:
        out.append(Series(f"{_ROOT}/story/swing", "swing angle θ from straight down [deg]",
                          ["θ"], [(255, 150, 40)], [2.0], np.degrees(sc["theta"][idx])[:, None]))
    if name == "tethered-pair" and "tension" in sc and "tension_linear" in sc:
        out.append(Series(
            f"{_ROOT}/story/tension", "tether tension: exact vs 3mω²Δr (8.6) [N]",
            ["tension", "3 m ω² Δr"], [(255, 150, 40), (60, 150, 255)], [2.5, 1.5],
            np.stack([sc["tension"][idx], sc["tension_linear"][idx]], 1)))
    if name == "dumbbell-cog" and "dr_cog" in sc:
        out.append(Series(
            f"{_ROOT}/story/cog", "centre of gravity beyond the centre of mass: r_cog − b0 [m]",
            ["r_cog − b0"], [(255, 150, 40)], [2.0], sc["dr_cog"][idx][:, None]))
    if {"phi", "theta", "psi"} <= set(sc) and meta.get("angular_momentum") != "I omega":
        out.append(Series(
            f"{_ROOT}/story/euler", "Euler angles φ, θ, ψ of S' (zxz) [deg]", ["φ", "θ", "ψ"],
            [(255, 150, 40), (60, 150, 255), (80, 220, 120)], [2.0] * 3,
            np.degrees(np.stack([sc["phi"][idx], sc["theta"][idx], sc["psi"][idx]], 1))))
    if meta.get("angular_momentum") == "I omega" and "omega" in run:
        w = run.in_Sp("omega")[idx]
        out.append(Series(
            f"{_ROOT}/story/omega_body", "ω in the body frame S' [rad/s] (polhode)",
            [f"ω {c}'" for c in "xyz"], axis_rgb("Sp"), [2.0] * 3, w))
    return out


def _scalar_groups(run: Run, idx: np.ndarray) -> list[Series]:
    """The run's scalars, one plot per unit (angles in degrees)."""
    groups: dict[str, list[str]] = {}
    for name in run.scalars:
        u = "deg" if name in _ANGLES else _SCALAR_UNITS.get(name, "")
        groups.setdefault(u, []).append(name)
    out = []
    for u, names in groups.items():
        vals = np.stack([run.scalars[n][idx] for n in names], axis=1).astype(np.float64)
        if u == "deg":
            vals = np.degrees(vals)
        title = f"{_GROUP_TITLE.get(u, 'scalars')} [{u or '1'}]"
        key = (u or "other").replace("/", "_per_").replace("²", "2")
        out.append(Series(f"{_SCALARS}/{key}", title, names,
                          [_palette(k) for k in range(len(names))], [2.0] * len(names), vals))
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
        series of size 0 join the last.
    """
    nonzero = sorted((n for n in sizes if sizes[n] > 0), key=lambda n: -sizes[n])
    groups: list[list[str]] = []
    for n in nonzero:
        if groups and sizes[groups[-1][0]] <= ratio * sizes[n]:
            groups[-1].append(n)
        else:
            groups.append([n])
    if len(groups) > most:  # beyond the second plot: the negligible ones, shown with it
        groups[most - 1:] = [[n for g in groups[most - 1:] for n in g]]
    zeros = [n for n in sizes if not sizes[n] > 0]
    if zeros:
        (groups[-1] if groups else groups.append([]) or groups[-1]).extend(zeros)
    return groups


def _mag_label(name: str) -> str:
    return f"|{CATALOGUE[name].label}|"


def _magnitudes(run: Run, idx: np.ndarray, names: list[str], path: str, title: str,
                unit_: str) -> list[Series]:
    """Sizes of ``names`` (natural thick, cross thin), one plot per scale group."""
    logged = [n for n in names if n in run]
    if not logged:
        return []
    mags = {n: _mag(run[n][idx]) for n in logged}
    groups = scale_groups({n: float(np.nanmax(m)) if len(m) else 0.0 for n, m in mags.items()})
    out = []
    for k, group in enumerate(groups):
        group.sort(key=logged.index)
        suffix = "" if len(groups) == 1 else f" ({'larger' if k == 0 else 'smaller'})"
        out.append(Series(
            f"{path}/{k}" if len(groups) > 1 else path, f"{title}{suffix} [{unit_}]",
            [_mag_label(n) for n in group],
            [arrow_rgb(n) for n in group],
            [2.5 if CATALOGUE[n].nature == "natural" or n == "F" else 1.2 for n in group],
            np.stack([mags[n] for n in group], axis=1)))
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


def story_series(run: Run, idx: np.ndarray, state: dict[str, Any] | None = None
                 ) -> list[Series]:
    """Every plot series the blueprint shows beyond the logged components.

    Parameters
    ----------
    run : Run
        The run.
    idx : (M,) int array
        The display samples the series are taken at.

    Returns
    -------
    list of Series
        The scenario's story plot, the sizes of the four velocities (1.8.4) and of the eight
        accelerations (1.8.5-6) natural against cross (one plot per differentiated vector), of
        the forces (8.1.8) and of the terms of (7.6a), each split by :func:`scale_groups`, and
        the run's scalars grouped by unit (angles in degrees); values (M, k) float64.
    """
    out = _scenario_series(run, idx, state)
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
        groups = scale_groups({k: float(m.max()) if len(m) else 0.0 for k, m in mags.items()})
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
                np.stack([mags[k] for k in group], axis=1)))
    return out + _scalar_groups(run, idx)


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
    return [np.stack([columns[(_base(s.path), n)] for n in s.names], axis=1) for s in plan]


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


def top_views(run: Run, idx: np.ndarray) -> list[TopView]:
    """Pictures from above, in the frame the scenario's story is told in.

    Parameters
    ----------
    run : Run
        The run.
    idx : (M,) int array
        The display samples.

    Returns
    -------
    list of TopView
        The rosette of the Foucault and spherical pendulums (the bob r' in the NED lab S',
        north at the top); the symmetry axis of a top or rotor (the tip of e'3 in S, row 3 of
        R by (1.1.8), seen down the vertical of S); none for the other scenarios.
    """
    name = str(run.meta.get("scenario", ""))
    conv = coordinates(run)
    out = []
    if name in ("foucault", "spherical-pendulum") and "rp" in run:
        title = ("Foucault rosette: the bob seen from above in the lab (N up) [m]"
                 if name == "foucault" else "the bob seen from above (N up) [m]")
        out.append(TopView("Sp", "top", title, run.in_Sp("rp")[idx], arrow_rgb("rp"),
                           eye_up(conv["Sp"]), (1.0, 0.0, 0.0)))
    if name == "larmor" and "rp" in run:
        out.append(TopView("Sp", "top", "Larmor: the path in S', turning at the Larmor rate, "
                           "from above [m]", run.in_Sp("rp")[idx], arrow_rgb("rp"),
                           eye_up(conv["Sp"]), (0.0, 1.0, 0.0)))
    if name.startswith("turntable-") and "r" in run:
        out.append(TopView("S", "top", "the path in S seen from above (§15) [m]", run["r"][idx],
                           (255, 200, 80), eye_up(conv["S"]), (0.0, 1.0, 0.0)))
    if name in ("heavy-top", "rigid-rotor", "rigid-body"):
        out.append(TopView("S", "top", "symmetry axis e'3 seen from above in S: precession "
                           "and nutation [1]", run.R[idx, 2, :], (200, 110, 255),
                           eye_up(conv["S"]), (0.0, 1.0, 0.0)))
    return out


# -- blueprint -----------------------------------------------------------------------------------
def _plot(title: str, origin: str, contents: str | list[str] = "$origin") -> Any:
    """A plot of the whole run (x axis and data range), legend in the top right corner."""
    import rerun.blueprint as rrb

    inf = rrb.TimeRangeBoundary.infinite
    return rrb.TimeSeriesView(
        name=title, origin=origin, contents=contents,
        plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop),
        time_ranges=[rrb.VisibleTimeRange("t", start=inf(), end=inf())],
        axis_x=rrb.TimeAxis(view_range=rrb.TimeRange(start=inf(), end=inf())))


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
    pos = c + 2.6 * size * direction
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


def blueprint(run: Run, *, layout: Any = None, frames: tuple[str, ...] = ("S", "Sp")) -> Any:
    """The default Rerun blueprint of a rotframes recording.

    Parameters
    ----------
    run : Run
        The run the recording holds.
    layout : Layout, optional
        Entity paths (default :data:`rotframes.formats.rrd.layout.LAYOUT`).
    frames : tuple of str
        The frames whose 3D views are shown (``"S"``, ``"Sp"``).

    Returns
    -------
    rerun.blueprint.Blueprint
        Left: 3D views of S (origin ``world``, sized from r and b) and of S' (origin
        ``world/Sp``, following the frame, sized from r'), the scenario's top view if it has
        one.  Right, first tab: :func:`story_series` but the scalars; then the scalars, the
        logged S components, the S' components.  Every plot shows the whole run and has its
        unit in the title.
    """
    import rerun.blueprint as rrb

    L = layout or LAYOUT
    present = set(run.names())
    groups = group_columns(present)
    conv = coordinates(run)
    idx = _few(run.n)  # the display samples of the recorders: the same plots, split alike
    scales = view_scales(run, _few(run.n))
    s_S, s_Sp = scales["S"], scales["Sp"]
    shown_S, shown_Sp = shown_arrows(run, "S"), shown_arrows(run, "Sp")
    view_S = rrb.Spatial3DView(
        name=view_title(run, "S"),
        origin=L.world,
        eye_controls=_eye(s_S.center, s_S.size, eye_up(conv["S"])),
        contents=["+ $origin/**", f"- {L.arrows_S}/**", f"- {L.arrows_Sp}/**",
                  f"- {L.particle_Sp}", f"- {L.world}/top/**",
                  f"- {L.frame_Sp}/top/**",
                  *(f"+ {L.arrows_S}/{n}" for n in shown_S)],
    )
    view_Sp = rrb.Spatial3DView(
        name=view_title(run, "Sp"), origin=L.frame_Sp,
        eye_controls=_eye(s_Sp.center, s_Sp.size, eye_up(conv["Sp"])),
        contents=["+ $origin/**", f"- {L.arrows_Sp}/**", f"- {L.frame_Sp}/globe",
                  f"- {L.frame_Sp}/top/**",
                  *(f"+ {L.arrows_Sp}/{n}" for n in shown_Sp)],
    )
    left: list[Any] = [v for f, v in (("S", view_S), ("Sp", view_Sp)) if f in frames]
    for top in top_views(run, _few(run.n)):
        origin = L.world if top.frame == "S" else L.frame_Sp
        center, radius = top.extent()
        pos = center + 2.4 * radius * np.asarray(top.up)
        left.append(rrb.Spatial3DView(
            name=top.title, origin=origin, contents=[f"+ $origin/{top.entity}/**"],
            eye_controls=rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=pos.tolist(),
                                           look_target=center.tolist(),
                                           eye_up=list(top.north)),
            line_grid=False))

    series = story_series(run, idx)
    story = [_plot(s.title, s.path) for s in series if not s.path.startswith(_SCALARS)]
    scalars = [_plot(s.title, s.path) for s in series if s.path.startswith(_SCALARS)]
    comps_S = []
    for sub, title in (("velocities/natural", "velocities, natural"),
                       ("velocities/cross", "velocities, cross"),
                       ("accelerations/natural", "accelerations, natural"),
                       ("accelerations/cross", "accelerations, cross"),
                       ("positions", "positions"), ("frame", "frame"),
                       ("dynamics", "L, L' [kg m²/s], forces [N]")):
        if sub in groups:
            u = "" if sub in ("frame", "dynamics") else f" [{unit(groups[sub][0])}]"
            labels = ", ".join(CATALOGUE[n].label for n in groups[sub])
            comps_S.append(_plot(f"{title}{u}: {labels} — S comps", f"{L.vectors_S}/{sub}"))
    comps_Sp = []
    for sub in ("velocities/natural", "accelerations/natural", "velocities/cross",
                "accelerations/cross"):
        if sub in groups:
            u = unit(groups[sub][0])
            labels = ", ".join(CATALOGUE[n].label for n in groups[sub])
            comps_Sp.append(_plot(f"{sub.replace('/', ', ')} [{u}]: {labels} — S' comps",
                                  f"{L.vectors_Sp}/{sub}"))
    if split_terms(run.vectors, slice(0, 0)) is not None:
        comps_S.append(_plot("(7.6a) terms, S comps [m/s²]", L.split))
    tabs = [rrb.Grid(*story, grid_columns=2, name="story")]
    if scalars:
        tabs.append(rrb.Grid(*scalars, grid_columns=2, name="scalars"))
    if comps_S:
        tabs.append(rrb.Grid(*comps_S, grid_columns=2, name="S components"))
    if comps_Sp:
        tabs.append(rrb.Grid(*comps_Sp, grid_columns=2, name="S' components"))
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Vertical(*left), rrb.Tabs(*tabs, active_tab=0),
                       column_shares=[2, 3]),
        rrb.TimePanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.BlueprintPanel(state="collapsed"),
    )


def _few(n: int, most: int = 20_000) -> np.ndarray:
    """At most ``most`` evenly spread samples, the last included (display sizing)."""
    stride = max(1, math.ceil(n / most))
    idx = np.arange(0, n, stride, dtype=np.int64)
    return idx if idx[-1] == n - 1 else np.append(idx, n - 1)
