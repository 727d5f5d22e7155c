"""Benchmark: record turntable-spiral to .rrd with the full layout, and load it back.

Prints recording steps/s, bytes/step, peak memory, the per-row ``rr.log`` baseline (same
float64 entities, one ``log`` per entity per step) and the ratio, and load steps/s
(``read_rrd``, and ``iter_rrd_windows``).  DESIGN.md targets: record >= 100,000 steps/s,
load >= 200,000 steps/s, on the project's 2-core machine.

    .venv/bin/python benchmarks/record_rrd.py [--steps 1000000] [--baseline-steps 10000]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
import tracemalloc
import uuid

import numpy as np
import rerun as rr

import rotframes
from rotframes.recorders.rrd import LAYOUT, group_columns, ns_from_seconds, write_rrd
from rotframes.replay.rrd import iter_rrd_windows, read_rrd
from rotframes.run import Run


def _maxrss_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def per_row_baseline(run: Run, path: str) -> float:
    """Steps/s of the naive recorder: ``rr.log`` of every float64 entity, row by row."""
    rec = rr.RecordingStream("rotframes-baseline", recording_id=uuid.uuid4())
    rec.save(path)
    groups = group_columns(set(run.names()))
    ns = ns_from_seconds(run.t)
    Sp = {n: run.in_Sp(n) for n in run.names()}
    t0 = time.perf_counter()
    for i in range(run.n):
        rec.set_time(LAYOUT.timeline_t, duration=np.timedelta64(int(ns[i]), "ns"))
        rec.set_time(LAYOUT.timeline_step, sequence=i)
        rec.log(LAYOUT.t, rr.Scalars(run.t[i:i + 1]))
        rec.log(LAYOUT.R, rr.Scalars(run.R[i].reshape(9)))
        for sub, names in groups.items():
            rec.log(f"{LAYOUT.vectors_S}/{sub}",
                    rr.Scalars(np.concatenate([run[n][i] for n in names])))
            rec.log(f"{LAYOUT.vectors_Sp}/{sub}",
                    rr.Scalars(np.concatenate([Sp[n][i] for n in names])))
    rec.flush()
    rec.disconnect()
    return run.n / (time.perf_counter() - t0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--baseline-steps", type=int, default=10_000)
    ap.add_argument("--dir", default=None, help="where to write (default: a temp dir)")
    ap.add_argument("--keep", action="store_true", help="keep the .rrd files")
    args = ap.parse_args()
    outdir = args.dir or tempfile.mkdtemp(prefix="rotframes-bench-")
    os.makedirs(outdir, exist_ok=True)
    path = os.path.join(outdir, "spiral.rrd")

    t0 = time.perf_counter()
    run = rotframes.simulate("turntable-spiral", steps=args.steps)
    t_sim = time.perf_counter() - t0
    rss_before = _maxrss_mib()
    print(f"simulate turntable-spiral: {args.steps:,} steps in {t_sim:.2f} s "
          f"({len(list(run.names()))} vectors), peak RSS so far {rss_before:.0f} MiB")

    tracemalloc.start()
    c0, t0 = _cpu(), time.perf_counter()
    write_rrd(run, path)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    _, traced_peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    size = os.path.getsize(path)
    rate = args.steps / wall
    print(f"record .rrd : {rate:,.0f} steps/s  ({wall:.2f} s wall, {cpu:.2f} s CPU, "
          f"{size / args.steps:,.0f} bytes/step, {size / 2**20:,.0f} MiB)")
    print(f"   memory   : peak RSS {_maxrss_mib():,.0f} MiB (was {rss_before:,.0f} MiB before "
          f"recording); numpy/Python peak during recording {traced_peak / 2**20:,.0f} MiB "
          "(tracemalloc; includes the cached S' components)")

    base_run = run[: args.baseline_steps]
    base_path = os.path.join(outdir, "baseline.rrd")
    base_rate = per_row_baseline(base_run, base_path)
    print(f"per-row rr.log baseline ({args.baseline_steps:,} steps, float64 entities only): "
          f"{base_rate:,.0f} steps/s; columnar/per-row = {rate / base_rate:,.0f}x")

    c0, t0 = _cpu(), time.perf_counter()
    loaded = read_rrd(path)
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    print(f"load .rrd   : {args.steps / wall:,.0f} steps/s  ({wall:.2f} s wall, {cpu:.2f} s CPU)")
    equal = loaded == run
    print(f"   bit-exact round trip: {equal}")
    del loaded

    t0 = time.perf_counter()
    n = sum(w.n for w in iter_rrd_windows(path, 100_000))
    wall = time.perf_counter() - t0
    print(f"windows     : {n / wall:,.0f} steps/s (iter_rrd_windows, 100,000-sample windows)")

    if not args.keep:
        for p in (path, base_path):
            os.remove(p)
    if not equal:
        raise SystemExit("round trip not bit-exact")


if __name__ == "__main__":
    main()
