"""Transform chains: /tf + /tf_static composed against closed forms (edges chosen so that
linear interpolation and slerp are exact), walked either way; bad chains."""

from __future__ import annotations

import numpy as np
import pytest

from rotframes.errors import FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.tf import known_frames, pose_between, static_between
from tests.formats import writers as wr
from tests.formats.ros.test_ros2_mcap import TF


def quat_to_matrix(q):
    """(n, 4) xyzw → (n, 3, 3), the textbook formula (independent of scipy)."""
    x, y, z, w = (q / np.linalg.norm(q, axis=-1, keepdims=True)).T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def rz(a):
    c, s = np.cos(a), np.sin(a)
    z, o = np.zeros_like(a), np.ones_like(a)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1),
                     np.stack([z, z, o], -1)], -2)


T0 = 1_600_000_000_000_000_000


def map_odom(t_ns):
    """map→odom: rotation about z by an angle linear in t, translation linear in t."""
    t = (t_ns - T0) * 1e-9
    a = 0.2 + 0.05 * t
    q = np.stack([0 * t, 0 * t, np.sin(a / 2), np.cos(a / 2)], 1)
    p = np.stack([1 + 0.1 * t, -2 + 0.3 * t, 0.5 + 0 * t], 1)
    return p, q, rz(a)


Q_IMU = np.array([0.1, -0.2, 0.3, 0.9]) / np.linalg.norm([0.1, -0.2, 0.3, 0.9])
P_IMU = np.array([0.2, 0.0, 0.15])
Q_CAM = np.array([0.0, 0.7071067811865476, 0.0, 0.7071067811865476])
P_CAM = np.array([0.3, 0.05, 0.4])


def _log(tmp_path, motion):
    slow = T0 + np.arange(0, 41) * 100_000_000  # 10 Hz, 0..4 s
    fast = motion(300, 50.0, t0_ns=T0 - 500_000_000)  # 50 Hz, -0.5..5.5 s
    p1, q1, _ = map_odom(slow)
    msgs = [(int(t), wr.transform_stamped_msgs(np.array([t]), p1[k:k + 1], q1[k:k + 1],
                                               "map", "odom")[0])
            for k, t in enumerate(slow)]
    msgs += [(int(t), wr.transform_stamped_msgs(np.array([t]), fast.position[k:k + 1],
                                                fast.quat[k:k + 1], "odom", "base_link")[0])
             for k, t in enumerate(fast.t_ns)]
    msgs.sort(key=lambda r: r[0])
    static = (wr.transform_stamped_msgs(np.array([T0]), P_IMU[None], Q_IMU[None], "base_link",
                                        "imu")
              + wr.transform_stamped_msgs(np.array([T0]), P_CAM[None], Q_CAM[None], "base_link",
                                          "camera"))
    path = wr.write_ros2_mcap(tmp_path / "tf.mcap", {
        "/tf": (TF, wr.tf_msgs([[m] for _t, m in msgs])), "/tf_static": (TF, wr.tf_msgs([static]))})
    return read_foreign(path), fast


def test_chain_against_closed_form(tmp_path, motion):
    log, fast = _log(tmp_path, motion)
    assert known_frames(log) == ["base_link", "camera", "imu", "map", "odom"]
    pose = pose_between(log, "map", "imu")
    inside = (fast.t_ns >= T0) & (fast.t_ns <= T0 + 4_000_000_000)
    assert np.array_equal(pose.t_ns, fast.t_ns[inside])  # base = the 50 Hz edge, no extrapolation
    p1, _q1, r1 = map_odom(pose.t_ns)
    r2 = quat_to_matrix(fast.quat[inside])
    r3 = quat_to_matrix(Q_IMU[None])[0]
    want_r = r1 @ r2 @ r3
    want_p = p1 + np.einsum("nij,nj->ni", r1, fast.position[inside] + np.einsum(
        "nij,j->ni", r2, P_IMU))
    assert np.allclose(quat_to_matrix(pose.quat_xyzw), want_r, atol=1e-12, rtol=0)
    assert np.allclose(pose.position, want_p, atol=1e-12, rtol=0)
    # the other way round: the inverse transform
    back = pose_between(log, "imu", "map")
    assert np.array_equal(back.t_ns, pose.t_ns)
    assert np.allclose(quat_to_matrix(back.quat_xyzw), np.swapaxes(want_r, 1, 2), atol=1e-12)
    assert np.allclose(back.position, -np.einsum("nji,nj->ni", want_r, want_p), atol=1e-11)
    # sideways through base_link: camera -> imu is static
    st = static_between(log, "camera", "imu")
    rc = quat_to_matrix(Q_CAM[None])[0]
    assert np.allclose(quat_to_matrix(st.quat_xyzw[None])[0], rc.T @ r3, atol=1e-14)
    assert np.allclose(st.translation, rc.T @ (P_IMU - P_CAM), atol=1e-14)
    # one dynamic edge walked forwards: that edge's own values
    direct = pose_between(log, "odom", "base_link")
    assert np.array_equal(direct.position, fast.position)
    assert np.array_equal(direct.quat_xyzw, fast.quat)


def test_bad_chains(tmp_path, motion):
    log, _fast = _log(tmp_path, motion)
    with pytest.raises(FileFormatError, match="frames known: base_link, camera, imu, map, "
                                              "odom") as err:
        pose_between(log, "map", "laser")
    assert "'laser' not in any transform" in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(FileFormatError, match="tf_static transforms only"):
        pose_between(log, "camera", "imu")
    with pytest.raises(FileFormatError, match="dynamic transform"):
        static_between(log, "map", "imu")
    # an IMU with no /tf_static placing it
    m = motion(20)
    bare = read_foreign(wr.write_ros2_mcap(tmp_path / "bare.mcap", {"/tf": (TF, wr.tf_msgs(
        [[x] for x in wr.transform_stamped_msgs(m.t_ns, m.position, m.quat, "odom",
                                                "base_link")]))}))
    with pytest.raises(FileFormatError, match="'imu_link' not in any transform"):
        pose_between(bare, "odom", "imu_link")
