"""Realistic robot logs with one planted mistake each, written by independent writers.

None of this uses rotframes code: the truth is in closed form, the logs are written by
``mcap_ros2`` (ROS 2 MCAP), rosbags (ROS 1 bag, rosbag2 .db3), pyulog's writer (PX4 ULog),
foxglove schemas + mcap_protobuf (Foxglove MCAP) and plain text (EuRoC, TUM), and read back by the
code under test (the calibration: benchmarks/calibration.py, tests/replay/foreign/
test_calibration.py).

Kinds of log:

- ``ros2`` / ``ros1``: a warehouse robot (unicycle: body velocity v(t), yaw rate ω(t) in closed
  form).  ``/odom`` (nav_msgs/Odometry) at 50 Hz (``ros2``) or 20 Hz (``ros1``): its twist is
  the true body twist plus 0.5 % white noise, its pose is *integrated from that twist*
  (forward Euler, as a diff-drive controller does: it lags the twist by half a step and drifts
  from the truth).  ``/imu`` (sensor_msgs/Imu) at 200 Hz measures the *true* motion at its
  mount (lever arm (0.12, −0.05, 0.25) m, axes turned by roll 180°, yaw 90°), with white noise
  (gyro 0.003 rad/s, accelerometer 0.03 m/s²), bias (gyro (0.004, −0.006, 0.01) rad/s,
  accelerometer (0.08, −0.05, 0.12) m/s²) and ±0.2 ms stamp jitter; ``/tf_static`` carries the
  mount.
- ``euroc``: a flying platform (3D sines), Vicon-like ground truth at 200 Hz (1 mm and 2 mrad
  white noise) with its velocity v_RS_R (0.01 m/s noise), an IMU at 200 Hz in the body frame
  with the same noise and bias, as ``mav0/state_groundtruth_estimate0/data.csv`` and
  ``mav0/imu0/data.csv``.

Mistakes (``Plant``): ``scale`` (twist.linear / v_RS_R × size, or the gyro's with
``stream="gyro"``), ``lever arm`` (the IMU ``size`` m along x from base_link, /tf_static says 0),
``time offset`` (IMU stamps late by ``size`` s), ``imu rotation`` (the IMU turned by ``size``°
about z (90) or x (180) more than /tf_static says; ``stream="nostatic"``: no /tf_static at all),
``basis`` (twist.linear in the parent frame), ``sign`` (the gyro's), ``gravity missing``,
``gravity sign``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from tests.formats.writers import (
    imu_msgs,
    odometry_msgs,
    tf_msgs,
    transform_stamped_msgs,
    write_euroc_groundtruth,
    write_euroc_imu,
    write_ros1_bag,
    write_ros2_mcap,
    write_rosbag2,
)

G0 = 9.80665
T0_NS = 1_650_000_000_000_000_000
IMU_RATE = 200.0
GYRO_NOISE, ACCEL_NOISE = 0.003, 0.03
GYRO_BIAS = np.array([0.004, -0.006, 0.01])
ACCEL_BIAS = np.array([0.08, -0.05, 0.12])
TWIST_NOISE = 0.005
JITTER_NS = 200_000
MOUNT_ARM = np.array([0.12, -0.05, 0.25])
MOUNT_ROT = Rotation.from_euler("xyz", [180.0, 0.0, 90.0], degrees=True)  # IMU -> base_link


@dataclass(frozen=True)
class Plant:
    """One planted mistake: ``kind`` (the cause it should be named), ``size``, ``stream``."""

    kind: str = "clean"
    size: float = 0.0
    stream: str = ""

    @property
    def label(self) -> str:
        if self.kind == "clean":
            return "clean"
        size = f" {self.size:g}" if self.size else ""
        unit = {"lever arm": " m", "time offset": " s", "imu rotation": "°"}.get(self.kind, "")
        return f"{self.kind}{size}{unit if self.size else ''}" + (
            f" ({self.stream})" if self.stream else "")


# -- the warehouse robot: a unicycle with closed-form body twist -------------------------------
def _robot(t: np.ndarray) -> dict[str, np.ndarray]:
    """v, v̇, ω, ω̇ (each (N,)) of the unicycle at times t."""
    v = 0.9 + 0.5 * np.sin(0.45 * t) + 0.15 * np.sin(1.7 * t)
    vd = 0.5 * 0.45 * np.cos(0.45 * t) + 0.15 * 1.7 * np.cos(1.7 * t)
    w = 0.7 * np.sin(0.6 * t + 0.3) + 0.35 * np.sin(2.1 * t)
    wd = 0.7 * 0.6 * np.cos(0.6 * t + 0.3) + 0.35 * 2.1 * np.cos(2.1 * t)
    return {"v": v, "vd": vd, "w": w, "wd": wd}


def _yaw(t: np.ndarray) -> np.ndarray:
    """ψ(t) = ∫ω dt in closed form (ψ(0) = 0)."""
    return (-0.7 / 0.6 * (np.cos(0.6 * t + 0.3) - np.cos(0.3))
            - 0.35 / 2.1 * (np.cos(2.1 * t) - 1.0))


def _imu_truth(t: np.ndarray, arm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ω' and f' = a − g at the point ``arm`` (base_link components), base_link axes.

    Planar motion: a' = (v̇, v ω, 0) at the origin; at r': + ω̇ e_z × r' + ω e_z × (ω e_z × r')
    (7.6a); −g' = (0, 0, +g0).
    """
    k = _robot(t)
    z = np.zeros_like(t)
    w = np.c_[z, z, k["w"]]
    wd = np.c_[z, z, k["wd"]]
    a0 = np.c_[k["vd"], k["v"] * k["w"], z]
    r = np.broadcast_to(arm, w.shape)
    a = a0 + np.cross(wd, r) + np.cross(w, np.cross(w, r))
    return w, a + np.array([0.0, 0.0, G0])


