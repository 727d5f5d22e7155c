"""A stream slower than its pose, a vehicle near rest, a negative scale (docs/checks.md, 6.).

Fixtures are PX4 ULogs written by pyulog's writer (tests/formats/ulog_writer.py) of motions
given in closed form here (ZYX Euler angles and their rates), independent of rotframes:

- a multicopter wobbling at 1-1.5 Hz, its ``sensor_combined`` logged at 9 Hz (each sample a 4 ms
  mean, ``gyro_integral_dt``) against a 28 Hz attitude: the pose differentiated at each
  sample's own stamp holds the closed-form rate; the clean gyro is judged and passes, one
  stamped 100 ms late fails ``time offset`` with the planted figure; the same gyro at 1 Hz
  with a raw IMU's vibration is not judged;
- a vehicle near rest whose attitude integrates its own gyro (an EKF's): the motion is below
  the excitation's threshold, yet a flipped gyro and an FRD/FLU gyro are named by their own
  χ² while the clean one does not fail;
- decide() by hand: a pinned negative scale is no ``scale``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotframes.replay.foreign.estimates import Estimate
from rotframes.replay.foreign.frontend import map_file
from rotframes.replay.foreign.judge import MIN_MOTION, Cand, decide
from rotframes.replay.foreign.measured import MeasuredResult, measured_report
from rotframes.replay.foreign.readings import Reading
from tests.formats.ulog_writer import G, f32, us, write_ulog

# -- the wobbling multicopter ----------------------------------------------------------------
AMP = np.array([0.08, 0.06])  # roll, pitch amplitudes, rad
FREQ = np.array([1.5, 1.1])  # Hz
YAW_RATE = 0.2  # rad/s


def _euler(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ZYX angles (ψ, θ, φ) and their rates at t."""
    w = 2 * np.pi * FREQ
    ang = np.stack([YAW_RATE * t, AMP[1] * np.sin(w[1] * t), AMP[0] * np.sin(w[0] * t + 0.5)], 1)
    rate = np.stack([np.full_like(t, YAW_RATE), AMP[1] * w[1] * np.cos(w[1] * t),
                     AMP[0] * w[0] * np.cos(w[0] * t + 0.5)], 1)
    return ang, rate


def body_rate(t: np.ndarray) -> np.ndarray:
    """ω in FRD from the ZYX Euler rates (closed form)."""
    (_, th, ph), (psid, thd, phd) = _euler(t)[0].T, _euler(t)[1].T
    return np.stack([phd - psid * np.sin(th),
                     thd * np.cos(ph) + psid * np.sin(ph) * np.cos(th),
                     -thd * np.sin(ph) + psid * np.cos(ph) * np.cos(th)], 1)


def _wxyz(rot: Rotation) -> np.ndarray:
    q = rot.as_quat()
    return np.concatenate([q[:, 3:], q[:, :3]], 1)


