"""The measured checks' evidence a user can look at: ``check --residuals OUT.rrd`` (each
measured check's residual and tolerance against time), ``plot --residuals`` (one panel per
measured check) and ``inspect --at T`` (measured against derived, with the residual).  Logs
written by mcap_ros2; the planted mistake (the accelerometer at O', the lever arm left out)
is read back where it is."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.cli import main
from tests.replay.test_residuals import _columns, _names

from .motions import MOTIONS, Sampling, foreign_log
from .test_foreign_cli import write_log


@pytest.fixture(scope="module")
def bad(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_log(tmp_path_factory.mktemp("ev") / "bad.mcap", "turntable-cart",
                     Sampling(mistakes=frozenset({"no_lever"})))


def test_residuals_rrd_holds_each_measured_series(bad: Path, tmp_path: Path) -> None:
    out = tmp_path / "res.rrd"
    assert main(["check", str(bad), "--residuals", str(out)]) == 1
    rep = rotframes.check(bad, keep_residuals=True)
    cols, names = _columns(out), _names(out)
    lines = [r for r in rep.results if r.cls == "measured" and r.residual.size]
    assert len(lines) == 4
    for r in lines:
        ent = next(e for e in cols if e.startswith("/detail/measured/")
                   and e.endswith(_tail(r.name)))
        t_ns, vals = cols[ent]
        # the series at the stream's own stamps, residual and tolerance, as the check made them
        assert np.array_equal(t_ns, np.round(np.asarray(r.t) * 1e9).astype(np.int64))
        assert np.array_equal(vals[:, 0], r.residual) and np.array_equal(vals[:, 1], r.tolerance)
        assert any(f"[{r.unit}]" in n for n in names[ent])
    acc = next(r for r in lines if "linear_acceleration" in r.name)
    # the intervals where the turntable's lever-arm terms show: most of them
    assert acc.status == "fail" and (acc.residual > acc.tolerance).mean() > 0.5


def _tail(name: str) -> str:
    import re

    return re.sub(r"[^A-Za-z0-9_]+", "_", name).strip("_")[:80]


def test_plot_residuals_one_panel_per_measured_check(bad: Path, tmp_path: Path,
                                                     capsys: pytest.CaptureFixture[str]) -> None:
    png = tmp_path / "res.png"
    assert main(["plot", str(bad), "--residuals", "-o", str(png)]) == 0
    assert "the residuals of 4 measured checks" in capsys.readouterr().out
    import matplotlib.image as mpimg

    img = mpimg.imread(png)
    assert img.shape[0] > img.shape[1] * 0.9  # four stacked panels: a tall figure
    # a trajectory alone has no measured check to draw: one line, exit 2
    pose = foreign_log(MOTIONS["flying-camera"](), Sampling(duration=5.0), imu=False).poses[0]
    from tests.formats.writers import write_tum

    tum = write_tum(tmp_path / "t.txt", pose.t_ns, pose.position, pose.quat_xyzw)
    assert main(["plot", str(tum), "--residuals", "-o", str(tmp_path / "t.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no measured check to plot" in err[0]


def test_inspect_shows_measured_against_derived(bad: Path,
                                                capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["inspect", str(bad), "--at", "5", "--json"]) == 0
    snap = json.loads(capsys.readouterr().out)
    rows = {m["source"]: m for m in snap["measured"]}
    assert set(rows) == {"/odom twist.twist.linear", "/odom twist.twist.angular",
                         "/imu angular_velocity", "/imu linear_acceleration"}
    for m in rows.values():
        assert abs(m["t"] - 5.0) <= 0.2  # the nearest interval of the increments judged
        resid = float(np.linalg.norm(np.subtract(m["measured"], m["derived"])))
        assert resid == pytest.approx(m["residual"], rel=1e-12)
    acc = rows["/imu linear_acceleration"]
    assert acc["status"] == "fail" and acc["residual"] > acc["tolerance"]
    assert main(["inspect", str(bad), "--at", "5"]) == 0
    text = capsys.readouterr().out
    assert "measured against derived from the pose" in text and "|residual|" in text
