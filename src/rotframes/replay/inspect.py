"""Every quantity of a log at one instant, for ``rotframes inspect``.

Label, natural/cross, S and S' components and size of each logged vector, the split of a
into a' + Euler + Coriolis + centripetal + frame (7.6a) and the fictitious forces (8.1.8),
both from :mod:`rotframes.kinematics`.
"""

from __future__ import annotations

import math
import unicodedata
from typing import Any

import numpy as np

from rotframes.errors import ParameterError
from rotframes.kinematics import acceleration_split, fictitious_forces
from rotframes.replay.checks.meta import read_meta
from rotframes.run import Run
from rotframes.schemas import CATALOGUE

_GROUPS = (("frame", "frame S' relative to S"), ("position", "positions"),
           ("velocity", "the four velocities (1.8.4)"),
           ("acceleration", "the eight accelerations (1.8.5-6)"),
           ("momentum", "angular momentum (1.9)"), ("force", "forces (8.1.8)"))


def _pad(text: str, width: int) -> str:
    """Left-align ``text`` in ``width`` terminal columns.

    Combining marks (the dots of ω̇ and b̈) take none.
    """
    shown = sum(1 for c in text if not unicodedata.combining(c))
    return text + " " * max(0, width - shown)


def snapshot(run: Run, time: float) -> dict[str, Any]:
    """Collect everything at the sample nearest ``time``, as plain JSON types.

    Parameters
    ----------
    run : Run
    time : float
        s; within the log's span (a step either side allowed).

    Returns
    -------
    dict
        ``t``, ``sample``, ``R`` and, per quantity, its S and S' components and size; with the
        terms of (7.6a) and the forces of (8.1.8) (``split_7_6a``, ``fictitious_8_1_8``) when
        the run logs what they need.

    Raises
    ------
    ParameterError
        ``time`` is not finite or lies outside the log's span by more than a step.
    """
    t0, t1 = float(run.t[0]), float(run.t[-1])
    step = (t1 - t0) / max(run.n - 1, 1)
    if not math.isfinite(time) or not t0 - step <= time <= t1 + step:
        raise ParameterError(f"--at {time!r}: outside the log's time span "
                             f"{t0:.6g} .. {t1:.6g} s")
    i = run.index_at(time)
    m = read_meta(run.meta).mass or 1.0
    quantities = []
    for name in run.names():
        q = CATALOGUE[name]
        s, sp = run[name][i], run.in_Sp(name)[i]
        quantities.append({"name": name, "label": q.long_label, "short": q.label,
                           "kind": q.kind, "nature": q.nature, "definition": q.definition,
                           "S": s.tolist(), "Sp": sp.tolist(),
                           "magnitude": float(np.linalg.norm(s))})
    out: dict[str, Any] = {"t": float(run.t[i]), "sample": i, "requested_t": time,
                           "scenario": run.meta.get("scenario"), "quantities": quantities,
                           "R": run.R[i].tolist()}
    need = ("ap_SpSp", "omega", "omega_dot", "rp", "vp_Sp", "b_SS", "a_SS")
    if all(n in run for n in need):
        w, wd = run["omega"][i:i + 1], run["omega_dot"][i:i + 1]
        rp, vp = run["rp"][i:i + 1], run["vp_Sp"][i:i + 1]
        split = acceleration_split(w, wd, rp, vp, run["b_SS"][i:i + 1])
        terms = {
            "a'": run["ap_SpSp"][i:i + 1],
            "Euler ω̇×r'": split["euler"],
            "Coriolis 2ω×v'": split["coriolis"],
            "centripetal ω×(ω×r')": split["centripetal"],
            "frame b̈_S": split["frame"],
        }
        total = sum(terms.values())
        R = run.R[i]
        out["split_7_6a"] = {
            "terms": [{"term": k, "S": v[0].tolist(), "Sp": (R @ v[0]).tolist(),
                       "magnitude": float(np.linalg.norm(v[0]))} for k, v in terms.items()],
            "sum": total[0].tolist(), "a_logged": run["a_SS"][i].tolist(),
            "residual": float(np.linalg.norm(total[0] - run["a_SS"][i])),
        }
        f = fictitious_forces(m, w, wd, rp, vp, run["b_SS"][i:i + 1])
        forces = {
            "frame −m b̈_S": f["F_frame"],
            "centrifugal −m ω×(ω×r')": f["F_centrifugal"],
            "Coriolis −2m ω×v'": f["F_coriolis"],
            "Euler −m ω̇×r'": f["F_euler"],
        }
        out["fictitious_8_1_8"] = [{"force": k, "S": v[0].tolist(), "Sp": (R @ v[0]).tolist(),
                                    "magnitude": float(np.linalg.norm(v[0]))}
                                   for k, v in forces.items()]
    return out