def wobble_log(path: Path, *, imu_rate: float = 9.0, late: float = 0.0, noise: float = 0.05,
               seconds: float = 30.0, seed: int = 0) -> Path:
    """The wobbling hover: position 10 Hz, attitude 28 Hz, sensor_combined at ``imu_rate`` (its
    gyro the closed-form rate at its stamp plus white ``noise`` rad/s, stamped ``late`` s
    late)."""
    rng = np.random.default_rng(seed)
    tp = np.arange(0.0, seconds, 0.1)
    ta = np.arange(0.0013, seconds, 1 / 28)
    ti = np.arange(0.05, seconds, 1 / imu_rate)
    b = np.stack([0.3 * np.sin(0.2 * tp), 0.2 * np.cos(0.15 * tp), np.full_like(tp, -5.0)], 1)
    v = np.stack([0.06 * np.cos(0.2 * tp), -0.03 * np.sin(0.15 * tp), np.zeros_like(tp)], 1)
    rot_i = Rotation.from_euler("ZYX", _euler(ti)[0])
    f = rot_i.inv().apply(np.array([0.0, 0.0, -G]))  # a ≈ 0: f = −Rᵀ g
    n = ti.size
    topics = {
        ("vehicle_local_position", 0): {
            "timestamp": us(tp) + 300, "timestamp_sample": us(tp),
            "x": f32(b[:, 0]), "y": f32(b[:, 1]), "z": f32(b[:, 2]),
            "vx": f32(v[:, 0] + rng.normal(0, 0.01, tp.size)),
            "vy": f32(v[:, 1] + rng.normal(0, 0.01, tp.size)),
            "vz": f32(v[:, 2] + rng.normal(0, 0.01, tp.size)),
            "xy_valid": np.ones(tp.size, np.bool_), "z_valid": np.ones(tp.size, np.bool_)},
        ("vehicle_attitude", 0): {
            "timestamp": us(ta) + 150, "timestamp_sample": us(ta),
            "q": f32(_wxyz(Rotation.from_euler("ZYX", _euler(ta)[0])))},
        ("sensor_combined", 0): {
            "timestamp": us(ti + late),
            "gyro_rad": f32(body_rate(ti) + rng.normal(0, noise, (n, 3))),
            "gyro_integral_dt": np.full(n, 4000, np.uint32),
            "accelerometer_timestamp_relative": np.zeros(n, np.int32),
            "accelerometer_m_s2": f32(f + rng.normal(0, 0.05, (n, 3)))},
    }
    return write_ulog(path, topics)


def _gyro(path: Path) -> MeasuredResult:
    rep = measured_report(map_file(path))
    return next(r for r in rep.results
                if isinstance(r, MeasuredResult) and "gyro_rad" in str(r.source))


def test_pose_at_a_slow_streams_stamps_holds_the_motion(tmp_path: Path) -> None:
    """The 9 Hz gyro's design is sample by sample: the pose's rate at each sample's stamp is
    the closed-form ω there within 3 % (a cubic through the attitude's path), where the
    samples joined by lines and integrated over the pose's ⌈h_m/h_p⌉-step intervals (the
    rotation the old design compared) lose over 3x as much of it."""
    from rotframes.replay.foreign import measured as ms
    from rotframes.replay.foreign.point import PointDesign

    mp = map_file(wobble_log(tmp_path / "w.ulg"))
    ctx = ms.context(mp)
    gy = next(g for g, _ in ms.streams(mp, ctx.names)[1] if g is not None)
    d = ms._design(ctx, gy)
    assert isinstance(d, PointDesign) and d.K > 200
    s = d.centre + (mp.stamp_origin_ns * 1e-9 - 5.0)  # the fixture's clock (us(): +5 s)
    w = body_rate(s)
    err = np.sqrt(np.mean(np.sum((d.pose_at(None) - w) ** 2, axis=1)))
    rms = np.sqrt(np.mean(np.sum(w * w, axis=1)))
    # the cubic's error over 2m + 1 samples: the fifth-order term, under 3 % of the motion
    assert err < 0.03 * rms, (err, rms)
    # what the samples joined by lines (noise-free) integrate to over 4 attitude steps
    # (⌈h_m/h_p⌉, ≥ 111 ms), against the closed form's own mean over the same intervals
    ti = np.arange(0.05, 30.0, 1 / 9.0)
    wi = body_rate(ti)
    t0 = np.arange(1.0, 29.0, 4 / 28)
    u = t0[:, None] + np.linspace(0.0, 4 / 28, 50)[None, :]
    joined = np.stack([np.interp(u, ti, wi[:, c]).mean(axis=1) for c in range(3)], 1)
    exact = body_rate(u.ravel()).reshape(u.shape + (3,)).mean(axis=1)
    lost = np.sqrt(np.mean(np.sum((joined - exact) ** 2, axis=1)))
    assert lost > 3 * err, (lost, err)


