"""Load and check throughput, and the memory of a streamed check.

Usage:
    python benchmarks/replay.py [N] [--formats mcap,rrd] [--repeat K]
                                                           # N steps of turntable-spiral
    python benchmarks/replay.py --stream N                 # an N-step .mcap written in chunks,
                                                           # checked streaming (bounded memory)

Prints steps/s in wall time and per CPU-second (CPU of this process and of the forked
checkers; windows run on all cores, so CPU > wall), the machine's load average, and peak
memory: the resident high-water mark (VmHWM) of a child process that only checks the file
(so the Run of the benchmark itself is not counted), and the largest of its forked checkers
(their RSS counts the pages they share with it: the imported modules, the window slots).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import rotframes
from rotframes.replay.checks import DEFAULT_WINDOW, check_run

SCENARIO = "turntable-spiral"


def _cpu() -> float:
    """CPU seconds of this process and of its reaped children (the forked checkers)."""
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + ch.ru_utime + ch.ru_stime


#: each figure is the best of REPEAT runs (timeit's rule: the others measure the machine's
#: other work); the median is printed beside it
REPEAT = 3


def _timed(f, repeat: int = 1):  # noqa: ANN001, ANN202
    """f's result, and the wall and CPU seconds of the fastest of ``repeat`` calls, and the
    median wall seconds."""
    runs = []
    for _ in range(repeat):
        c0, t0 = _cpu(), time.perf_counter()
        out = f()
        runs.append((time.perf_counter() - t0, _cpu() - c0))
        if len(runs) < repeat:
            del out
    wall, cpu = min(runs)
    return out, wall, cpu, float(np.median([w for w, _ in runs]))


def _line(label: str, n: int, wall: float, cpu: float, extra: str = "",
          median: float | None = None) -> None:
    med = "" if median is None else f", median {n / median:,.0f}"
    print(f"{label:<26} {n / wall:12,.0f} steps/s wall  {n / cpu:12,.0f} per CPU-s"
          f"  ({wall:.2f} s{med}){extra}", flush=True)


def _child_check(path: Path, window: int, repeat: int = 1) -> dict:
    """Check ``path`` in a fresh process (the fastest of ``repeat``, the median beside it);
    its wall/CPU time and peak RSS."""
    runs = [_child_check_once(path, window) for _ in range(repeat)]
    best = min(runs, key=lambda r: r["wall"])
    best["median"] = float(np.median([r["wall"] for r in runs]))
    return best


def _child_check_once(path: Path, window: int) -> dict:
    code = (
        "import json, resource, time; import rotframes\n"
        "def cpu():  # this process and its reaped children (the forked checkers)\n"
        "    ch = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
        "    return time.process_time() + ch.ru_utime + ch.ru_stime\n"
        "def hwm():  # this process's own peak RSS (ru_maxrss would include the parent's)\n"
        "    for line in open('/proc/self/status'):\n"
        "        if line.startswith('VmHWM:'):\n"
        "            return int(line.split()[1]) / 1024\n"
        "base = hwm()\n"
        "c0, t0 = cpu(), time.perf_counter()\n"
        f"rep = rotframes.check({str(path)!r}, window={window})\n"
        "print(json.dumps({'wall': time.perf_counter() - t0, 'cpu': cpu() - c0,"
        " 'ok': rep.ok, 'n': rep.n, 'failed': [r.name for r in rep.failed],"
        " 'rss': hwm(), 'rss_import': base,"
        " 'rss_worker': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024}))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _report_child(label: str, res: dict) -> None:
    _line(label, res["n"], res["wall"], res["cpu"],
          f", ok={res['ok']}, peak RSS {res['rss']:.0f} MiB"
          f" ({res['rss_import']:.0f} MiB of it is importing rotframes), each forked checker"
          f" {res.get('rss_worker', 0):.0f} MiB (with the pages it shares)", res.get("median"))
    if res["failed"]:
        print("   failed:", ", ".join(res["failed"]))


def in_memory_and_files(n: int, formats: list[str], repeat: int = REPEAT) -> None:
    run = rotframes.simulate(SCENARIO, steps=n)
    print(f"{SCENARIO}, {n:,} steps, {len(list(run.names()))} vectors; load average "
          f"{os.getloadavg()[0]:.2f}; window {DEFAULT_WINDOW}; best of {repeat}")
    for jobs in (1, None):
        rep, wall, cpu, med = _timed(lambda j=jobs: check_run(run, jobs=j), repeat)
        _line(f"check in memory ({'1 job' if jobs == 1 else 'all cores'})", n, wall, cpu,
              f", {len(rep.results)} checks, ok={rep.ok}", med)
    with tempfile.TemporaryDirectory() as d:
        for fmt in formats:
            path = Path(d) / f"bench.{fmt}"
            rotframes.record(run, path)
            loaded, wall, cpu, med = _timed(lambda p=path: rotframes.load(p), repeat)
            _line(f"load .{fmt}", n, wall, cpu,
                  f", equal: {loaded == run}, {path.stat().st_size / n:.0f} bytes/step", med)
            rep, wall, cpu, med = _timed(lambda r=loaded: check_run(r), repeat)
            _line(f"check loaded .{fmt} run", n, wall, cpu,
                  f", ok={rep.ok} (S' components logged: bases checked too)", med)
            del loaded
            _report_child(f"check .{fmt} (streamed)", _child_check(path, DEFAULT_WINDOW, repeat))
    print(f"this process: peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f}"
          " MiB")


def streamed(n: int, chunk: int = 200_000) -> None:
    """Write an n-step .mcap from chunks (never holding the whole run), check it streaming."""
    from rotframes.recorders.stream import write_mcap_chunks
    from rotframes.scenarios.base import get, resolve_params

    # a closed-form scenario evaluated on consecutive slices of its time grid is exactly
    # the run simulate() would return in one piece
    scenario = get(SCENARIO)
    values = resolve_params(scenario, {})
    t_end = float(scenario.default_t_end(values))
    grid = np.linspace(0.0, t_end, n)
    print(f"{SCENARIO}, {n:,} steps over t = 0..{t_end:g}, written in chunks of {chunk:,};"
          f" load average {os.getloadavg()[0]:.2f}")

    def chunks():
        for i in range(0, n, chunk):
            yield scenario.func(grid[i:i + chunk], **values)

    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "stream.mcap"
        _, wall, cpu, _ = _timed(lambda: write_mcap_chunks(chunks(), path))
        _line("record .mcap (chunked)", n, wall, cpu,
              f", {path.stat().st_size / 2**30:.2f} GiB, "
              f"peak RSS {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MiB")
        _report_child("check .mcap (streamed)", _child_check(path, DEFAULT_WINDOW))


def main() -> None:
    args = sys.argv[1:]
    if "--stream" in args:
        streamed(int(float(args[args.index("--stream") + 1])))
        return
    n = int(float(args[0])) if args and not args[0].startswith("-") else 10**6
    formats = ["mcap", "rrd"]
    if "--formats" in args:
        formats = args[args.index("--formats") + 1].split(",")
    repeat = int(args[args.index("--repeat") + 1]) if "--repeat" in args else REPEAT
    in_memory_and_files(n, formats, repeat)


if __name__ == "__main__":
    main()
