"""The measured checks' decision rules, each held to an independent computation.

- the scale's σ against the spread of the estimate over many noise realisations (correlated
  residuals: the sandwich error must count the independent increments, not the intervals);
- a gyro reading a fraction of its pose's rate, and a delayed one: the scale and the offset
  the log was made with (closed forms), the line failing with the cause and its figure;
- a vehicle at rest: the motion within the increments' own noise is not judged, whatever is
  planted on the gyro (its noise alone is what the readings would be told apart by);
- decide() on readings and estimates built by hand: a decisive estimate fails a stream whose
  claimed reading fits, a sign flip is named as a sign (not as a scale of −1).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from rotframes.replay.foreign.estimates import Estimate, scale
from rotframes.replay.foreign.judge import MIN_MOTION, Cand, decide
from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import MeasuredResult, measured_report
from rotframes.replay.foreign.readings import Reading

from .motions import MOTIONS, Motion, Sampling, _sines, foreign_log


def _lines(log) -> dict[str, MeasuredResult]:  # noqa: ANN001
    rep = measured_report(map_log(log))
    return {r.source.split()[-1]: r for r in rep.results if isinstance(r, MeasuredResult)}


# -- the scale's standard error ---------------------------------------------------------------
def test_scale_sigma_is_the_spread_of_the_estimate_with_correlated_residuals() -> None:
    """AR(1) residuals (ρ = 0.9: 19 intervals per independent value): σ_k is the standard
    deviation of k̂ over 300 realisations (within 25 %), ~4x the white-noise formula."""
    rng = np.random.default_rng(11)
    K = 3000
    P = np.c_[np.sin(np.arange(K) / 40.0), np.cos(np.arange(K) / 55.0), np.zeros(K)]
    ks, sigs = [], []
    for _ in range(300):
        r = lfilter([1.0], [1.0, -0.9], 0.05 * rng.standard_normal((K, 3)), axis=0)
        est = scale(0.9 * P + r, P, np.zeros(3), False, np.full(3, 0.1), np.zeros(3))
        ks.append(est.value)
        sigs.append(est.sigma)
    spread = float(np.std(ks))
    assert np.mean(ks) == pytest.approx(0.9, abs=3 * spread / np.sqrt(300))
    assert float(np.median(sigs)) == pytest.approx(spread, rel=0.25)
    white = 0.05 / np.sqrt(1 - 0.81) / np.sqrt(np.sum(P[:, :2] ** 2))  # no correlation counted
    assert spread > 3 * white


def test_scale_sigma_does_not_depend_on_the_tolerance_level() -> None:
    """σ_k from the fit's own residual: a noise σ ten times larger (a tolerance widened by
    a misfit) changes neither k nor σ_k."""
    rng = np.random.default_rng(12)
    P = rng.standard_normal((2000, 3))
    Y = 0.2 * P + 0.01 * rng.standard_normal(P.shape)
    a = scale(Y, P, np.zeros(3), True, np.full(3, 0.01), np.zeros(3))
    b = scale(Y, P, np.zeros(3), True, np.full(3, 0.1), np.zeros(3))
    assert a.value == pytest.approx(b.value, rel=1e-9) and a.sigma == pytest.approx(b.sigma)
    # white residual: the textbook σ_k = σ / √Σp² (centred)
    want = 0.01 / np.sqrt(np.sum((P - P.mean(axis=0)) ** 2))
    assert a.sigma == pytest.approx(want, rel=0.1) and a.significant


# -- a gyro that reads a fraction of the rate, or late ------------------------------------------
def _scaled_gyro(k: float, offset: float = 0.0):  # noqa: ANN202
    s = Sampling(imu_offset=offset, seed=3)
    log = foreign_log(MOTIONS["flying-camera"](), s)
    imu = log.imus[0]
    bias = np.asarray(s.gyro_bias)
    imu = dataclasses.replace(imu, angular_velocity=k * (imu.angular_velocity - bias) + bias)
    return dataclasses.replace(log, imus=(imu,))


def test_gyro_reading_a_fifth_of_its_pose_fails_scale() -> None:
    """ω_imu = 0.2 ω: a systematic misfit the tolerance must not absorb; the scale estimate is
    0.2 within 3σ and the line says so."""
    line = _lines(_scaled_gyro(0.2))["angular_velocity"]
    k = line.estimates["scale"]
    assert line.status == "fail" and line.cause == "scale", line.detail_verbose
    assert k["value"] == pytest.approx(0.2, abs=max(3 * k["sigma"], 2e-3))
    assert "scaled by 0.2" in line.detail


def test_offset_of_a_scaled_gyro_is_estimated_with_the_scale_free() -> None:
    """ω_imu = 0.5 ω with its stamps 40 ms late: the offset is 40 ms (the scale profiled),
    the scale at that offset 0.5; both are decisive, either names the mistake."""
    line = _lines(_scaled_gyro(0.5, 0.040))["angular_velocity"]
    off, k = line.time_offset, line.estimates["scale"]
    assert off["value"] == pytest.approx(0.040, abs=max(3 * off["sigma"], 1e-3))
    assert off["significant"]
    assert k["value"] == pytest.approx(0.5, abs=max(3 * k["sigma"], 5e-3))
    assert line.status == "fail" and line.cause in ("scale", "time offset")


# -- at rest --------------------------------------------------------------------------------
def _rest() -> Motion:
    zero = _sines(np.zeros((3, 1)), np.ones((3, 1)), np.zeros((3, 1)), np.zeros(3),
                  np.array([1.0, 2.0, 0.0]))
    return Motion("rest", zero, _sines(np.zeros((3, 1)), np.ones((3, 1)), np.zeros((3, 1)),
                                       np.zeros(3), np.zeros(3)),
                  np.array([0.1, 0.0, 0.05]), Rotation.identity())


@pytest.mark.parametrize("plant", ["clean", "gyro_sign", "offset"])
def test_at_rest_the_gyro_and_twist_are_not_judged(plant: str) -> None:
    """Nothing moves: the pose's increments are its noise (1 mrad, 1 mm at 100 Hz) and the
    gyro's its noise; whatever is planted, the gyro and twist lines are not judged (the
    motion, by an independent estimate from the injected noise, is below MIN_MOTION x it)."""
    s = Sampling(mistakes=frozenset({"gyro_sign"}) if plant == "gyro_sign" else frozenset(),
                 imu_offset=0.1 if plant == "offset" else 0.0, seed=5)
    lines = _lines(foreign_log(_rest(), s))
    for key in ("angular_velocity", "twist.twist.angular", "twist.twist.linear"):
        ln = lines[key]
        assert ln.status in ("not judged", "not measured"), (key, ln.detail_verbose)
    assert lines["angular_velocity"].status == "not judged"
    # the accelerometer does not take an offset its gyro's motion did not pin
    acc = lines["linear_acceleration"]
    assert acc.status == "pass" or acc.cause != "time offset", acc.detail_verbose
    # the independent figure: the attitude's noise through a one-step increment, √2 σ / h,
    # against what the pose's increments show at rest: the same, not MIN_MOTION times it
    gyro = lines["angular_velocity"]
    assert gyro.signal_rms < MIN_MOTION * np.sqrt(3) * np.hypot(
        np.sqrt(2) * s.att_noise * s.pose_rate, s.gyro_noise)


def test_moving_gyro_is_judged() -> None:
    """The same log moving: the gyro and twist lines are judged and pass."""
    lines = _lines(foreign_log(MOTIONS["flying-camera"](), Sampling(seed=5)))
    for key in ("angular_velocity", "twist.twist.angular", "twist.twist.linear"):
        assert lines[key].status == "pass", lines[key].detail_verbose


# -- decide() by hand ---------------------------------------------------------------------------
def _cand(cause: str, q: float, sep: float = 100.0) -> Cand:
    r = Reading(cause or "claimed", "omega", "Sp", 1.0, False, lambda f: f, cause=cause)
    return Cand(r, np.zeros((1, 3)), np.zeros(3), q=q, sep=sep)


def test_decisive_scale_fails_a_stream_whose_reading_fits() -> None:
    """k = 0.96 ± 0.004 (10σ, beyond 2 %): fail scale though q ≤ 1; 0.99 ± 0.001 (10σ,
    within 2 %) and 0.9 ± 0.03 (3.3σ) pass."""
    claimed, sign = _cand("", 0.5, 0.0), _cand("sign", 9.0)
    scaled = _cand("scale", 0.4, 0.0)
    for k, want in (((0.96, 0.004), "fail"), ((0.99, 0.001), "pass"), ((0.9, 0.03), "pass")):
        est = Estimate(k[0], k[1], abs(k[0] - 1) > 5 * k[1])
        dec = decide([claimed, sign], [scaled], est, None, 0.01)
        assert dec.status == want, (k, dec)
        if want == "fail":
            assert dec.cause == "scale"


def test_sign_flip_is_a_sign_not_a_scale_of_minus_one() -> None:
    """A sign flip makes k = −1 (decisive): the sign reading fits as well as the scale's, and
    the discrete reading names it."""
    claimed, sign, scaled = _cand("", 7.0, 0.0), _cand("sign", 0.3), _cand("scale", 0.3, 200)
    dec = decide([claimed, sign], [scaled], Estimate(-1.0, 0.01, True), None, 0.01)
    assert dec.status == "fail" and dec.cause == "sign"


def test_offset_within_the_allowance_passes() -> None:
    """τ = 30 ± 1 ms against a 50 ms step: within the allowance (τ − 3σ < one step) it is no
    mistake; 80 ± 1 ms is (fail time offset) when its reading fits decisively better (χ²
    drop 100 > 25), not when the shift only rearranges noise (χ² drop 10)."""
    claimed, sign = _cand("", 0.4, 0.0), _cand("sign", 9.0)
    late = _cand("time offset", 0.3, 0.0)
    late.lr = 100.0
    for tau, want in ((0.030, "pass"), (0.080, "fail")):
        dec = decide([claimed, sign], [late], None, Estimate(tau, 0.001, True), 0.05)
        assert dec.status == want, (tau, dec)
    assert dec.cause == "time offset"
    late.lr = 10.0
    assert decide([claimed, sign], [late], None, Estimate(0.08, 0.001, True),
                  0.05).status == "pass"


def test_motion_below_the_noise_is_not_judged() -> None:
    """An excitation ratio below MIN_MOTION: not judged, whatever the estimates say."""
    claimed, sign = _cand("", 3.0, 0.0), _cand("sign", 0.2)
    dec = decide([claimed, sign], [], Estimate(0.05, 0.001, True), Estimate(0.1, 0.001, True),
                 0.01, motion=(MIN_MOTION * 0.9, 0.009, 0.01))
    assert dec.status == "not judged" and "noise" in dec.why


def test_rolling_mean_twist_lags_half_its_window(tmp_path) -> None:  # noqa: ANN001
    """A ROS 1 bag (rosbags' writer) whose twist.angular is the 1 s causal rolling mean of the
    yaw rate, (ψ(t) − ψ(t − 1 s)) / 1 s in closed form: its group delay is half the window,
    0.5 s, at the end of the first ± 0.5 s searched; the search widens and the line fails
    ``time offset`` at +0.5 s (within 40 ms)."""
    from rotframes.formats.read import read_foreign
    from tests.formats.writers import odometry_msgs, write_ros1_bag

    from .realistic import T0_NS, _robot, _yaw

    to = T0_NS + np.arange(800) * 100_000_000
    t = (to - T0_NS) * 1e-9 + 2.0
    k = _robot(t)
    yaw = _yaw(t)
    x = np.cumsum(k["v"] * np.cos(yaw)) * 0.1  # positions from the speed (10 Hz, Euler)
    y = np.cumsum(k["v"] * np.sin(yaw)) * 0.1
    z = np.zeros_like(t)
    quat = Rotation.from_euler("z", yaw[:, None]).as_quat()
    w_mean = (_yaw(t) - _yaw(t - 1.0)) / 1.0
    bag = write_ros1_bag(tmp_path / "lag.bag", {"/odom": ("nav_msgs/msg/Odometry", odometry_msgs(
        to, np.c_[x, y, z], quat, np.c_[k["v"], z, z], np.c_[z, z, w_mean]))})
    rep = measured_report(map_log(read_foreign(bag)))
    ang = next(r for r in rep.results if isinstance(r, MeasuredResult)
               and r.source.endswith("angular"))
    assert ang.status == "fail" and ang.cause == "time offset", ang.detail_verbose
    assert abs(ang.time_offset["value"] - 0.5) < 0.04, ang.time_offset


# -- a vibrating multicopter: the vibration is motion the attitude holds, not noise ----------
def _vibrating(sign: float, duration: float = 30.0):  # noqa: ANN202 - a ForeignLog
    """A hovering multicopter: slow corrections (0.1-0.2 rad/s) under a propeller vibration
    of 61-87 Hz at 0.8-1.5 rad/s about every axis, integrated on a 4 kHz grid (midpoint
    rotations, composed by a doubling scan); the attitude at 20 Hz, the gyro at 200 Hz as
    the mean rate over each 5 ms sample (a delta angle / dt, as a MEMS gyro's decimation
    filter delivers it), 0.003 rad/s white noise; no position motion."""
    from rotframes.formats.streams import ForeignLog, ImuStream, PoseStream

    t0 = 1_700_000_000_000_000_000
    fs = 4000.0
    n = int(duration * fs) + 1
    t = np.arange(n) / fs
    two_pi = 2.0 * np.pi
    w = np.c_[0.15 * np.sin(two_pi * 0.4 * t) + 0.08 * np.sin(two_pi * 1.1 * t + 1.0)
              + 1.5 * np.sin(two_pi * 87.0 * t),
              0.12 * np.sin(two_pi * 0.55 * t + 0.5) + 1.2 * np.sin(two_pi * 61.0 * t + 1.0),
              0.2 * np.sin(two_pi * 0.3 * t + 2.0) + 0.8 * np.sin(two_pi * 73.0 * t + 2.0)]
    wm = 0.5 * (w[1:] + w[:-1])
    prod = Rotation.from_rotvec(wm / fs).as_matrix()  # R_k = Π_{j<k} ΔR_j, by doubling
    step = 1
    while step < prod.shape[0]:
        prod[step:] = np.einsum("nij,njk->nik", prod[:-step], prod[step:])
        step *= 2
    R = np.concatenate([np.eye(3)[None], prod])
    ia = np.arange(0, n, 200)  # 20 Hz
    att = Rotation.from_matrix(R[ia])
    pose = PoseStream("/att", "world", "base_link", t0 + np.round(t[ia] * 1e9).astype(np.int64),
                      np.zeros((ia.size, 3)), att.as_quat())
    ig = np.arange(20, n, 20)  # 200 Hz, each the mean over its 5 ms
    cw = np.concatenate([np.zeros((1, 3)), np.cumsum(wm, axis=0) / fs])
    gyro = sign * (cw[ig] - cw[ig - 20]) / 0.005
    gyro += 0.003 * np.random.default_rng(5).standard_normal(gyro.shape)
    acc = att[np.minimum(np.searchsorted(ia, ig), ia.size - 1)].inv().apply([0.0, 0.0, 9.80665])
    imu = ImuStream("/imu", "base_link", t0 + np.round((t[ig] - 0.0025) * 1e9).astype(np.int64),
                    gyro, acc, "/imu angular_velocity", "/imu linear_acceleration")
    return ForeignLog("<vibrating multicopter>", "ros2-mcap",
                      (("/att", "geometry_msgs/msg/PoseStamped"), ("/imu", "sensor_msgs/msg/Imu")),
                      poses=(pose,), imus=(imu,))


def test_vibration_the_pose_holds_does_not_hide_the_motion(monkeypatch) -> None:  # noqa: ANN001
    """The excitation's noise is no more than the best reading's residual (E|e|² = noise² +
    misfit²): the gyro's second differences see the 61-87 Hz vibration as white noise of
    ~1 rad/s per sample (√(h/T) of it over a 50 ms interval: ~0.2 rad/s, above the 0.18 rad/s
    of hover motion), but the attitude holds that vibration too, so the claimed reading leaves
    ~0.003 rad/s. The clean gyro is judged and passes, the flipped one fails `sign`; the
    noise model alone (the cap taken away) calls the clean one `not judged`, and the flipped
    one still fails `sign` on its own χ² (a discrete reading below the motion's threshold:
    docs/checks.md, Near rest)."""
    from rotframes.replay.foreign import measured

    clean, flipped = _lines(_vibrating(1.0)), _lines(_vibrating(-1.0))
    assert clean["angular_velocity"].status == "pass", clean["angular_velocity"].detail
    assert flipped["angular_velocity"].status == "fail", flipped["angular_velocity"].detail
    assert flipped["angular_velocity"].cause == "sign"
    uncapped = measured.excitation
    monkeypatch.setattr(measured, "excitation",
                        lambda d, kind, e=None, best=None: uncapped(d, kind, e, None))
    line = _lines(_vibrating(1.0))["angular_velocity"]
    assert line.status == "not judged" and "noise" in line.detail, line.detail
    line = _lines(_vibrating(-1.0))["angular_velocity"]
    assert line.status == "fail" and line.cause == "sign", line.detail
