"""A plot's series and its range: the floor, the scale groups, the title of a constant.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from rotframes.kinematics import Array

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


def own_scale(values: Array) -> float:
    """Largest finite |value| (1 if none is nonzero): a plot's own physical scale."""
    v = np.abs(np.asarray(values, dtype=np.float64))
    v = v[np.isfinite(v)]
    m = float(v.max()) if v.size else 0.0
    return m if m > 0 else 1.0


def magnitude(v: Array) -> Array:
    return np.sqrt(np.einsum("ij,ij->i", v, v))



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

