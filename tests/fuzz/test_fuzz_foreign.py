"""Fuzzing the surfaces of issue 22: the foreign readers, the Recorder API, the output paths.

Property-based (hypothesis, few examples each: the whole module runs in seconds), every call
in a forked, time- and memory-limited child (:mod:`tests.fuzz.sandbox`).  Inputs are built by
independent writers (``mcap_ros2``'s writer, rosbags' ROS 1 writer, plain text) and then
damaged; the only allowed endings are a value or one clean :class:`RotframesError` line.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rotframes

from ..formats import writers as wr
from ..formats.conftest import make_motion
from ..formats.ulog_writer import px4_topics, write_ulog
from .sandbox import Outcome, sandboxed

FUZZ = settings(max_examples=12, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])


def _clean(out: Outcome, what: str) -> str:
    assert out.kind in ("value", "error"), f"{what}: {out.kind}: {out.value} {out.detail}"
    if out.kind == "error":
        msg = str(out.value)
        assert msg and "\n" not in msg and msg.isprintable(), f"{what}: {msg!r}"
    return out.kind


@pytest.fixture(scope="module")
def foreign(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("foreign")
    m = make_motion(60)
    odom = {"/odom": ("nav_msgs/msg/Odometry",
                      wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular)),
            "/imu": ("sensor_msgs/msg/Imu", wr.imu_msgs(m.t_ns, m.angular, m.accel))}
    return {
        "tum": wr.write_tum(d / "traj.txt", m.t_ns, m.position, m.quat),
        "euroc": wr.write_euroc_imu(d / "imu.csv", m.t_ns, m.angular, m.accel),
        "ros2": wr.write_ros2_mcap(d / "ros2.mcap", odom, compression="lz4",
                                   chunk_size=2048),
        "ros1": wr.write_ros1_bag(d / "ros1.bag", {"/odom": odom["/odom"]}),
        "ulog": write_ulog(d / "px4.ulg", px4_topics(seconds=1.5, rates=(20, 40, 60))),
        "kitti": _kitti(d / "00.txt", m.position),
    }


def _kitti(path: Path, position: np.ndarray) -> Path:
    """KITTI poses, plain text: a turn about the camera's y axis and the positions."""
    lines = []
    for k, p in enumerate(position):
        c, s = float(np.cos(0.01 * k)), float(np.sin(0.01 * k))
        x, y, z = (float(v) for v in p)
        lines.append(f"{c!r} 0 {s!r} {x!r} 0 1 0 {y!r} {-s!r} 0 {c!r} {z!r}")
    path.write_text("\n".join(lines) + "\n")
    return path


def _read(path: Path) -> int:
    from rotframes.formats.read import read_foreign
    from rotframes.formats.selection import Selection

    log = read_foreign(path, Selection(rate=10.0))  # KITTI poses without their times.txt
    for s in (*log.poses, *log.twists, *log.imus):
        assert s.t_ns.dtype == np.int64
    return len(log.poses) + len(log.imus)


@pytest.mark.parametrize("kind", ["tum", "euroc", "ros2", "ros1", "ulog", "kitti"])
@FUZZ
@given(data=st.data())
def test_damaged_foreign_files_read_or_fail_in_one_line(tmp_path, foreign, kind, data):
    raw = bytearray(foreign[kind].read_bytes())
    how = data.draw(st.sampled_from(["flip", "cut", "splice"]))
    if how == "flip":
        for _ in range(data.draw(st.integers(1, 4))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] ^= 1 << data.draw(st.integers(0, 7))
    elif how == "cut":
        raw = raw[:data.draw(st.integers(0, len(raw)))]
    else:
        i = data.draw(st.integers(0, len(raw)))
        raw[i:i] = data.draw(st.binary(min_size=1, max_size=64))
    path = Path(tempfile.mkdtemp(dir=tmp_path)) / foreign[kind].name
    path.write_bytes(bytes(raw))
    _clean(sandboxed(lambda: _read(path), timeout=30), f"{kind} {how}")


NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-10**25, 10**25).map(str),
    st.text(alphabet="0123456789.eE+-_x ", min_size=1, max_size=12),
    st.sampled_from(["1.5_0", "1.-5", "+-5", "9.3e9", "1e-99999", ".", "-", "1e", "0x1",
                     "9" * 5000, "１"]),
)


@FUZZ
@given(cells=st.lists(st.lists(NUMBERS, min_size=7, max_size=9), min_size=1, max_size=6))
def test_tum_lines_exact_or_refused_with_their_line(tmp_path, cells):
    from decimal import Decimal, InvalidOperation

    path = Path(tempfile.mkdtemp(dir=tmp_path)) / "t.txt"
    path.write_text("".join(" ".join(c) + "\n" for c in cells))
    out = sandboxed(lambda: _stamps(path), timeout=30)
    if _clean(out, "tum") == "error":
        return
    for c, ns in zip(cells, out.value, strict=True):  # every stamp read is the decimal's
        try:
            want = int((Decimal(c[0]) * 10**9).to_integral_value())
        except InvalidOperation:
            raise AssertionError(f"{c[0]!r} accepted as a stamp") from None
        assert abs(want - ns) <= 1 and len(c) == 8


