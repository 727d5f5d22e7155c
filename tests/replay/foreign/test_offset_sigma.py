"""The time offset's standard error and decision, on ROS 1 bags written by rosbags.

A planar robot (a unicycle in closed form) with exact wheel odometry at 50 Hz and an IMU at
50 Hz in base_link whose accelerometer carries white vibration larger than the motion's
acceleration (a skid-steer on rough ground): the stream's noise is in its increments' slope
J = ∂Y/∂τ as much as in its residual, so JᵀJ overstates what the data say about τ.

- σ_τ is the spread of τ̂ over realisations of the noise (the sandwich error's bread is the
  cost's own curvature, docs/checks.md "Estimates");
- an IMU whose stamps are 150 ms late fails ``time offset`` with τ̂ within 3σ of 150 ms,
  although its motion is below 3x the increments' noise (the estimate's own σ and likelihood
  ratio decide); the same IMU on time passes;
- a component the pose does not move in (the planar pose's z) is left out of the offset.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rotframes.replay.foreign import estimates as est
from rotframes.replay.foreign import measured
from rotframes.replay.foreign.frontend import map_file
from rotframes.replay.foreign.measured import (
    MeasuredResult,
    _design,
    _error_model,
    context,
    measured_report,
    streams,
)
from tests.formats.writers import imu_msgs, odometry_msgs, write_ros1_bag

G0 = 9.80665
T0_NS = 1_650_000_000_000_000_000
RATE = 50.0


def _unicycle(t: np.ndarray) -> tuple[np.ndarray, ...]:
    """v, v̇, ω and ψ = ∫ω of the unicycle (closed form, ψ(0) = 0)."""
    v = 1.2 + 0.6 * np.sin(0.9 * t) + 0.3 * np.sin(2.3 * t)
    vd = 0.54 * np.cos(0.9 * t) + 0.69 * np.cos(2.3 * t)
    w = 0.5 * np.sin(0.7 * t) + 0.3 * np.sin(1.9 * t)
    psi = -0.5 / 0.7 * (np.cos(0.7 * t) - 1.0) - 0.3 / 1.9 * (np.cos(1.9 * t) - 1.0)
    return v, vd, w, psi


def _bag(path: Path, offset: float, seed: int, duration: float = 60.0,
         noise: float = 0.5, gyro: bool = True, twist_scale: float = 1.0,
         twist_noise: float = 0.0) -> Path:
    """/odom (exact: positions by a 1 kHz trapezoid of the closed-form velocity) and /imu
    (frame base_link, stamps late by ``offset`` s, white accelerometer noise ``noise``; its
    angular velocity all zeros without ``gyro``: not measured, so it lends no offset; the
    odometry's twist.linear × ``twist_scale`` with AR(1) noise ``twist_noise`` m/s, ρ 0.98:
    a slow disagreement, few independent values)."""
    rng = np.random.default_rng(seed)
    n = int(duration * RATE)
    to = T0_NS + np.round(np.arange(n) * 1e9 / RATE).astype(np.int64)
    t = (to - T0_NS) * 1e-9
    fine = np.linspace(0.0, t[-1], int(t[-1] * 1000) + 1)
    v, _, _, psi = _unicycle(fine)
    vx, vy = v * np.cos(psi), v * np.sin(psi)
    dt = np.diff(fine)
    x = np.concatenate([[0.0], np.cumsum(0.5 * (vx[1:] + vx[:-1]) * dt)])
    y = np.concatenate([[0.0], np.cumsum(0.5 * (vy[1:] + vy[:-1]) * dt)])
    v, vd, w, psi = _unicycle(t)
    z = np.zeros_like(t)
    pos = np.c_[np.interp(t, fine, x), np.interp(t, fine, y), z]
    quat = Rotation.from_euler("z", psi[:, None]).as_quat()
    # the IMU (base_link axes, at its origin): f = a − g = (v̇, v ω, g) at the true times
    f = np.c_[vd, v * w, np.full_like(t, G0)] + noise * rng.standard_normal((n, 3))
    rate = np.c_[z, z, w] + 0.003 * rng.standard_normal((n, 3)) if gyro else np.zeros((n, 3))
    ti = to + int(round(offset * 1e9))
    slow = np.zeros(n)
    kick = twist_noise * np.sqrt(1 - 0.98 ** 2) * rng.standard_normal(n)
    for i in range(1, n):  # AR(1), ρ = 0.98 (a fixture's few thousand samples)
        slow[i] = 0.98 * slow[i - 1] + kick[i]
    lin = np.c_[twist_scale * v + slow, z, z]
    topics = {
        "/odom": ("nav_msgs/msg/Odometry", odometry_msgs(to, pos, quat, lin,
                                                          np.c_[z, z, w])),
        "/imu": ("sensor_msgs/msg/Imu", imu_msgs(ti, rate, f, frame_id="base_link")),
    }
    return write_ros1_bag(path, topics)


def _accel_offsets(path: Path, blocks: int) -> list[tuple[est.Estimate, float]]:
    """The accelerometer's offset estimate on each of ``blocks`` contiguous blocks of its
    intervals (independent realisations of the noise), and J ᵀJ's σ there (the bread before)."""
    mp = map_file(path)
    ctx = context(mp)
    _tw, imus = streams(mp, ctx.names)
    ac = imus[0][1]
    full = _design(ctx, ac)
    _cands, nz = _error_model(ctx, ac, full)
    r = ac.readings[0]
    out = []
    for sel in np.array_split(np.arange(full.K), blocks):
        d = full.subset(sel)
        M = est.bias_matrix(d, "accel")
        P = d.pose_at(r.lever)
        off = est.offset(d, r, P, M, nz.sigma, est.BIAS_LIMIT["accel"])
        w = 1.0 / nz.sigma ** 2
        w = np.where(est._moving(P, d.noise_pose), w, est.STILL_WEIGHT * w.max())
        e = est._fit(d.measured(r, off.value, True), P, M, w, est.BIAS_LIMIT["accel"],
                     False)[0]
        h = max(0.25 * min(d.h_stream, d.h_pose), 1e-4)
        J, ok = est._slope(d, r, P, M, w, off.value, h, True, False, e)
        u = np.sum(J[ok] * e[ok] * w, axis=1)
        out.append((off, float(np.sqrt(est.correlation_length(u[:, None]) * np.sum(u * u))
                               / np.sum(J[ok] ** 2 * w))))
    return out


