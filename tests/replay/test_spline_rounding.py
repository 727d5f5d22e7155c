"""The spline-form derivative checks on imports of noise-free trajectories (issue 30): a pose
at rest (every derivative is the spline's rounding) and a helix in exact closed form (the
S'-component pairs, whose trapezoid on a spline's step lacks the motion's b⁗) pass their own
checks, and a planted fault of the size those allowances add is still seen.

TUM files written as plain text; the import and the check through the CLI and the API.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.cli import main
from rotframes.replay.checks import check_run
from rotframes.run import Run
from tests.formats.writers import write_tum

N = 600


def _stamps() -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(N) * 0.01
    return t, (10**9 + np.round(t * 1e9)).astype(np.int64)


def _imported(tmp_path: Path, pos: np.ndarray, q: np.ndarray) -> Run:
    _t, t_ns = _stamps()
    tum = write_tum(tmp_path / "traj.txt", t_ns, pos, q)
    out = tmp_path / "traj.rrd"
    assert main(["import", str(tum), "-o", str(out)]) == 0
    return rotframes.load(out)


def _derivatives(run: Run) -> dict[str, str]:
    rep = check_run(run)
    return {r.name: r.status for r in rep.results if r.cls == "derivatives"}


def test_a_pose_at_rest_passes_its_spline_checks(tmp_path: Path) -> None:
    pos = np.tile([1.0, 2.0, 3.0], (N, 1))
    q = np.tile([0.0, 0.0, 0.2, np.sqrt(1 - 0.04)], (N, 1))
    run = _imported(tmp_path, pos, q)
    # the spline's derivatives of constant samples are its rounding, ~EPS |b| / h
    assert np.abs(run.vectors["b_S"]).max() < 1e-10
    st = _derivatives(run)
    assert st and all(s == "pass" for s in st.values()), st


def test_a_helix_passes_its_frame_derivative_checks(tmp_path: Path) -> None:
    t, _ = _stamps()
    pos = np.stack([np.cos(t), np.sin(t), 0.1 * t], 1)  # a circle at 1 rad/s, turning at 0.8
    h = 0.4 * t
    q = np.stack([np.zeros(N), np.zeros(N), np.sin(h), np.cos(h)], 1)
    run = _imported(tmp_path, pos, q)
    st = _derivatives(run)
    frame = {k: s for k, s in st.items() if k.startswith("d/dt_S' ") and "ω" not in k}
    assert len(frame) >= 4 and all(s == "pass" for s in frame.values()), st
    linear = {k: s for k, s in st.items() if "ω" not in k}
    assert all(s == "pass" for s in linear.values()), st


@pytest.mark.parametrize("size", [1e-3, 1e-2])
def test_a_planted_derivative_fault_is_still_seen(tmp_path: Path, size: float) -> None:
    """An error of ``size`` m/s² in b̈ for 0.2 s (≥ 2e-6 m/s of ḃ over one 16-step span): far
    above the rounding floor (~1e-11 m/s) and the step allowances (~1e-8 m/s a span)."""
    t, _ = _stamps()
    pos = np.stack([np.cos(t), np.sin(t), 0.1 * t], 1)
    h = 0.4 * t
    q = np.stack([np.zeros(N), np.zeros(N), np.sin(h), np.cos(h)], 1)
    run = _imported(tmp_path, pos, q)
    vec = dict(run.vectors)
    bad = vec["b_SS"].copy()
    bad[300:320, 0] += size
    vec["b_SS"] = bad
    st = _derivatives(Run(run.t, run.R, vec, run.meta))
    assert st["d/dt_S ḃ_S = b̈_S"] == "fail", st
