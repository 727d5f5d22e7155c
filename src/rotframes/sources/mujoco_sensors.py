"""A MuJoCo model's sensors held to the recorded vectors, like a robot's IMU.

Each sensor (and a free joint's ``qvel``, and the frame body's ``cvel``) is a measured stream
with MuJoCo's convention as its claimed reading; the usual mistakes are the other readings,
and the one that fits best is named (the same scheme as the ``measured`` checks of foreign
logs, :mod:`rotframes.replay.foreign.measured`).  The recorded vectors and the sensors come
from one ``mjData`` at one instant through different code paths, so the claimed reading must
agree to float64 rounding: the tolerance is :data:`TOL_REL` of the signal's RMS.

MuJoCo's conventions (its documentation, "Sensors" and "mjData"):

- ``gyro``, ``velocimeter``, ``accelerometer`` at a site: in the site's axes; the
  accelerometer reads a − g (it includes gravity: 0 in free fall);
- ``framelinvel``, ``frameangvel``, ``framelinacc``, ``frameangacc`` of a body (its centre of
  mass), xbody (its frame) or site: world axes (with no reference frame); ``framelinacc``
  is a − g too;
- a free joint's ``qvel``: the body origin's linear velocity in world axes, then ω in the
  body's axes;
- ``cvel``: rotation first, then the linear velocity of the point at the subtree's centre of
  mass (``subtree_com`` of the root), world axes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from rotframes.kinematics import Array, cross, to_S, to_Sp
from rotframes.replay.foreign.mapping import FrameAt
from rotframes.replay.foreign.measured import BETTER, MeasuredResult, Reading

from .mujoco_model import Target, Trace, clean, mujoco_module

#: the claimed reading must agree to this fraction of the signal's RMS
TOL_REL = 1e-9


def frame_at(tr: Trace) -> FrameAt:
    """The recorded frame motion as the measured checks take it."""
    return FrameAt(np.ones(tr.t.shape[0], bool), tr.b, tr.b_S, tr.b_SS, tr.R, tr.omega,
                   tr.omega_dot)


def _quat_matrix(q_wxyz: Array) -> Array:
    """(3, 3) rotation of a unit quaternion (w, x, y, z): site components -> body components."""
    w, x, y, z = q_wxyz / np.linalg.norm(q_wxyz)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _v(f: FrameAt, arm: Array) -> Array:
    """Velocity of the body point at r' = arm (S' components): ḃ_S + ω × r', S components."""
    return f.b_S + cross(f.omega, to_S(f.R, np.broadcast_to(arm, f.b.shape)))


def _a(f: FrameAt, arm: Array) -> Array:
    """Acceleration of that point: b̈_S + ω̇ × r' + ω × (ω × r') (7.6a, v' = a' = 0)."""
    rp = to_S(f.R, np.broadcast_to(arm, f.b.shape))
    return f.b_SS + cross(f.omega_dot, rp) + cross(f.omega, cross(f.omega, rp))


def _site(f: FrameAt, v_S: Array, C: Array) -> Array:
    """Site components Cᵀ (v)' of a vector given in S components."""
    return to_Sp(f.R, v_S) @ C


R_ = Reading  # short


def _rd(label: str, quantity: str, basis: str, predict: Callable[[FrameAt], Array],
        mistake: str = "", gravity: str = "a − g", sign: float = 1.0,
        lever: bool = False) -> Reading:
    return R_(label, quantity, basis, sign, lever, predict, mistake, gravity)


def site_readings(kind: str, arm: Array, C: Array, g: Array) -> list[Reading]:
    """gyro, velocimeter or accelerometer at a site of the frame body (site axes)."""
    if kind == "gyro":
        return [_rd("ω in the site's axes (MuJoCo gyro)", "omega", "Sp",
                    lambda f: _site(f, f.omega, C)),
                _rd("ω in world axes", "omega", "S", lambda f: f.omega,
                    "world axes for the site's"),
                _rd("−ω in the site's axes", "omega", "Sp", lambda f: -_site(f, f.omega, C),
                    "the sign flipped", sign=-1.0)]
    if kind == "velocimeter":
        return [_rd("∂S r of the site in its axes (MuJoCo velocimeter)", "v_S", "Sp",
                    lambda f: _site(f, _v(f, arm), C), lever=True),
                _rd("∂S b in the site's axes (lever arm left out)", "b_S", "Sp",
                    lambda f: _site(f, f.b_S, C), "the lever-arm term ω×r' left out"),
                _rd("∂S r of the site in world axes", "v_S", "S", lambda f: _v(f, arm),
                    "world axes for the site's", lever=True)]
    return [_rd("a − g at the site in its axes (MuJoCo accelerometer)", "a_SS", "Sp",
                lambda f: _site(f, _a(f, arm) - g, C), lever=True),
            _rd("a at the site (gravity left out)", "a_SS", "Sp",
                lambda f: _site(f, _a(f, arm), C),
                "gravity left out: MuJoCo's accelerometer includes it (0 in free fall)", "a",
                lever=True),
            _rd("a + g (gravity with the wrong sign)", "a_SS", "Sp",
                lambda f: _site(f, _a(f, arm) + g, C), "gravity with the wrong sign", "a + g",
                lever=True),
            _rd("a − g at O' (lever arm left out)", "a_SS", "Sp",
                lambda f: _site(f, _a(f, np.zeros(3)) - g, C),
                "the lever-arm terms ω̇×r' + ω×(ω×r') left out"),
            _rd("a − g in world axes", "a_SS", "S", lambda f: _a(f, arm) - g,
                "world axes for the site's", lever=True)]


