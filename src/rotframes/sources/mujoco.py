"""MuJoCo simulations recorded as rotframes logs (the ``mujoco`` extra: ``rotframes[mujoco]``).

S = MuJoCo's world (inertial, with the model's gravity), S' = the frame of a chosen body, the
particle = a chosen site or body origin anywhere in the tree (so r' moves with the joints).
Every step is MuJoCo's own: ``mj_forward`` then the model's integrator (``mj_Euler``,
``mj_RungeKutta`` or ``mj_implicit``, which is ``mj_step`` split at the point where the state
and its derivatives belong to one instant).  At that instant:

- b = ``xpos``, R = ``xmat``ᵀ (``xmat`` takes body components to world components; rotframes'
  R has the body axes e'_n as rows),
- ω and ḃ_S = ``mj_objectVelocity(mjOBJ_XBODY, frame, world axes)`` (rotation first; XBODY is
  the body's frame, mjOBJ_BODY would be its centre of mass),
- ω̇ and b̈_S = ``mj_objectAcceleration`` after ``mj_rnePostConstraint``, whose linear part is
  a − g (MuJoCo's accelerations carry −g from the world body): b̈_S = that + g,
- r, ∂S r, ∂S∂S r of the point the same way (site or body frame), the rest of the catalogue
  by the inverse problem (:func:`rotframes.kinematics.inverse`).

The model's sensors are recorded as measured streams and held to the same quantities
(:mod:`rotframes.sources.mujoco_sensors`).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from rotframes.errors import ParameterError, RotframesError
from rotframes.formats.files import Recorded
from rotframes.kinematics import FrameMotion, ParticleMotion
from rotframes.recorders.stream import Recorder
from rotframes.scenarios.base import MAX_STEPS
from rotframes.schemas import SCHEMA_VERSION

from .mujoco_model import (
    Target,
    Trace,
    clean,
    find_body,
    find_point,
    load_model,
    mujoco_module,
    sensor_scalars,
)

#: steps simulated before a block of samples goes to the recorder
BLOCK = 4096
#: frequencies (Hz) and number of the sinusoids of ``--ctrl random``
RANDOM_BAND = (0.2, 2.0)
RANDOM_TERMS = 3


# -- controls ----------------------------------------------------------------------------
def controls(model: Any, ctrl: str | os.PathLike[str] | np.ndarray | None, seed: int = 0,
             ) -> Callable[[int, float], np.ndarray | None]:
    """The control of step k at time t: ``zero``, ``random`` or a table.

    Parameters
    ----------
    model : mujoco.MjModel
    ctrl : str, path, (K, nu) array or None
        ``"zero"`` (or None): no actuation; ``"random"``: a smooth random signal per actuator,
        a sum of :data:`RANDOM_TERMS` sinusoids of frequencies in :data:`RANDOM_BAND`, random
        phases, within the actuator's ``ctrlrange`` (±1 where it has none), seeded; a file
        (``.npy``, or text of K rows of nu numbers) or an array: row k at step k, the last row
        held after its end.

    Returns
    -------
    callable
        ``(k, t) -> (nu,) float64 or None``.

    Raises
    ------
    ParameterError
        A table of the wrong width, empty, not finite, or unreadable.
    """
    nu = int(model.nu)
    if ctrl is None or (isinstance(ctrl, str) and ctrl == "zero") or nu == 0:
        return lambda k, t: None
    if isinstance(ctrl, str) and ctrl == "random":
        rng = np.random.default_rng(seed)
        lo, hi = np.full(nu, -1.0), np.full(nu, 1.0)
        limited = np.asarray(model.actuator_ctrllimited, bool)
        lo[limited], hi[limited] = model.actuator_ctrlrange[limited].T
        mid, half = (lo + hi) / 2, (hi - lo) / 2
        f = rng.uniform(*RANDOM_BAND, (RANDOM_TERMS, nu))
        ph = rng.uniform(0, 2 * np.pi, (RANDOM_TERMS, nu))
        amp = rng.uniform(0.2, 1.0, (RANDOM_TERMS, nu))
        amp /= amp.sum(axis=0)  # |Σ| ≤ 1
        return lambda k, t: mid + half * np.sum(amp * np.sin(2 * np.pi * f * t + ph), axis=0)
    table = _table(ctrl, nu)
    last = table.shape[0] - 1
    return lambda k, t: table[min(k, last)]


def _table(ctrl: str | os.PathLike[str] | np.ndarray, nu: int) -> np.ndarray:
    name = "the control table" if isinstance(ctrl, np.ndarray) else f"--ctrl {ctrl}"
    if isinstance(ctrl, np.ndarray):
        table = np.asarray(ctrl, dtype=np.float64)
    else:
        p = Path(ctrl)
        if not p.is_file():
            raise ParameterError(f"--ctrl {ctrl!r}: choose zero, random or a file of controls")
        if p.suffix != ".npy" and not p.read_text(errors="replace").strip():
            raise ParameterError(f"{name}: empty (no rows of controls)")
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                table = (np.load(p) if p.suffix == ".npy"
                         else np.loadtxt(p, delimiter=None, ndmin=2))
            table = np.asarray(table, dtype=np.float64)
        except (ValueError, OSError, EOFError) as exc:
            raise ParameterError(f"{name}: unreadable ({str(exc).splitlines()[0]})") from None
    if table.ndim == 1 and nu == 1:
        table = table[:, None]
    if table.ndim != 2 or table.shape[1] != nu or table.shape[0] == 0:
        raise ParameterError(f"{name}: shape {table.shape}, expected (K, {nu}) (one column per "
                             "actuator)")
    if not np.isfinite(table).all():
        raise ParameterError(f"{name}: not finite")
    return table


# -- the recording -----------------------------------------------------------------------
@dataclass
class MujocoRecording:
    """What :func:`record_mujoco` did: the files and the sensor lines."""

    recorded: list[Recorded]
    steps: int
    meta: dict[str, Any]
    sensors: list[Any] = field(default_factory=list)
    seconds_stepping: float = 0.0


def _integrator(model: Any) -> Callable[[Any, Any], None]:
    """The second half of ``mj_step`` for the model's integrator."""
    mj = mujoco_module()
    it = mj.mjtIntegrator(model.opt.integrator)
    if it == mj.mjtIntegrator.mjINT_RK4:
        return lambda m, d: mj.mj_RungeKutta(m, d, 4)
    if it == mj.mjtIntegrator.mjINT_EULER:
        return mj.mj_Euler
    return mj.mj_implicit


