"""The metadata keys the checker reads, each read once with its type checked.

Any key may hold any JSON value: :func:`read_meta` treats a key of the wrong type or value
as absent and lists it, for the structure check's ``metadata`` line (never raising).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotframes.kinematics import Array

#: What ``meta["angular_momentum"]`` may say L is (the checks of (1.9.3) and (I.2)).
ANGULAR_MOMENTUM_KINDS = ("r x m v", "I omega")


@dataclass(frozen=True)
class CheckMeta:
    """The checker's view of a log's metadata.

    Attributes
    ----------
    mass : the particle's mass (kg, finite, > 0), or None.
    inertial : whether S is inertial (the dynamics checks need it).
    special_case : the special case the log claims (4.4.2), (7.13), or "".
    rtol : the integrator's relative tolerance (0 for closed forms).
    integration_steps : the integrator's step count, or None.
    time_origin : t0 of a closed form evaluated at t − t0 (s).
    conserved : name -> expression of the quantities the log declares constant.
    params : the numeric scenario parameters (expression names).
    angular_momentum : "r x m v" or "I omega".
    inertia : (3,) principal moments in S' for "I omega", or None.
    euler_zxz : names of the scalar series holding the z-x-z Euler angles (φ, θ, ψ) of R
        (H.3.9), or None.
    problems : one line per key of the wrong type or value.
    """

    mass: float | None = None
    inertial: bool = False
    special_case: str = ""
    rtol: float = 0.0
    integration_steps: float | None = None
    time_origin: float = 0.0
    conserved: dict[str, str] = field(default_factory=dict)
    params: dict[str, float] = field(default_factory=dict)
    angular_momentum: str = "r x m v"
    inertia: Array | None = None
    euler_zxz: tuple[str, str, str] | None = None
    problems: tuple[str, ...] = ()


def _number(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        x = float(v)
    except OverflowError:
        return None
    return x if math.isfinite(x) else None


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 40 else text[:37] + "..."


def read_meta(meta: Mapping[str, Any]) -> CheckMeta:
    """Read the checker's keys of ``meta`` (see :class:`CheckMeta`), never raising.

    Parameters
    ----------
    meta : Mapping of str to object
        A log's metadata (any JSON values; a non-mapping reads as empty).

    Returns
    -------
    CheckMeta
        The values the checks use, a wrong key treated as absent and named in its problems.
    """
    problems: list[str] = []
    get = meta.get if isinstance(meta, Mapping) else (lambda _k, _d=None: _d)
    out: dict[str, Any] = {}

    m = get("mass")
    if m is not None:
        x = _number(m)
        if x is None or x <= 0:
            problems.append(f"mass {_show(m)} is not a positive number")
        else:
            out["mass"] = x
    inertial = get("inertial", False)
    if isinstance(inertial, bool):
        out["inertial"] = inertial
    elif inertial is not None:
        problems.append(f"inertial {_show(inertial)} is not true or false")
    sc = get("special_case")
    if isinstance(sc, str):
        out["special_case"] = sc
    elif sc is not None:
        problems.append(f"special_case {_show(sc)} is not a string")

    integ = get("integration")
    if isinstance(integ, Mapping):
        if "rtol" in integ:
            x = _number(integ["rtol"])
            if x is None or not 0 <= x < 1:
                problems.append(f"integration rtol {_show(integ['rtol'])} is not in [0, 1)")
            else:
                out["rtol"] = x
        if "steps" in integ:
            x = _number(integ["steps"])
            if x is None or x < 1:
                problems.append(f"integration steps {_show(integ['steps'])} is not >= 1")
            else:
                out["integration_steps"] = x
    elif integ is not None:
        problems.append(f"integration {_show(integ)} is not a mapping")

    t0 = get("time_origin")
    if t0 is not None:
        x = _number(t0)
        if x is None:
            problems.append(f"time_origin {_show(t0)} is not a finite number")
        else:
            out["time_origin"] = x

    conserved = get("conserved")
    if isinstance(conserved, Mapping):
        good = {str(k): v for k, v in conserved.items() if isinstance(v, str) and str(k)}
        bad = [k for k in conserved if k not in good]
        if bad:
            problems.append(f"conserved {_show(bad)}: each must be a name and an expression")
        out["conserved"] = good
    elif conserved is not None:
        problems.append(f"conserved {_show(conserved)} is not a mapping of expressions")

    params = get("params")
    if isinstance(params, Mapping):
        out["params"] = {str(k): x for k, v in params.items()
                         if (x := _number(v)) is not None}
    elif params is not None:
        problems.append(f"params {_show(params)} is not a mapping")

    kind = get("angular_momentum")
    if kind is not None:
        if kind in ANGULAR_MOMENTUM_KINDS:
            out["angular_momentum"] = kind
        else:
            problems.append(f"angular_momentum {_show(kind)} is not one of "
                            f"{', '.join(ANGULAR_MOMENTUM_KINDS)}")
    inertia = get("inertia")
    if inertia is not None:
        vals = [_number(v) for v in inertia] if isinstance(inertia, list) else []
        if len(vals) != 3 or any(v is None or v < 0 for v in vals):
            problems.append(f"inertia {_show(inertia)} is not three moments >= 0")
        else:
            out["inertia"] = np.array(vals, dtype=np.float64)

    euler = get("euler_zxz")
    if euler is not None:
        if isinstance(euler, list) and len(euler) == 3 and all(isinstance(e, str)
                                                               for e in euler):
            out["euler_zxz"] = (euler[0], euler[1], euler[2])
        else:
            problems.append(f"euler_zxz {_show(euler)} is not three scalar names")
    return CheckMeta(**out, problems=tuple(problems))


__all__ = ["ANGULAR_MOMENTUM_KINDS", "CheckMeta", "read_meta"]
