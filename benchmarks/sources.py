"""The sources of issue 20: a 10-minute PX4 log read and checked, and MuJoCo recording against
``mj_step`` alone, side by side.

    .venv/bin/python benchmarks/sources.py [--minutes 10] [--imu-hz 500] [--ant-steps 20000]
                                           [--dir DIR] [--only px4|mujoco]

PX4: a log of the known flight of tests/formats/ulog_writer.py (vehicle_local_position 50 Hz,
vehicle_attitude 100 Hz, vehicle_angular_velocity and sensor_combined at ``--imu-hz``),
written once by pyulog's own writer into ``--dir`` (cached: pyulog's writer packs every field
in Python, a minute or so), then ``rotframes check`` on it in this process: wall and CPU
seconds for the read, the mapping and the measured checks.  Budget: under 10 s on 2 cores.

MuJoCo: Gymnasium's ant.xml (tests/data/mujoco), after a 10-step warm-up recording (the
imports of rerun and MuJoCo, paid once per process), ``--ant-steps`` of ``mj_step`` alone, then
the same steps recorded to .rrd and .mcap by :func:`rotframes.sources.mujoco.record_mujoco`
(sensor checks included), steps/s of each and their ratio.  Budget: the recording at >= 50 %
of ``mj_step``'s speed.  The machine is shared: the load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the tests' PX4 writer


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def px4(minutes: float, imu_hz: float, folder: Path) -> bool:
    from tests.formats.ulog_writer import px4_topics, write_ulog

    from rotframes.formats.read import read_foreign
    from rotframes.replay.foreign.frontend import check_foreign
    from rotframes.replay.foreign.mapping import map_log

    path = folder / f"px4_{minutes:g}min_{imu_hz:g}hz.ulg"
    if not path.exists():
        t0 = time.perf_counter()
        write_ulog(path, px4_topics(seconds=60 * minutes, rates=(50, 100, imu_hz)))
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB) with pyulog's writer in "
              f"{time.perf_counter() - t0:.1f} s")
    from rotframes.replay.foreign.measured import check_measured

    marks = [(time.perf_counter(), _cpu())]
    log = read_foreign(path)
    marks.append((time.perf_counter(), _cpu()))
    mp = map_log(log)
    marks.append((time.perf_counter(), _cpu()))
    lines = list(check_measured(mp))  # PX4's mix-ups and a(NED) included
    marks.append((time.perf_counter(), _cpu()))
    (w0, c0), (w1, c1), (w2, c2), (w3, c3) = marks
    n_imu = sum(i.t_ns.shape[0] for i in log.imus)
    print(f"PX4 {minutes:g} min, IMU {imu_hz:g} Hz: {mp.n} poses, {n_imu} IMU samples; "
          f"read {w1 - w0:.2f} s wall / {c1 - c0:.2f} CPU s, map {w2 - w1:.2f} / "
          f"{c2 - c1:.2f}, measured checks ({len(lines)} lines) {w3 - w2:.2f} / {c3 - c2:.2f}; "
          f"total {w3 - w0:.2f} s wall / {c3 - c0:.2f} CPU s; {_load()}")
    wall = time.perf_counter()
    rep = check_foreign(path)
    t_check = time.perf_counter() - wall
    ok = t_check < 10.0
    print(f"  `rotframes check` (check_foreign) {t_check:.2f} s wall: budget 10 s "
          f"{'met' if ok else 'NOT met'}; {sum(r.status == 'fail' for r in rep.results)} "
          "lines failed (expected 0)")
    return ok


def mujoco(steps: int, folder: Path) -> bool:
    from rotframes.sources.mujoco import record_mujoco, stepping_alone

    ant = ROOT / "tests" / "data" / "mujoco" / "ant.xml"
    outs = (folder / "ant.rrd", folder / "ant.mcap")
    # warm-up: the imports (rerun ~1-3 s) and first blueprint are paid once per process
    record_mujoco(ant, "torso", "aux_1", 10, *outs, ctrl="random", force=True)
    base = stepping_alone(ant, steps, ctrl="random")
    wall = time.perf_counter()
    rec = record_mujoco(ant, "torso", "aux_1", steps, *outs, ctrl="random", force=True)
    t_rec = time.perf_counter() - wall
    ratio = base / t_rec
    print(f"MuJoCo ant.xml, {steps} steps: mj_step alone {steps / base:,.0f} steps/s; recorded "
          f"to .rrd + .mcap (with the sensor checks) {steps / t_rec:,.0f} steps/s = "
          f"{100 * ratio:.0f} % of mj_step; of it the MuJoCo loop (mj_forward, the analytic "
          f"quantities, the integrator) {steps / rec.seconds_stepping:,.0f} steps/s; "
          f"{_load()}")
    ok = ratio >= 0.5
    print(f"  budget >= 50 %: {'met' if ok else 'NOT met'}; "
          + ", ".join(f"{r.path.name} {r.size / 1e6:.1f} MB" for r in rec.recorded))
    return ok


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=10.0)
    ap.add_argument("--imu-hz", type=float, default=500.0)
    ap.add_argument("--ant-steps", type=int, default=30000)
    ap.add_argument("--dir", default=None)
    ap.add_argument("--only", choices=("px4", "mujoco"), default=None)
    args = ap.parse_args()
    folder = Path(args.dir or Path(tempfile.gettempdir()) / "rotframes-bench-sources")
    folder.mkdir(parents=True, exist_ok=True)
    ok = True
    if args.only in (None, "px4"):
        ok &= px4(args.minutes, args.imu_hz, folder)
    if args.only in (None, "mujoco"):
        ok &= mujoco(args.ant_steps, folder)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
