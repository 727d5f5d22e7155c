"""Every file a reader opens is an input of the output guard, special files are never
replaced, and every output's ``.part`` is made exclusively (issue 30).

KITTI poses and times.txt are plain text, the EuRoC folder comes from plain-text CSV, the
rosbag2 folder from rosbags' writer.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from rotframes.cli import main

from ..formats.writers import (
    imu_msgs,
    odometry_msgs,
    write_euroc_groundtruth,
    write_euroc_imu,
    write_rosbag2,
)

N = 120


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def _motion(n: int = N):
    t = np.arange(n) * 0.05
    t_ns = (1_000_000_000 + np.round(t * 1e9)).astype(np.int64)
    pos = np.stack([np.cos(t), np.sin(t), 0.1 * t], 1)
    h = 0.5 * 0.3 * t
    q = np.stack([np.zeros(n), np.zeros(n), np.sin(h), np.cos(h)], 1)
    return t_ns, pos, q


def _kitti(d):
    t_ns, pos, q = _motion()
    lines = []
    for k in range(N):
        c, s = float(np.cos(0.3 * k * 0.05)), float(np.sin(0.3 * k * 0.05))
        x, y, z = (float(v) for v in pos[k])
        lines.append(f"{c!r} {-s!r} 0 {x!r} {s!r} {c!r} 0 {y!r} 0 0 1 {z!r}")
    (d / "00.txt").write_text("\n".join(lines) + "\n")
    (d / "times.txt").write_text("".join(f"{k * 0.05:.6e}\n" for k in range(N)))
    return d / "00.txt"


def _euroc(d):
    t_ns, pos, q = _motion()
    gt = d / "mav0" / "state_groundtruth_estimate0"
    imu = d / "mav0" / "imu0"
    gt.mkdir(parents=True)
    imu.mkdir()
    z = np.zeros((N, 3))
    write_euroc_groundtruth(gt / "data.csv", t_ns, pos, q, z, z, z)
    write_euroc_imu(imu / "data.csv", t_ns, z, z + [0, 0, 9.81])
    return d / "mav0"


def _bag(d):
    t_ns, pos, q = _motion()
    z = np.zeros((N, 3))
    topics = {"/odom": ("nav_msgs/msg/Odometry",
                        odometry_msgs(t_ns, pos, q, z, z, "odom", "base_link")),
              "/imu": ("sensor_msgs/msg/Imu", imu_msgs(t_ns, z, z + [0, 0, 9.81], "base_link"))}
    return write_rosbag2(d / "bag", topics)


@pytest.mark.parametrize(("make", "target"), [
    (_kitti, "times.txt"),
    (_euroc, "mav0/imu0/data.csv"),
    (_euroc, "mav0/state_groundtruth_estimate0/data.csv"),
    (_bag, "bag/metadata.yaml"),
])
def test_a_file_the_reader_opens_is_never_an_output(capsys, tmp_path, make, target):
    log = make(tmp_path)
    victim = tmp_path / target
    before = victim.read_bytes()
    for flag in ("--json",):
        code, _out, err = _run(capsys, "check", log, flag, victim, "--force")
        assert code == 2 and "is the input" in err and len(err.strip().splitlines()) == 1, err
        assert victim.read_bytes() == before
    link = tmp_path / "link.json"
    link.symlink_to(victim)
    code, _out, err = _run(capsys, "check", log, "--json", link, "--force")
    assert code == 2 and "is the input" in err, err
    assert victim.read_bytes() == before


def test_check_of_kitti_with_times_still_writes_its_report(capsys, tmp_path):
    log = _kitti(tmp_path)
    code, _out, err = _run(capsys, "check", log, "--json", tmp_path / "r.json")
    assert code in (0, 1, 3) and (tmp_path / "r.json").stat().st_size > 0, err


def test_special_outputs_are_refused_not_replaced(capsys, tmp_path):
    log = _kitti(tmp_path)
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    link = tmp_path / "stdout"
    link.symlink_to(fifo)  # as /dev/stdout -> /proc/self/fd/1 -> a pipe
    for out in (fifo, link, "/dev/null"):
        code, _out, err = _run(capsys, "check", log, "--json", out, "--force")
        assert code == 2 and "not a regular file" in err, err
        assert len(err.strip().splitlines()) == 1
    assert link.is_symlink() and os.readlink(link) == str(fifo)
    assert not (tmp_path / "stdout.part").exists()


def test_sweep_index_part_is_never_followed(capsys, tmp_path):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me\n")
    out = tmp_path / "sweep"
    out.mkdir()
    (out / "index.parquet.part").symlink_to(victim)
    code, _out, err = _run(capsys, "sweep", "turntable-spiral", "-p", "omega=0.5,1", "--steps",
                           "51", "--out", out, "--workers", "0", "--force")
    assert code == 2 and "index.parquet.part: exists (a symlink)" in err, err
    assert victim.read_text() == "keep me\n"
    assert not list(out.glob("*.mcap")) and not list(out.glob("*.rrd"))  # refused first


@pytest.mark.parametrize("name", ["demo.mcap", "demo.png", "demo.rrd"])
def test_demo_needs_force_to_replace_its_outputs(capsys, tmp_path, name):
    (tmp_path / name).write_text("mine\n")
    code, out, err = _run(capsys, "demo", "--out", tmp_path)
    assert code == 2 and f"{name}: exists (use --force" in err, err
    assert (tmp_path / name).read_text() == "mine\n" and not out


def test_demo_figure_never_written_through_a_symlink(tmp_path):
    from rotframes.formats.files import output_path, write_output

    victim = tmp_path / "victim.png"
    victim.write_bytes(b"keep")
    link = tmp_path / "demo.png"
    link.symlink_to(victim)
    write_output(output_path(link, force=True), lambda p: p.write_bytes(b"new figure"))
    assert victim.read_bytes() == b"keep"
    assert not link.is_symlink() and link.read_bytes() == b"new figure"