def _free_root(model: Any, body: int) -> bool:
    """The body is a child of the world whose only joint is a free joint (its b, ḃ_S, ω and
    R are the integrator's own state)."""
    mj = mujoco_module()
    return (int(model.body_parentid[body]) == 0 and int(model.body_jntnum[body]) == 1
            and model.jnt_type[int(model.body_jntadr[body])] == mj.mjtJoint.mjJNT_FREE)


def _step_meta(model: Any, frame: Target, point: Target, h: float, t0: float,
               forces: bool) -> dict[str, Any]:
    """``meta["integration"]["step"]``: the integrator and what a sample holds."""
    mj = mujoco_module()
    it = mj.mjtIntegrator(model.opt.integrator)
    exact: list[str] = []
    if _free_root(model, frame.id):
        exact = ["omega", "b", "b_S", "R"]
        if point.kind == "body" and point.id == frame.id and not forces:
            exact += ["r", "v_S"]
    return {
        "method": "RK4" if it == mj.mjtIntegrator.mjINT_RK4 else "semi-implicit Euler",
        "mujoco": it.name[len("mjINT_"):], "timestep": h, "start": t0, "exact": exact,
        "sample": "sample k is the state (qpos_k, qvel_k) at t_k = data.time, after mj_forward "
                  "and before the step: positions and velocities of that state",
        "accelerations": "b̈_S, ω̇, a (and the vectors computed from them): the acceleration "
                         "the step k -> k+1 used, (qvel_(k+1) − qvel_k)/h through the state's "
                         "Jacobians (MuJoCo's qacc for Euler without damping; the implicit "
                         "solve for damped Euler and implicit(fast); RK4's mean of its "
                         "stages); mujoco_*_sensor scalars: the accelerations at the state "
                         "that MuJoCo's sensors read",
        "relations": "velocities v_(k+1) = v_k + h a_k; positions x_(k+1) = x_k + h v_(k+1) "
                     "(RK4: + h (v_k + v_(k+1))/2 to order); R_(k+1) = exp(−h[ω'_(k+1)]×) R_k",
        "rate": "mujoco_chain_rate", "rate_dot": "mujoco_chain_rate_dot",
        "rate_note": "Σ |q̇| (rad/s) and Σ |q̈| of the step (rad/s²) of the rotational joints "
                     "from the world to the frame body and to the point: the fastest any "
                     "lever of their chains turns, and its angular acceleration",
    }