def _stamps(rate: float, duration: float, rng: np.random.Generator, jitter: int = 0
            ) -> np.ndarray:
    n = int(duration * rate)
    t = T0_NS + np.round(np.arange(n) * 1e9 / rate).astype(np.int64)
    if jitter:
        t = t + rng.integers(-jitter, jitter + 1, n)
    return t


def robot_log(path: Path, plant: Plant, *, odom_rate: float = 50.0, writer: str = "ros2",
              duration: float = 40.0, seed: int = 0) -> Path:
    """Write a warehouse robot's /odom, /imu and /tf_static with ``plant`` (module notes)."""
    rng = np.random.default_rng(seed)
    to = _stamps(odom_rate, duration, rng)
    t = (to - T0_NS) * 1e-9
    k = _robot(t)
    v = k["v"] * (1.0 + TWIST_NOISE * rng.standard_normal(t.shape))
    w = k["w"] + TWIST_NOISE * np.sqrt(np.mean(k["w"] ** 2)) * rng.standard_normal(t.shape)
    # the pose integrated from the (noisy) twist, forward Euler
    h = np.diff(t)
    yaw = np.concatenate([[0.0], np.cumsum(w[:-1] * h)])
    x = np.concatenate([[0.0], np.cumsum(v[:-1] * np.cos(yaw[:-1]) * h)])
    y = np.concatenate([[0.0], np.cumsum(v[:-1] * np.sin(yaw[:-1]) * h)])
    z = np.zeros_like(t)
    pos = np.c_[x + 2.0, y - 1.0, z]
    quat = Rotation.from_euler("z", yaw[:, None]).as_quat()
    lin = np.c_[v, z, z]
    ang = np.c_[z, z, w]
    if plant.kind == "scale" and plant.stream != "gyro":
        lin = lin * plant.size
    if plant.kind == "basis":
        lin = Rotation.from_euler("z", yaw[:, None]).apply(lin)  # odom axes for base_link's
    # the IMU
    ti = _stamps(IMU_RATE, duration, rng, JITTER_NS)
    t_true = (ti - T0_NS) * 1e-9
    arm_true = MOUNT_ARM.copy()
    arm_said = MOUNT_ARM.copy()
    rot_true = MOUNT_ROT
    if plant.kind == "lever arm":
        arm_true = np.array([plant.size, 0.0, 0.0])
        arm_said = np.zeros(3)
    if plant.kind == "imu rotation":
        axis = "z" if plant.size == 90 else "x"
        rot_true = MOUNT_ROT * Rotation.from_euler(axis, plant.size, degrees=True)
    if plant.kind == "time offset":
        ti = ti + int(round(plant.size * 1e9))
    wb, fb = _imu_truth(t_true, arm_true)
    if plant.kind == "gravity missing":
        fb = fb - np.array([0.0, 0.0, G0])
    if plant.kind == "gravity sign":
        fb = fb - np.array([0.0, 0.0, 2 * G0])
    gyro = rot_true.inv().apply(wb)
    acc = rot_true.inv().apply(fb)
    if plant.kind == "sign":
        gyro = -gyro
    if plant.kind == "scale" and plant.stream == "gyro":
        gyro = gyro * plant.size
    gyro = gyro + GYRO_BIAS + GYRO_NOISE * rng.standard_normal(gyro.shape)
    acc = acc + ACCEL_BIAS + ACCEL_NOISE * rng.standard_normal(acc.shape)
    topics = {
        "/odom": ("nav_msgs/msg/Odometry", odometry_msgs(to, pos, quat, lin, ang)),
        "/imu": ("sensor_msgs/msg/Imu", imu_msgs(ti, gyro, acc)),
    }
    if not (plant.kind == "imu rotation" and plant.stream == "nostatic"):
        topics["/tf_static"] = ("tf2_msgs/msg/TFMessage", tf_msgs([transform_stamped_msgs(
            to[:1], arm_said[None], MOUNT_ROT.as_quat()[None], "base_link", "imu_link")]))
    if writer == "ros1":
        return write_ros1_bag(path, topics)
    if writer == "rosbag2":
        return write_rosbag2(path, topics, "sqlite3")
    return write_ros2_mcap(path, topics)


