"""A simulator's sensors, stored in its log, held to the recorded vectors (exact to round-off).

A log written by ``rotframes mujoco`` stores every model sensor (and the frame body's free
joint ``qvel`` and ``cvel``) as scalar series, and describes each in ``meta["sensors"]``: its
kind, where it sits (``"arm"``: the site or centre of mass in the frame body's axes, ``"C"``:
the site's axes in the body's) and the reading it claims.  Each stream is judged on every
sample against that reading of the recorded vectors: a simulator has no noise, so the claimed
reading must agree to :data:`TOL_REL` of the sample's size (the two come from one state through
different code paths).  Where it does not and another reading fits :data:`BETTER` times
better, that reading's mistake is named (a sensor in the wrong axes, gravity left out, cvel read
as the body origin's velocity, a stream one step off the vectors).

MuJoCo's conventions (its documentation, "Sensors" and "mjData"):

- ``gyro``, ``velocimeter``, ``accelerometer`` at a site: the site's axes; the accelerometer
  reads a − g (0 in free fall);
- ``framelinvel``, ``frameangvel``, ``framelinacc``, ``frameangacc`` of a body (its centre of
  mass), xbody (its frame) or site: world axes; ``framelinacc`` is a − g too;
- a free joint's ``qvel``: the body origin's velocity in world axes, then ω in the body's axes;
- ``cvel``: rotation first, then the velocity of the point at the subtree's centre of mass,
  world axes.

The accelerations a sensor reads are the simulator's at the sample's state; where the log's
catalogue accelerations are the step's (RK4's mean, an implicit solve) those are stored too
(``meta["sensor_accelerations"]``: the scalar names of b̈_S, ω̇ and a) and the acceleration
sensors are held to them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from rotframes.kinematics import Array, cross, to_S, to_Sp
from rotframes.replay.checks.verdicts import Item, Part, judge, skipped
from rotframes.replay.frame_at import FrameAt, Reading
from rotframes.replay.planes import Planes
from rotframes.rotations import quat_from_R

#: the claimed reading must agree to this fraction of the sample's size
TOL_REL = 1e-9
#: plus this absolute floor (in the stream's unit): rounding of a stream that is ~0
TOL_ABS = 1e-12
#: another reading is named when it fits this many times better than the claimed one
BETTER = 10.0
CLS = "measured"
UNITS = {"gyro": "rad/s", "frameangvel": "rad/s", "frameangacc": "rad/s²",
         "velocimeter": "m/s", "framelinvel": "m/s", "accelerometer": "m/s²",
         "framelinacc": "m/s²", "qvel_linear": "m/s", "qvel_angular": "rad/s",
         "cvel_angular": "rad/s", "cvel_linear": "m/s", "framepos": "m", "framequat": ""}
ACCELERATION_KINDS = ("accelerometer", "framelinacc", "frameangacc")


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


def _rd(label: str, quantity: str, basis: str, predict: Callable[[FrameAt], Array],
        mistake: str = "", gravity: str = "a − g", sign: float = 1.0,
        lever: bool = False) -> Reading:
    return Reading(label, quantity, basis, sign, lever, predict, mistake, gravity)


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


def _body_to_world(f: FrameAt, C: Array) -> Array:
    """(N, 3, 3) the rotation taking the object's components to world ones: Rᵀ C."""
    return np.einsum("nji,jk->nik", f.R, C)


def _wxyz(M: Array) -> Array:
    """(N, 4) unit quaternions (w, x, y, z) of rotations M, MuJoCo's order."""
    q = quat_from_R(M)  # (x, y, z, w)
    return np.concatenate([q[:, 3:], q[:, :3]], axis=1)