def test_offset_sigma_is_the_spread_of_the_estimate(tmp_path: Path) -> None:
    """16 blocks of 12 s of one log (independent realisations of the noise): the median σ_τ
    is the standard deviation of τ̂ (no more than 25 % below it: the decisions need it not
    overconfident; at most 60 % above: the cost's wiggles, the noise interpolated with the
    stream's period, move τ̂ less than a white score would), τ̂ is unbiased, and J ᵀJ's σ
    is several times below the spread (the noise's own slope counted as information)."""
    got = _accel_offsets(_bag(tmp_path / "log.bag", 0.04, 5, duration=192.0, noise=0.1), 16)
    taus = np.array([o.value for o, _ in got])
    sigs = np.array([o.sigma for o, _ in got])
    gns = np.array([g for _, g in got])
    spread = float(np.std(taus, ddof=1))
    assert float(np.mean(taus)) == pytest.approx(0.04, abs=3 * spread / np.sqrt(len(taus)))
    assert 0.75 * spread < float(np.median(sigs)) < 1.6 * spread
    assert float(np.median(gns)) < 0.3 * spread


def _accel_line(path: Path) -> MeasuredResult:
    rep = measured_report(map_file(path))
    return next(r for r in rep.results if isinstance(r, MeasuredResult)
                and r.source.endswith("linear_acceleration"))


def test_late_imu_fails_time_offset_below_the_motion_ratio(tmp_path: Path,
                                                           monkeypatch: pytest.MonkeyPatch
                                                           ) -> None:
    """Stamps 150 ms late, the gyro not filled (it lends no offset): the accelerometer's
    motion is below 3x its increments' noise, but
    τ̂ is pinned (> 5σ, likelihood ratio > 25) and beyond one 20 ms step + 3σ: it fails
    ``time offset`` with τ̂ = 150 ms within 3σ; on time it passes."""
    ratios: list[float] = []
    real = measured.excitation

    def spy(*a, **k):  # noqa: ANN002, ANN003, ANN202
        out = real(*a, **k)
        ratios.append(out[0])
        return out

    monkeypatch.setattr(measured, "excitation", spy)
    late = _accel_line(_bag(tmp_path / "late.bag", 0.15, 1, duration=90.0, noise=0.4,
                            gyro=False))
    off = late.time_offset
    assert ratios[-1] < measured.MIN_MOTION  # the regime: motion within 3x the noise
    assert late.status == "fail" and late.cause == "time offset", late.detail_verbose
    assert off["value"] == pytest.approx(0.15, abs=3 * off["sigma"])
    on_time = _accel_line(_bag(tmp_path / "on_time.bag", 0.0, 1, duration=90.0, noise=0.4,
                               gyro=False))
    assert on_time.status == "pass", on_time.detail_verbose
    assert abs(on_time.time_offset["value"]) < 5 * on_time.time_offset["sigma"] + 0.02


