"""TUM trajectories and EuRoC CSV files / mav0 folders written as plain text, read back."""

from __future__ import annotations

import numpy as np
import pytest

from rotframes.errors import FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect
from tests.formats import writers as wr


def test_tum(tmp_path, motion):
    m = motion(250, 30.0)
    path = wr.write_tum(tmp_path / "traj.dat", m.t_ns, m.position, m.quat)
    assert detect(path).kind == "tum"
    log = read_foreign(path)
    (p,) = log.poses
    assert log.format == "tum" and (p.parent, p.child) == ("world", "body")
    assert p.t_ns.dtype == np.int64 and np.array_equal(p.t_ns, m.t_ns)
    assert np.array_equal(p.position, m.position) and np.array_equal(p.quat_xyzw, m.quat)


def test_tum_decimals_and_comments(tmp_path):
    path = tmp_path / "t.txt"
    path.write_text("# ground truth\n#   timestamp tx ty tz qx qy qz qw\n\n"
                    "1305031102.175304 1.3405 0.6266 1.6575 0.6574 0.6126 -0.2949 -0.3248\n"
                    "  1305031102.1853  1 2 3 0 0 0 1   # a trailing comment\n"
                    "1305031102.1234567891 1 2 3 0 0 0 1\n"
                    "5 1e-3 2 3 0 0 0 1\n")
    (p,) = read_foreign(path).poses
    assert p.t_ns.tolist() == [1305031102175304000, 1305031102185300000, 1305031102123456789,
                               5_000_000_000]
    assert p.position[0].tolist() == [1.3405, 0.6266, 1.6575]
    assert p.quat_xyzw[0].tolist() == [0.6574, 0.6126, -0.2949, -0.3248]
    assert p.position[3, 0] == 1e-3


def _gt(m):
    rng = np.random.default_rng(9)
    return m.t_ns, m.position, m.quat, m.linear, rng.normal(0, 1e-3, (len(m.t_ns), 3)), \
        rng.normal(0, 1e-2, (len(m.t_ns), 3))


def test_euroc_files_and_folder(tmp_path, motion):
    m, mi = motion(200, 200.0, t0_ns=1403636579758555392), motion(1000, 200.0, seed=2)
    t, p, q, v, bw, ba = _gt(m)
    mav0 = tmp_path / "MH_01" / "mav0"
    (mav0 / "state_groundtruth_estimate0").mkdir(parents=True)
    (mav0 / "imu0").mkdir()
    gt_path = wr.write_euroc_groundtruth(mav0 / "state_groundtruth_estimate0" / "data.csv",
                                         t, p, q, v, bw, ba)
    imu_path = wr.write_euroc_imu(mav0 / "imu0" / "data.csv", mi.t_ns, mi.angular, mi.accel)
    assert detect(gt_path).kind == "euroc-groundtruth" and detect(imu_path).kind == "euroc-imu"
    assert detect(mav0).kind == "euroc" and detect(mav0.parent).kind == "euroc"
    for path in (gt_path, mav0.parent):
        log = read_foreign(path)
        (pose,) = log.poses
        assert (pose.parent, pose.child) == ("R", "S")
        assert np.array_equal(pose.t_ns, t)
        assert not np.array_equal(t.astype(np.float64).astype(np.int64), t)  # beyond float
        assert np.array_equal(pose.position, p) and np.array_equal(pose.quat_xyzw, q)
        (tw,) = log.twists
        assert tw.frame == "R" and tw.angular is None and np.array_equal(tw.linear, v)
        assert "v_RS_R_x" in tw.linear_field
        assert np.array_equal(log.extras["b_w_RS_S"][1], bw)
        assert np.array_equal(log.extras["b_a_RS_S"][0], t)
        assert np.array_equal(log.extras["b_a_RS_S"][1], ba)
    for path in (imu_path, mav0):
        (imu,) = read_foreign(path).imus
        assert imu.frame == "S" and np.array_equal(imu.t_ns, mi.t_ns)
        assert np.array_equal(imu.angular_velocity, mi.angular)
        assert np.array_equal(imu.linear_acceleration, mi.accel)
    assert read_foreign(mav0).format == "euroc"


def test_euroc_without_header_and_reordered(tmp_path, motion):
    m = motion(20)
    t, p, q, v, bw, ba = _gt(m)
    path = wr.write_euroc_groundtruth(tmp_path / "gt.csv", t, p, q, v, bw, ba)
    lines = path.read_text().splitlines()
    bare = tmp_path / "bare.txt"
    bare.write_text("\n".join(lines[1:]) + "\n")
    assert detect(bare).kind == "euroc-groundtruth"
    assert np.array_equal(read_foreign(bare).poses[0].quat_xyzw, q)
    # columns in another order, found by name
    imu = tmp_path / "imu.csv"
    imu.write_text("#timestamp [ns],a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2],"
                   "w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n"
                   "1403636579758555392,1,2,3,4,5,6\n")
    (s,) = read_foreign(imu).imus
    assert s.angular_velocity.tolist() == [[4, 5, 6]] and s.linear_acceleration.tolist() == [
        [1, 2, 3]]


@pytest.mark.parametrize("text,words", [
    ("# only a comment\n", "not a recognised"),
    ("1 2 3\n4 5 6\n", "not a recognised"),
    ("1.0 1 2 3 0 0 0 1\n2.0 1 2 3 0 0 x 1\n", "TUM"),
    ("1.0 1 2 3 0 0 0 1\n2.0 1 2 3 0 0 0\n", "TUM"),
    ("#timestamp,w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n", "no samples"),
    ("#timestamp,w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n1,2,3\n", "EuRoC"),
    ("#timestamp,p_RS_R_x,q_RS_w\n1,2,3\n", "without column"),
])
def test_bad_text(tmp_path, text, words):
    path = tmp_path / "bad.txt"
    path.write_text(text)
    with pytest.raises(FileFormatError, match=words) as err:
        read_foreign(path)
    assert "\n" not in str(err.value) and str(path) in str(err.value)