def pose_readings(kind: str, arm: Array, C: Array, what: str) -> list[Reading]:
    """framepos / framequat of a point (or frame) of the frame body, world axes."""
    if kind == "framepos":
        return [_rd(f"position of {what} in world axes (MuJoCo framepos)", "r", "S",
                    lambda f: f.b + to_S(f.R, np.broadcast_to(arm, f.b.shape)), lever=True),
                _rd("b (the body origin)", "b", "S", lambda f: f.b,
                    "the body origin's position for the point's (lever arm left out)"),
                _rd(f"position of {what} in the body's axes", "r", "Sp",
                    lambda f: to_Sp(f.R, f.b) + arm, "the body's axes for world axes",
                    lever=True)]
    return [_rd(f"the quaternion (w, x, y, z) of {what}'s axes in world axes (MuJoCo framequat)",
                "R", "S", lambda f: _wxyz(_body_to_world(f, C))),
            _rd("the quaternion of R (world -> body, the inverse rotation)", "R", "S",
                lambda f: _wxyz(np.transpose(_body_to_world(f, C), (0, 2, 1))),
                "the inverse rotation: MuJoCo's framequat takes the object's components to "
                "world ones"),
            _rd("the quaternion in (x, y, z, w) order", "R", "S",
                lambda f: np.roll(_wxyz(_body_to_world(f, C)), -1, axis=1),
                "scalar-last order: MuJoCo's quaternions are (w, x, y, z)")]


def point_readings(kind: str, v: Array, a: Array, g: Array) -> list[Reading]:
    """framelinvel / framelinacc of the particle's site (not on the frame body), world axes."""
    if kind == "framelinvel":
        return [_rd("∂S r of the point in world axes (MuJoCo framelinvel)", "v_S", "S",
                    lambda f: v, lever=True),
                _rd("∂S b", "b_S", "S", lambda f: f.b_S, "the frame's velocity")]
    return [_rd("a − g of the point in world axes (MuJoCo framelinacc)", "a_SS", "S",
                lambda f: a - g),
            _rd("a (gravity left out)", "a_SS", "S", lambda f: a,
                "gravity left out: MuJoCo's framelinacc includes it", "a")]


def qvel_readings(part: str) -> list[Reading]:
    """A free joint's qvel[0:3] (``part="linear"``) or qvel[3:6] (``"angular"``)."""
    if part == "linear":
        return [_rd("∂S b in world axes (MuJoCo free joint qvel[0:3])", "b_S", "S",
                    lambda f: f.b_S),
                _rd("∂S b in the body's axes", "b_S", "Sp", lambda f: to_Sp(f.R, f.b_S),
                    "the body's axes: MuJoCo's free-joint linear qvel is in world axes")]
    return [_rd("ω in the body's axes (MuJoCo free joint qvel[3:6])", "omega", "Sp",
                lambda f: to_Sp(f.R, f.omega)),
            _rd("ω in world axes", "omega", "S", lambda f: f.omega,
                "the angular part of a free joint's qvel read in world axes: it is in the "
                "body's axes")]


def cvel_readings(part: str, com: Array) -> list[Reading]:
    """The frame body's cvel[0:3] (``"angular"``) or cvel[3:6] (``"linear"``), world axes."""
    def at_com(f: FrameAt) -> Array:
        return f.b_S + cross(f.omega, com - f.b)

    if part == "linear":
        return [_rd("velocity of the point at the subtree's centre of mass (MuJoCo "
                    "cvel[3:6])", "v_S", "S", at_com),
                _rd("∂S b (the body origin's velocity)", "b_S", "S", lambda f: f.b_S,
                    "cvel taken as the body origin's velocity: it is about the subtree's "
                    "centre of mass"),
                _rd("ω in world axes", "omega", "S", lambda f: f.omega,
                    "cvel holds rotation first, then translation")]
    return [_rd("ω in world axes (MuJoCo cvel[0:3], rotation first)", "omega", "S",
                lambda f: f.omega),
            _rd("the linear velocity at the subtree's centre of mass", "v_S", "S", at_com,
                "cvel holds rotation first: [0:3] is ω, [3:6] the linear velocity")]