def test_a_component_the_pose_does_not_move_in_is_left_out() -> None:
    """A planar pose's z increments are exactly 0, the x ones move: only x is used."""
    P = np.c_[np.sin(np.arange(200) / 9.0), 1e-4 * np.cos(np.arange(200)), np.zeros(200)]
    assert est._moving(P, np.array([1e-3, 1e-3, 0.0])).tolist() == [True, False, False]


def _twist_line(path: Path) -> MeasuredResult:
    rep = measured_report(map_file(path))
    return next(r for r in rep.results if isinstance(r, MeasuredResult)
                and r.source.endswith("twist.linear"))


@pytest.mark.parametrize("slow", [0.0, 0.3])
def test_a_pass_states_the_scale_it_cannot_tell(tmp_path: Path, slow: float) -> None:
    """twist.linear × 1.04: with the twist exact it fails ``scale`` (σ_k ≪ 1 %); with a slow
    0.3 m/s disagreement (ρ 0.98) σ_k is several %, and a pass must not claim more than the
    data hold: the smallest scale it would fail, max(2 %, 5σ_k), is beyond the 4 % planted,
    in the JSON and on the line."""
    ln = _twist_line(_bag(tmp_path / "odom.bag", 0.0, 2, duration=60.0, gyro=False,
                          twist_scale=1.04, twist_noise=slow))
    k = ln.estimates["scale"]
    assert k["detectable"] == pytest.approx(max(0.02, 5 * k["sigma"]))
    if ln.status == "fail":
        assert slow == 0.0 and ln.cause == "scale", ln.detail_verbose
        assert k["value"] == pytest.approx(1.04, abs=3 * k["sigma"] + 1e-3)
    else:
        assert slow > 0.0 and k["detectable"] > 0.04, ln.detail_verbose
        assert f"(±{100 * k['detectable']:.2g} % would pass)" in ln.detail


def _rest_bag(path: Path, offset: float, seed: int, duration: float = 30.0) -> Path:
    """A robot at rest: /odom at 50 Hz with 2 mm white position noise (an estimator's jitter),
    /imu (base_link) at 200 Hz, f = (0, 0, g) + 0.03 m/s² white noise, stamps late by
    ``offset`` s, its angular velocity not filled."""
    rng = np.random.default_rng(seed)
    n = int(duration * RATE)
    to = T0_NS + np.round(np.arange(n) * 1e9 / RATE).astype(np.int64)
    z = np.zeros(n)
    pos = np.c_[1.0 + 0.002 * rng.standard_normal(n), 2.0 + 0.002 * rng.standard_normal(n), z]
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    m = 4 * n
    ti = T0_NS + np.round(np.arange(m) * 1e9 / (4 * RATE)).astype(np.int64)
    f = np.c_[np.zeros(m), np.zeros(m), np.full(m, G0)] + 0.03 * rng.standard_normal((m, 3))
    topics = {
        "/odom": ("nav_msgs/msg/Odometry", odometry_msgs(to, pos, quat, np.zeros((n, 3)),
                                                          np.zeros((n, 3)))),
        "/imu": ("sensor_msgs/msg/Imu", imu_msgs(ti + int(round(offset * 1e9)),
                                                 np.zeros((m, 3)), f, frame_id="base_link")),
    }
    return write_ros1_bag(path, topics)


@pytest.mark.parametrize("offset", [0.0, 0.1])
def test_at_rest_an_offset_of_noise_is_no_offset(tmp_path: Path, offset: float) -> None:
    """At rest the pose's increments are its own noise and a shift only aligns noise: the
    accelerometer's offset, whatever it fits, must not fail the line (gravity is still
    judged: the line passes)."""
    ln = _accel_line(_rest_bag(tmp_path / "rest.bag", offset, 3))
    assert ln.status == "pass", ln.detail_verbose