def _v(x: list[float]) -> str:
    return "(" + ", ".join(f"{c + 0.0: .6e}" for c in x) + ")"  # + 0.0: no "-0"


def format_snapshot(snap: dict[str, Any]) -> str:
    """Format a :func:`snapshot` as a terminal table."""
    lines = [f"{snap['scenario']} at t = {snap['t']:.9g} s (sample {snap['sample']}, "
             f"nearest to {snap['requested_t']:g})",
             f"  {'quantity':<10} {'label':<10} {'kind':<8} {'S components':<44} "
             f"{'S′ components':<44} {'|x|':>12}"]
    by_kind: dict[str, list[dict[str, Any]]] = {}
    for q in snap["quantities"]:
        by_kind.setdefault(q["kind"], []).append(q)
    for kind, title in _GROUPS:
        if kind not in by_kind:
            continue
        lines.append(f"  -- {title}")
        for q in by_kind[kind]:
            lines.append(f"  {q['name']:<10} {_pad(q['label'], 10)} {q['nature']:<8} "
                         f"{_v(q['S']):<44} {_v(q['Sp']):<44} {q['magnitude']:12.6e}")
    if "split_7_6a" in snap:
        sp = snap["split_7_6a"]
        lines.append("  -- a = a' + Euler + Coriolis + centripetal + frame (7.6a)")
        for term in sp["terms"]:
            lines.append(f"  {_pad(term['term'], 32)} {_v(term['S']):<44} {_v(term['Sp']):<44} "
                         f"{term['magnitude']:12.6e}")
        lines.append(f"  {'sum':<32} {_v(sp['sum']):<44} |sum − a| = {sp['residual']:.3g}")
        lines.append("  -- fictitious forces in S' (8.1.8): m a' = F + ΣF'")
        for f in snap["fictitious_8_1_8"]:
            lines.append(f"  {_pad(f['force'], 32)} {_v(f['S']):<44} {_v(f['Sp']):<44} "
                         f"{f['magnitude']:12.6e}")
    return "\n".join(lines)


def measured_at(report: Any, time: float) -> list[dict[str, Any]]:
    """Each measured check's measured and derived values at the sample nearest ``time``.

    Parameters
    ----------
    report : Report
        A report of a robot log (or of a file imported from one).
    time : float
        s, on the mapped Run's clock.

    Returns
    -------
    list of dict
        Per measured check with an evidence series: ``name``, ``source``, ``unit``, ``t``
        (the stream's sample nearest ``time``), ``measured`` and ``derived`` (3,) (the
        claimed reading, in the stream's axes), ``residual`` ``|measured − derived|``,
        ``tolerance`` and the line's ``status``.
    """
    from rotframes.replay.plot_residuals import measured_lines

    out = []
    for r in measured_lines(report):
        t = np.asarray(r.t)
        i = int(np.clip(np.searchsorted(t, time), 0, t.shape[0] - 1))
        if i > 0 and abs(t[i - 1] - time) <= abs(t[i] - time):
            i -= 1
        out.append({"name": r.name, "source": r.source, "unit": r.unit, "t": float(t[i]),
                    "measured": np.asarray(r.measured)[i].tolist(),
                    "derived": np.asarray(r.derived)[i].tolist(),
                    "residual": float(np.asarray(r.residual)[i]),
                    "tolerance": float(np.asarray(r.tolerance)[i]), "status": r.status})
    return out


def format_measured(rows: list[dict[str, Any]]) -> str:
    """Format :func:`measured_at` as terminal lines ("" when there is none)."""
    if not rows:
        return ""
    lines = ["  -- measured against derived from the pose (the claimed reading), "
             "nearest sample of each stream"]
    for m in rows:
        lines.append(f"  {m['name']}  [{m['status']}]  t = {m['t']:.9g} s")
        lines.append(f"      measured {_v(m['measured'])}  derived {_v(m['derived'])}  "
                     f"|residual| {m['residual']:.3g} {m['unit']} (tol {m['tolerance']:.3g})")
    return "\n".join(lines)
