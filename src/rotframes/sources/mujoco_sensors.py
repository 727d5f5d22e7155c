"""A MuJoCo model's sensors described for the log, and held to the recorded vectors.

Each sensor (and the frame body's free joint ``qvel`` and its ``cvel``) becomes a measured
stream of the log: its scalars, and an entry of ``meta["sensors"]`` saying what it is, where it
sits and which reading it claims (:func:`stream_specs`).  The judging itself is below the
sources layer (:mod:`rotframes.replay.checks.sensors`), so ``rotframes check FILE`` and the
record command give the same lines: here the recorder's blocks are judged as they are made
(:class:`SensorLines`), in bounded memory.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.sensors import (
    FrameAt,
    cvel_readings,
    frame_readings,
    judge_block,
    qvel_readings,
    site_readings,
)
from rotframes.replay.checks.verdicts import Accumulator, CheckResult

from .mujoco_model import Target, Trace, clean, mujoco_module, sensor_axes, sensor_stems

#: what a planted claim of a test names, per stream kind: the index of its reading
#: (:mod:`rotframes.replay.checks.sensors`'s lists, 0 = MuJoCo's convention)
CLAIMS = {"gyro": {"world": 1, "minus": 2}, "accelerometer": {"no gravity": 1},
          "framequat": {"inverse": 1, "xyzw": 2},
          "qvel_angular": {"world": 1}, "qvel_linear": {"body": 1},
          "cvel_linear": {"origin": 1}, "cvel_angular": {"linear-first": 1}}


def _quat_matrix(q_wxyz: Array) -> Array:
    """(3, 3) rotation of a unit quaternion (w, x, y, z): site components -> body components."""
    w, x, y, z = q_wxyz / np.linalg.norm(q_wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _claim(kind: str, claims: Mapping[str, str], sensor: str = "") -> int:
    want = claims.get(sensor) or claims.get(kind)
    return CLAIMS.get(kind, {}).get(want, 0) if want else 0


def stream_specs(model: Any, frame: Target, point: Target, free: bool,
                 claims: Mapping[str, str] | None = None) -> list[dict[str, Any]]:
    """``meta["sensors"]``: every sensor's scalars, convention and how it is judged.

    Parameters
    ----------
    model : mujoco.MjModel
    frame, point : Target
        S' and the particle.
    free : bool
        The frame body has a free joint (its qvel is recorded).
    claims : mapping, optional
        Plant a claimed reading (tests of the diagnosis): ``{"gyro": "world",
        "qvel_angular": "world", "cvel_linear": "origin", "cvel_angular": "linear-first",
        "accelerometer": "no gravity"}``, by kind or by sensor name.

    Returns
    -------
    list of dict
        One entry per sensor (those judged with ``kind``, ``columns``, ``arm``... or ``skip``
        and why), then the free joint's qvel and the frame body's cvel.
    """
    from .mujoco_model import CONVENTIONS

    mj = mujoco_module()
    claims = claims or {}
    S, O = mj.mjtSensor, mj.mjtObj
    kinds = {S.mjSENS_GYRO: "gyro", S.mjSENS_VELOCIMETER: "velocimeter",
             S.mjSENS_ACCELEROMETER: "accelerometer", S.mjSENS_FRAMELINVEL: "framelinvel",
             S.mjSENS_FRAMEANGVEL: "frameangvel", S.mjSENS_FRAMELINACC: "framelinacc",
             S.mjSENS_FRAMEANGACC: "frameangacc", S.mjSENS_FRAMEPOS: "framepos",
             S.mjSENS_FRAMEQUAT: "framequat"}
    out: list[dict[str, Any]] = []
    for i, stem in enumerate(sensor_stems(model)):
        name = mj.mj_id2name(model, O.mjOBJ_SENSOR, i) or f"sensor{i}"
        ty = S(model.sensor_type[i])
        ot = O(model.sensor_objtype[i])
        objid = int(model.sensor_objid[i])
        obj = mj.mj_id2name(model, ot, objid) if ot.value > 0 else None
        kind = kinds.get(ty)
        e: dict[str, Any] = {
            "scalars": f"measured_{stem}_*", "sensor": name,
            "type": ty.name[len("mjSENS_"):].lower(),
            "object": f"{ot.name[len('mjOBJ_'):].lower()} {obj or ''}".strip(),
            "convention": CONVENTIONS.get(ty.name, "as MuJoCo defines it (not checked)")}
        out.append(e)
        if kind is None:
            continue  # not a kinematic vector of the catalogue: stored, not judged
        e["line"] = f"sensor {stem} ({kind})"
        e["columns"] = [f"measured_{stem}_{a}" for a in sensor_axes(int(model.sensor_dim[i]))]
        if kind in ("gyro", "velocimeter", "accelerometer"):
            if model.site_bodyid[objid] != frame.id:
                e["skip"] = "its site is not on the frame body: not judged"
                continue
            e.update(kind=kind, arm=[float(x) for x in model.site_pos[objid]],
                     C=_quat_matrix(np.array(model.site_quat[objid])).tolist())
        elif O(model.sensor_reftype[i]) != O.mjOBJ_UNKNOWN and int(model.sensor_refid[i]) >= 0:
            e["skip"] = "a frame sensor with a reference frame: not judged"
            continue
        elif (ot == O.mjOBJ_SITE and point.kind == "site" and objid == point.id
              and model.site_bodyid[objid] != frame.id and kind in ("framelinvel",
                                                                      "framelinacc")):
            e.update(kind=kind, at="point")
        elif kind == "framequat" and ot == O.mjOBJ_SITE and model.site_bodyid[objid] == frame.id:
            e.update(kind=kind, C=_quat_matrix(np.array(model.site_quat[objid])).tolist(),
                     what="the site")
        elif kind == "framequat" and ot in (O.mjOBJ_XBODY, O.mjOBJ_BODY) and objid == frame.id:
            q = model.body_iquat[objid] if ot == O.mjOBJ_BODY else np.array([1.0, 0, 0, 0])
            e.update(kind=kind, C=_quat_matrix(np.array(q)).tolist(),
                     what="the body's inertia frame" if ot == O.mjOBJ_BODY else "the body")
        else:
            body = {O.mjOBJ_SITE: lambda k: int(model.site_bodyid[k]),
                    O.mjOBJ_XBODY: lambda k: k, O.mjOBJ_BODY: lambda k: k}.get(ot)
            if body is None or body(objid) != frame.id:
                e["skip"] = "not of the frame body nor of the point: not judged"
                continue
            if ot == O.mjOBJ_SITE:
                arm, what = model.site_pos[objid], "the site"
            elif ot == O.mjOBJ_BODY:
                arm, what = model.body_ipos[objid], "the body's centre of mass"
            else:
                arm, what = np.zeros(3), "the body origin"
            e.update(kind=kind, arm=[float(x) for x in arm], what=what)
        e["claim"] = _claim(kind, claims, name)
    fn = clean(frame.name)
    if free:
        for part, a in (("linear", 0), ("angular", 3)):
            out.append({
                "scalars": f"measured_qvel_{fn}_*", "type": "free joint qvel",
                "object": f"body {frame.name}", "kind": "qvel", "part": part,
                "line": f"qvel of the free joint of {frame.name} [{a}:{a + 3}]",
                "columns": [f"measured_qvel_{fn}_{c}" for c in range(a, a + 3)],
                "claim": _claim(f"qvel_{part}", claims),
                "convention": "[0:3] the body origin's velocity in world axes, [3:6] ω in the "
                              "body's axes"})
    for part, a in (("angular", 0), ("linear", 3)):
        out.append({
            "scalars": f"measured_cvel_{fn}_*", "type": "cvel", "object": f"body {frame.name}",
            "kind": "cvel", "part": part, "line": f"cvel of {frame.name} [{a}:{a + 3}]",
            "columns": [f"measured_cvel_{fn}_{c}" for c in range(a, a + 3)],
            "claim": _claim(f"cvel_{part}", claims),
            "convention": "rotation first, then the velocity of the point at the subtree's "
                          "centre of mass (mujoco_subtree_com_*), world axes"})
    return out


class SensorLines:
    """The record command's sensor lines, judged block by block as the recording goes.

    Parameters
    ----------
    specs : list of dict
        :func:`stream_specs`.
    g : (3,) float64
        The model's gravity.
    """

    def __init__(self, specs: list[dict[str, Any]], g: Array) -> None:
        self.specs = [s for s in specs if "kind" in s or "skip" in s]
        self.g = g
        self.acc: dict[str, Accumulator] = {}

    def add(self, tr: Trace, scalars: Mapping[str, Array]) -> None:
        """Judge one block (its trace and the scalars written for it)."""
        f = FrameAt(np.ones(tr.t.shape[0], bool), tr.b, tr.b_S, tr.b_SS, tr.R, tr.omega,
                    tr.omega_dot)
        fa = FrameAt(f.ok, tr.b, tr.b_S, tr.b_SS_sensor, tr.R, tr.omega, tr.omega_dot_sensor)
        for part in judge_block(self.specs, tr.t, f, scalars, self.g, (tr.v, tr.a), fa,
                                tr.a_sensor):
            if part.key not in self.acc:
                self.acc[part.key] = Accumulator(part.key, part.cls, part.quantity)
            self.acc[part.key].merge(part)

    def results(self) -> list[CheckResult]:
        """One line per stream."""
        return [a.finish() for a in self.acc.values()]


__all__ = ["CLAIMS", "SensorLines", "cvel_readings", "frame_readings", "qvel_readings",
           "site_readings", "stream_specs"]