def frame_readings(kind: str, arm: Array, g: Array, what: str) -> list[Reading]:
    """framelinvel / frameangvel / framelinacc / frameangacc of a point of the frame body."""
    if kind == "frameangvel":
        return [_rd("ω in world axes (MuJoCo frameangvel)", "omega", "S", lambda f: f.omega),
                _rd("ω in the body's axes", "omega", "Sp", lambda f: to_Sp(f.R, f.omega),
                    "the body's axes for world axes")]
    if kind == "frameangacc":
        return [_rd("ω̇ in world axes (MuJoCo frameangacc)", "omega_dot", "S",
                    lambda f: f.omega_dot),
                _rd("ω̇ in the body's axes", "omega_dot", "Sp",
                    lambda f: to_Sp(f.R, f.omega_dot), "the body's axes for world axes")]
    if kind == "framelinvel":
        return [_rd(f"∂S r of {what} in world axes (MuJoCo framelinvel)", "v_S", "S",
                    lambda f: _v(f, arm), lever=True),
                _rd("∂S b (the body origin's velocity)", "b_S", "S", lambda f: f.b_S,
                    "the body origin's velocity for the point's (lever arm left out)"),
                _rd(f"∂S r of {what} in the body's axes", "v_S", "Sp",
                    lambda f: to_Sp(f.R, _v(f, arm)), "the body's axes for world axes",
                    lever=True)]
    return [_rd(f"a − g of {what} in world axes (MuJoCo framelinacc)", "a_SS", "S",
                lambda f: _a(f, arm) - g, lever=True),
            _rd("a (gravity left out)", "a_SS", "S", lambda f: _a(f, arm),
                "gravity left out: MuJoCo's framelinacc includes it", "a", lever=True),
            _rd("a − g in the body's axes", "a_SS", "Sp", lambda f: to_Sp(f.R, _a(f, arm) - g),
                "the body's axes for world axes", lever=True),
            _rd("a − g at the body origin (lever arm left out)", "a_SS", "S",
                lambda f: _a(f, np.zeros(3)) - g, "the lever-arm terms left out")]


def qvel_readings(part: str, claim: str = "mujoco") -> list[Reading]:
    """A free joint's qvel[0:3] (``part="linear"``) or qvel[3:6] (``"angular"``).

    ``claim="mujoco"`` reads it as MuJoCo defines it; ``"world"`` / ``"body"`` plant the
    other axes as the claim (a test of the diagnosis).
    """
    if part == "linear":
        body = _rd("∂S b in the body's axes", "b_S", "Sp", lambda f: to_Sp(f.R, f.b_S),
                   "the body's axes: MuJoCo's free-joint linear qvel is in world axes")
        world = _rd("∂S b in world axes (MuJoCo free joint qvel[0:3])", "b_S", "S",
                    lambda f: f.b_S, "")
        return [world, body] if claim in ("mujoco", "world") else [body, world]
    body = _rd("ω in the body's axes (MuJoCo free joint qvel[3:6])", "omega", "Sp",
               lambda f: to_Sp(f.R, f.omega),
               "a free joint's angular qvel is in the body's axes, not world axes")
    world = _rd("ω in world axes", "omega", "S", lambda f: f.omega,
                "world axes: MuJoCo's free-joint angular qvel is in the body's axes")
    return [body, world] if claim in ("mujoco", "body") else [world, body]


