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

from rotframes.display.series import NEGLIGIBLE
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
    of each logged vector's arrow in this view (1 for r, r', b); ``hidden``: the vectors that
    are zero to round-off in this view (below :data:`~rotframes.display.series.NEGLIGIBLE` of
    their family), drawn by neither arrow nor label."""

    size: float
    center: tuple[float, float, float]
    arrows: dict[str, float] = field(default_factory=dict)
    hidden: frozenset[str] = frozenset()


#: The length quantile an arrow family is sized from: at an ordinary instant its arrows are
#: about :data:`ARROW_FRACTION` of the view (sized from the largest, they were stubs under
#: their labels most of the run) ...
ARROW_TYPICAL = 0.9
#: ... and the longest is at most this fraction of the view's size.
ARROW_LONGEST = 1.0


def _extent(points: list[Array]) -> tuple[float, np.ndarray]:
    pts = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 3) for p in points])
    pts = pts[np.isfinite(pts).all(axis=1)]
    if not len(pts):
        return 1.0, np.zeros(3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    center = 0.5 * (lo + hi)
    size = float(np.sqrt(((pts - center) ** 2).sum(axis=1)).max())
    return (size if size > 0 else 1.0), center


def _norms(v: Array) -> Array:
    n = np.sqrt(np.einsum("ij,ij->i", v, v))
    return n[np.isfinite(n)]


def _reference(family: tuple[str, ...], size: float, duration: float) -> float:
    """The least size of a family that moves the picture: a velocity that carries a point
    ``NEGLIGIBLE·size`` in the whole run, and so on; 0 for L and the forces."""
    if duration <= 0:
        return 0.0
    if "v_S" in family:
        return size / duration
    if "a_SS" in family:
        return size / duration**2
    if family == ("omega",):
        return 1.0 / duration
    if family == ("omega_dot",):
        return 1.0 / duration**2
    return 0.0


def _family_scales(vectors: Mapping[str, Array], shown: list[str], size: float,
                   duration: float) -> tuple[dict[str, float], frozenset[str]]:
    """One display factor per family of arrows, and the vectors zero to round-off.

    A vector below :data:`NEGLIGIBLE` of the largest of its family (or of the least size
    that would move the picture, :func:`_reference`) is zero to round-off: hidden, and no
    factor is sized from it.  The factor of a family comes from the vectors of it the view
    shows: their :data:`ARROW_TYPICAL` length quantile is drawn :data:`ARROW_FRACTION` of
    the view, the longest at most :data:`ARROW_LONGEST` of it (every logged member of the
    family gets the factor, so arrows of one family stay comparable).  r, r', b are drawn at
    true length, hidden where they are zero.
    """
    out = dict.fromkeys(vectors, 1.0)
    hidden: set[str] = set()
    for name in ("r", "rp", "b"):
        if name in vectors and _norm_max(vectors[name]) <= NEGLIGIBLE * size:
            hidden.add(name)
    for family in ARROW_FAMILIES:
        logged = [n for n in family if n in vectors]
        if not logged:
            continue
        norms = {n: _norms(vectors[n]) for n in logged}
        longest_of = {n: float(v.max()) if v.size else 0.0 for n, v in norms.items()}
        top = max(max(longest_of.values()), _reference(family, size, duration))
        real = [n for n in logged if longest_of[n] > NEGLIGIBLE * top]
        hidden.update(n for n in logged if n not in real)
        measured = [n for n in real if n in shown] or real
        if not measured:
            continue
        longest = max(longest_of[n] for n in measured)
        typical = max(float(np.quantile(norms[n], ARROW_TYPICAL)) for n in measured)
        k = ARROW_LONGEST * size / longest
        if typical > 0:
            k = min(k, ARROW_FRACTION * size / typical)
        out.update(dict.fromkeys(logged, _nice_floor(k)))
    return out, frozenset(hidden)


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
        ``"S"``: radius of the box around O, r and b (m; and the far end 2b − r of a rod),
        centred on it (about O, radius max |r|, |b|, when the scenario draws a globe), arrows
        scaled per family (:func:`_family_scales`); ``"Sp"``: radius of the box around r' and
        O' (and −r' of a rod), centred on it, arrows likewise from the S' components
        ``(a)' = R (a)`` (1.1.2).
    """
    sel = slice(None) if idx is None else idx
    zero = np.zeros((1, 3))
    R = run.R[sel]
    vec_S = {n: run[n][sel] for n in run.names()}
    vec_Sp = {n: np.einsum("nij,nj->ni", R, v) for n, v in vec_S.items()}  # (a)' = R (a)
    view = run.meta.get("view") or {}
    # a rod through O' (a dumbbell) has its other end at −r' (S': −r', S: 2b − r)
    rod_S = ([2.0 * vec_S["b"] - vec_S["r"]] if view.get("rod") and "r" in vec_S
             and "b" in vec_S else [])
    rod_Sp = [-vec_Sp["rp"]] if view.get("rod") and "rp" in vec_Sp else []
    if view.get("globe"):  # the globe about O: the view is centred there
        size_S = max([_norm_max(vec_S[n]) for n in ("r", "b") if n in vec_S] or [1.0]) or 1.0
        center_S = np.zeros(3)
    else:  # the box around O, r and b, so that the scene fills the view
        size_S, center_S = _extent([zero, *(vec_S[n] for n in ("r", "b") if n in vec_S),
                                    *rod_S])
    size_Sp, center_Sp = _extent([zero, *(vec_Sp[n] for n in ("rp",) if n in vec_Sp), *rod_Sp])
    if "rp" in vec_Sp and _norm_max(vec_Sp["rp"]) == 0.0:
        size_Sp = size_S
    t = run.t[sel]
    duration = float(t[-1] - t[0]) if len(t) else 0.0
    out = {}
    for frame, size, center, vectors in (("S", size_S, center_S, vec_S),
                                         ("Sp", size_Sp, center_Sp, vec_Sp)):
        arrows, hidden = _family_scales(vectors, shown_arrows(run, frame), size, duration)
        out[frame] = ViewScale(size, tuple(float(c) for c in center),  # type: ignore[arg-type]
                               arrows, hidden)
    return out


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