def readings_of(spec: Mapping[str, Any], g: Array, point: tuple[Array, Array] | None,
                com: Array | None) -> list[Reading] | None:
    """The readings of one stream, its claimed reading first (``spec["claim"]``, an index)."""
    kind = spec.get("kind")
    arm = np.asarray(spec.get("arm", [0.0, 0.0, 0.0]), dtype=np.float64)
    if kind in ("gyro", "velocimeter", "accelerometer"):
        rds = site_readings(kind, arm, np.asarray(spec["C"], dtype=np.float64), g)
    elif kind in ("framepos", "framequat"):
        if spec.get("at") == "point":
            return None
        rds = pose_readings(kind, arm, np.asarray(spec.get("C", np.eye(3)), dtype=np.float64),
                            str(spec.get("what", "the body origin")))
    elif kind in ("frameangvel", "frameangacc", "framelinvel", "framelinacc"):
        if spec.get("at") == "point":
            if point is None:
                return None
            rds = point_readings(kind, point[0], point[1], g)
        else:
            rds = frame_readings(kind, arm, g, str(spec.get("what", "the body origin")))
    elif kind == "qvel":
        rds = qvel_readings(str(spec.get("part")))
    elif kind == "cvel":
        if com is None:
            return None
        rds = cvel_readings(str(spec.get("part")), com)
    else:
        return None
    c = spec.get("claim", 0)
    if isinstance(c, int) and not isinstance(c, bool) and 0 < c < len(rds):
        rds = [rds[c], *rds[:c], *rds[c + 1:]]
    return rds


def _rms(x: Array) -> float:
    return float(np.sqrt(np.mean(np.sum(x * x, axis=1)))) if x.size else 0.0


def judge_stream(name: str, t: Array, f: FrameAt, meas: Array, readings: Sequence[Reading],
                 unit: str, keep: bool = False) -> Part:
    """One stream over one block: every sample against the claimed reading.

    Parameters
    ----------
    name : str
        The line's name (the stream's).
    t : (N,) float64
        Times, s.
    f : FrameAt
        The recorded frame motion (N samples, S components; R (N, 3, 3)).
    meas : (N, 3) float64
        The stream.
    readings : sequence of Reading
        The claimed reading first.
    unit : str
    keep : bool
        Keep the per-sample series.

    Returns
    -------
    Part
        Fails where |meas − claimed| > TOL_REL (|claimed| + |meas|) + TOL_ABS; its note says
        the reading judged, or the mistake of a reading that fits :data:`BETTER` times better
        (the readings of the next and the previous sample too: a stream one step off).
    """
    quat = meas.shape[1] == 4  # q and −q are one rotation: each prediction takes meas's sign

    def predict(r: Reading) -> Array:
        x = r.predict(f)
        if quat:
            x = x * np.where(np.sum(x * meas, axis=1, keepdims=True) < 0, -1.0, 1.0)
        return x

    pred = predict(readings[0])
    res = np.linalg.norm(meas - pred, axis=1)
    tol = TOL_REL * (np.linalg.norm(pred, axis=1) + np.linalg.norm(meas, axis=1)) + TOL_ABS
    part = judge(name, CLS, t, res, tol, readings[0].quantity, None, keep)
    note = f"{name} = {readings[0].label}" + (f" ({unit})" if unit else "")
    if part.failures:
        claimed = _rms(meas - pred)
        alts = [(r.label, r.mistake or readings[0].mistake, _rms(meas - predict(r)))
                for r in readings[1:]]
        if meas.shape[0] > 2:
            alts.append(("the reading of the next sample", "the stream one step ahead of the "
                         "vectors (a value after the step with the state before it)",
                         _rms(meas[:-1] - pred[1:])))
            alts.append(("the reading of the previous sample", "the stream one step behind "
                         "the vectors", _rms(meas[1:] - pred[:-1])))
        if alts:
            label, mistake, rms = min(alts, key=lambda x: x[2])
            if rms * BETTER < claimed:
                note = f"{name} fits {label} — {mistake}, not {readings[0].label}"
    part.note = note
    return part


def specs(meta: Mapping[str, Any]) -> list[Mapping[str, Any]]:
    """The judged streams a log describes (``meta["sensors"]`` entries with a ``kind``)."""
    s = meta.get("sensors") if isinstance(meta, Mapping) else None
    return [x for x in s if isinstance(x, Mapping) and ("kind" in x or "skip" in x)] \
        if isinstance(s, list) else []


