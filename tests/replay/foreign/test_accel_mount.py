"""The accelerometer's lines and the IMU's mount, each rule held to an independent computation.

- a lever arm left out of /tf_static: the accelerometer's residual is the closed-form
  lever-arm specific force ω̇×r' + ω×(ω×r') (numpy, from the motion's own derivatives), and
  the line fails ``lever arm`` with the r' the data fit;
- an IMU whose frame is the body's own (EuRoC's S), its axes turned 90°: both lines fail
  ``imu rotation`` with the angle of the planted rotation, never "publish it in /tf_static";
- a gyro whose claimed reading fails on another cause (its sign) lends its accelerometer no
  time offset (its offset is the wrong reading's);
- no /tf_static, the IMU turned 90° about x and its gyro's sign flipped (a ROS 1 bag by
  rosbags): the accelerometer's mount from its own data is the planted rotation, and its line
  fails ``imu rotation`` with it (a mount fitted to both vectors is turned by the flipped gyro);
- decide() by hand: a pinned mount reading that fits decisively better (χ² drop > 25) fails
  a stream whose claimed reading fits; one within that drop passes.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.formats.read import read_foreign
from rotframes.formats.streams import StaticTransform
from rotframes.replay.foreign.judge import Cand, decide
from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import MeasuredResult, measured_report
from rotframes.replay.foreign.readings import Reading
from tests.formats.writers import imu_msgs, odometry_msgs, write_ros1_bag

from .motions import MOTIONS, Sampling, foreign_log
from .realistic import T0_NS, _imu_truth, _robot


def _lines(log) -> dict[str, MeasuredResult]:  # noqa: ANN001
    rep = measured_report(map_log(log))
    return {r.source.split()[-1]: r for r in rep.results if isinstance(r, MeasuredResult)}


def test_lever_arm_left_out_is_the_closed_form_specific_force() -> None:
    """The IMU at r' = (0.6, −0.25, 0.1) m on the turntable, /tf_static saying r' = 0: the
    claimed reading's residual is |ω̇×r' + ω×(ω×r')| (numpy, the motion's closed forms) to
    within the windows' averaging, and the line fails ``lever arm`` with the data's r'."""
    arm = np.array([0.6, -0.25, 0.1])
    motion = dataclasses.replace(MOTIONS["turntable-cart"](), lever_arm=arm)
    log = foreign_log(motion, Sampling(seed=3))
    st = log.tf_static[0]
    log = dataclasses.replace(log, tf_static=(StaticTransform(
        st.source, st.parent, st.child, np.zeros(3), st.quat_xyzw),))
    acc = _lines(log)["linear_acceleration"]
    assert acc.status == "fail" and acc.cause == "lever arm", acc.detail_verbose
    # the closed form, independently of the code under test
    t = np.linspace(1.0, 19.0, 4000)
    tr = motion.truth(t)
    rp_S = Rotation.from_quat(tr["quat"]).apply(arm)
    w, wd = tr["omega"], tr["omega_dot"]
    lever = np.cross(wd, rp_S) + np.cross(w, np.cross(w, rp_S))
    closed = float(np.sqrt(np.mean(np.sum(lever ** 2, axis=1))))
    assert 0.7 * closed < acc.rms < 1.2 * closed, (acc.rms, closed)
    # the data's lever arm: x, y (r'_z is barely excited by a turntable, ω ∥ z)
    assert np.allclose(acc.lever_arm[:2], arm[:2], atol=0.03), acc.lever_arm


def test_imu_in_the_body_frame_turned_90_is_its_imu_rotation() -> None:
    """An IMU whose frame is base_link itself (no /tf_static to publish) with its axes turned
    90° about x on the flying camera: both lines fail ``imu rotation``, the angle that of the
    planted rotation within 1°, and the line never says to publish a /tf_static."""
    turn = Rotation.from_euler("x", 90, degrees=True)
    motion = dataclasses.replace(MOTIONS["flying-camera"](), lever_arm=np.zeros(3),
                                 imu_axes=turn)
    log = foreign_log(motion, Sampling(seed=4), static=False)
    imu = dataclasses.replace(log.imus[0], frame="base_link")
    lines = _lines(dataclasses.replace(log, imus=(imu,)))
    for key in ("angular_velocity", "linear_acceleration"):
        ln = lines[key]
        assert ln.status == "fail" and ln.cause == "imu rotation", ln.detail_verbose
        assert "tf_static" not in ln.detail
        assert abs(ln.estimates["imu_rotation"]["angle_deg"] - 90.0) < 1.0
        est = Rotation.from_quat(ln.imu_rotation)
        assert np.degrees((est.inv() * turn).magnitude()) < 1.0


