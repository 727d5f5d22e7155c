"""Mapping a foreign log onto the catalogue: exact b and R, derived quantities against the test
motions' closed forms, stamps, selection errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.interpolate import make_smoothing_spline
from scipy.spatial.transform import Rotation, RotationSpline

from rotframes.errors import DataLossWarning
from rotframes.formats.streams import PoseStream
from rotframes.replay.foreign.mapping import MappingError, Selection, attitude, map_log
from rotframes.replay.foreign.smoothing import refit, smooth
from rotframes.run import Run

from .motions import MOTIONS, Sampling, foreign_log


def _rel(x: np.ndarray, y: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((x - y) ** 2, 1)) / np.mean(np.sum(y ** 2, 1))))


@pytest.mark.parametrize("name", sorted(MOTIONS))
def test_motion_closed_forms_by_finite_differences(name: str) -> None:
    """The test motions' own derivatives (independent of rotframes)."""
    m = MOTIONS[name]()
    t = np.linspace(0.0, 10.0, 20001)
    tr = m.truth(t)
    Md = np.gradient(tr["M"], t, axis=0)
    W = Md @ tr["M"].transpose(0, 2, 1)
    w = 0.5 * np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0],
                        W[:, 1, 0] - W[:, 0, 1]], 1)
    core = slice(10, -10)
    assert np.abs(w - tr["omega"])[core].max() < 1e-6
    assert np.abs(np.gradient(tr["omega"], t, axis=0) - tr["omega_dot"])[core].max() < 1e-5
    assert np.abs(np.gradient(tr["b"], t, axis=0) - tr["b_S"])[core].max() < 1e-6
    assert np.abs(np.gradient(tr["b_S"], t, axis=0) - tr["b_SS"])[core].max() < 1e-5


def test_smoothing_spline_is_make_smoothing_spline() -> None:
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0.0, 20.0, 300))
    y = np.sin(t) + 0.01 * rng.standard_normal(300)
    ref = make_smoothing_spline(t, y, lam=0.02)
    pp = refit(t, y, 0.02).pp
    assert np.abs(ref(t) - pp(t)[:, 0]).max() < 1e-7
    assert np.abs(ref.derivative(2)(t) - pp(t, 2)[:, 0]).max() < 1e-5
    fit = smooth(t, y)  # GCV: the noise it finds is the noise put in
    assert 0.008 < fit.sigma[0] < 0.012


def test_attitude_is_rotation_spline_rate() -> None:
    """ω, ω̇ from the quaternion kinematics against scipy's RotationSpline through the same
    (smoothed) rotations, whose rates are in the rotated (child) frame."""
    m = MOTIONS["flying-camera"]()
    t = np.linspace(0.0, 10.0, 4001)
    q = m.truth(t)["quat"]
    pp = refit(t, q, 1e-9).pp
    R, w, wd = attitude(pp(t), pp(t, 1), pp(t, 2))
    rs = RotationSpline(t, Rotation.from_quat(pp(t)))
    M = Rotation.from_quat(pp(t))
    core = slice(50, -50)
    assert np.abs(M.apply(rs(t, 1)) - w)[core].max() < 1e-5
    assert np.abs(M.apply(rs(t, 2)) - wd)[core].max() < 1e-3
    assert np.abs(R - M.as_matrix().transpose(0, 2, 1)).max() < 1e-12


@pytest.mark.parametrize("name", sorted(MOTIONS))
def test_derived_against_closed_forms(name: str) -> None:
    m = MOTIONS[name]()
    mp = map_log(foreign_log(m, Sampling(pos_noise=1e-5, att_noise=1e-5)))
    run = mp.run
    tr = m.truth(run.t)
    ok = mp.frame_at(run.t).ok
    assert ok.mean() > 0.9
    assert _rel(run["b_S"][ok], tr["b_S"][ok]) < 1e-3
    assert _rel(run["b_SS"][ok], tr["b_SS"][ok]) < 4e-2
    assert _rel(run["omega"][ok], tr["omega"][ok]) < 3e-3
    # ω̇ is the second derivative of the attitude: its noise is the largest (the turntable's
    # ω̇ is small beside its 2 rad/s turn)
    assert _rel(run["omega_dot"][ok], tr["omega_dot"][ok]) < 0.2
    assert _rel(run["a_SS"][ok], tr["a_SS"][ok]) < 4e-2  # (7.6a) at the IMU point
    assert _rel(run["b_Sp"][ok], tr["b_Sp"][ok]) < 1e-3  # (4.3.1)


