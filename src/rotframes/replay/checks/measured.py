"""Measured checks (class 6): a robot log's measured streams held to its pose.

A check class like the others, over a mapped log rather than one window's planes: the
increments, the noise levels and the estimates are taken over whole segments, so the class
runs once per log (:func:`rotframes.replay.foreign.report.check`), beside the windowed
classes, into the same :class:`Report` (docs/checks.md, "6. measured").  This module holds
what the check engine and the reports know of it (its name, its evidence); the judging is in
:mod:`rotframes.replay.foreign`, which depends on the check engine and never the reverse.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.verdicts import CheckResult

#: the class name of every measured line
CLS = check_class("measured", 6, windowed=False)
#: the class of the lines about the mapping itself (the pose chosen, its stamps)
MAPPING = check_class("mapping", 6, windowed=False)
#: why the windowed classes are not run on a mapped log: its vectors are the file's b and R
#: and what rotframes.kinematics.forward derives from them and their smoothed derivatives,
#: so the identities hold by construction, and the derivative checks would compare the
#: file's noisy samples with smoothing-spline fits, which only a noise tolerance can judge
BY_CONSTRUCTION = ("by construction (b and R the file's, the rest smoothing-spline "
                   "derivatives and kinematics.forward of them)")


def evidence(results: list[CheckResult]) -> dict[str, tuple[Any, Any, Any]]:
    """The residual series of each measured line that has one.

    Parameters
    ----------
    results : list of CheckResult
        A report's lines.

    Returns
    -------
    dict of str to ((n,), (n,), (n,)) float64
        Check name -> (t s, residual, tolerance), in the line's unit.
    """
    out: dict[str, tuple[Any, Any, Any]] = {}
    for r in results:
        t = getattr(r, "t", None)
        if r.cls == CLS and isinstance(t, np.ndarray) and t.size:
            out[r.name] = (t, np.asarray(r.residual), np.asarray(r.tolerance))
    return out


__all__ = ["BY_CONSTRUCTION", "CLS", "MAPPING", "evidence"]