def test_gyro_failing_on_its_sign_lends_no_offset() -> None:
    """The gyro's sign flipped: it fails ``sign``; its offset (estimated on the wrong reading)
    is not the accelerometer's, which passes."""
    lines = _lines(foreign_log(MOTIONS["flying-camera"](), Sampling(
        seed=6, mistakes=frozenset({"gyro_sign"}))))
    assert lines["angular_velocity"].cause == "sign", lines["angular_velocity"].line()
    assert lines["linear_acceleration"].status == "pass", lines["linear_acceleration"].line()


def _cand(cause: str, q: float, lr: float = 0.0, sep: float = 100.0) -> Cand:
    r = Reading(cause or "claimed", "a_SS", "Sp", 1.0, True, lambda f: f, cause=cause)
    return Cand(r, np.zeros((1, 3)), np.zeros(3), q=q, sep=sep, lr=lr)


def test_pinned_mount_reading_decisively_better_fails_the_stream() -> None:
    """The claimed reading fits (q 0.6, the tolerance's floor absorbing a lever arm); the
    data's lever arm fits with a χ² drop of 400 (> 25): fail ``lever arm``; a drop of 9 (3σ)
    passes; the turned axes alike fail ``imu rotation``."""
    claimed, grav = _cand("", 0.6, sep=0.0), _cand("gravity missing", 9.0)
    for lr, want in ((400.0, "fail"), (9.0, "pass")):
        lev = _cand("lever arm", 0.3, lr=lr, sep=3.0)  # not told apart beyond the tolerance
        dec = decide([claimed, grav], [lev], None, None, 0.01)
        assert dec.status == want, (lr, dec)
        if want == "fail":
            assert dec.cause == "lever arm" and dec.best is lev
    rot = _cand("imu rotation", 0.2, lr=1e3)
    dec = decide([claimed, grav], [rot], None, None, 0.01)
    assert dec.status == "fail" and dec.cause == "imu rotation"


def _husky_like_bag(path: Path, turn: Rotation, seed: int = 2) -> Path:
    """A planar robot's ROS 1 bag (rosbags' writer): /odom at 20 Hz integrated from its twist,
    /imu (frame imu_link) at 200 Hz with its axes turned by ``turn`` from base_link, no
    /tf_static, and the gyro's sign flipped."""
    rng = np.random.default_rng(seed)
    to = T0_NS + np.arange(800) * 50_000_000
    t = (to - T0_NS) * 1e-9
    k = _robot(t)
    h = np.diff(t)
    yaw = np.concatenate([[0.0], np.cumsum(k["w"][:-1] * h)])
    x = np.concatenate([[0.0], np.cumsum(k["v"][:-1] * np.cos(yaw[:-1]) * h)])
    y = np.concatenate([[0.0], np.cumsum(k["v"][:-1] * np.sin(yaw[:-1]) * h)])
    z = np.zeros_like(t)
    quat = Rotation.from_euler("z", yaw[:, None]).as_quat()
    ti = T0_NS + np.arange(8000) * 5_000_000
    wb, fb = _imu_truth((ti - T0_NS) * 1e-9, np.zeros(3))
    gyro = -turn.inv().apply(wb) + 0.003 * rng.standard_normal(wb.shape)
    acc = turn.inv().apply(fb) + 0.03 * rng.standard_normal(fb.shape)
    return write_ros1_bag(path, {
        "/odom": ("nav_msgs/msg/Odometry", odometry_msgs(
            to, np.c_[x, y, z], quat, np.c_[k["v"], z, z], np.c_[z, z, k["w"]])),
        "/imu": ("sensor_msgs/msg/Imu", imu_msgs(ti, gyro, acc))})


def test_flipped_gyro_leaves_the_accelerometer_its_own_mount(tmp_path: Path) -> None:
    """No /tf_static, the IMU turned 90° about x (gravity along its y) and its gyro's sign
    flipped: a mount fitted to both vectors is turned away by the flipped gyro; the
    accelerometer's own (gravity's direction and the robot's horizontal accelerations) is
    the planted rotation: its line fails ``imu rotation`` at 90° (within 3°)."""
    turn = Rotation.from_euler("x", 90, degrees=True)
    bag = _husky_like_bag(tmp_path / "husky.bag", turn)
    rep = measured_report(map_log(read_foreign(bag)))
    lines = {r.source.split()[-1]: r for r in rep.results if isinstance(r, MeasuredResult)}
    acc = lines["linear_acceleration"]
    assert acc.status == "fail" and acc.cause == "imu rotation", acc.detail_verbose
    assert abs(acc.estimates["imu_rotation"]["angle_deg"] - 90.0) < 3.0, acc.estimates
    est = Rotation.from_quat(acc.imu_rotation)
    assert np.degrees((est.inv() * turn).magnitude()) < 3.0
    assert lines["angular_velocity"].status == "fail", lines["angular_velocity"].detail
