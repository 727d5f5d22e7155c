"""Fixtures of the whole suite: an independent high-order finite difference, the recorder
killer, and the logs the format tests read (one module-scoped file per format)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.formats.rrd import writer as rec_rrd
from rotframes.recorders import write_mcap
from rotframes.run import Run
from tests.helpers import write_rrd_file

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


# -- the .mcap logs ------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mcap_spiral() -> Run:
    return rotframes.simulate("turntable-spiral", steps=2001)


@pytest.fixture(scope="module")
def mcap_with_scalars() -> Run:
    """Forces logged, plus scalar extras: every optional part of the layout."""
    base = rotframes.simulate("turntable-projectiles", steps=501)
    scalars = {"tension": np.sin(base.t), "energy": np.cos(base.t) * 1e-300}
    return Run(base.t, base.R, base.vectors, base.meta, scalars=scalars)


@pytest.fixture(scope="module")
def mcap_spiral_file(mcap_spiral: Run, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("mcap") / "spiral.mcap"
    write_mcap(mcap_spiral, path)
    return path


# -- the .rrd recordings ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def rrd_spiral() -> Run:
    return rotframes.simulate("turntable-spiral", steps=301)


@pytest.fixture(scope="module")
def rrd_spiral_file(rrd_spiral: Run, tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_rrd_file(rrd_spiral, tmp_path_factory.mktemp("rrd"))


@pytest.fixture(scope="module")
def rrd_blocks_file(tmp_path_factory: pytest.TempPathFactory) -> tuple[Run, Path]:
    """A 2001-step recording in blocks of 200 rows (11 blocks), for cuts and flips."""
    run = rotframes.simulate("turntable-spiral", steps=2001)
    mp = pytest.MonkeyPatch()
    mp.setattr(rec_rrd, "BLOCK_ROWS", 200)
    try:
        path = write_rrd_file(run, tmp_path_factory.mktemp("blocks"))
    finally:
        mp.undo()
    return run, path
