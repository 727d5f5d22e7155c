"""Coverage-guided fuzzing of the readers with atheris (libFuzzer for Python).

    .venv/bin/python benchmarks/fuzz_readers.py                # 60 s from tests/fuzz/corpus
    .venv/bin/python benchmarks/fuzz_readers.py -max_total_time=600 -jobs=2
    .venv/bin/python benchmarks/fuzz_readers.py --foreign      # the foreign readers
    .venv/bin/python benchmarks/fuzz_readers.py --make-corpus  # rewrite the seed files

``--foreign`` fuzzes the foreign readers instead (``rotframes.formats.read.read_foreign``):
an input starting with the MCAP magic is a ``.mcap``, with ``#ROSBAG`` a ``.bag``, one
containing a comma a EuRoC ``.csv``, anything else a TUM ``.txt``; seeds ``foreign-*`` (ROS 2
MCAP from ``mcap_ros2``'s writer, ROS 1 bag from rosbags', TUM and EuRoC text).  The endings
allowed are the same (a value, or one printable RotframesError line).  The Recorder API and
the output paths are fuzzed property-based in the test suite (``tests/fuzz/
test_fuzz_foreign.py``), where each call runs in a sandboxed fork.

(or ``make fuzz``).  Each input is written to a file whose extension its first bytes choose
(``RRF2``: .rrd, else .mcap, and every 4th input as a ``.part``) and loaded with
:func:`rotframes.load` and, streamed, checked.  The only acceptable ways out are a returned
Run (whose arrays must then be finite where the reader says they are complete) and a
:class:`~rotframes.errors.RotframesError` whose message is one printable line; any other
exception, an abort or a hang is a finding that libFuzzer saves as ``crash-*``/``timeout-*``.
The seeds (``tests/fuzz/corpus``) are small real recordings of both formats; new inputs that
reach new code are added to the corpus folder given (pass a scratch copy to keep the
repository's corpus small).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
CORPUS = HERE.parent / "tests" / "fuzz" / "corpus"


def make_corpus(folder: Path = CORPUS) -> None:
    """Seed files: 12 steps of two scenarios in both formats, and a cut .mcap."""
    import rotframes
    from rotframes.recorders import write_mcap, write_rrd

    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name in ("turntable-ant", "simple-pendulum"):  # one .rrd seed: they are 0.5 MB
            run = rotframes.simulate(name, steps=12)
            m, r = Path(tmp) / "x.mcap", Path(tmp) / "x.rrd"
            write_mcap(run, m, chunk_size=1024)
            write_rrd(run, r)
            shutil.copy(m, folder / f"mcap-{name}")
            if name == "turntable-ant":
                shutil.copy(r, folder / f"rrd-{name}")
            data = m.read_bytes()
            (folder / f"mcap-{name}-cut").write_bytes(data[:len(data) * 2 // 3])
    make_foreign_corpus(folder)
    for p in sorted(folder.iterdir()):
        print(f"{p}: {p.stat().st_size} bytes")


def make_foreign_corpus(folder: Path) -> None:
    """Seeds of the foreign readers, from independent writers (tests/replay/foreign)."""
    sys.path.insert(0, str(HERE.parent))
    from tests.formats import writers as wr
    from tests.formats.conftest import make_motion

    m = make_motion(20)
    odom = ("nav_msgs/msg/Odometry",
            wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))
    with tempfile.TemporaryDirectory() as tmp:
        t = Path(tmp)
        files = {"foreign-ros2-mcap": wr.write_ros2_mcap(t / "a.mcap", {"/odom": odom},
                                                         compression="lz4", chunk_size=1024),
                 "foreign-ros1-bag": wr.write_ros1_bag(t / "a.bag", {"/odom": odom}),
                 "foreign-tum": wr.write_tum(t / "a.txt", m.t_ns, m.position, m.quat),
                 "foreign-euroc": wr.write_euroc_imu(t / "a.csv", m.t_ns, m.angular, m.accel)}
        for name, p in files.items():
            shutil.copy(p, folder / name)


def main() -> None:
    import atheris
    import mcap.reader  # noqa: F401
    import numpy as np  # the libraries uninstrumented: coverage guides through rotframes
    import rerun  # noqa: F401
    import scipy.integrate  # noqa: F401

    with atheris.instrument_imports(include=["rotframes"]):
        import rotframes
        import rotframes.formats.read  # noqa: F401 - the foreign readers, instrumented too
        import rotframes.formats.ros.rosbag  # noqa: F401
        import rotframes.formats.textlines  # noqa: F401
        from rotframes.errors import RotframesError

    warnings.simplefilter("ignore")
    scratch = Path(tempfile.mkdtemp(prefix="rotframes-fuzz-"))
    counter = [0]

    foreign = "--foreign" in sys.argv

    def foreign_input(data: bytes) -> None:
        from rotframes.formats.read import read_foreign

        ext = (".mcap" if data[:8] == b"\x89MCAP0\r\n" else ".bag" if data[:7] == b"#ROSBAG"
               else ".csv" if b"," in data[:4096] else ".txt")
        path = scratch / f"input{ext}"
        path.write_bytes(data)
        try:
            log = read_foreign(path)
        except RotframesError as exc:
            msg = str(exc)
            if "\n" in msg or not msg.isprintable():
                raise AssertionError(f"error message is not one printable line: {msg!r}") \
                    from None
            return
        for s in (*log.poses, *log.twists, *log.imus):
            if s.t_ns.dtype != np.int64:
                raise AssertionError("stamps that are not int64 ns")

    def one_input(data: bytes) -> None:
        counter[0] += 1
        ext = ".rrd" if data[:4] == b"RRF2" else ".mcap"
        if counter[0] % 4 == 0:
            ext += ".part"
        path = scratch / f"input{ext}"
        path.write_bytes(data)
        try:
            run = rotframes.load(path)
        except RotframesError as exc:
            msg = str(exc)
            if "\n" in msg or not msg.isprintable():
                raise AssertionError(f"error message is not one printable line: {msg!r}") \
                    from None
            return
        if not np.isfinite(run.t).all():
            raise AssertionError("a loaded Run with non-finite t")
        try:
            rotframes.check(path, jobs=1)
        except RotframesError:
            pass

    argv = [sys.argv[0], *[a for a in sys.argv[1:] if a.startswith("-") and a != "--foreign"]]
    if not any(a.startswith(("-max_total_time", "-runs", "-atheris_runs")) for a in argv):
        argv.append("-max_total_time=60")
    argv.append("-timeout=30")
    argv.append("-rss_limit_mb=3072")
    work = Path(tempfile.mkdtemp(prefix="rotframes-corpus-"))
    for p in CORPUS.iterdir():
        if p.name.startswith("foreign-") == foreign:
            shutil.copy(p, work / p.name)
    folders = [a for a in sys.argv[1:] if not a.startswith("-")] or [str(work)]
    print(f"fuzzing from {folders} (scratch {scratch}); findings are saved as crash-* here",
          flush=True)
    atheris.Setup(argv + folders, foreign_input if foreign else one_input)
    try:
        atheris.Fuzz()
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


if __name__ == "__main__":
    if "--make-corpus" in sys.argv:
        make_corpus()
    else:
        main()
