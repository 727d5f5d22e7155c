"""The error model's pieces and the mount's estimators against closed forms."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from rotframes.errors import ParameterError
from rotframes.formats.selection import parse_imu_rotation
from rotframes.replay.foreign import error_model as em
from rotframes.replay.foreign.estimates import correlation_length, estimate_offset, lsq_scale
from rotframes.replay.foreign.mount import wahba


def test_robust_noise_ignores_outliers() -> None:
    rng = np.random.default_rng(1)
    t = np.linspace(0, 10, 20_000)
    x = np.c_[np.sin(t), np.cos(2 * t), t] + 0.01 * rng.standard_normal((t.size, 3))
    x[::500] += 5.0  # 40 glitches
    assert em.robust_noise(x) == pytest.approx(0.01 * np.sqrt(3), rel=0.05)


def test_stamp_jitter() -> None:
    rng = np.random.default_rng(2)
    t = np.arange(10_000) * 0.005 + 1e-4 * rng.standard_normal(10_000)
    assert em.stamp_jitter(t) == pytest.approx(1e-4, rel=0.05)
    assert em.stamp_jitter(np.arange(100) * 0.01) == pytest.approx(0.0, abs=1e-12)


def test_tolerance_terms() -> None:
    tol = em.tolerance(0.3, np.array([0.4, 0.0]), np.array([0.0, 2.0]), 0.01, 0.0)
    assert tol == pytest.approx([3 * 0.5, 3 * 0.3 + 2.0 * 0.01])
    ratio = np.r_[np.full(999, 0.3), 50.0]
    out = em.outliers(ratio)
    assert out.sum() == 1 and em.fit_statistic(ratio, ~out) == pytest.approx(0.3)
    assert not em.outliers(np.r_[np.full(900, 0.3), np.full(100, 50.0)]).any()


@pytest.mark.parametrize("text,expected", [
    ("0,0,0,2", (0.0, 0.0, 0.0, 1.0)),
    ("0,0,90", (0.0, 0.0, np.sqrt(0.5), np.sqrt(0.5))),
    ("180,0,0", (1.0, 0.0, 0.0, 0.0)),
])
def test_parse_imu_rotation(text: str, expected: tuple[float, ...]) -> None:
    q = np.array(parse_imu_rotation(text))
    assert abs(float(np.dot(q, expected))) == pytest.approx(1.0)


def test_parse_imu_rotation_rpy_order() -> None:
    """roll, pitch, yaw as tf2's setRPY: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = np.radians([10.0, 20.0, 30.0])
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    got = Rotation.from_quat(parse_imu_rotation("10,20,30")).as_matrix()
    assert got == pytest.approx(rz @ ry @ rx)


@pytest.mark.parametrize("bad", ["1,2", "a,b,c", "0,0,0,0", "nan,0,0"])
def test_parse_imu_rotation_errors(bad: str) -> None:
    with pytest.raises(ParameterError, match="--imu-rotation"):
        parse_imu_rotation(bad)


def test_wahba_recovers_a_rotation() -> None:
    rng = np.random.default_rng(3)
    Q = Rotation.from_rotvec([0.3, -1.2, 2.0]).as_matrix()
    ref = rng.standard_normal((500, 3))
    obs = ref @ Q.T + 1e-3 * rng.standard_normal((500, 3))
    got, cov = wahba([obs], [ref], [1e6])
    assert np.degrees(Rotation.from_matrix(got.T @ Q).magnitude()) < 0.02
    # info = Σ w (|u|² I − u uᵀ) ≈ 1e6 · 500 · 2 I: σ_θ ≈ 3.2e-5 rad per axis
    assert np.sqrt(np.diag(cov)) == pytest.approx(np.full(3, 1 / np.sqrt(1e9)), rel=0.2)
    # references along one axis: the rotation about it is undetermined
    _, cov1 = wahba([obs[:, :1] * 0 + np.array([[0, 0, 1.0]]) @ Q.T],
                    [np.tile([0.0, 0.0, 1.0], (500, 1))], [1.0])
    assert not np.isfinite(cov1).all()


def test_scale_and_offset_closed_form() -> None:
    rng = np.random.default_rng(4)
    t = np.arange(20_000) * 0.005
    truth = lambda s: np.c_[np.sin(0.9 * s), np.cos(1.3 * s), np.sin(0.4 * s + 1)]  # noqa: E731
    m = 1.07 * truth(t - 0.0123) + 0.01 * rng.standard_normal((t.size, 3))
    k, sk, _ = lsq_scale(1.07 * truth(t), truth(t), intercept=False)
    assert k == pytest.approx(1.07) and sk < 1e-9

    def predict_at(times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return truth(times), np.ones(times.shape[0], bool)

    off = estimate_offset(t, m, predict_at, lambda tau: 0.5, (t > 1) & (t < t[-1] - 1))
    assert off is not None and off.significant
    assert off.value == pytest.approx(0.0123, abs=3 * off.sigma + 1e-5)
    assert off.sigma < 1e-3
    # a flat cost (a constant prediction): no offset is significant
    flat = estimate_offset(t, m, lambda s: (np.ones((s.shape[0], 3)), np.ones(s.shape[0], bool)),
                           lambda tau: 0.5, (t > 1) & (t < t[-1] - 1))
    assert flat is None or not flat.significant


def test_correlation_length() -> None:
    rng = np.random.default_rng(5)
    white = rng.standard_normal((50_000, 3))
    assert correlation_length(white) < 1.5
    ar = lfilter([1.0], [1.0, -0.9], white, axis=0)  # AR(1), ρ = 0.9: 1 + 2ρ/(1 − ρ) = 19
    assert correlation_length(ar) == pytest.approx(19.0, rel=0.2)
