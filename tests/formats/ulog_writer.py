"""PX4 ULog files written by pyulog's own writer (``ULog.write_ulog``), and a known flight.

:func:`write_ulog` fills a :class:`pyulog.ULog` with topics given as numpy columns and lets
pyulog write the file (formats, subscriptions, data messages: pyulog's code, not ours).
:func:`flight` is a closed-form motion in NED with its FRD attitude, body rates and specific
force, computed here independently of rotframes (ZYX Euler angles, their rates).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pyulog import ULog
from scipy.spatial.transform import Rotation

G = 9.80665
_C = {np.dtype(np.uint64): "uint64_t", np.dtype(np.float32): "float",
      np.dtype(np.int32): "int32_t", np.dtype(np.uint32): "uint32_t",
      np.dtype(np.uint8): "uint8_t", np.dtype(np.bool_): "bool",
      np.dtype(np.float64): "double", np.dtype(np.int8): "int8_t"}

Columns = dict[str, np.ndarray]


def write_ulog(path: Path, topics: dict[tuple[str, int], Columns],
               params: dict[str, float] | None = None,
               twice: tuple[str, int] | None = None) -> Path:
    """A .ulg file of ``{(name, instance): {field: (N,) or (N, k) array}}`` by pyulog's writer.

    Each (N, k) column becomes the ``type[k] field`` array PX4 writes; ``timestamp`` first.
    ``twice`` names a topic subscribed under two message ids (a logger that subscribed it
    twice): its odd samples are written under the second.
    """
    u = ULog(None)
    u._file_version = 1
    u._start_timestamp = 0
    u._msg_info_dict = {"sys_name": "PX4", "ver_hw": "ROTFRAMES_TEST"}
    u._msg_info_dict_types = {"sys_name": "char[3]", "ver_hw": "char[14]"}
    u._initial_parameters = dict(params or {})
    for (name, _inst), cols in topics.items():
        if name in u._message_formats:
            continue
        fields = []
        for key, col in cols.items():
            ty = _C[np.asarray(col).dtype]
            fields.append(f"{ty}[{col.shape[1]}] {key}" if np.ndim(col) == 2 else f"{ty} {key}")
        u._message_formats[name] = ULog.MessageFormat(f"{name}:{';'.join(fields)};".encode(),
                                                      None)
    for msg_id, ((name, inst), cols) in enumerate(topics.items()):
        n = np.asarray(cols["timestamp"]).shape[0]
        every = np.arange(n)
        parts = ([(msg_id, every[0::2]), (len(topics) + msg_id, every[1::2])]
                 if twice == (name, inst) else [(msg_id, every)])
        for mid, rows in parts:
            add = ULog._MessageAddLogged(struct.pack("<BH", inst, mid) + name.encode(), None,
                                         u._message_formats)
            rec = np.zeros(n, dtype=add.dtype)
            for key, col in cols.items():
                if np.ndim(col) == 2:
                    for k in range(col.shape[1]):
                        rec[f"{key}[{k}]"] = col[:, k]
                else:
                    rec[key] = col
            add.buffer = bytearray(rec[rows].tobytes())
            u._data_list.append(ULog.Data(add))
    u.write_ulog(str(path))
    return path


@dataclass
class Flight:
    """A closed-form flight, sampled: NED position, FRD→NED attitude, ω (FRD), f = a − g (FRD)."""

    t: np.ndarray
    b: np.ndarray
    v: np.ndarray
    a: np.ndarray
    q_wxyz: np.ndarray
    omega_frd: np.ndarray
    f_frd: np.ndarray


def flight(t: np.ndarray) -> Flight:
    """A circle of radius 20 m at 2 m/s... with a bob, banking and pitching, heading along it.

    Position ``b = (r cos Ωt, r sin Ωt, −h − A sin νt)`` (NED, m); ZYX Euler angles ψ = Ωt + π/2,
    θ = θ0 sin κt, φ = φ0 sin μt; ω in FRD from the Euler rates,
    ``ω = (φ̇ − ψ̇ sin θ, θ̇ cos φ + ψ̇ sin φ cos θ, −θ̇ sin φ + ψ̇ cos φ cos θ)``; the specific
    force ``f = Rᵀ (a − g)`` with ``g = (0, 0, +G)`` (NED, z down).
    """
    r, Om, h, A, nu = 20.0, 0.1, 10.0, 1.5, 0.7
    th0, ka, ph0, mu = 0.15, 0.9, 0.25, 0.6
    c, s = np.cos(Om * t), np.sin(Om * t)
    b = np.stack([r * c, r * s, -h - A * np.sin(nu * t)], 1)
    v = np.stack([-r * Om * s, r * Om * c, -A * nu * np.cos(nu * t)], 1)
    a = np.stack([-r * Om**2 * c, -r * Om**2 * s, A * nu**2 * np.sin(nu * t)], 1)
    psi, psid = Om * t + np.pi / 2, np.full_like(t, Om)
    th, thd = th0 * np.sin(ka * t), th0 * ka * np.cos(ka * t)
    ph, phd = ph0 * np.sin(mu * t), ph0 * mu * np.cos(mu * t)
    w = np.stack([phd - psid * np.sin(th),
                  thd * np.cos(ph) + psid * np.sin(ph) * np.cos(th),
                  -thd * np.sin(ph) + psid * np.cos(ph) * np.cos(th)], 1)
    rot = Rotation.from_euler("ZYX", np.stack([psi, th, ph], 1))
    q = rot.as_quat()
    f = rot.inv().apply(a - np.array([0.0, 0.0, G]))
    return Flight(t, b, v, a, np.concatenate([q[:, 3:], q[:, :3]], 1), w, f)


def us(t: np.ndarray, t0_us: int = 5_000_000) -> np.ndarray:
    """Times (s) as PX4 microsecond stamps (uint64)."""
    return (t0_us + np.round(t * 1e6)).astype(np.uint64)


def f32(x: np.ndarray) -> np.ndarray:
    return np.asarray(x, dtype=np.float32)


def px4_topics(seconds: float = 20.0, rates: tuple[float, float, float] = (50, 100, 250),
               seed: int = 0, gyro_axes: np.ndarray | None = None,
               vel_axes: np.ndarray | None = None, gravity_sign: float = 1.0,
               odometry: int | None = None, attitude: bool = True,
               odometry_old: bool = False) -> dict[tuple[str, int], Columns]:
    """The topics of a PX4 log of :func:`flight`, float32 as PX4 writes them, with noise.

    ``gyro_axes`` / ``vel_axes`` (3, 3) plant a mix-up (the gyro's and the velocity's
    components multiplied by it); ``gravity_sign`` −1 plants ROS's z-up gravity;
    ``odometry`` adds vehicle_odometry with that velocity_frame (1 NED, 3 BODY_FRD), in the
    fields of PX4 v1.14+ or, with ``odometry_old``, of before (``local_frame``, x y z, vx vy vz,
    rollspeed …; the frame enum then 0 NED, 3 BODY_FRD).
    """
    rng = np.random.default_rng(seed)
    r_pos, r_att, r_imu = rates
    tp = np.arange(0, seconds, 1 / r_pos)
    ta = np.arange(0.0013, seconds, 1 / r_att)
    ti = np.arange(0.0007, seconds, 1 / r_imu)
    fp, fa, fi = flight(tp), flight(ta), flight(ti)
    rel_us = 1000  # the accelerometer sample 1 ms after the gyro's
    fi_acc = flight(ti + rel_us * 1e-6)
    vel = fp.v @ (vel_axes if vel_axes is not None else np.eye(3)).T
    gyro = fi.omega_frd @ (gyro_axes if gyro_axes is not None else np.eye(3)).T
    g_frd = Rotation.from_quat(np.concatenate([fi_acc.q_wxyz[:, 1:], fi_acc.q_wxyz[:, :1]], 1)
                               ).inv().apply(np.array([0.0, 0.0, G]))
    f = fi_acc.f_frd + (1.0 - gravity_sign) * g_frd  # −1: a + g, ROS's g = (0, 0, −G) in NED
    n = rng.normal
    topics: dict[tuple[str, int], Columns] = {
        ("vehicle_local_position", 0): {
            "timestamp": us(tp) + 300, "timestamp_sample": us(tp),
            "x": f32(fp.b[:, 0] + n(0, 2e-3, tp.size)), "y": f32(fp.b[:, 1] + n(0, 2e-3, tp.size)),
            "z": f32(fp.b[:, 2] + n(0, 2e-3, tp.size)),
            "vx": f32(vel[:, 0] + n(0, 0.01, tp.size)), "vy": f32(vel[:, 1] + n(0, 0.01, tp.size)),
            "vz": f32(vel[:, 2] + n(0, 0.01, tp.size)),
            "ax": f32(fp.a[:, 0] + n(0, 0.05, tp.size)),
            "ay": f32(fp.a[:, 1] + n(0, 0.05, tp.size)),
            "az": f32(fp.a[:, 2] + n(0, 0.05, tp.size)),
            "xy_valid": np.ones(tp.size, np.bool_), "z_valid": np.ones(tp.size, np.bool_)},
        ("vehicle_angular_velocity", 0): {
            "timestamp": us(ti) + 200, "timestamp_sample": us(ti),
            "xyz": f32(gyro + n(0, 3e-3, (ti.size, 3)))},
        ("sensor_combined", 0): {
            "timestamp": us(ti), "gyro_rad": f32(gyro + n(0, 5e-3, (ti.size, 3))),
            "accelerometer_timestamp_relative": np.full(ti.size, rel_us, np.int32),
            "accelerometer_m_s2": f32(f + n(0, 0.05, (ti.size, 3)))},
    }
    if attitude:
        q = fa.q_wxyz * np.where(np.arange(ta.size) % 7 == 3, -1.0, 1.0)[:, None]  # q ~ −q
        topics[("vehicle_attitude", 0)] = {"timestamp": us(ta) + 150, "timestamp_sample": us(ta),
                                           "q": f32(q)}
    if odometry is not None:
        vo = fp.v if odometry == 1 else Rotation.from_quat(np.concatenate(
            [fp.q_wxyz[:, 1:], fp.q_wxyz[:, :1]], 1)).inv().apply(fp.v)
        topics[("vehicle_odometry", 0)] = {
            "timestamp": us(tp) + 400, "timestamp_sample": us(tp),
            "pose_frame": np.ones(tp.size, np.uint8), "position": f32(fp.b), "q": f32(fp.q_wxyz),
            "velocity_frame": np.full(tp.size, odometry, np.uint8),
            "velocity": f32(vo + n(0, 0.01, (tp.size, 3))),
            "angular_velocity": f32(flight(tp).omega_frd + n(0, 3e-3, (tp.size, 3)))}
    if odometry is not None and odometry_old:
        od = topics.pop(("vehicle_odometry", 0))
        topics[("vehicle_odometry", 0)] = {
            "timestamp": od["timestamp"], "timestamp_sample": od["timestamp_sample"],
            "local_frame": np.zeros(tp.size, np.uint8),
            "x": od["position"][:, 0], "y": od["position"][:, 1], "z": od["position"][:, 2],
            "q": od["q"], "velocity_frame": np.full(tp.size, 0 if odometry == 1 else 3, np.uint8),
            "vx": od["velocity"][:, 0], "vy": od["velocity"][:, 1], "vz": od["velocity"][:, 2],
            "rollspeed": od["angular_velocity"][:, 0], "pitchspeed": od["angular_velocity"][:, 1],
            "yawspeed": od["angular_velocity"][:, 2]}
    return topics
