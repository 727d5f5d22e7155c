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


def _sigkill_when_ready(proc, ready) -> None:  # noqa: ANN001 - subprocess.Popen, callable
    """Wait for ``ready()`` (a recorder has written something), then SIGKILL ``proc`` while
    it is still running, the way a crash or an OOM kill would stop it."""
    import os
    import signal

    try:
        ready()
        assert proc.poll() is None, "the recorder finished before it could be killed"
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait(timeout=30)
    assert proc.returncode == -signal.SIGKILL


@pytest.fixture
def sigkill_when_ready():
    """:func:`_sigkill_when_ready` for the recorder-killing tests of both formats."""
    return _sigkill_when_ready
