"""KITTI odometry poses written with plain text from a known motion: read, import, check
(nothing measured), inspect, and the bad-input lines."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import rotframes
from rotframes.cli import main
from rotframes.formats.kitti import read_kitti
from rotframes.formats.registry import detect
from rotframes.formats.selection import Selection
from rotframes.replay.foreign.frontend import map_file


def motion(n: int, dt: float = 0.1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A car on a circle (camera axes: x right, y down, z forward): t (n,), R (n,3,3), p (n,3).

    The camera drives forward along z at 10 m/s, turning about its −y axis (up) at 0.2 rad/s:
    centre 50 m to its right... ``p = (50 (1 − cos ψ), 0, 50 sin ψ)``, ψ = 0.2 t, with
    R = Rot_y(ψ) (camera -> first camera).
    """
    t = np.arange(n) * dt
    psi = 0.2 * t
    R = Rotation.from_rotvec(np.stack([0 * t, psi, 0 * t], 1)).as_matrix()
    p = np.stack([50 * (1 - np.cos(psi)), 0 * t, 50 * np.sin(psi)], 1)
    return t, R, p


def write_kitti(path: Path, R: np.ndarray, p: np.ndarray) -> Path:
    rows = np.concatenate([R, p[:, :, None]], axis=2).reshape(len(p), 12)
    np.savetxt(path, rows, fmt="%.9e")
    return path


@pytest.fixture
def seq(tmp_path: Path) -> tuple[Path, np.ndarray, np.ndarray, np.ndarray]:
    t, R, p = motion(300)
    f = write_kitti(tmp_path / "00.txt", R, p)
    (tmp_path / "times.txt").write_text("".join(f"{x:.6e}\n" for x in t))
    return f, t, R, p


def test_read_kitti(seq: tuple[Path, np.ndarray, np.ndarray, np.ndarray]) -> None:
    f, t, R, p = seq
    assert detect(f).kind == "kitti"
    log = read_kitti(f)
    (pose,) = log.poses
    assert (pose.parent, pose.child) == ("cam0", "camera")
    assert np.array_equal(pose.t_ns, np.round(t * 1e9).astype(np.int64))
    assert np.abs(pose.position - p).max() < 1e-7
    assert np.abs(Rotation.from_quat(pose.quat_xyzw).as_matrix() - R).max() < 1e-8
    assert log.coordinates == {"S": "RDF", "Sp": "RDF"}


def test_mapped_motion_closed_form(seq: tuple[Path, np.ndarray, np.ndarray, np.ndarray]) -> None:
    """ḃ_S and ω from the poses against the circle's closed forms, away from the ends."""
    f, t, _, _ = seq
    run = map_file(f).run
    psi = 0.2 * run.t
    v = np.stack([10 * np.sin(psi), 0 * psi, 10 * np.cos(psi)], 1)
    mid = slice(30, -30)
    assert np.abs(run["b_S"][mid] - v[mid]).max() < 1e-3 * 10
    assert np.abs(run["omega"][mid] - [0.0, 0.2, 0.0]).max() < 1e-4


def test_check_import_inspect(seq: tuple[Path, np.ndarray, np.ndarray, np.ndarray],
                              tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = seq[0]
    out = tmp_path / "rep.json"
    assert main(["check", str(f), "--json", str(out)]) == 3  # poses alone: nothing to check
    rep = json.loads(out.read_text())
    assert rep["verdict"] == "nothing to check"
    assert [c["status"] for c in rep["checks"]] == ["skip"]  # nothing measured to hold
    assert main(["import", str(f), "-o", str(tmp_path / "k.rrd"),
                 "-o", str(tmp_path / "k.mcap")]) == 0
    assert main(["inspect", str(tmp_path / "k.mcap"), "--at", "10"]) == 0
    assert rotframes.load(tmp_path / "k.rrd").meta["view"]["coordinates"] == {"S": "RDF",
                                                                              "Sp": "RDF"}
    assert main(["inspect", str(f), "--at", "10"]) == 0
    assert "[R | t] rows" in capsys.readouterr().out  # the provenance of b and R


def test_rate_instead_of_times(tmp_path: Path) -> None:
    _, R, p = motion(50)
    f = write_kitti(tmp_path / "poses.txt", R, p)
    log = map_file(f, Selection.parse(rate=10)).log
    assert np.array_equal(log.poses[0].t_ns, np.arange(50) * 100_000_000)


def _one_line(capsys: pytest.CaptureFixture[str], argv: list[str], words: str) -> None:
    try:
        code = main(argv)
    except SystemExit as exc:  # an option's own value refused while the line is parsed
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_bad_kitti(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _, R, p = motion(40)
    f = write_kitti(tmp_path / "p.txt", R, p)
    _one_line(capsys, ["check", str(f)], "give --rate HZ")
    with pytest.raises(SystemExit, match="2"):  # argparse's one line
        main(["check", str(f), "--rate", "0"])
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "argument --rate: '0': expected a sample rate" in err[0], err
    lines = f.read_text().splitlines()
    short = tmp_path / "short.txt"
    short.write_text("\n".join(lines[:17] + [" ".join(lines[17].split()[:11])] + lines[18:]))
    _one_line(capsys, ["check", str(short), "--rate", "10"], "line 18: 11 columns, expected 12")
    word = tmp_path / "word.txt"
    word.write_text("\n".join(lines[:5] + [lines[5].replace(lines[5].split()[3], "x1")]
                              + lines[6:]))
    _one_line(capsys, ["check", str(word), "--rate", "10"], "line 6: 'x1' is not a number")
    skew = tmp_path / "skew.txt"
    bad = np.concatenate([R, p[:, :, None]], axis=2).reshape(40, 12)
    bad[9, 0] = 3.0
    np.savetxt(skew, bad)
    _one_line(capsys, ["check", str(skew), "--rate", "10"], "KITTI pose 10: its 3×3 block")
    (tmp_path / "times.txt").write_text("0\n0.1\n")
    _one_line(capsys, ["check", str(f)], "2 times for 40 poses")
