"""Streaming benchmark: samples appended to a :class:`rotframes.Recorder` in blocks of 1, 100
and 10,000, to each format, against :func:`rotframes.record` of the whole Run (the
baseline, same process setup).  Steps/s (wall, block construction included) and peak
memory (the child process's peak RSS, every case in a fresh process).

Blocks are cut from a pool of 20,000 turntable-spiral samples (every catalogue vector) on a
continuing time axis, so no case holds the run except ``record``, which needs it whole.
Blocks of 1: a Run of one sample per append (``run[i:i+1]``), and the fast path (the frame
and particle motion of one sample, buffered and completed per natural block).

    .venv/bin/python benchmarks/stream.py            # N = 10^6 (and 2·10^5 for memory)
    .venv/bin/python benchmarks/stream.py --n 200000 # quicker
    .venv/bin/python benchmarks/stream.py --repeat 3 # best of 3 per case
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

POOL = 20_000


def _pool():
    from rotframes.scenarios.base import get, resolve_params

    scenario = get("turntable-spiral")
    values = resolve_params(scenario, {})
    t = np.linspace(0.0, float(scenario.default_t_end(values)), POOL)
    return scenario.func(t, **values), float(t[1] - t[0])


def _cpu() -> float:
    use = resource.getrusage(resource.RUSAGE_SELF)
    return use.ru_utime + use.ru_stime


def _case(fmt: str, mode: str, block: int, n: int) -> dict[str, float]:
    """One measurement, in this (fresh) process: wall and CPU seconds (every thread: the
    SDK's encoder and the MCAP writer thread included), peak RSS."""
    import rotframes
    from rotframes.kinematics import FrameMotion, ParticleMotion
    from rotframes.run import Run

    pool, dt = _pool()
    names = list(pool.names())
    vec = {k: pool[k] for k in names}
    meta = pool.meta
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / f"bench.{fmt}"
        if mode == "record":
            reps = -(-n // POOL)
            run = Run(np.arange(n) * dt, np.tile(pool.R, (reps, 1, 1))[:n],
                      {k: np.tile(v, (reps, 1))[:n] for k, v in vec.items()}, meta,
                      strict=False)
            start, cpu0 = time.perf_counter(), _cpu()
            rotframes.record(run, path)
        elif mode == "fast":
            R, om, od = pool.R, vec["omega"], vec["omega_dot"]
            b, bS, bSS = vec["b"], vec["b_S"], vec["b_SS"]
            rp, vp, ap = vec["rp"], vec["vp_Sp"], vec["ap_SpSp"]
            start, cpu0 = time.perf_counter(), _cpu()
            with rotframes.Recorder(path, meta=meta) as rec:
                for i in range(n):
                    j = i % POOL
                    rec.append(t=i * dt, frame=FrameMotion(R[j], om[j], od[j], b[j], bS[j],
                                                           bSS[j]),
                               rp=ParticleMotion(rp[j], vp[j], ap[j]))
        else:
            start, cpu0 = time.perf_counter(), _cpu()
            with rotframes.Recorder(path, meta=meta) as rec:
                for i in range(0, n, block):
                    j = i % POOL
                    k = min(block, n - i)
                    rec.append(Run(np.arange(i, i + k) * dt, pool.R[j:j + k],
                                   {name: v[j:j + k] for name, v in vec.items()}, meta,
                                   strict=False))
        seconds, cpu = time.perf_counter() - start, _cpu() - cpu0
        size = path.stat().st_size
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB -> MiB
    return {"seconds": seconds, "steps_per_s": n / seconds, "steps_per_cpu_s": n / cpu,
            "peak_mb": peak,
            "mb": size / 1e6}


def _run_case(fmt: str, mode: str, block: int, n: int) -> dict[str, float]:
    out = subprocess.run([sys.executable, __file__, "--case", fmt, mode, str(block), str(n)],
                         capture_output=True, text=True, check=True,
                         env={**os.environ, "PYTHONWARNINGS": "ignore"})
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--n-small", type=int, default=200_000,
                    help="second length (memory) and the length for Run-of-1 blocks")
    ap.add_argument("--formats", default="rrd,mcap")
    ap.add_argument("--repeat", type=int, default=1,
                    help="runs of each case, the best kept (the machine's other work only "
                         "slows a run down)")
    ap.add_argument("--case", nargs=4, metavar=("FMT", "MODE", "BLOCK", "N"))
    args = ap.parse_args()
    if args.case:
        fmt, mode, block, n = args.case
        print(json.dumps(_case(fmt, mode, int(block), int(n))))
        return
    n, small = args.n, args.n_small
    print("steps/s: wall; per CPU-s: steps per CPU second of every thread (the fair measure "
          "on a shared machine);\nvs record: the CPU throughput over record's at the same "
          "length")
    print(f"{'format':6} {'case':26} {'steps':>9} {'steps/s':>9} {'per CPU-s':>10} "
          f"{'vs record':>9} {'peak MB':>8} {'file MB':>8}")
    for fmt in args.formats.split(","):
        base: dict[int, float] = {}
        cases = [("record", 0, n), ("record", 0, small), ("blocks", 10_000, n),
                 ("blocks", 10_000, small), ("blocks", 1_000, n), ("blocks", 100, n),
                 ("fast", 1, n), ("blocks", 1, small // 4)]
        for mode, block, steps in cases:
            r = max((_run_case(fmt, mode, block, steps) for _ in range(args.repeat)),
                    key=lambda x: x["steps_per_cpu_s"])
            if mode == "record":
                base[steps] = r["steps_per_cpu_s"]
                name = "record (whole Run)"
            elif mode == "fast":
                name = "blocks of 1 (fast path)"
            else:
                name = f"blocks of {block:,}" + (" (Run of 1)" if block == 1 else "")
            ref = base.get(steps) or base[n]
            print(f"{fmt:6} {name:26} {steps:>9,} {r['steps_per_s']:>9,.0f} "
                  f"{r['steps_per_cpu_s']:>10,.0f} {r['steps_per_cpu_s'] / ref:>8.0%} "
                  f"{r['peak_mb']:>8.0f} {r['mb']:>8.1f}", flush=True)


if __name__ == "__main__":
    main()
