"""Degenerate logs and out-of-range options through the CLI (issue 30): one clear line and
the right exit code, no traceback, no numpy warning, no value silently wrong.

Logs are plain text (TUM, EuRoC, KITTI) written here, and PX4 ULogs by pyulog's writer.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rotframes.cli import main
from rotframes.errors import ParameterError
from rotframes.formats.kitti import read_kitti
from rotframes.formats.read import read_foreign
from rotframes.formats.selection import Selection

from ..formats.ulog_writer import px4_topics, write_ulog
from ..formats.writers import write_euroc_groundtruth, write_tum

N = 600
PX4 = Path(__file__).resolve().parents[1] / "data" / "px4" / "px4_sitl_tagged_trimmed.ulg"


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err.strip().splitlines()


def _motion(n: int = N):
    """A helix at 100 Hz turning at 0.8 rad/s about z: stamps, b, q (x, y, z, w), ∂b/∂t."""
    t = np.arange(n) * 0.01
    t_ns = (10**9 + np.round(t * 1e9)).astype(np.int64)
    pos = np.stack([np.cos(t), np.sin(t), 0.1 * t], 1)
    h = 0.4 * t
    q = np.stack([np.zeros(n), np.zeros(n), np.sin(h), np.cos(h)], 1)
    v = np.stack([-np.sin(t), np.cos(t), np.full(n, 0.1)], 1)
    return t_ns, pos, q, v


@pytest.mark.parametrize("option", [
    ["--imu-rotation", "1e300,1e300,0,0"], ["--lever-arm", "1e200,0,0"],
    ["--gravity", "1e308,0,0"], ["--gravity", "nan,0,0"], ["--lever-arm", "1,2"],
    ["--rate", "1e-9"], ["--rate", "2e9"], ["--imu-rotation", "1e5,0,0"],
])
def test_numeric_options_bounded(capsys, option):
    with pytest.raises(SystemExit) as exc:  # argparse's one line
        main(["check", str(PX4), *option])
    err = capsys.readouterr().err.strip().splitlines()
    assert exc.value.code == 2 and len(err) == 1 and f"argument {option[0]}" in err[0], err
    assert "magnitude at most" in err[0] or "sample rate from" in err[0]


def _kitti(path: Path, n: int = 300) -> Path:
    lines = []
    for k in range(n):
        c, s = float(np.cos(0.01 * k)), float(np.sin(0.01 * k))
        lines.append(f"{c!r} {-s!r} 0 {0.1 * k!r} {s!r} {c!r} 0 0 0 0 1 0")
    path.write_text("\n".join(lines) + "\n")
    return path


def test_kitti_rate_never_wraps_int64(tmp_path):
    path = _kitti(tmp_path / "00.txt")
    with pytest.raises(ParameterError, match="int64 ns stamps"):
        read_kitti(path, rate=1e-9)  # 300 poses 1e18 ns apart: past int64
    log = read_kitti(path, rate=10.0)
    assert np.array_equal(log.poses[0].t_ns, np.arange(300) * 100_000_000)


def test_kitti_and_tum_first_line_with_a_trailing_comment(capsys, tmp_path):
    k = _kitti(tmp_path / "00.txt")
    k.write_text(k.read_text().replace("\n", "  # pose 0\n", 1))
    assert read_foreign(k, Selection(rate=10.0)).format == "kitti"
    t_ns, pos, q, _v = _motion(50)
    tum = write_tum(tmp_path / "t.txt", t_ns, pos, q, comment="")
    tum.write_text(tum.read_text().replace("\n", " # first pose\n", 1))
    log = read_foreign(tum)
    assert log.format == "tum" and log.poses[0].t_ns.shape == (50,)


def test_a_form_feed_line_is_named(capsys, tmp_path):
    t_ns, pos, q, _v = _motion(50)
    tum = write_tum(tmp_path / "t.txt", t_ns, pos, q)
    lines = tum.read_text().splitlines(keepends=True)
    tum.write_text("".join(lines[:5]) + "\f\n" + "".join(lines[5:]))
    code, _out, err = _run(capsys, "check", tum)
    assert code == 2 and len(err) == 1 and "line 6: not text (byte 0x0c" in err[0], err


def test_tum_quaternions_scaled_by_1e160(capsys, tmp_path):
    t_ns, pos, q, _v = _motion()
    big = write_tum(tmp_path / "big.txt", t_ns, pos, q * 1e160)
    log = read_foreign(big)
    qs = log.poses[0].quat_xyzw
    assert np.isfinite(np.linalg.norm(qs, axis=1)).all()
    # the same rotation: the unit quaternions agree to rounding
    assert np.allclose(qs / np.linalg.norm(qs, axis=1, keepdims=True), q, atol=1e-15)
    code, _out, err = _run(capsys, "inspect", big)
    assert code == 0 and not err, err
    code, _out, err = _run(capsys, "import", big, "-o", tmp_path / "big.rrd")
    assert code == 0 and not err, err


def test_nan_attitudes_dropped_with_a_count(capsys, tmp_path):
    t_ns, pos, q, _v = _motion()
    q[100:400] = np.nan
    tum = write_tum(tmp_path / "nan.txt", t_ns, pos, q)
    code, out, err = _run(capsys, "check", tum)
    assert code in (0, 3), err
    assert len(err) == 1 and "300 samples not finite (first at sample 100): dropped, 300 of " \
        "600 kept" in err[0], err
    assert "2 segments" in out  # the gap is never bridged by a spline


def test_px4_nan_attitudes_counted(capsys, tmp_path):
    topics = px4_topics(seconds=6.0)
    topics[("vehicle_attitude", 0)]["q"][100:400] = np.nan
    path = write_ulog(tmp_path / "nan.ulg", topics)
    code, _out, err = _run(capsys, "check", path, "--pose", "vehicle_local_position")
    lines = [e for e in err if "vehicle_attitude q: 300 samples not finite" in e]
    assert code in (0, 1) and len(lines) == 1, err


def _euroc(path: Path, t_ns, pos, q, v) -> Path:
    z = np.zeros((t_ns.shape[0], 3))
    return write_euroc_groundtruth(path, t_ns, pos, q, v, z, z)


def test_euroc_repeated_lines_dropped_with_a_count_and_a_verdict(capsys, tmp_path):
    t_ns, pos, q, v = _motion()
    idx = np.sort(np.r_[np.arange(N), np.arange(200, 210)])  # 10 lines written twice
    gt = _euroc(tmp_path / "gt.csv", t_ns[idx], pos[idx], q[idx], v[idx])
    code, out, err = _run(capsys, "check", gt)
    assert code == 0, (out, err)
    assert any("v_RS_R_x v_RS_R_y v_RS_R_z: 10 stamps that repeat or go back (first at "
               "sample 201): dropped, 600 of 610 kept" in e for e in err), err
    assert not [e for e in err if "encountered" in e]  # no numpy warning
    assert "nan" not in out and "PASS  measured" in out


def test_euroc_duplicated_column_refused(capsys, tmp_path):
    t_ns, pos, q, v = _motion(50)
    gt = _euroc(tmp_path / "gt.csv", t_ns, pos + [2.0, 0, 0], q, v)
    lines = gt.read_text().splitlines(keepends=True)
    gt.write_text(lines[0].replace("b_w_RS_S_x", "p_RS_R_x") + "".join(lines[1:]))
    code, _out, err = _run(capsys, "check", gt)
    assert code == 2 and len(err) == 1 and "p_RS_R_x twice" in err[0], err


def test_import_of_a_missing_file_says_so(capsys, tmp_path):
    code, _out, err = _run(capsys, "import", tmp_path / "missing.txt", "-o", tmp_path / "x.rrd")
    assert code == 2 and len(err) == 1 and "missing.txt: no such file" in err[0], err


def test_residuals_must_be_an_rrd(capsys, tmp_path):
    t_ns, pos, q, _v = _motion(50)
    tum = write_tum(tmp_path / "t.txt", t_ns, pos, q)
    code, _out, err = _run(capsys, "check", tum, "--residuals", tmp_path / "out.csv")
    assert code == 2 and len(err) == 1 and "name it OUT.rrd" in err[0], err
    assert not (tmp_path / "out.csv").exists()


@pytest.mark.parametrize("kw", [{"gravity": (1e308, 0.0, 0.0)}, {"lever_arm": "1e200,0,0"},
                                {"imu_rotation": "1e300,1e300,0,0"}, {"rate": 1e-9},
                                {"gravity": (float("nan"), 0.0, 0.0)}])
def test_the_api_applies_the_same_bounds(kw):
    with pytest.raises(ParameterError, match="magnitude at most|sample rate from") as exc:
        Selection.parse(**kw)  # what rotframes.check and the CLI parse the options with
    assert "\n" not in str(exc.value)