# -- the flying platform (EuRoC-like) -----------------------------------------------------------
def _sines(t: np.ndarray, amp: np.ndarray, freq: np.ndarray, phase: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    arg = freq * t[:, None] + phase
    return amp * np.sin(arg), amp * freq * np.cos(arg), -amp * freq ** 2 * np.sin(arg)


def _flight(t: np.ndarray) -> dict[str, np.ndarray]:
    """b, ḃ, b̈ (S components) and R(t) (body -> world), ω, ω̇ (world components) in closed form.

    Attitude z-y-x angles (ψ, θ, φ) as sines; ω = ψ̇ e_z + θ̇ Rz e_y + φ̇ Rz Ry e_x.
    """
    amp = np.array([1.5, 1.2, 0.4])
    fr = np.array([0.5, 0.7, 0.9])
    ph = np.array([0.0, 1.0, 0.5])
    b, bd, bdd = _sines(t, amp, fr, ph)
    b = b + np.array([0.0, 0.0, 1.5])
    a_amp = np.array([0.25, 0.2, 0.8])  # φ, θ, ψ
    a_fr = np.array([1.1, 0.8, 0.35])
    a_ph = np.array([0.0, 0.4, 0.2])
    an, ad, add = _sines(t, a_amp, a_fr, a_ph)
    phi, th, psi = an.T
    ez = np.broadcast_to([0.0, 0.0, 1.0], b.shape)
    ey = Rotation.from_euler("z", psi[:, None]).apply([0.0, 1.0, 0.0])
    ex = Rotation.from_euler("ZY", np.c_[psi, th]).apply([1.0, 0.0, 0.0])
    w_zy = ad[:, 2:3] * ez + ad[:, 1:2] * ey
    w = w_zy + ad[:, 0:1] * ex
    wd = (add[:, 2:3] * ez + add[:, 1:2] * ey + (ad[:, 1] * ad[:, 2])[:, None] * np.cross(ez, ey)
          + add[:, 0:1] * ex + ad[:, 0:1] * np.cross(w_zy, ex))
    M = Rotation.from_euler("ZYX", np.c_[psi, th, phi])
    return {"b": b, "bd": bd, "bdd": bdd, "M": M, "w": w, "wd": wd}


def euroc_log(root: Path, plant: Plant, *, duration: float = 40.0, seed: int = 0) -> Path:
    """Write a EuRoC ``mav0`` folder under ``root`` with ``plant``; returns the mav0 folder."""
    rng = np.random.default_rng(seed)
    tg = _stamps(200.0, duration, rng)
    tr = _flight((tg - T0_NS) * 1e-9)
    pos = tr["b"] + 1e-3 * rng.standard_normal(tr["b"].shape)
    M = tr["M"] * Rotation.from_rotvec(2e-3 * rng.standard_normal(tr["b"].shape))
    vel = tr["bd"] + 0.01 * rng.standard_normal(tr["b"].shape)
    if plant.kind == "scale" and plant.stream != "gyro":
        vel = vel * plant.size
    if plant.kind == "basis":
        vel = tr["M"].inv().apply(tr["bd"]) + 0.01 * rng.standard_normal(tr["b"].shape)
    ti = _stamps(IMU_RATE, duration, rng, JITTER_NS)
    ft = _flight((ti - T0_NS) * 1e-9)
    g = np.array([0.0, 0.0, -G0])
    acc_w = ft["bdd"] - g
    if plant.kind == "gravity missing":
        acc_w = ft["bdd"]
    if plant.kind == "gravity sign":
        acc_w = ft["bdd"] + g
    rot = ft["M"]
    if plant.kind == "imu rotation":
        rot = rot * Rotation.from_euler("z" if plant.size == 90 else "x", plant.size,
                                        degrees=True)
    gyro = rot.inv().apply(ft["w"])
    acc = rot.inv().apply(acc_w)
    if plant.kind == "time offset":
        ti = ti + int(round(plant.size * 1e9))
    if plant.kind == "sign":
        gyro = -gyro
    if plant.kind == "scale" and plant.stream == "gyro":
        gyro = gyro * plant.size
    gyro = gyro + GYRO_BIAS + GYRO_NOISE * rng.standard_normal(gyro.shape)
    acc = acc + ACCEL_BIAS + ACCEL_NOISE * rng.standard_normal(acc.shape)
    mav0 = root / "mav0"
    (mav0 / "state_groundtruth_estimate0").mkdir(parents=True, exist_ok=True)
    (mav0 / "imu0").mkdir(parents=True, exist_ok=True)
    n = tg.shape[0]
    write_euroc_groundtruth(mav0 / "state_groundtruth_estimate0" / "data.csv", tg, pos,
                            M.as_quat(), vel, np.tile(GYRO_BIAS, (n, 1)),
                            np.tile(ACCEL_BIAS, (n, 1)))
    write_euroc_imu(mav0 / "imu0" / "data.csv", ti, gyro, acc)
    return mav0


#: the mount /tf_static carries in a robot log, and the true one for a plant
def true_mount(plant: Plant) -> Rotation:
    """IMU -> base_link rotation the robot's IMU truly has under ``plant``."""
    if plant.kind == "imu rotation":
        axis = "z" if plant.size == 90 else "x"
        return MOUNT_ROT * Rotation.from_euler(axis, plant.size, degrees=True)
    return MOUNT_ROT


#: the planted mistakes of the calibration, per kind of log
PLANTS: dict[str, list[Plant]] = {
    "robot": [Plant(), Plant("scale", 1.05), Plant("scale", 1.1), Plant("scale", 1.1, "gyro"),
              Plant("lever arm", 0.2), Plant("lever arm", 3.0), Plant("time offset", 0.005),
              Plant("time offset", 0.030), Plant("imu rotation", 90), Plant("imu rotation", 180),
              Plant("imu rotation", 90, "nostatic"), Plant("basis"), Plant("sign"),
              Plant("gravity missing"), Plant("gravity sign")],
    "euroc": [Plant(), Plant("scale", 1.05), Plant("scale", 1.1), Plant("scale", 1.1, "gyro"),
              Plant("time offset", 0.005), Plant("time offset", 0.030),
              Plant("imu rotation", 90), Plant("imu rotation", 180), Plant("basis"),
              Plant("sign"), Plant("gravity missing"), Plant("gravity sign")],
    "px4": [Plant(), Plant("scale", 1.1), Plant("scale", 1.1, "gyro"),
            Plant("time offset", 0.030), Plant("sign"), Plant("gravity sign"),
            Plant("basis", 0.0, "FRD/FLU"), Plant("basis", 0.0, "NED/ENU")],
    "none": [Plant()],
}

#: the stream whose line should name a plant's cause (the others should pass)
def target_streams(plant: Plant, kind: str) -> set[str]:
    """The line sources (their endings) on which ``plant`` shows."""
    if kind == "px4":
        vel, gyros = {"vx vy vz (timestamp_sample)"}, {"gyro_rad", "xyz"}
        return {"clean": set(), "scale": gyros if plant.stream == "gyro" else vel,
                "basis": gyros if plant.stream == "FRD/FLU" else vel,
                "time offset": gyros | {"accelerometer_m_s2"}, "sign": gyros,
                "gravity sign": {"accelerometer_m_s2"}}[plant.kind]
    lin = "v_RS_R_z" if kind == "euroc" else "twist.twist.linear"
    return {
        "clean": set(),
        "scale": {"angular_velocity" if kind != "euroc" else "w_RS_S_z"}
        if plant.stream == "gyro" else {lin},
        "basis": {lin},
        "lever arm": {"linear_acceleration"},
        "time offset": {"angular_velocity", "linear_acceleration"} if kind != "euroc"
        else {"w_RS_S_z", "a_RS_S_z"},
        "imu rotation": {"angular_velocity", "linear_acceleration"} if kind != "euroc"
        else {"w_RS_S_z", "a_RS_S_z"},
        "sign": {"angular_velocity" if kind != "euroc" else "w_RS_S_z"},
        "gravity missing": {"linear_acceleration" if kind != "euroc" else "a_RS_S_z"},
        "gravity sign": {"linear_acceleration" if kind != "euroc" else "a_RS_S_z"},
    }[plant.kind]


# -- the same robot in rosbag2 (.db3), a PX4 flight (ULog), pose-only logs --------------------
def rosbag2_log(path: Path, plant: Plant, *, duration: float = 40.0, seed: int = 0) -> Path:
    """The robot log of :func:`robot_log` (odometry 50 Hz) as a rosbag2 folder, sqlite3
    storage, written by rosbags' rosbag2 writer."""
    return robot_log(path, plant, odom_rate=50.0, writer="rosbag2", duration=duration,
                     seed=seed)


def px4_log(path: Path, plant: Plant, *, duration: float = 40.0, seed: int = 0) -> Path:
    """A PX4 ULog of the known flight of tests/formats/ulog_writer.py (pyulog's writer) with
    ``plant``.

    Position 50 Hz, attitude 100 Hz, IMU 250 Hz (sensor_combined, vehicle_angular_velocity),
    float32 with noise.  Mistakes: ``scale`` (vx, vy, vz × size, or both gyros' with
    ``stream="gyro"``), ``time offset`` (both IMU topics' stamps late by ``size`` s), ``sign``
    (both gyros'), ``gravity sign`` (ROS's z-up gravity, a + g), ``basis`` with
    ``stream="FRD/FLU"`` (both gyros in FLU axes) or ``"NED/ENU"`` (vx, vy, vz in ENU).
    """
    from tests.formats.ulog_writer import px4_topics, write_ulog

    kw: dict[str, object] = {}
    if plant.kind == "sign":
        kw["gyro_axes"] = -np.eye(3)
    if plant.kind == "gravity sign":
        kw["gravity_sign"] = -1.0
    if plant.kind == "basis":
        kw["gyro_axes" if plant.stream == "FRD/FLU" else "vel_axes"] = (
            np.diag([1.0, -1.0, -1.0]) if plant.stream == "FRD/FLU"
            else np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]))
    topics = px4_topics(seconds=duration, seed=seed, **kw)  # type: ignore[arg-type]
    lp = topics[("vehicle_local_position", 0)]
    av = topics[("vehicle_angular_velocity", 0)]
    sc = topics[("sensor_combined", 0)]
    if plant.kind == "scale" and plant.stream != "gyro":
        for c in ("vx", "vy", "vz"):
            lp[c] = (lp[c] * plant.size).astype(np.float32)
    if plant.kind == "scale" and plant.stream == "gyro":
        av["xyz"] = (av["xyz"] * plant.size).astype(np.float32)
        sc["gyro_rad"] = (sc["gyro_rad"] * plant.size).astype(np.float32)
    if plant.kind == "time offset":
        late = np.uint64(round(plant.size * 1e6))
        for cols, key in ((av, "timestamp"), (av, "timestamp_sample"), (sc, "timestamp")):
            cols[key] = cols[key] + late
    return write_ulog(path, topics)


def pose_only_log(path: Path, fmt: str, *, duration: float = 40.0, seed: int = 0) -> Path:
    """The robot's pose alone at 50 Hz: a Foxglove PoseInFrame MCAP (foxglove schemas +
    mcap_protobuf's writer, ``fmt="foxglove"``) or a TUM file (plain text, ``fmt="tum"``)."""
    from tests.formats.writers import pose_in_frame_msgs, write_foxglove_mcap, write_tum

    rng = np.random.default_rng(seed)
    to = _stamps(50.0, duration, rng)
    t = (to - T0_NS) * 1e-9
    k = _robot(t)
    yaw = _yaw(t)
    h = np.diff(t, prepend=t[0])
    pos = np.c_[np.cumsum(k["v"] * np.cos(yaw) * h), np.cumsum(k["v"] * np.sin(yaw) * h),
                np.zeros_like(t)] + 1e-3 * rng.standard_normal((t.size, 3))
    quat = Rotation.from_euler("z", yaw[:, None]).as_quat()
    if fmt == "tum":
        return write_tum(path, to, pos, quat)
    return write_foxglove_mcap(path, {"/pose": ("foxglove.PoseInFrame",
                                                pose_in_frame_msgs(to, pos, quat, "odom"))})
