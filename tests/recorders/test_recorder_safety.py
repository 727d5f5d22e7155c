"""The Recorder loses no data and never lies (issue 22): single samples refused exactly like
the first, a stopped recording says so, the note counts what the .part really holds, .part
files are made exclusively, a live viewer is an optional sink."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

import rotframes
import rotframes.formats.rrd.writer as rec_rrd
from rotframes.errors import RecordError, RunValidationError
from rotframes.kinematics import FrameMotion, ParticleMotion
from rotframes.recorders.live import probe_grpc
from rotframes.replay.load import load_file

from .test_recorder import _frame_and_motion


def _sample(frame: FrameMotion, motion: ParticleMotion, i: int) -> tuple[FrameMotion,
                                                                          ParticleMotion]:
    return (FrameMotion(*(a[i] for a in frame.__dict__.values())),
            ParticleMotion(*(a[i] for a in motion.__dict__.values())))


@pytest.mark.parametrize("field,value", [
    ("omega", 1.0), ("omega", [1.0, 2.0]), ("b", np.zeros((2, 3))), ("R", np.eye(3)[0]),
    ("rp", np.zeros(4)),
])
def test_a_single_sample_of_the_wrong_shape_is_refused_like_the_first(tmp_path, field, value):
    t = np.linspace(0.0, 1.0, 20)
    frame, motion = _frame_and_motion(t)

    def bad(i: int) -> tuple[FrameMotion, ParticleMotion]:
        f, m = _sample(frame, motion, i)
        if field == "rp":
            return f, ParticleMotion(np.asarray(value), m.x_d, m.x_dd)
        return FrameMotion(**{**f.__dict__, field: np.asarray(value)}), m

    messages = []
    for first in (True, False):
        with pytest.raises(RunValidationError) as err, \
                rotframes.Recorder(tmp_path / f"x{first}.mcap") as rec:
            if not first:
                for i in range(5):
                    f, m = _sample(frame, motion, i)
                    rec.append(t=float(t[i]), frame=f, rp=m)
            f, m = bad(5)
            rec.append(t=float(t[5]), frame=f, rp=m)
        messages.append(str(err.value).split(": shape")[0])
    assert messages[0] == messages[1]  # the same refusal, first sample or fast path


def test_after_a_caught_block_error_append_says_the_recording_stopped(monkeypatch, tmp_path):
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 10)
    t = np.linspace(0.0, 1.0, 40)
    frame, motion = _frame_and_motion(t)
    x = motion.x.copy()
    x[15, 0] = np.nan  # found when its block is completed
    path = tmp_path / "x.mcap"
    rec = rotframes.Recorder(path)
    with pytest.raises(RunValidationError, match="non-finite value at sample 15"):
        for i in range(20):
            f, _m = _sample(frame, motion, i)
            rec.append(t=float(t[i]), frame=f, rp=ParticleMotion(x[i], motion.x_d[i],
                                                                motion.x_dd[i]))
    f, m = _sample(frame, motion, 20)
    with pytest.raises(RecordError, match="stopped at an earlier error .*sample 15"):
        rec.append(t=float(t[20]), frame=f, rp=m)
    with pytest.raises(RecordError, match="not finished"):
        rec.close()
    assert not path.exists()
    assert load_file(tmp_path / "x.mcap.part").run.n == 10  # the block before the error


@pytest.mark.parametrize("n", [1_700, 20_018])
def test_the_note_counts_what_each_part_really_holds(tmp_path, n):
    run = rotframes.simulate("turntable-spiral", steps=n)
    paths = [tmp_path / "x.rrd", tmp_path / "x.mcap"]
    with pytest.raises(ZeroDivisionError) as err, rotframes.Recorder(*paths) as rec:
        for i in range(0, n, 997):
            rec.append(run[i:i + 997])
        1 / 0  # noqa: B018 - the user's simulation fails
    note = " ".join(getattr(err.value, "__notes__", []))
    said = int(note.split(" samples written")[0].split()[-1])
    assert said == n // 20_000 * 20_000
    for p in paths:
        part = p.with_name(p.name + ".part")
        if said == 0:
            assert not part.exists()  # nothing recoverable: no empty .part left
            continue
        loaded = load_file(part)
        assert loaded.run.n == said, (p, note)
        assert loaded.run == run[:said]


def test_an_existing_part_is_kept_and_a_symlink_never_followed(tmp_path):
    run = rotframes.simulate("turntable-spiral", steps=50)
    out = tmp_path / "run.mcap"
    part = tmp_path / "run.mcap.part"
    part.write_bytes(b"an interrupted recording")
    with pytest.raises(RecordError, match="run.mcap.part: exists .*kept"):
        rotframes.record(run, out, force=True)
    assert part.read_bytes() == b"an interrupted recording" and not out.exists()
    part.unlink()
    victim = tmp_path / "victim"
    victim.write_bytes(b"precious")
    part.symlink_to(victim)
    with pytest.raises(RecordError, match="symlink"):
        rotframes.record(run, out)
    assert victim.read_bytes() == b"precious"
    part.unlink()
    rotframes.record(run, out)
    assert rotframes.load(out) == run and not part.exists()


def test_two_recorders_on_one_path_are_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = rotframes.simulate("turntable-spiral", steps=50)
    with pytest.raises(RecordError, match="given twice"):
        rotframes.record(run, "run.rrd", tmp_path / "run.rrd")
    first = rotframes.Recorder(tmp_path / "run.rrd")
    with pytest.raises(RecordError, match="another recorder"):
        rotframes.Recorder(tmp_path / "." / "run.rrd")
    first.append(run)
    first.close()
    assert rotframes.load(tmp_path / "run.rrd") == run
    # another process
    code = ("import rotframes, sys\nrun = rotframes.simulate('turntable-spiral', steps=50)\n"
            "try:\n    rotframes.record(run, sys.argv[1])\n"
            "except rotframes.RotframesError as e:\n    print(e)\n")
    holder = rotframes.Recorder(tmp_path / "b.mcap")
    out = subprocess.run([sys.executable, "-c", code, str(tmp_path / "b.mcap")],
                         capture_output=True, text=True, timeout=120)
    assert "another recorder" in out.stdout, out.stderr[-400:]
    holder.append(run)
    holder.close()
    assert rotframes.load(tmp_path / "b.mcap") == run


# ------------------------------------------------------------------ live viewers
def _silent_server() -> tuple[socket.socket, int]:
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    return srv, int(srv.getsockname()[1])


def test_connect_to_a_port_that_never_speaks_grpc_fails_in_seconds(tmp_path):
    srv, port = _silent_server()
    try:
        t0 = time.monotonic()
        assert "no gRPC answer" in (probe_grpc("127.0.0.1", port, timeout=1.0) or "")
        with pytest.raises(RecordError, match="no Rerun viewer there"):
            rotframes.Recorder(tmp_path / "x.mcap", connect=f"rerun+http://127.0.0.1:{port}"
                                                           "/proxy")
        assert time.monotonic() - t0 < 10
    finally:
        srv.close()
    assert not (tmp_path / "x.mcap.part").exists()


def test_spawn_without_a_display_is_one_line(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "rotframes.cli", "record", "turntable-spiral",
                          "--steps", "50", "--spawn"], capture_output=True, text=True,
                         timeout=120, env=env, cwd=tmp_path)
    assert out.returncode == 2 and time.monotonic() - t0 < 60
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display" in lines[0], out.stderr


def test_a_grpc_server_answers_the_probe():
    grpc = pytest.importorskip("grpc")
    from concurrent import futures

    server = grpc.server(futures.ThreadPoolExecutor(max_workers=1))
    port = server.add_insecure_port("127.0.0.1:0")
    server.start()
    try:
        assert probe_grpc("127.0.0.1", port) is None
    finally:
        server.stop(0)


@pytest.mark.parametrize("names", [("S", "S"), ("", ""), ("a",), ("a", "b", "c"), (1, 2), 5,
                                   (" ", "x")])
def test_frame_names_other_than_two_different_names_are_one_error(tmp_path, names):
    with pytest.raises(RecordError, match="expected two different, non-empty names") as exc:
        rotframes.Recorder(tmp_path / "x.rrd", frame_names=names)
    assert "\n" not in str(exc.value)
    assert not list(tmp_path.iterdir())  # refused before anything is made
