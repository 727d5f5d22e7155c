"""The derivative pairs of the catalogue a window logs, for both forms of the derivative checks."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from rotframes.kinematics import Array
from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.verdicts import Part, skipped
from rotframes.replay.planes import Planes
from rotframes.schemas import CATALOGUE

#: the class of checks: derivatives (docs/checks.md, section 4), registered here, below both
#: of its modules (:mod:`.derivatives` by finite differences, :mod:`.spline` by increments)
CLS = check_class("derivatives", 4)

DerivativePair = tuple[str, Any, str, str, Array, Array]


def derivative_pairs(p: Planes) -> Iterator[DerivativePair | Part]:
    """Every logged (history, its derivative) pair of the catalogue, in catalogue order.

    Parameters
    ----------
    p : Planes
        A window of the log.

    Yields
    ------
    tuple or Part
        ``(key, quantity, frame, target, x, xdot)``: the check's key, the catalogue entry of
        the history, ``"S"`` or ``"Sp"`` (the frame whose components are differentiated),
        the derivative's catalogue name, and the two (3, n) component planes in that frame;
        or a ``skipped`` Part when the derivative is not logged.
    """
    for q in CATALOGUE.values():
        if q.name not in p:
            continue
        for frame, target in (("S", q.d_S), ("Sp", q.d_Sp)):
            if target is None:
                continue
            fr = "S" if frame == "S" else "S'"
            key = f"d/dt_{fr} {q.label} = {CATALOGUE[target].label}"
            if target not in p:
                yield skipped(key, CLS, f"{target} not logged", target)
                continue
            x = p.S[q.name] if frame == "S" else p.rows_Sp(q.name)
            y = p.S[target] if frame == "S" else p.rows_Sp(target)
            yield key, q, frame, target, x, y


__all__ = ["DerivativePair", "derivative_pairs"]
