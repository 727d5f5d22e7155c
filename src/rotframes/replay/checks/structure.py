"""Structure checks (class 1): what a log must be before any relation is tested.

Once per log, the required quantities and the schema version; per window, finite values,
t strictly increasing, R orthonormal with det +1 (docs/checks.md).
"""

from __future__ import annotations

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.meta import read_meta
from rotframes.replay.checks.verdicts import EPS, Item, Part, judge
from rotframes.replay.planes import Planes
from rotframes.run import Run
from rotframes.schemas import REQUIRED, SCHEMA_VERSION

#: the class of checks: structure (docs/checks.md, section 1)
CLS = check_class("structure", 1)

#: R's orthonormality and determinant may be off by this many ε (a rotation made by a
#: few products of rotations, e.g. Euler angles, rounds to a few ε per entry)
R_ROUNDING = 64


def whole_log(run: Run) -> list[Part]:
    """Make the checks done once per log: the required quantities, the schema version, the
    types of the metadata keys the checks read.

    Parameters
    ----------
    run : Run
        The log's first window.

    Returns
    -------
    list of Part
    """
    missing = [n for n in REQUIRED if n not in run]
    required = Part("required quantities", CLS, samples=len(REQUIRED),
                    failures=len(missing),
                    note=("missing: " + ", ".join(missing)) if missing else None)
    key = "schema version"
    sv = run.meta.get("schema_version")
    if sv is None:
        version = Part(key, CLS, skip="no schema_version in the metadata")
    elif sv != SCHEMA_VERSION:
        version = Part(key, CLS, failures=1,
                       note=f"schema_version {sv!r}, known: {SCHEMA_VERSION}")
    else:
        version = Part(key, CLS)
    problems = read_meta(run.meta).problems
    meta = Part("metadata", CLS, samples=1, failures=len(problems),
                note="; ".join(problems) or None)
    return [required, version, meta]


def check(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Make the per-window structure checks: finite values, t increasing, R a rotation.

    Parameters
    ----------
    p : Planes
        One window of a log.
    t : (n_core,) float64
        Times of the window's core (the samples judged), s.
    keep : bool
        Keep each check's per-sample series (t, residual, tolerance) for the residual plot.

    Returns
    -------
    list of Item
        One verdict of the window per check (:class:`Part` or :class:`Conserved`).
    """
    core = p.core
    out: list[Item] = []
    key = "finite values"
    fine = np.isfinite(p.buffer[:, core].sum(axis=0)) & np.isfinite(t)
    if fine.all() and not keep:
        out.append(Part(key, CLS, samples=t.shape[0], tol=0.5, t=float(t[0])))
    else:
        bad = ~np.isfinite(t)
        first_bad = ""
        arrays = [("t", p.t[None, :]), ("R", p.buffer[0:9]), *p.S.items(),
                  *((n + " (S')", p.Sp[n]) for n in sorted(p.logged_Sp)),
                  *((k, v[None, :]) for k, v in p.scalars.items())]
        for name, rows in arrays:
            b = ~np.isfinite(rows[:, core]).all(axis=0)
            if b.any() and not first_bad:
                first_bad = name
            bad |= b
        out.append(judge(key, CLS, np.where(np.isfinite(t), t, 0.0),
                         bad.astype(float), 0.5, first_bad, keep=keep))
    lo = max(core.start - 1, 0)
    step = np.diff(p.t[lo:core.stop])
    if core.start == 0:
        step = np.r_[np.inf, step]
    out.append(judge("t strictly increasing", CLS, t, np.where(step > 0, 0.0, 1.0),
                     0.5, "t", keep=keep))
    R = p.R[..., core]
    orth = np.zeros(t.shape[0])
    for i in range(3):
        for k in range(i, 3):
            g = R[i, 0] * R[k, 0] + R[i, 1] * R[k, 1] + R[i, 2] * R[k, 2]
            if i == k:
                g -= 1.0
            np.maximum(orth, np.abs(g), out=orth)
    det = (R[0, 0] * (R[1, 1] * R[2, 2] - R[1, 2] * R[2, 1])
           - R[0, 1] * (R[1, 0] * R[2, 2] - R[1, 2] * R[2, 0])
           + R[0, 2] * (R[1, 0] * R[2, 1] - R[1, 1] * R[2, 0]))
    out.append(judge("R orthonormal", CLS, t, orth, R_ROUNDING * EPS, "R", keep=keep))
    out.append(judge("det R = +1", CLS, t, np.abs(det - 1.0), R_ROUNDING * EPS, "R",
                     keep=keep))
    return out