def cvel_readings(part: str, com: Array, claim: str = "mujoco") -> list[Reading]:
    """The frame body's cvel[0:3] (``"angular"``) or cvel[3:6] (``"linear"``), world axes.

    ``claim="origin"`` plants the mistake of reading cvel's linear part as the body origin's
    velocity; ``claim="linear-first"`` that of reading cvel[0:3] as the linear part.
    """
    def at_com(f: FrameAt) -> Array:
        return f.b_S + cross(f.omega, com - f.b)

    com_r = _rd("velocity of the point at the subtree's centre of mass (MuJoCo cvel[3:6])",
                "v_S", "S", at_com,
                "cvel is about the subtree's centre of mass, not the body origin")
    origin = _rd("∂S b (the body origin's velocity)", "b_S", "S", lambda f: f.b_S,
                 "cvel read as the body origin's velocity: it is about the subtree's centre "
                 "of mass")
    omega = _rd("ω in world axes (MuJoCo cvel[0:3], rotation first)", "omega", "S",
                lambda f: f.omega, "cvel holds rotation first, then translation")
    if part == "linear":
        return [origin, com_r, omega] if claim == "origin" else [com_r, origin, omega]
    lin_first = _rd("the linear velocity at the subtree's centre of mass", "v_S", "S", at_com,
                    "cvel holds rotation first: [0:3] is ω, [3:6] the linear velocity")
    return [lin_first, omega] if claim == "linear-first" else [omega, lin_first]


def judge(name: str, source: str, f: FrameAt, meas: Array, readings: list[Reading],
          unit: str, axes: str) -> MeasuredResult:
    """One measured line: RMS residual of the claimed reading against :data:`TOL_REL`.

    Parameters
    ----------
    name, source : str
        The line's name and the stream's provenance.
    f : FrameAt
        The recorded frame motion (N samples).
    meas : (N, 3) float64
        The stream.
    readings : list of Reading
        The claimed reading first.
    unit, axes : str
        For the line.

    Returns
    -------
    MeasuredResult
        Fails when the RMS residual exceeds the tolerance or another reading fits
        :data:`~rotframes.replay.foreign.measured.BETTER` times better (named).
    """
    preds = [r.predict(f) for r in readings]
    rms = [float(np.sqrt(np.mean(np.sum((meas - p) ** 2, axis=1)))) for p in preds]
    signal = float(np.sqrt(np.mean(np.sum(preds[0] ** 2, axis=1))))
    tol = TOL_REL * max(signal, 1e-300)
    c = readings[0]
    res = MeasuredResult(name, "measured", quantity=c.quantity, source=source, basis=c.basis,
                         axes=axes, unit=unit, samples=int(meas.shape[0]))
    mag = np.linalg.norm(meas - preds[0], axis=1)
    iw = int(np.argmax(mag))
    res.rms, res.worst, res.t, res.tol = rms[0], float(mag[iw]), 0.0, tol
    res.signal_rms = signal
    res.ratio = rms[0] / tol
    res.readings = [{"reading": r.label, "rms": x} for r, x in zip(readings, rms, strict=True)]
    bi = int(np.argmin(rms))
    res.best = {"reading": readings[bi].label, "rms": rms[bi]}
    wrong = bi != 0 and rms[bi] * BETTER < rms[0]
    res.failures = int(wrong or rms[0] > tol)
    res.status = "fail" if res.failures else "pass"
    fig = f"rms {rms[0]:.3g} {unit} ({rms[0] / max(signal, 1e-300):.2g} of the signal)"
    if wrong:
        rb = readings[bi]
        res.detail = (f"{source} fits {rb.label} — {rb.mistake}: rms {rms[bi]:.3g} {unit}; as "
                      f"{c.label}: {fig}, tol {tol:.2g} {unit}")
    else:
        others = sorted(range(1, len(rms)), key=lambda k: rms[k])
        alt = (f"; read as {readings[others[0]].label}: rms {rms[others[0]]:.3g} {unit}"
               if others else "")
        res.detail = f"{source} = {c.label}: {fig}, tol {tol:.2g} {unit}{alt}"
    return res


def _skip(name: str, why: str) -> MeasuredResult:
    return MeasuredResult(name, "measured", status="skip", source=name, detail=why)