def _meta(model: Any, path: str, frame: Target, point: Target, ctrl: Any,
          dt: float) -> dict[str, Any]:
    mj = mujoco_module()
    g = [float(x) for x in model.opt.gravity]
    obj = "mjOBJ_SITE" if point.kind == "site" else "mjOBJ_XBODY"
    return {
        "scenario": "mujoco",
        "schema_version": SCHEMA_VERSION,
        "mass": 1.0,
        "mass_note": "L and L' per unit mass: the particle is a point of the model",
        "source": {"model": path, "frame": frame.name, "point": f"{point.kind} {point.name}"},
        "frames": {"S": "world", "Sp": frame.name},
        "inertial": True,
        "gravity": g,
        "integrator": {"method": f"MuJoCo {mj.mjtIntegrator(model.opt.integrator).name}",
                       "timestep": dt},
        "ctrl": ctrl if isinstance(ctrl, str) else "table",
        "sensor_accelerations": {"b_SS": "mujoco_b_SS_sensor",
                                 "omega_dot": "mujoco_omega_dot_sensor",
                                 "a_SS": "mujoco_a_SS_sensor"},
        "provenance": {
            "t": "MuJoCo data.time at each mj_forward",
            "b": f"data.xpos[{frame.name}]",
            "R": f"data.xmat[{frame.name}]ᵀ (rows: the body axes in world components)",
            "omega, b_S": f"mj_objectVelocity(mjOBJ_XBODY, {frame.name}, world axes)",
            "omega_dot, b_SS": (f"mj_objectAcceleration(mjOBJ_XBODY, {frame.name}, world axes) "
                                "after mj_rnePostConstraint, + g (MuJoCo's linear part is a − g)"
                                ", + the Jacobian times the step's change of qacc"),
            "r, v_S, a_SS": (f"the {point.kind} {point.name}: xpos, mj_objectVelocity and "
                             f"mj_objectAcceleration ({obj}) + g, + the Jacobian times the "
                             "step's change of qacc"),
            "other vectors": "rotframes.kinematics.inverse",
        },
    }


def _steps(steps: Any) -> int:
    if isinstance(steps, bool) or not isinstance(steps, (int, float, np.integer, np.floating)):
        raise ParameterError(f"--steps {steps!r}: must be an integer >= 2")
    if not (np.isfinite(steps) and int(steps) == steps and steps >= 2):
        raise ParameterError(f"--steps {steps!r}: must be an integer >= 2")
    if steps > MAX_STEPS:
        raise ParameterError(f"--steps {steps!r} is more than {MAX_STEPS}")
    return int(steps)