def judge_block(sp: Sequence[Mapping[str, Any]], t: Array, f: FrameAt,
                scalars: Mapping[str, Array], g: Array,
                point: tuple[Array, Array] | None, fa: FrameAt | None = None,
                a_point: Array | None = None, keep: bool = False) -> list[Part]:
    """Every described stream over one block of samples.

    Parameters
    ----------
    sp : sequence of mapping
        The streams (:func:`specs`).
    t : (N,) float64
    f : FrameAt
        The recorded frame motion.
    scalars : mapping of str to (N,) float64
        The log's scalar series.
    g : (3,) float64
        Gravity of S.
    point : ((N, 3), (N, 3)) or None
        The particle's velocity and acceleration (S components).
    fa : FrameAt, optional
        The frame motion with the accelerations the sensors read, where they differ.
    a_point : (N, 3) float64, optional
        The particle's acceleration the sensors read, where it differs.
    keep : bool

    Returns
    -------
    list of Part
    """
    out: list[Part] = []
    com = _cols(scalars, "mujoco_subtree_com")
    for s in sp:
        name = str(s.get("line") or s.get("scalars"))
        if "skip" in s:
            out.append(skipped(name, CLS, str(s["skip"])))
            continue
        cols = s.get("columns")
        if not (isinstance(cols, list) and len(cols) in (3, 4)
                and all(c in scalars for c in cols)):
            out.append(skipped(name, CLS, "its scalars are not in the log"))
            continue
        meas = np.stack([scalars[c] for c in cols], axis=1)
        kind = str(s.get("kind"))
        acc = kind in ACCELERATION_KINDS
        fr = fa if (acc and fa is not None) else f
        pt = point
        if acc and point is not None and a_point is not None:
            pt = (point[0], a_point)
        rds = readings_of(s, g, pt, com)
        if rds is None:
            out.append(skipped(name, CLS, "not judged (the log lacks what it needs)"))
            continue
        unit = UNITS.get(kind if kind not in ("qvel", "cvel") else f"{kind}_{s.get('part')}",
                         "")
        out.append(judge_stream(name, t, fr, meas, rds, unit, keep))
    return out


def _cols(scalars: Mapping[str, Array], stem: str) -> Array | None:
    names = [f"{stem}_{a}" for a in "xyz"]
    if not all(n in scalars for n in names):
        return None
    return np.stack([scalars[n] for n in names], axis=1)


def check(p: Planes, t: Array, keep: bool) -> list[Item]:
    """The stored sensor streams of a simulator's log, over one window's core.

    Parameters
    ----------
    p : Planes
        One window.
    t : (n_core,) float64
    keep : bool

    Returns
    -------
    list of Item
        One Part per described stream, none for a log without them.
    """
    sp = specs(p.meta)
    if not sp:
        return []
    core = p.core
    n = core.stop - core.start
    need = ("b", "b_S", "b_SS", "omega", "omega_dot")
    if not all(q in p for q in need):
        return [skipped(str(s.get("line") or s.get("scalars")), CLS,
                        "the frame's vectors are not all logged") for s in sp]
    S = {q: p.S[q][:, core].T for q in need}
    R = p.buffer[0:9, core].T.reshape(n, 3, 3)
    f = FrameAt(np.ones(n, bool), S["b"], S["b_S"], S["b_SS"], R, S["omega"],
                S["omega_dot"])
    g = np.asarray(p.meta.get("gravity", [0.0, 0.0, 0.0]), dtype=np.float64)
    scal = {k: v[core] for k, v in p.scalars.items()}
    point = ((p.S["v_S"][:, core].T, p.S["a_SS"][:, core].T)
             if "v_S" in p and "a_SS" in p else None)
    fa, a_point = None, None
    names = p.meta.get("sensor_accelerations")
    if isinstance(names, Mapping):
        got = {k: _cols(scal, str(v)) for k, v in names.items()}
        if all(got.get(k) is not None for k in ("b_SS", "omega_dot", "a_SS")):
            fa = FrameAt(f.ok, f.b, f.b_S, got["b_SS"], f.R, f.omega, got["omega_dot"])
            a_point = got["a_SS"]
    return list(judge_block(sp, t, f, scal, g, point, fa, a_point, keep))


__all__ = ["BETTER", "TOL_ABS", "TOL_REL", "check", "cvel_readings", "frame_readings",
           "judge_block", "judge_stream", "qvel_readings", "readings_of", "site_readings",
           "specs"]