def test_slow_gyro_is_judged_and_a_late_one_fails(tmp_path: Path) -> None:
    """The clean 9 Hz gyro passes (judged); 100 ms late it fails ``time offset``, τ̂ within
    3σ of the planted 0.100 s, beyond its allowance (the attitude's step plus half the 4 ms
    window: 38 ms)."""
    clean = _gyro(wobble_log(tmp_path / "c.ulg"))
    assert clean.status == "pass", clean.detail
    late = _gyro(wobble_log(tmp_path / "l.ulg", late=0.1))
    assert late.status == "fail" and late.cause == "time offset", late.detail
    tau = late.estimates["time_offset"]
    assert abs(tau["value"] - 0.1) < 3 * tau["sigma"] + 1e-3, tau
    assert tau["sigma"] < 0.02


def test_one_hz_gyro_with_raw_vibration_is_not_judged(tmp_path: Path) -> None:
    """A 1 Hz gyro carrying a raw IMU's vibration (1.2 rad/s per sample) against the 28 Hz
    attitude: 29 samples cannot tell its readings apart (a sign flip moves a sample by 2|ω|,
    ~1 rad/s, within 3x the noise): not judged, not pass."""
    line = _gyro(wobble_log(tmp_path / "s.ulg", imu_rate=1.0, noise=1.2))
    assert line.status in ("not judged", "not measured"), line.detail


# -- near rest -------------------------------------------------------------------------------
def rest_log(path: Path, axes: np.ndarray, seconds: float = 10.0, seed: int = 3) -> Path:
    """A vehicle near rest (a band-limited rate of ~6 mrad/s rms), its attitude the integral of
    its gyro's samples (an EKF's: the pose holds the sensor's noise), logged at 50 Hz, the gyro
    at 250 Hz written in ``axes`` (3, 3) times FRD."""
    rng = np.random.default_rng(seed)
    fs = 250.0
    t = np.arange(0.0, seconds, 1 / fs)
    k = np.exp(-0.5 * (np.arange(-60, 61) / 20.0) ** 2)
    w = np.stack([np.convolve(rng.standard_normal(t.size), k / np.sqrt(np.sum(k * k)), "same")
                  for _ in range(3)], 1) * 0.006
    gyro = w + rng.normal(0, 0.002, w.shape)
    # the attitude integrates the measured gyro (body rates: right-multiplied increments)
    inc = Rotation.from_rotvec(gyro[:-1] / fs).as_matrix()
    R = np.empty((t.size, 3, 3))
    R[0] = np.eye(3)
    for i in range(1, t.size):  # fixture only (2500 steps)
        R[i] = R[i - 1] @ inc[i - 1]
    ia = np.arange(0, t.size, 5)
    n = t.size
    f = Rotation.from_matrix(R).inv().apply(np.array([0.0, 0.0, -G]))
    topics = {
        ("vehicle_local_position", 0): {
            "timestamp": us(t[ia]) + 300, "timestamp_sample": us(t[ia]),
            "x": f32(rng.normal(0, 1e-3, ia.size)), "y": f32(rng.normal(0, 1e-3, ia.size)),
            "z": f32(rng.normal(0, 1e-3, ia.size) - 0.1),
            "vx": f32(rng.normal(0, 0.005, ia.size)), "vy": f32(rng.normal(0, 0.005, ia.size)),
            "vz": f32(rng.normal(0, 0.005, ia.size)),
            "xy_valid": np.ones(ia.size, np.bool_), "z_valid": np.ones(ia.size, np.bool_)},
        ("vehicle_attitude", 0): {
            "timestamp": us(t[ia]) + 150, "timestamp_sample": us(t[ia]),
            "q": f32(_wxyz(Rotation.from_matrix(R[ia])))},
        ("sensor_combined", 0): {
            "timestamp": us(t), "gyro_rad": f32(gyro @ axes.T),
            "accelerometer_timestamp_relative": np.zeros(n, np.int32),
            "accelerometer_m_s2": f32(f + rng.normal(0, 0.03, (n, 3)))},
    }
    return write_ulog(path, topics)