def check_sensors(model: Any, tr: Trace, frame: Target, point: Target, g: Array,
                  free: bool, claims: dict[str, str] | None = None) -> list[MeasuredResult]:
    """Every sensor of the model, the free joint's qvel and cvel of the frame body, judged.

    Parameters
    ----------
    model : mujoco.MjModel
    tr : Trace
        The recording's per-step series.
    frame, point : Target
        S' and the particle.
    g : (3,) float64
        The model's gravity, world components.
    free : bool
        The frame body has a free joint (its qvel is in ``tr.qvel``).
    claims : dict, optional
        Plant a claimed convention: ``{"qvel_angular": "world", "cvel_linear": "origin",
        "cvel_angular": "linear-first"}`` (tests of the diagnosis).

    Returns
    -------
    list of MeasuredResult
        One line per stream; sensors that are neither on the frame body nor at the point, or
        that have a reference frame, are skipped with the reason.
    """
    mj = mujoco_module()
    claims = claims or {}
    f = frame_at(tr)
    out: list[MeasuredResult] = []
    S = mj.mjtSensor
    kinds = {S.mjSENS_GYRO: "gyro", S.mjSENS_VELOCIMETER: "velocimeter",
             S.mjSENS_ACCELEROMETER: "accelerometer", S.mjSENS_FRAMELINVEL: "framelinvel",
             S.mjSENS_FRAMEANGVEL: "frameangvel", S.mjSENS_FRAMELINACC: "framelinacc",
             S.mjSENS_FRAMEANGACC: "frameangacc"}
    units = {"gyro": "rad/s", "frameangvel": "rad/s", "frameangacc": "rad/s²",
             "velocimeter": "m/s", "framelinvel": "m/s", "accelerometer": "m/s²",
             "framelinacc": "m/s²"}
    O = mj.mjtObj
    for i in range(int(model.nsensor)):
        name = mj.mj_id2name(model, O.mjOBJ_SENSOR, i) or f"sensor{i}"
        kind = kinds.get(S(model.sensor_type[i]))
        adr = int(model.sensor_adr[i])
        meas = tr.sensordata[:, adr:adr + 3]
        src = f"sensor {clean(name)} ({kind or S(model.sensor_type[i]).name})"
        if kind is None:
            continue  # not a kinematic vector of the catalogue
        objtype, objid = O(model.sensor_objtype[i]), int(model.sensor_objid[i])
        if kind in ("gyro", "velocimeter", "accelerometer"):
            if model.site_bodyid[objid] != frame.id:
                out.append(_skip(src, "its site is not on the frame body: not judged"))
                continue
            arm, C = np.array(model.site_pos[objid]), _quat_matrix(np.array(
                model.site_quat[objid]))
            out.append(judge(f"{src} = {units[kind]}", src, f, meas,
                             site_readings(kind, arm, C, g), units[kind], "site"))
            continue
        if O(model.sensor_reftype[i]) != O.mjOBJ_UNKNOWN and int(model.sensor_refid[i]) >= 0:
            out.append(_skip(src, "a frame sensor with a reference frame: not judged"))
            continue
        if objtype == O.mjOBJ_SITE and objid == point.id and point.kind == "site" and (
                model.site_bodyid[objid] != frame.id) and kind in ("framelinvel",
                                                                    "framelinacc"):
            if kind == "framelinvel":
                rds = [_rd("∂S r of the point in world axes (MuJoCo framelinvel)", "v_S", "S",
                           lambda f: tr.v, lever=True),
                       _rd("∂S b", "b_S", "S", lambda f: f.b_S, "the frame's velocity")]
            else:
                rds = [_rd("a − g of the point in world axes (MuJoCo framelinacc)", "a_SS",
                           "S", lambda f: tr.a - g),
                       _rd("a (gravity left out)", "a_SS", "S", lambda f: tr.a,
                           "gravity left out: MuJoCo's framelinacc includes it", "a")]
            out.append(judge(src, src, f, meas, rds, units[kind], "world"))
            continue
        body = {O.mjOBJ_SITE: lambda k: int(model.site_bodyid[k]),
                O.mjOBJ_XBODY: lambda k: k, O.mjOBJ_BODY: lambda k: k}.get(objtype)
        if body is None or body(objid) != frame.id:
            out.append(_skip(src, "not of the frame body nor of the point: not judged"))
            continue
        if objtype == O.mjOBJ_SITE:
            arm, what = np.array(model.site_pos[objid]), "the site"
        elif objtype == O.mjOBJ_BODY:
            arm, what = np.array(model.body_ipos[objid]), "the body's centre of mass"
        else:
            arm, what = np.zeros(3), "the body origin"
        out.append(judge(src, src, f, meas, frame_readings(kind, arm, g, what), units[kind],
                         "world"))
    if free:
        for part, sl, unit in (("linear", slice(0, 3), "m/s"), ("angular", slice(3, 6),
                                                                  "rad/s")):
            src = f"qvel of the free joint of {frame.name} [{sl.start}:{sl.stop}]"
            out.append(judge(src, src, f, tr.qvel[:, sl],
                             qvel_readings(part, claims.get(f"qvel_{part}", "mujoco")), unit,
                             "world" if part == "linear" else "body"))
    for part, sl in (("angular", slice(0, 3)), ("linear", slice(3, 6))):
        src = f"cvel of {frame.name} [{sl.start}:{sl.stop}]"
        out.append(judge(src, src, f, tr.cvel[:, sl],
                         cvel_readings(part, tr.com, claims.get(f"cvel_{part}", "mujoco")),
                         "rad/s" if part == "angular" else "m/s", "world"))
    return out
