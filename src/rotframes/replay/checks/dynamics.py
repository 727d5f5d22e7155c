"""Dynamics checks (class 5), where S is inertial and the real force is logged.

F = m a (8.1.2), m a' = F + ΣF'_fict with the fictitious forces of (8.1.8), each force
against its term, and the conserved quantities the metadata declares (judged at the merge
against the first sample's value).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.identities import Terms, X
from rotframes.replay.checks.meta import read_meta
from rotframes.replay.checks.verdicts import (
    EPS,
    K_ROUND,
    Conserved,
    Item,
    Part,
    failed,
    integration_rtol,
    judge,
    skipped,
)
from rotframes.replay.expr import ExpressionError, evaluate
from rotframes.replay.planes import Planes, norm3
from rotframes.schemas import FICTITIOUS

#: the class of checks: dynamics (docs/checks.md, section 5)
CLS = check_class("dynamics", 5)


def check(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Check F = m a (8.1.2), m a' = F + ΣF'_fict and each fictitious force (8.1.8).

    Also evaluates the declared conserved quantities over the core, as :class:`Conserved`
    items judged at the merge.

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
    cm = read_meta(p.meta)
    m, inertial, rtol = cm.mass, cm.inertial, cm.rtol
    k = K_ROUND * (EPS + rtol)
    k1 = "F = m a (S inertial)"
    k2 = "m a' = F + F_frame + F_centrifugal + F_coriolis + F_euler (8.1.8)"
    k3 = "fictitious forces (8.1.8) from the frame motion"
    out: list[Item] = []
    if not inertial or "F" not in p or m is None:
        why = ("the metadata does not say S is inertial" if not inertial
               else "no real force F logged" if "F" not in p else "no mass")
        out += [skipped(k1, CLS, why, "F"), skipped(k2, CLS, why, "ap_SpSp"),
                skipped(k3, CLS, why)]
    else:
        m = float(m)
        q = Terms(p)
        # a's rounding is that of the terms it is made of (7.6a), not of its own size
        a_mag = (q.ap_SpSp + X(q.omega_dot, q.rp) + 2.0 * X(q.omega, q.vp_Sp)
                 + X(q.omega, X(q.omega, q.rp)) + q.b_SS).m
        r = q.F - m * q.a_SS
        out.append(judge(k1, CLS, t, norm3(r.v), k * (r.m + m * a_mag), "F", keep=keep))
        if all(n in p for n in FICTITIOUS):
            tot = q.F + q.F_frame + q.F_centrifugal + q.F_coriolis + q.F_euler
            r = m * q.ap_SpSp - tot
            out.append(judge(k2, CLS, t, norm3(r.v), k * r.m, "ap_SpSp", keep=keep))
            for name, rel in (
                    ("F_frame", q.F_frame + m * q.b_SS),
                    ("F_centrifugal", q.F_centrifugal + m * X(q.omega, X(q.omega, q.rp))),
                    ("F_coriolis", q.F_coriolis + 2.0 * m * X(q.omega, q.vp_Sp)),
                    ("F_euler", q.F_euler + m * X(q.omega_dot, q.rp))):
                out.append(judge(k3, CLS, t, norm3(rel.v), K_ROUND * EPS * rel.m, name,
                                 keep=keep))
        else:
            out += [skipped(k2, CLS, "fictitious forces not logged", "ap_SpSp"),
                    skipped(k3, CLS, "fictitious forces not logged")]
    conserved = cm.conserved
    if not conserved:
        out.append(skipped("conserved quantities", CLS, "none declared in the metadata"))
        return out
    names = _ExprNames(p)
    for qname, expr in conserved.items():
        try:
            val, mag = evaluate(str(expr), names)
        except ExpressionError as exc:  # the metadata promises what the log cannot show
            out.append(failed(f"conserved {qname} = {expr}", CLS, str(exc), qname))
            continue
        key = f"conserved {qname} = {expr}"
        try:
            val = np.broadcast_to(np.asarray(val, dtype=float), t.shape)
            mag = np.broadcast_to(np.asarray(mag, dtype=float), t.shape)
        except (ValueError, TypeError):
            out.append(failed(key, CLS, f"gives shape {np.shape(val)}, not one value "
                              "per sample", qname))
            continue
        if not (np.isfinite(val).all() and np.isfinite(mag).all()):
            i = int(np.flatnonzero(~(np.isfinite(val) & np.isfinite(mag)))[0])
            out.append(failed(key, CLS, f"not finite at t = {t[i]:.6g} s", qname))
            continue
        out.append(Conserved(key, qname, t, val, mag))
    return out


class _ExprNames(Mapping[str, Any]):
    """The names an expression may use, built on demand from a window's core.

    A name the expression does not use costs nothing.
    """

    def __init__(self, p: Planes) -> None:
        self._p = p
        self._fixed: dict[str, Any] = {"pi": math.pi}
        cm = read_meta(p.meta)
        self._fixed.update(cm.params)
        if cm.mass is not None:
            self._fixed["m"] = cm.mass

    def _value(self, key: str) -> Any:
        p = self._p
        if key in self._fixed:
            return self._fixed[key]
        if key == "R":
            return p.R_samples()
        if key in p.S:
            return p.as_samples(key)
        if key.startswith("Sp_") and key[3:] in p.S:
            return p.as_samples(key[3:], "Sp")
        if key in p.scalars:
            return p.scalars[key][p.core]
        raise KeyError(key)

    def __getitem__(self, key: str) -> Any:
        return self._value(key)

    def __contains__(self, key: object) -> bool:
        if not isinstance(key, str):
            return False
        return (key in self._fixed or key == "R" or key in self._p.S
                or (key.startswith("Sp_") and key[3:] in self._p.S) or key in self._p.scalars)

    def __iter__(self) -> Iterator[str]:
        p = self._p
        yield from self._fixed
        yield "R"
        yield from p.S
        yield from ("Sp_" + n for n in p.S)
        yield from p.scalars

    def __len__(self) -> int:
        return sum(1 for _ in self)


def integration_steps(meta: dict[str, Any], fallback: int) -> float:
    """Return the integrator steps over which local errors of a conserved quantity may add up."""
    steps = read_meta(meta).integration_steps
    return steps if steps is not None else max(1.0, math.sqrt(max(fallback, 1)) * 10)


def judge_conserved(c: Conserved, first: tuple[float, float], meta: dict[str, Any],
                    n: int, keep: bool) -> Part:
    """Judge a conserved quantity over one window against its value at the log's first sample.

    Parameters
    ----------
    c : Conserved
        Values and magnitudes over the window's core.
    first : tuple of float
        (value, magnitude) at the first sample of the log.
    meta : dict
        The log's metadata (the integrator's tolerance and steps).
    n : int
        Samples merged so far (the integrator's error grows with the steps).
    keep : bool
        Keep the per-sample series.

    Returns
    -------
    Part
    """
    v0, m0 = first
    n_int = integration_steps(meta, n)
    tol = K_ROUND * (EPS + integration_rtol(meta) * n_int) * (c.mag + m0)
    return judge(c.key, CLS, c.t, np.abs(c.val - v0), tol, c.quantity, keep=keep)