def _rate_residual(w_att: np.ndarray, gyro: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((gyro - w_att) ** 2, axis=1))))


@pytest.mark.parametrize("plant", ["sign", "basis"])
def test_near_rest_a_discrete_reading_is_decided_by_its_chi2(tmp_path: Path, plant: str) -> None:
    """Near rest (the motion below MIN_MOTION x the 0.01 rad/s resolution, so no scale or
    offset is judged), the gyro flipped or in FLU axes fails ``sign`` / ``basis``: the numpy
    residual over the attitude's 20 ms steps is ≥ 3x the clean one's, and the clean gyro
    does not fail."""
    axes = -np.eye(3) if plant == "sign" else np.diag([1.0, -1.0, -1.0])
    clean_path = rest_log(tmp_path / "c.ulg", np.eye(3))
    bad_path = rest_log(tmp_path / "b.ulg", axes)
    clean, bad = _gyro(clean_path), _gyro(bad_path)
    assert clean.status != "fail", clean.detail
    assert "the motion" in clean.detail, clean.detail  # below the excitation's threshold
    assert clean.signal_rms < MIN_MOTION * 0.01 * np.sqrt(3)
    assert bad.status == "fail" and bad.cause == plant, bad.detail
    # the independent figure: the attitude's rate over its own steps against the gyro's mean
    from pyulog import ULog

    def figure(p: Path, ax: np.ndarray) -> float:
        d = {x.name: x.data for x in ULog(str(p)).data_list}
        ta = d["vehicle_attitude"]["timestamp_sample"] / 1e6
        q = np.stack([d["vehicle_attitude"][f"q[{i}]"] for i in (1, 2, 3, 0)], 1)
        r = Rotation.from_quat(q)
        w_att = (r[:-1].inv() * r[1:]).as_rotvec() / np.diff(ta)[:, None]
        ts = d["sensor_combined"]["timestamp"] / 1e6
        g = np.stack([d["sensor_combined"][f"gyro_rad[{i}]"] for i in range(3)], 1)
        cum = np.concatenate([np.zeros((1, 3)), np.cumsum(g[:-1] * np.diff(ts)[:, None], 0)])
        ci = np.stack([np.interp(ta, ts, cum[:, c]) for c in range(3)], 1)
        mean = np.diff(ci, axis=0) / np.diff(ta)[:, None]
        ok = (ta[:-1] > ts[0]) & (ta[1:] < ts[-1])
        return _rate_residual(w_att[ok], mean[ok] @ ax)

    assert figure(bad_path, np.eye(3)) > 3 * figure(clean_path, np.eye(3))


# -- decide() by hand ------------------------------------------------------------------------
def _cand(cause: str, q: float, sep: float = 100.0) -> Cand:
    r = Reading(cause or "claimed", "omega", "S", 1.0, False, lambda f: f, cause=cause)
    return Cand(r, np.zeros((1, 3)), np.zeros(3), q=q, sep=sep)


def test_a_negative_scale_is_no_scale() -> None:
    """k = −0.38 ± 0.27 (5.1σ from 1, the clean stream's own k 0.38 sign-flipped): no
    ``scale`` (a gain is positive; the discrete readings, not told apart, decide): not judged;
    the same magnitude positive and pinned, 0.38 ± 0.1, fails ``scale``."""
    claimed, sign = _cand("", 0.5, 0.0), _cand("sign", 0.4, 0.0)
    dec = decide([claimed, sign], [], Estimate(-0.38, 0.27, True), None, 0.01)
    assert dec.status == "not judged" and dec.cause is None, dec
    assert "negative" in dec.why
    dec = decide([claimed, sign], [_cand("scale", 0.3, 0.0)], Estimate(0.38, 0.1, True), None,
                 0.01)
    assert dec.status == "fail" and dec.cause == "scale", dec
