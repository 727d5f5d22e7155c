"""The finite-difference stencils of the derivative checks against plain computations."""

from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("half", [0, 1, 3, 4, 7])
def test_rolling_max_by_doubling_equals_the_plain_window_max(half):
    from rotframes.replay.finite_diff import rolling_max

    x = np.random.default_rng(half).normal(size=101)
    want = np.array([x[max(0, i - half):i + half + 1].max() for i in range(x.size)])
    np.testing.assert_array_equal(rolling_max(x, half), want)


@pytest.mark.parametrize("uniform", [True, False])
def test_fused_residual_norms_equal_the_stencil_derivative(uniform):
    """The derivative check's fused per-component path against the generic stencils."""
    from rotframes.replay import finite_diff as fdm

    rng = np.random.default_rng(3)
    t = np.linspace(0.0, 3.0, 400) if uniform else np.sort(rng.uniform(0.0, 3.0, 400))
    x = np.stack([np.sin(t), np.cos(2 * t), t ** 3])
    want = np.stack([np.cos(t), -2 * np.sin(2 * t), 3 * t ** 2])
    st = fdm.stencils(t)
    d7, e = fdm.derivative(st, x)
    core = slice(0, t.size)
    res, trunc, size = fdm.residual_norms(st, x, want, core)
    np.testing.assert_allclose(res, np.linalg.norm(d7 - want, axis=0), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(trunc, np.linalg.norm(e, axis=0), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(size, np.linalg.norm(want, axis=0), rtol=1e-4)
    assert res.max() < 1e-4 and trunc.max() > 0