def record_mujoco(model_path: str | os.PathLike[str], frame: str, point: str, steps: int,
                  *outputs: str | os.PathLike[str], dt: float | None = None,
                  ctrl: str | os.PathLike[str] | np.ndarray | None = "zero", seed: int = 0,
                  spawn: bool = False, force: bool = False, check_sensors: bool = True,
                  forces: bool = False, claims: dict[str, str] | None = None,
                  progress: Any = None) -> MujocoRecording:
    """Step a MuJoCo model and stream its motion through :class:`Recorder`.

    Each block of :data:`BLOCK` steps is written (and its sensors judged) before the next is
    simulated: memory stays bounded however long the run.

    Parameters
    ----------
    model_path : str or os.PathLike
        An MJCF model.
    frame : str
        The body whose frame is S'.
    point : str
        The site (or body) that is the particle.
    steps : int
        Samples to record (one per MuJoCo step, the first at the initial state: the model's
        first keyframe if it has one), at most ``MAX_STEPS``.
    *outputs : str or os.PathLike
        .rrd and/or .mcap files.
    dt : float, optional
        The timestep, s (default the model's ``opt.timestep``).
    ctrl : str, path or array, optional
        The controls (:func:`controls`).
    seed : int, optional
        Seed of ``ctrl="random"``.
    spawn : bool, optional
        Stream to a new Rerun viewer too.
    force : bool, optional
        Overwrite existing outputs.
    check_sensors : bool, optional
        Hold the model's sensors to the recorded vectors
        (:class:`rotframes.sources.mujoco_sensors.SensorLines`).
    forces : bool, optional
        The particle is the centre of mass of the body ``point`` (``xipos``) with its mass, and
        F the net force on that body: the force parts of ``cfrc_int`` of the body minus those
        of its children plus ``cfrc_ext`` (after ``mj_rnePostConstraint``), + m g, + m times
        the step's change of its acceleration (F = m a of the step's acceleration).  The
        dynamics checks of an inertial S (F = m a, (8.1.8)) then apply.
    claims : dict, optional
        Plant a claimed sensor reading in the metadata (tests of the diagnosis,
        :func:`rotframes.sources.mujoco_sensors.stream_specs`).
    progress : callable, optional
        ``progress(path)`` -> a ``(done, total)`` callback or None, as :class:`Recorder` takes it.

    Returns
    -------
    MujocoRecording

    Raises
    ------
    FileFormatError, ParameterError, RecordError
        A bad model, body, site, step count, timestep, control or output.
    """
    import time

    from .mujoco_sensors import SensorLines, stream_specs

    mj = mujoco_module()
    steps = _steps(steps)
    if dt is not None and not (isinstance(dt, (int, float)) and np.isfinite(dt) and dt > 0):
        raise ParameterError(f"--dt {dt!r}: must be a finite timestep > 0")
    model = load_model(model_path, dt)
    fr = find_body(model, frame)
    pt = find_point(model, point)
    if forces and pt.kind != "body":
        raise ParameterError(f"--forces: --point {point!r} is a site; forces need a body (the "
                             "particle is its centre of mass)")
    if dt is not None:
        model.opt.timestep = float(dt)
    h = float(model.opt.timestep)
    control = controls(model, ctrl, seed)
    data = mj.MjData(model)
    if model.nkey > 0:  # the model's first keyframe is its initial state
        mj.mj_resetDataKeyframe(model, data, 0)
    meta = _meta(model, os.fspath(model_path), fr, pt, ctrl, h)
    free = _free_dofs(model, fr.id)
    meta["sensors"] = stream_specs(model, fr, pt, free is not None, claims)
    meta["integration"] = {"step": _step_meta(model, fr, pt, h, float(data.time), forces)}
    mass = float(model.body_mass[pt.id]) if forces else 0.0
    children: list[int] = []
    if forces:
        children = [c for c in range(model.nbody) if c != pt.id and model.body_parentid[c] == pt.id]
        meta["mass"] = mass
        meta["mass_note"] = f"the mass of body {pt.name}; the particle is its centre of mass"
        meta["source"]["point"] = f"centre of mass of body {pt.name}"
        meta["provenance"]["r, v_S, a_SS"] = (
            f"the centre of mass of body {pt.name}: xipos, mj_objectVelocity and "
            "mj_objectAcceleration (mjOBJ_BODY) + g, + the Jacobian times the step's change "
            "of qacc")
        meta["provenance"]["F"] = (f"net force on body {pt.name}: cfrc_int[{pt.name}] − Σ "
                                   "cfrc_int[children] + cfrc_ext (force parts) + m g, + m "
                                   "times the step's change of the centre of mass's "
                                   "acceleration")
    integrate = _integrator(model)
    g = np.asarray(model.opt.gravity, dtype=np.float64).copy()
    XB, SITE = mj.mjtObj.mjOBJ_XBODY, mj.mjtObj.mjOBJ_SITE
    p_type, p_id = (SITE, pt.id) if pt.kind == "site" else (XB, pt.id)
    p_pos = data.site_xpos if pt.kind == "site" else data.xpos
    if forces:
        p_type, p_pos = mj.mjtObj.mjOBJ_BODY, data.xipos
    if pt.kind == "site":
        def jac_point(jp: np.ndarray) -> None:
            mj.mj_jacSite(model, data, jp, None, pt.id)
    elif forces:
        def jac_point(jp: np.ndarray) -> None:
            mj.mj_jacBodyCom(model, data, jp, None, pt.id)
    else:
        def jac_point(jp: np.ndarray) -> None:
            mj.mj_jacBody(model, data, jp, None, pt.id)
    root = int(model.body_rootid[fr.id])
    groups = {tuple(g) for g in _chain_dofs(model, pt.body) + _chain_dofs(model, fr.id)}
    chain = [np.asarray(g) for g in sorted(groups)]
    nsd, nv = int(model.nsensordata), int(model.nv)
    scalar_names = sensor_scalars(model)
    fn = clean(fr.name)
    lines = SensorLines(meta["sensors"], g) if check_sensors else None
    n_blk = min(BLOCK, steps)
    rec = Recorder(*outputs, spawn=spawn, force=force, steps=steps, meta=meta,
                   frame_names=("world", fr.name), progress=progress)
    stepping = 0.0
    qvel0 = np.empty(nv)
    with rec:
        k = 0
        while k < steps:
            m = min(n_blk, steps - k)
            t = np.empty(m)
            xpos, xmat = np.empty((m, 3)), np.empty((m, 9))
            vel, acc = np.empty((m, 6)), np.empty((m, 6))
            pos, pvel, pacc = np.empty((m, 3)), np.empty((m, 6)), np.empty((m, 6))
            com, sens = np.empty((m, 3)), np.empty((m, nsd))
            qv, cv = np.empty((m, 6)), np.empty((m, 6))
            jf_p, jf_r, jp = np.zeros((m, 3, nv)), np.zeros((m, 3, nv)), np.zeros((m, 3, nv))
            dq, qvs, qas = np.empty((m, nv)), np.empty((m, nv)), np.empty((m, nv))
            frc = np.empty((m, 3)) if forces else None
            t0 = time.perf_counter()
            for i in range(m):
                u = control(k + i, data.time)
                if u is not None:
                    data.ctrl[:] = u
                mj.mj_forward(model, data)
                mj.mj_rnePostConstraint(model, data)
                t[i] = data.time
                xpos[i] = data.xpos[fr.id]
                xmat[i] = data.xmat[fr.id]
                mj.mj_objectVelocity(model, data, XB, fr.id, vel[i], 0)
                mj.mj_objectAcceleration(model, data, XB, fr.id, acc[i], 0)
                pos[i] = p_pos[p_id]
                mj.mj_objectVelocity(model, data, p_type, p_id, pvel[i], 0)
                mj.mj_objectAcceleration(model, data, p_type, p_id, pacc[i], 0)
                mj.mj_jacBody(model, data, jf_p[i], jf_r[i], fr.id)
                jac_point(jp[i])
                com[i] = data.subtree_com[root]
                cv[i] = data.cvel[fr.id]
                if frc is not None:
                    fi = data.cfrc_int[pt.id, 3:] + data.cfrc_ext[pt.id, 3:]
                    for c in children:
                        fi = fi - data.cfrc_int[c, 3:]
                    frc[i] = fi
                sens[i] = data.sensordata
                if free is not None:
                    qv[i] = data.qvel[free:free + 6]
                qvel0[:] = data.qvel
                qvs[i] = qvel0
                dq[i] = data.qacc
                integrate(model, data)
                # the acceleration the step used, less MuJoCo's at the state
                qas[i] = (data.qvel - qvel0) / h
                dq[i] = qas[i] - dq[i]
            stepping += time.perf_counter() - t0
            if not (np.isfinite(vel).all() and np.isfinite(pacc).all()
                    and np.isfinite(dq).all()):
                raise RotframesError(f"{model_path}: the simulation diverged (non-finite "
                                     f"state) before step {k + m}")
            R = xmat.reshape(m, 3, 3).transpose(0, 2, 1)
            b_SS_s, w_dot_s, a_s = acc[:, 3:] + g, acc[:, :3].copy(), pacc[:, 3:] + g
            d_b = np.einsum("kij,kj->ki", jf_p, dq)
            d_w = np.einsum("kij,kj->ki", jf_r, dq)
            d_a = np.einsum("kij,kj->ki", jp, dq)
            frame_motion = FrameMotion(R, vel[:, :3].copy(), w_dot_s + d_w, xpos,
                                       vel[:, 3:].copy(), b_SS_s + d_b)
            particle = ParticleMotion(pos, pvel[:, 3:].copy(), a_s + d_a)
            scalars = {name: sens[:, c] for c, name in enumerate(scalar_names)}
            if free is not None:
                scalars.update({f"measured_qvel_{fn}_{c}": qv[:, c] for c in range(6)})
            scalars.update({f"measured_cvel_{fn}_{c}": cv[:, c] for c in range(6)})
            rate, rate_dot = np.zeros(m), np.zeros(m)
            for grp in chain:
                rate += np.linalg.norm(qvs[:, grp], axis=1)
                rate_dot += np.linalg.norm(qas[:, grp], axis=1)
            scalars["mujoco_chain_rate"] = rate
            scalars["mujoco_chain_rate_dot"] = rate_dot
            for c, ax in enumerate("xyz"):
                scalars[f"mujoco_subtree_com_{ax}"] = com[:, c]
                scalars[f"mujoco_b_SS_sensor_{ax}"] = b_SS_s[:, c]
                scalars[f"mujoco_omega_dot_sensor_{ax}"] = w_dot_s[:, c]
                scalars[f"mujoco_a_SS_sensor_{ax}"] = a_s[:, c]
            rec.append(t=t, frame=frame_motion, r=particle, scalars=scalars,
                       F=None if frc is None else frc + mass * (g + d_a))
            if lines is not None:
                lines.add(Trace(t, xpos, R, frame_motion.omega, frame_motion.omega_dot,
                                frame_motion.b_S, frame_motion.b_SS, pos, particle.x_d,
                                particle.x_dd, b_SS_s, w_dot_s, a_s), scalars)
            k += m
    return MujocoRecording(rec.recorded, steps, meta,
                           lines.results() if lines is not None else [], stepping)