def test_run_is_the_file_exactly() -> None:
    m = MOTIONS["turntable-cart"]()
    log = foreign_log(m, Sampling())
    mp = map_log(log)
    run = mp.run
    pose = log.poses[0]
    assert isinstance(run, Run) and run.n == pose.t_ns.shape[0]
    assert np.array_equal(run["b"], pose.position)
    assert np.array_equal(run.R, Rotation.from_quat(pose.quat_xyzw).as_matrix()
                          .transpose(0, 2, 1))
    stamps = run.meta["stamp_origin_ns"] + np.round(run.t * 1e9).astype(np.int64)
    assert np.array_equal(stamps, pose.t_ns)
    prov = run.meta["provenance"]
    assert prov["b"].startswith("measured: /odom pose.pose")
    assert prov["b_SS"].startswith("derived: from b")
    assert "REP" not in prov["omega"]
    np.testing.assert_allclose(run["rp"], np.einsum("nji,j->ni", run.R, m.lever_arm),
                               atol=1e-15)  # the particle is the IMU point
    assert np.array_equal(run["vp_Sp"], np.zeros_like(run["b"]))


def test_stamps_repeat_go_back_and_gap() -> None:
    log = foreign_log(MOTIONS["diff-drive"](), Sampling(), imu=False)
    p = log.poses[0]
    keep = np.r_[0:700, 900:2000]  # a 2 s gap
    t = p.t_ns[keep].copy()
    t[100] = t[99]  # a repeat
    t[300] = t[290]  # a step back
    pose = PoseStream(p.source, p.parent, p.child, t, p.position[keep], p.quat_xyzw[keep])
    log = dataclasses.replace(log, poses=(pose,), twists=())
    with pytest.warns(DataLossWarning) as caught:  # drops are warnings, not only details
        mp = map_log(log)
    assert sum("dropped" in str(w.message) for w in caught) == 2
    text = " ".join(mp.issues)
    assert "1 stamps repeat" in text and "1 stamps go back" in text
    assert "1 gaps" in text and "2 segments" in text
    assert len(mp.segments) == 2 and mp.run.n == keep.shape[0] - 2
    assert mp.run.meta["stamp_issues"] == mp.issues
    # nothing derived across the gap: the second segment starts at its own first sample
    assert mp.segments[1].t[0] - mp.segments[0].t[-1] > 1.9


def test_selection_errors() -> None:
    log = foreign_log(MOTIONS["diff-drive"](), Sampling())
    two = dataclasses.replace(log, poses=log.poses + (dataclasses.replace(
        log.poses[0], source="/slam/pose pose"),))
    with pytest.raises(MappingError, match="2 pose sources.*--pose: /odom pose.pose, "
                       "/slam/pose pose"):
        map_log(two)
    assert map_log(two, Selection(pose="/slam/pose")).pose.source == "/slam/pose pose"
    with pytest.raises(MappingError, match="no pose '/nope'"):
        map_log(two, Selection(pose="/nope"))
    no_static = dataclasses.replace(log, tf_static=())
    m = map_log(no_static).mounts[0]  # not an error: the mount is estimated, never assumed
    assert not m.rotation_known and not m.lever_known and "estimated" in m.source
    mp = map_log(no_static, Selection(lever_arm=(0.2, 0.0, 0.1)))
    assert mp.mounts[0].lever_arm.tolist() == [0.2, 0.0, 0.1]
    assert mp.mounts[0].lever_known and not mp.mounts[0].rotation_known
    q = (0.0, 0.0, np.sin(np.pi / 8), np.cos(np.pi / 8))  # 45° about z
    m = map_log(no_static, Selection(imu_rotation=q)).mounts[0]
    assert m.rotation_known
    assert m.C == pytest.approx(np.array([[np.cos(np.pi / 4), -np.sin(np.pi / 4), 0],
                                          [np.sin(np.pi / 4), np.cos(np.pi / 4), 0],
                                          [0, 0, 1]]))
    with pytest.raises(MappingError, match="no IMU topic '/imu2'"):
        map_log(log, Selection(imu="/imu2"))
