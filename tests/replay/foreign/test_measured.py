"""The measured checks: clean logs pass, each usual mistake is caught and its cause named."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import CAUSES, MeasuredResult, measured_report

from .motions import MOTIONS, Sampling, foreign_log


def _report(name: str, s: Sampling, **kw):  # noqa: ANN003, ANN202
    return measured_report(map_log(foreign_log(MOTIONS[name](), s, **kw)))


def _line(rep, field: str) -> MeasuredResult:  # noqa: ANN001
    return next(r for r in rep.results if isinstance(r, MeasuredResult)
                and r.source.endswith(field))


@pytest.mark.parametrize("name", sorted(MOTIONS))
@pytest.mark.parametrize("noise", [0.1, 1.0])
def test_clean_logs_pass(name: str, noise: float) -> None:
    """Noise up to ~1 % of the signal, gyro bias, 100 Hz pose and 400 Hz IMU: consistent."""
    s = Sampling(pos_noise=1e-3 * noise, att_noise=1e-3 * noise, twist_noise=0.01 * noise,
                 gyro_noise=0.005 * noise, accel_noise=0.05 * noise, seed=int(noise * 10))
    rep = _report(name, s)
    assert rep.ok, rep.table()
    gyro = _line(rep, "angular_velocity")
    assert gyro.bias == pytest.approx([0.01, -0.02, 0.005], abs=2e-3)
    assert gyro.scale == pytest.approx(1.0, abs=1e-2)
    assert gyro.cause is None and gyro.best["cause"] is None
    for r in rep.results:
        if isinstance(r, MeasuredResult):
            n = r.t.shape[0]
            assert n == r.samples and r.residual.shape == r.tolerance.shape == (n,)
            assert r.measured.shape == r.derived.shape == (n, 3)
            assert (r.tolerance > 0).all() and r.q <= 1.0
            assert len(r.line()) <= 170, r.line()
    # the mount as the data fit it: the motion's own (closed form), within a degree
    true_C = MOTIONS[name]().imu_axes
    est = Rotation.from_quat(gyro.imu_rotation)
    assert np.degrees((est.inv() * true_C).magnitude()) < 1.0


@pytest.mark.parametrize("name,mistake,field,cause", [
    ("diff-drive", "twist_parent", "twist.linear", "basis"),
    ("flying-camera", "twist_parent", "twist.linear", "basis"),
    ("diff-drive", "b_Sp", "twist.linear", "derivative frame"),
    ("flying-camera", "twist_angular_sign", "twist.angular", "sign"),
    ("turntable-cart", "no_lever", "linear_acceleration", "lever arm"),
    ("flying-camera", "gravity_out", "linear_acceleration", "gravity missing"),
    ("diff-drive", "gravity_sign", "linear_acceleration", "gravity sign"),
    ("flying-camera", "gyro_sign", "angular_velocity", "sign"),
])
def test_mistakes_are_caught_and_named(name: str, mistake: str, field: str, cause: str) -> None:
    rep = _report(name, Sampling(mistakes=frozenset({mistake})))
    assert not rep.ok
    line = _line(rep, field)
    assert line.status == "fail" and line.cause == cause, line.detail_verbose
    assert line.best["cause"] == cause
    if cause != "lever arm":
        assert "x better than claimed" in line.detail
    others = [r for r in rep.results if r is not line and isinstance(r, MeasuredResult)]
    assert all(r.status == "pass" for r in others), rep.table()


@pytest.mark.parametrize("offset", [0.020, -0.025])
def test_imu_time_offset(offset: float) -> None:
    """The pose is the truth here (no lag): τ̂ = the IMU's offset, significant, the cause
    (beyond the allowance of one pose step, 10 ms)."""
    rep = _report("flying-camera", Sampling(imu_offset=offset))
    for field in ("angular_velocity", "linear_acceleration"):
        line = _line(rep, field)
        assert line.status == "fail" and line.cause == "time offset", line.detail_verbose
        assert line.time_offset["value"] == pytest.approx(offset, abs=1e-3)
        assert line.time_offset["significant"] is True
        assert line.time_offset["sigma"] < 3e-3  # milliseconds, from the increments
        assert "stamps offset" in line.detail and " ms ± " in line.detail


def test_no_offset_is_not_significant() -> None:
    rep = _report("turntable-cart", Sampling())
    for r in rep.results:
        if isinstance(r, MeasuredResult) and r.time_offset is not None:
            off = r.time_offset
            assert not off["significant"] and abs(off["value"]) < 4 * off["sigma"]


def test_missing_static_estimates_the_mount() -> None:
    """No /tf_static: never identity silently; the turned IMU (90° z, 180° x) is the cause."""
    motion = MOTIONS["turntable-cart"]()
    rep = _report("turntable-cart", Sampling(), static=False)
    gyro, acc = _line(rep, "angular_velocity"), _line(rep, "linear_acceleration")
    assert gyro.status == acc.status == "fail"
    assert gyro.cause == acc.cause == "imu rotation"
    assert "turned from base_link by" in acc.detail and "--imu-rotation" in acc.detail
    est = Rotation.from_quat(acc.imu_rotation)
    assert np.degrees((est.inv() * motion.imu_axes).magnitude()) < 1.0
    # r'_z is barely excited by a turntable (ω ∥ z): x, y only
    assert acc.lever_arm[:2] == pytest.approx(motion.lever_arm[:2].tolist(), abs=0.01)
    # given as the option would: passes
    mp = map_log(foreign_log(motion, Sampling(), static=False), dataclasses.replace(
        _sel(), imu_rotation=tuple(motion.imu_axes.as_quat()),
        lever_arm=tuple(motion.lever_arm)))
    assert measured_report(mp).ok


def _sel():  # noqa: ANN202
    from rotframes.replay.foreign.mapping import Selection

    return Selection()


def test_all_zero_fields_are_not_measured() -> None:
    log = foreign_log(MOTIONS["diff-drive"](), Sampling())
    imu = log.imus[0]
    zero = dataclasses.replace(imu, angular_velocity=np.zeros_like(imu.angular_velocity),
                               linear_acceleration=np.zeros_like(imu.linear_acceleration))
    rep = measured_report(map_log(dataclasses.replace(log, imus=(zero,))))
    for field in ("angular_velocity", "linear_acceleration"):
        line = _line(rep, field)
        assert line.status == "not measured" and line.cause == "not measured"
        assert "not filled" in line.detail
    assert rep.ok


def test_pose_glitches_do_not_inflate_the_tolerance() -> None:
    """Three 0.5 m glitches in the pose: the intervals holding them set aside as spikes
    (counted), and the tolerance stays that of the clean log."""
    log = foreign_log(MOTIONS["flying-camera"](), Sampling())
    clean = measured_report(map_log(log))
    pose = log.poses[0]
    pos = pose.position.copy()
    pos[[500, 900, 1400]] += 0.5
    rep = measured_report(map_log(dataclasses.replace(log, poses=(
        dataclasses.replace(pose, position=pos),))))
    assert rep.ok, rep.table()
    for field in ("twist.linear", "linear_acceleration"):
        a, b = _line(clean, field), _line(rep, field)
        assert np.median(b.tolerance) <= 1.25 * np.median(a.tolerance)
        assert b.noise["spikes"] >= a.noise["spikes"]


def test_json_fields() -> None:
    rep = _report("turntable-cart", Sampling())
    d = json.loads(json.dumps(rep.to_dict()))
    checks = {c["source"]: c for c in d["checks"] if c.get("source")}
    acc = checks["/imu linear_acceleration"]
    assert acc["cls"] == "measured" and acc["quantity"] == "a_SS" and acc["basis"] == "Sp"
    assert acc["gravity"] == [0.0, 0.0, -9.80665]
    assert acc["status"] == "pass" and acc["cause"] is None
    assert set(acc["time_offset"]) == {"value", "sigma", "significant"}
    assert len(acc["imu_rotation"]) == 4 and len(acc["lever_arm"]) == 3
    assert acc["frames"] == {"parent": "odom", "child": "base_link", "sensor": "imu_link"}
    assert "∂S" in checks["/odom twist.twist.linear"]["detail_verbose"]
    assert not {"t", "residual", "tolerance", "measured", "derived"} & set(acc)
    lin = checks["/odom twist.twist.linear"]
    assert lin["quantity"] == "b_S" and lin["basis"] == "Sp" and lin["imu_rotation"] is None
    assert lin["q"] < 1.0 and lin["worst"] >= lin["rms"]
    assert set(acc["estimates"]) >= {"scale", "time_offset", "bias", "imu_rotation", "lever_arm"}
    assert set(acc["estimates"]["scale"]) == {"value", "sigma", "significant", "detectable"}
    assert set(acc["estimates"]["time_offset"]) == {"value", "sigma", "significant",
                                                     "detectable"}
    assert all(c["cause"] in (None, *CAUSES) for c in checks.values())