def _chain_dofs(model: Any, body: int) -> list[np.ndarray]:
    """The rotational dof groups (hinge: one; ball and a free joint's angular part: three) of
    the joints from ``body`` up to the world: Σ |q̇| over them bounds the rate at which any
    lever of the chain turns."""
    mj = mujoco_module()
    J = mj.mjtJoint
    out: list[np.ndarray] = []
    b = body
    while b > 0:
        for j in range(int(model.body_jntadr[b]), int(model.body_jntadr[b])
                       + int(model.body_jntnum[b])):
            adr, ty = int(model.jnt_dofadr[j]), model.jnt_type[j]
            if ty == J.mjJNT_HINGE:
                out.append(np.array([adr]))
            elif ty == J.mjJNT_BALL:
                out.append(np.arange(adr, adr + 3))
            elif ty == J.mjJNT_FREE:
                out.append(np.arange(adr + 3, adr + 6))
        b = int(model.body_parentid[b])
    return out


def _free_dofs(model: Any, body: int) -> int | None:
    """The dof address of the body's free joint, or None."""
    mj = mujoco_module()
    for j in range(int(model.body_jntadr[body]),
                   int(model.body_jntadr[body]) + int(model.body_jntnum[body])):
        if j >= 0 and model.jnt_type[j] == mj.mjtJoint.mjJNT_FREE:
            return int(model.jnt_dofadr[j])
    return None


def stepping_alone(model_path: str | os.PathLike[str], steps: int,
                   ctrl: str | os.PathLike[str] | np.ndarray | None = "zero",
                   seed: int = 0) -> float:
    """Seconds ``mj_step`` alone takes for ``steps`` steps (the benchmark's baseline)."""
    import time

    mj = mujoco_module()
    model = load_model(model_path)
    data = mj.MjData(model)
    if model.nkey > 0:
        mj.mj_resetDataKeyframe(model, data, 0)
    control = controls(model, ctrl, seed)
    t0 = time.perf_counter()
    for k in range(steps):
        u = control(k, data.time)
        if u is not None:
            data.ctrl[:] = u
        mj.mj_step(model, data)
    return time.perf_counter() - t0


__all__: Sequence[str] = ("MujocoRecording", "Target", "Trace", "controls", "find_body",
                          "find_point", "load_model", "record_mujoco", "stepping_alone")
