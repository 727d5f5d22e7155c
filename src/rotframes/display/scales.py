"""Display sizes of the 3D views: each view's box, its camera centre and its arrows' factors.

Decided once from the first block (:data:`FIRST_BLOCK` samples at most) at the display
samples (:func:`sample_indices`), so a recording streamed in blocks of any size looks like
the recording of the whole run (docs/viewer.md, "decided when").
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from rotframes.display.style import ARROW_FRACTION
from rotframes.kinematics import Array
from rotframes.run import Run
from rotframes.schemas import ACCELERATIONS, FORCES, VELOCITIES

#: The recorders decide every display size (view scales, story plots and their scale groups,
#: top views, the blueprint's cameras) from the first samples they are given, at most this
#: many: the first natural block of :class:`rotframes.Recorder`, so that a recording streamed
#: in blocks of any size is the recording of the whole run (docs/viewer.md, "decided when").
FIRST_BLOCK = 20_000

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


