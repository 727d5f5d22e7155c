"""Load and check throughput: 10^6 steps of turntable-spiral from .mcap and .rrd.

Usage: python benchmarks/replay.py [N] [--formats mcap,rrd]
Prints steps/s and peak memory (RSS high-water mark of the process, and of the checker
streaming the file in windows).
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import rotframes
from rotframes.replay.checks import check_run


def _rss_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    n = int(float(sys.argv[1])) if len(sys.argv) > 1 and not sys.argv[1].startswith("-") else 10**6
    formats = ["mcap", "rrd"]
    if "--formats" in sys.argv:
        formats = sys.argv[sys.argv.index("--formats") + 1].split(",")
    run = rotframes.simulate("turntable-spiral", steps=n)
    print(f"turntable-spiral, {n} steps, {len(list(run.names()))} vectors in both bases")
    t0 = time.perf_counter()
    rep = check_run(run)
    dt = time.perf_counter() - t0
    print(f"check (in memory)   {n / dt:12,.0f} steps/s  ({dt:.2f} s, {len(rep.results)} checks,"
          f" ok={rep.ok})")
    with tempfile.TemporaryDirectory() as d:
        for fmt in formats:
            path = Path(d) / f"bench.{fmt}"
            rotframes.record(run, path)
            t0 = time.perf_counter()
            loaded = rotframes.load(path)
            dt = time.perf_counter() - t0
            print(f"load .{fmt:<5}         {n / dt:12,.0f} steps/s  ({dt:.2f} s, equal: "
                  f"{loaded == run}, {path.stat().st_size / n:.0f} bytes/step)")
            del loaded
            tracemalloc.start()
            t0 = time.perf_counter()
            rep = rotframes.check(path, window=100_000)
            dt = time.perf_counter() - t0
            peak = tracemalloc.get_traced_memory()[1] / 2**20
            tracemalloc.stop()
            print(f"check .{fmt:<5} (file) {n / dt:12,.0f} steps/s  ({dt:.2f} s, ok={rep.ok}, "
                  f"peak traced memory {peak:.0f} MiB with 100k-sample windows)")
    print(f"process peak RSS {_rss_mb():.0f} MiB")


if __name__ == "__main__":
    main()
