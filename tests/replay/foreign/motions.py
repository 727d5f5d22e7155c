"""Test motions with closed-form derivatives, sampled into foreign logs with realistic noise.

Each motion gives b(t) and its first two derivatives in S components, and the attitude as
z-y-x angles (ψ, θ, φ) with their derivatives: the child -> parent rotation is
``M = Rz(ψ) Ry(θ) Rx(φ)`` (rotframes' R = Mᵀ), so, independently of the code under test,

    ω = ψ̇ e_z + θ̇ Rz e_y + φ̇ Rz Ry e_x                                   (S components)
    ω̇ = ψ̈ e_z + θ̈ Rz e_y + θ̇ ψ̇ e_z×(Rz e_y) + φ̈ Rz Ry e_x + φ̇ (ψ̇ e_z + θ̇ Rz e_y)×(Rz Ry e_x)

and at an IMU point r' (S' components) with axes C (IMU -> S'), REP 145:
``f = Cᵀ Mᵀ (b̈ + ω̇×r' + ω×(ω×r') − g)``, ``ω_imu = Cᵀ Mᵀ ω``.

Motions: a planar differential-drive robot (heading along its path), an IMU off-centre on a
turntable riding a cart, a 3D flying camera.  :func:`foreign_log` samples one into a
:class:`ForeignLog` (Odometry-like pose + twist, IMU, /tf_static) with noise, gyro bias,
rates, time offset and the usual mistakes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.formats.streams import (
    ForeignLog,
    ImuStream,
    PoseStream,
    StaticTransform,
    TwistStream,
)

G = np.array([0.0, 0.0, -9.80665])
Fn = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray, np.ndarray]]


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.cross(a, b)


@dataclass(frozen=True)
class Motion:
    """b(t) -> (b, ḃ, b̈) each (N, 3); angles(t) -> (ang, ang_d, ang_dd) each (N, 3) as
    (φ, θ, ψ); the IMU's lever arm (S' components) and axes (IMU -> S' rotation)."""

    name: str
    b: Fn
    angles: Fn
    lever_arm: np.ndarray
    imu_axes: Rotation

    def truth(self, t: np.ndarray) -> dict[str, np.ndarray]:
        b, bd, bdd = self.b(t)
        a, ad, add = self.angles(t)
        phi, th, psi = a.T
        rz = Rotation.from_euler("z", psi[:, None])
        rzy = Rotation.from_euler("ZY", np.c_[psi, th])
        M = Rotation.from_euler("ZYX", np.c_[psi, th, phi])
        ez = np.broadcast_to([0.0, 0.0, 1.0], b.shape)
        ey = rz.apply([0.0, 1.0, 0.0])
        ex = rzy.apply([1.0, 0.0, 0.0])
        w_zy = ad[:, 2:3] * ez + ad[:, 1:2] * ey
        w = w_zy + ad[:, 0:1] * ex
        wd = (add[:, 2:3] * ez + add[:, 1:2] * ey + (ad[:, 1] * ad[:, 2])[:, None]
              * _cross(ez, ey) + add[:, 0:1] * ex + ad[:, 0:1] * _cross(w_zy, ex))
        rp_S = M.apply(self.lever_arm)
        acc = bdd + _cross(wd, rp_S) + _cross(w, _cross(w, rp_S))  # (7.6a), v' = a' = 0
        imu = M * self.imu_axes  # IMU -> S
        return {"b": b, "b_S": bd, "b_SS": bdd, "omega": w, "omega_dot": wd,
                "quat": M.as_quat(), "R": M.as_matrix().transpose(0, 2, 1),
                "b_Sp": bd - _cross(w, b), "a_SS": acc,
                "gyro": imu.inv().apply(w), "f": imu.inv().apply(acc - G),
                "a_O": bdd, "M": M.as_matrix()}


def _sines(amps: np.ndarray, freqs: np.ndarray, phases: np.ndarray, rate: np.ndarray,
           offset: np.ndarray) -> Fn:
    """x_k(t) = offset_k + rate_k t + Σ_j amps[k, j] sin(freqs[k, j] t + phases[k, j])."""

    def f(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        arg = freqs[None] * t[:, None, None] + phases[None]
        x = offset + rate * t[:, None] + np.sum(amps * np.sin(arg), axis=2)
        xd = rate + np.sum(amps * freqs * np.cos(arg), axis=2)
        xdd = -np.sum(amps * freqs ** 2 * np.sin(arg), axis=2)
        return x, xd + 0.0 * x, xdd
    return f


def diff_drive() -> Motion:
    """A planar robot driving forward along x = 5 + 0.5t + 0.3 sin 0.8t, y = −3 + 1.5 sin 0.4t,
    heading ψ = atan2(ẏ, ẋ) (no side slip); its IMU 0.2 m ahead, 0.1 m up, axes = S'."""
    path = _sines(np.array([[0.3, 0.0], [1.5, 0.0], [0.0, 0.0]]),
                  np.array([[0.8, 1.0], [0.4, 1.0], [1.0, 1.0]]), np.zeros((3, 2)),
                  np.array([0.5, 0.0, 0.0]), np.array([5.0, -3.0, 0.0]))

    def third(t: np.ndarray) -> np.ndarray:
        return np.c_[-0.3 * 0.8 ** 3 * np.cos(0.8 * t), -1.5 * 0.4 ** 3 * np.cos(0.4 * t)]

    def angles(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        _, v, a = path(t)
        j = third(t)
        s = v[:, 0] ** 2 + v[:, 1] ** 2
        num = v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]
        num_d = v[:, 0] * j[:, 1] - v[:, 1] * j[:, 0]
        s_d = 2.0 * (v[:, 0] * a[:, 0] + v[:, 1] * a[:, 1])
        psi = np.arctan2(v[:, 1], v[:, 0])
        z = np.zeros_like(t)
        return (np.c_[z, z, psi], np.c_[z, z, num / s],
                np.c_[z, z, (num_d * s - num * s_d) / s ** 2])
    return Motion("diff-drive", path, angles, np.array([0.2, 0.0, 0.1]), Rotation.identity())


def turntable_cart() -> Motion:
    """A cart oscillating along x (0.8 sin 0.6t) carrying a turntable (ψ = 2t + 0.5 sin 1.3t)
    0.4 m up; the IMU 0.3 m off the axis, its axes turned 90° about z and 180° about x."""
    cart = _sines(np.array([[0.8, 0.0], [0.0, 0.0], [0.0, 0.0]]),
                  np.array([[0.6, 1.0], [1.0, 1.0], [1.0, 1.0]]), np.zeros((3, 2)),
                  np.zeros(3), np.array([0.0, 0.0, 0.4]))
    ang = _sines(np.array([[0.0, 0.0], [0.0, 0.0], [0.5, 0.0]]),
                 np.array([[1.0, 1.0], [1.0, 1.0], [1.3, 1.0]]), np.zeros((3, 2)),
                 np.array([0.0, 0.0, 2.0]), np.zeros(3))
    return Motion("turntable-cart", cart, ang, np.array([0.3, 0.05, 0.02]),
                  Rotation.from_euler("zx", [90.0, 180.0], degrees=True))


def flying_camera() -> Motion:
    """A camera platform flying a 3D path, rolling, pitching and yawing (Special Case #2);
    the IMU 5 cm from O' with tilted axes."""
    path = _sines(np.array([[2.0, 0.3], [2.0, 0.2], [0.5, 0.1]]),
                  np.array([[0.5, 1.7], [0.7, 2.1], [0.3, 1.1]]),
                  np.array([[1.5708, 0.0], [0.0, 0.5], [0.0, 1.0]]),
                  np.zeros(3), np.array([0.0, 0.0, 3.0]))
    ang = _sines(np.array([[0.3, 0.1], [0.25, 0.05], [1.0, 0.2]]),
                 np.array([[0.9, 2.3], [0.7, 1.9], [0.4, 1.5]]),
                 np.array([[0.0, 0.3], [0.4, 0.0], [0.0, 0.7]]),
                 np.array([0.0, 0.0, 0.3]), np.zeros(3))
    return Motion("flying-camera", path, ang, np.array([0.05, -0.03, 0.02]),
                  Rotation.from_euler("xyz", [10.0, -20.0, 5.0], degrees=True))


MOTIONS = {"diff-drive": diff_drive, "turntable-cart": turntable_cart,
           "flying-camera": flying_camera}


@dataclass(frozen=True)
class Sampling:
    """Rates, durations, noise levels and the mistakes a log may carry.

    ``mistakes``: "twist_parent" (twist.linear in S components), "b_Sp" (∂S' b for ∂S b),
    "twist_angular_sign", "no_lever" (accelerometer at O'), "gravity_out" (a, no gravity),
    "gravity_sign" (a + g), "gyro_sign"; ``imu_offset`` (s): IMU stamps late by it.
    """

    duration: float = 20.0
    pose_rate: float = 100.0
    imu_rate: float = 400.0
    pos_noise: float = 1e-3  # m
    att_noise: float = 1e-3  # rad
    twist_noise: float = 0.005  # relative to the rms signal
    gyro_noise: float = 0.003  # rad/s
    accel_noise: float = 0.02  # m/s²
    gyro_bias: tuple[float, float, float] = (0.01, -0.02, 0.005)
    imu_offset: float = 0.0
    mistakes: frozenset[str] = frozenset()
    seed: int = 0
    t0_ns: int = 1_700_000_000_123_456_789


def _stamps(t0_ns: int, rate: float, duration: float) -> np.ndarray:
    n = int(duration * rate)
    return t0_ns + np.round(np.arange(n) * 1e9 / rate).astype(np.int64)


def foreign_log(motion: Motion, s: Sampling = Sampling(), *, imu: bool = True,
                twist: bool = True, static: bool = True) -> ForeignLog:
    """Sample ``motion`` into a ForeignLog as a ROS 2 log would hold it: /odom (Odometry:
    pose of base_link in odom, twist in base_link axes, REP 105), /imu (sensor_msgs/Imu in
    imu_link, REP 145), /tf_static base_link -> imu_link."""
    rng = np.random.default_rng(s.seed)
    tp_ns = _stamps(s.t0_ns, s.pose_rate, s.duration)
    tp = (tp_ns - s.t0_ns) * 1e-9
    tr = motion.truth(tp)
    pos = tr["b"] + s.pos_noise * rng.standard_normal(tr["b"].shape)
    M = Rotation.from_quat(tr["quat"]) * Rotation.from_rotvec(
        s.att_noise * rng.standard_normal(tr["b"].shape))
    pose = PoseStream("/odom pose.pose", "odom", "base_link", tp_ns, pos, M.as_quat())
    twists: tuple[TwistStream, ...] = ()
    if twist:
        Mt = Rotation.from_quat(tr["quat"])
        lin = tr["b_Sp"] if "b_Sp" in s.mistakes else tr["b_S"]
        lin = lin if "twist_parent" in s.mistakes else Mt.inv().apply(lin)
        ang = Mt.inv().apply(tr["omega"]) * (-1.0 if "twist_angular_sign" in s.mistakes else 1)
        lin = lin + s.twist_noise * np.sqrt(np.mean(lin ** 2)) * rng.standard_normal(lin.shape)
        ang = ang + s.twist_noise * np.sqrt(np.mean(ang ** 2)) * rng.standard_normal(ang.shape)
        twists = (TwistStream("/odom twist.twist", "odom", "base_link", "base_link", tp_ns,
                              lin, ang, "/odom twist.twist.linear",
                              "/odom twist.twist.angular"),)
    imus: tuple[ImuStream, ...] = ()
    statics: tuple[StaticTransform, ...] = ()
    topics = [("/odom", "nav_msgs/msg/Odometry")]
    if imu:
        ti_ns = _stamps(s.t0_ns, s.imu_rate, s.duration)
        ti_true = (ti_ns - s.t0_ns) * 1e-9
        ti_ns = ti_ns + int(round(s.imu_offset * 1e9))
        ti = motion.truth(ti_true)
        gyro = ti["gyro"] * (-1.0 if "gyro_sign" in s.mistakes else 1.0) + np.asarray(
            s.gyro_bias) + s.gyro_noise * rng.standard_normal(ti["gyro"].shape)
        imu_rot = (Rotation.from_matrix(ti["M"]) * motion.imu_axes).inv()
        if "no_lever" in s.mistakes:
            f = imu_rot.apply(ti["a_O"] - G)
        elif "gravity_out" in s.mistakes:
            f = imu_rot.apply(ti["a_SS"])
        elif "gravity_sign" in s.mistakes:
            f = imu_rot.apply(ti["a_SS"] + G)
        else:
            f = ti["f"]
        f = f + s.accel_noise * rng.standard_normal(f.shape)
        imus = (ImuStream("/imu", "imu_link", ti_ns, gyro, f, "/imu angular_velocity",
                          "/imu linear_acceleration"),)
        topics.append(("/imu", "sensor_msgs/msg/Imu"))
        if static:
            statics = (StaticTransform("/tf_static base_link->imu_link", "base_link",
                                       "imu_link", motion.lever_arm.copy(),
                                       motion.imu_axes.as_quat()),)
            topics.append(("/tf_static", "tf2_msgs/msg/TFMessage"))
    return ForeignLog("<simulated " + motion.name + ">", "ros2-mcap", tuple(topics),
                      poses=(pose,), twists=twists, imus=imus, tf_static=statics)
