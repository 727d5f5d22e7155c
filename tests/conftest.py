"""Shared test helpers: an independent high-order finite difference."""

from __future__ import annotations

import numpy as np
import pytest

# Central-difference weights for the first derivative, 8th order (offsets -4..4).
_W8 = np.array([1 / 280, -4 / 105, 1 / 5, -4 / 5, 0.0, 4 / 5, -1 / 5, 4 / 105, -1 / 280])


def fd8(t: np.ndarray, x: np.ndarray) -> tuple[slice, np.ndarray]:
    """d/dt of x (first axis = time, uniform t) on the interior samples 4..N-5."""
    h = t[1] - t[0]
    assert np.allclose(np.diff(t), h, rtol=1e-9, atol=0), "fd8 needs uniform steps"
    n = x.shape[0]
    out = np.zeros((n - 8,) + x.shape[1:])
    for k, w in enumerate(_W8):
        if w:
            out += w * x[k:n - 8 + k]
    return slice(4, n - 4), out / h


@pytest.fixture
def fd():
    return fd8