def _stamps(path: Path) -> list[int]:
    from rotframes.formats.read import read_foreign

    return read_foreign(path).poses[0].t_ns.tolist()


# ------------------------------------------------------------------ the Recorder API
VALUES = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, 1.0, -1.0]))


@FUZZ
@given(data=st.data())
def test_recorder_appends_are_taken_or_refused_cleanly(tmp_path, data):
    t = np.linspace(0.0, 1.0, 40)
    from ..recorders.test_recorder import _frame_and_motion

    frame, motion = _frame_and_motion(t)
    steps = data.draw(st.lists(st.tuples(
        st.sampled_from(["ok", "shape", "value", "dtype", "time", "block"]),
        st.sampled_from(["omega", "b", "R", "x"]), VALUES), min_size=1, max_size=30))
    path = Path(tempfile.mkdtemp(dir=tmp_path)) / "x.mcap"  # one per example

    def program() -> tuple[int, int]:
        from rotframes.errors import RotframesError
        from rotframes.kinematics import FrameMotion, ParticleMotion

        taken = 0
        rec = rotframes.Recorder(path)
        for i, (what, field, v) in enumerate(steps):
            f = {k: np.array(a[i]) for k, a in frame.__dict__.items()}
            x = motion.x[i].copy()
            tt = float(t[i])
            if what == "shape":
                f[field if field in f else "omega"] = np.full(
                    (2,) if field != "R" else (3,), v)
            elif what == "value":
                (f if field in f else {"x": x})[field if field in f else "x"][..., 0] = v
            elif what == "dtype":
                f["b"] = f["b"].astype(np.float32)
            elif what == "time":
                tt = float(t[max(i - 2, 0)]) if i else -1.0
            try:
                if what == "block":
                    rec.append(t=t[i:i + 1], frame=FrameMotion(**{k: a[i:i + 1] for k, a in
                                                                  frame.__dict__.items()}),
                               rp=ParticleMotion(x[None], motion.x_d[i:i + 1],
                                                 motion.x_dd[i:i + 1]))
                else:
                    rec.append(t=tt, frame=FrameMotion(**f),
                               rp=ParticleMotion(x, motion.x_d[i], motion.x_dd[i]))
                taken += 1
            except RotframesError:
                pass
        try:
            rec.close()
        except RotframesError:
            return taken, -1
        return taken, rotframes.load(path).n

    out = sandboxed(program, timeout=60)
    assert out.kind == "value", f"{steps}: {out.kind}: {out.value} {out.detail}"
    taken, loaded = out.value
    assert loaded in (-1, taken), (steps, taken, loaded)  # all accepted samples, or an error


# ------------------------------------------------------------------ output paths
@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("out") / "run.mcap"
    rotframes.record(rotframes.simulate("turntable-spiral", steps=120), path)
    return path


@FUZZ
@given(kind=st.sampled_from(["input", "symlink", "hardlink", "existing", "new", "dangling",
                             "part-exists", "dir"]),
       force=st.booleans(),
       command=st.sampled_from(["json", "residuals", "layout", "import", "record", "plot"]))
def test_outputs_never_destroy_inputs(tmp_path, log, kind, force, command):
    tmp_path = Path(tempfile.mkdtemp(dir=tmp_path))  # one folder per example
    src = tmp_path / "in.mcap"
    src.write_bytes(log.read_bytes())
    ext = {"json": ".json", "residuals": ".rrd", "layout": ".json", "import": ".mcap",
           "record": ".mcap", "plot": ".png"}[command]
    out = tmp_path / f"out{ext}"
    keep = {src: src.read_bytes()}
    if kind == "input":
        out = src
    elif kind == "symlink":
        out.symlink_to(src)
    elif kind == "hardlink":
        os.link(src, out)
    elif kind == "existing":
        out.write_bytes(b"existing")
        keep[out] = b"existing"
    elif kind == "dangling":
        out.symlink_to(tmp_path / "nowhere")
    elif kind == "part-exists":
        (tmp_path / (out.name + ".part")).write_bytes(b"part")
        keep[tmp_path / (out.name + ".part")] = b"part"
    elif kind == "dir":
        out.mkdir()
    argv = {"json": ["check", src, "--json", out],
            "residuals": ["check", src, "--residuals", out],
            "layout": ["foxglove-layout", src, "-o", out],
            "import": ["import", src, "-o", out],
            "record": ["record", "turntable-spiral", "--steps", "30", "-o", out],
            "plot": ["plot", src, "-o", out]}[command]
    argv = [str(a) for a in argv] + (["--force"] if force else [])

    def run() -> int:
        import contextlib
        import io

        from rotframes.cli import main

        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            return main(argv)

    res = sandboxed(run, timeout=60)
    assert res.kind == "value", f"{argv}: {res.kind}: {res.value} {res.detail}"
    for p, content in keep.items():  # an input, a kept .part, an existing file without force
        if p == out and force and kind == "existing":
            continue
        assert p.read_bytes() == content, (argv, p)
    if kind in ("input", "symlink", "hardlink") and command != "record":
        assert res.value == 2, argv
    if kind == "existing" and not force:
        assert res.value == 2, argv
