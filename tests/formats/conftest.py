"""Simulated streams for the foreign-reader tests: stamps, smooth poses, twists, IMU."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest
from scipy.spatial.transform import Rotation


@dataclass
class Motion:
    t_ns: np.ndarray  # (n,) int64, jittered, increasing
    position: np.ndarray  # (n, 3)
    quat: np.ndarray  # (n, 4) xyzw, as scipy gives it (not renormalised by the readers)
    linear: np.ndarray  # (n, 3)
    angular: np.ndarray  # (n, 3)
    accel: np.ndarray  # (n, 3)


def make_motion(n: int, rate_hz: float = 100.0, t0_ns: int = 1_700_000_000_123_456_789,
                seed: int = 0) -> Motion:
    rng = np.random.default_rng(seed)
    dt = int(round(1e9 / rate_hz))
    t_ns = t0_ns + np.arange(n, dtype=np.int64) * dt + rng.integers(0, dt // 10, n)
    t = (t_ns - t0_ns) * 1e-9
    position = np.stack([np.cos(0.3 * t) * 2.0, np.sin(0.3 * t) * 2.0, 0.1 * t], axis=1)
    position += rng.normal(0, 1e-3, position.shape)
    rotvec = np.stack([0.1 * np.sin(t), 0.2 * np.cos(0.5 * t), 0.3 * t], axis=1)
    quat = Rotation.from_rotvec(rotvec).as_quat()
    return Motion(t_ns, position, quat, rng.normal(0, 1, (n, 3)), rng.normal(0, 0.5, (n, 3)),
                  rng.normal(0, 3, (n, 3)))


@pytest.fixture
def motion():
    return make_motion
