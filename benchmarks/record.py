"""Record 10^6 steps of turntable-spiral to .rrd and to .mcap (the full layouts); print the
figures of issue 3 and docs/performance.md.

    .venv/bin/python benchmarks/record.py [--steps 1000000] [--baseline-steps 10000]
                                          [--formats rrd,mcap] [--dir DIR] [--keep]

For each format: steps/s in wall time and per CPU-second of this process (all threads:
the .mcap recorder compresses on a second thread, rerun encodes on its own), bytes/step,
and the peak resident memory *during* the recording (VmHWM, reset before each one; the
Run and its S' components, which the caller holds anyway, are reported separately).
Then each file is loaded back (steps/s, bit-exact against the Run), and, in the same run,
the per-row ``rr.log`` baseline on ``--baseline-steps`` steps (the same float64 entities,
one ``log`` per entity per step) and the ratio; for .mcap the official protobuf decoder's
messages/s on 10^4 messages is printed as the bound the numpy codec avoids.  The machine
has 2 cores used by other work too: the load average is printed with every figure, and
CPU seconds are the steadier figure when the machine is busy.
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
import uuid
from collections.abc import Callable
from itertools import islice
from pathlib import Path
from typing import Any

import numpy as np

import rotframes
from rotframes.run import Run

SCENARIO = "turntable-spiral"


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _timed(fn: Callable[[], Any]) -> tuple[Any, float, float]:
    """fn(), its wall seconds and the process CPU seconds (every thread) it took."""
    wall, cpu = time.perf_counter(), _cpu()
    out = fn()
    return out, time.perf_counter() - wall, _cpu() - cpu


def _rss_mib(field: str) -> float:
    """VmRSS or VmHWM of this process, MiB (Linux /proc)."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024
    return float("nan")


def _reset_peak() -> None:
    """Reset VmHWM to the current RSS (Linux >= 4.0: write 5 to clear_refs)."""
    try:
        with open("/proc/self/clear_refs", "w") as f:
            f.write("5")
    except OSError:
        pass


def _load_avg() -> str:
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def _line(label: str, n: int, wall: float, cpu: float, extra: str = "") -> None:
    print(f"{label:<14} {n / wall:>9,.0f} steps/s wall ({wall:.2f} s), {n / cpu:>9,.0f} per "
          f"CPU-second ({cpu:.2f} s){extra}; {_load_avg()}", flush=True)


def per_row_rrd_baseline(run: Run, path: Path) -> float:
    """Steps/s of the naive recorder: ``rr.log`` of every float64 entity, row by row."""
    import rerun as rr

    from rotframes.formats.rrd.layout import LAYOUT, group_columns
    from rotframes.schemas.time import ns_from_seconds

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


def official_decoder_rate(path: Path, n: int = 10_000) -> float:
    """Messages/s of mcap's reader with the official protobuf decoder on /rotframes/state."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    t0 = time.perf_counter()
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        count = sum(1 for _ in islice(reader.iter_decoded_messages(
            topics=["/rotframes/state"]), n))
    return count / (time.perf_counter() - t0)


def bench_format(fmt: str, run: Run, out: Path, base_rss: float) -> float:
    """Record, report, load back; returns the recording's wall steps/s."""
    from rotframes.recorders import write_mcap, write_rrd

    path = out / f"spiral.{fmt}"
    write = write_rrd if fmt == "rrd" else write_mcap
    _reset_peak()
    _, wall, cpu = _timed(lambda: write(run, path))
    size = path.stat().st_size
    _line(f"record .{fmt}", run.n, wall, cpu,
          f", {size / run.n:,.0f} bytes/step ({size / 2**20:,.0f} MiB)")
    print(f"{'':<14} peak RSS {_rss_mib('VmHWM'):,.0f} MiB during the recording, of which "
          f"the Run and its S' components {base_rss:,.0f} MiB", flush=True)
    rate = run.n / wall
    _reset_peak()
    loaded, lwall, lcpu = _timed(lambda: rotframes.load(path))
    _line(f"load .{fmt}", run.n, lwall, lcpu,
          f", bit-exact: {loaded == run}, peak RSS {_rss_mib('VmHWM'):,.0f} MiB")
    del loaded
    if fmt == "mcap":
        print(f"{'':<14} official protobuf decoder: {official_decoder_rate(path):,.0f} "
              "messages/s (10^4 messages)", flush=True)
    return rate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1_000_000)
    ap.add_argument("--baseline-steps", type=int, default=10_000)
    ap.add_argument("--formats", default="rrd,mcap")
    ap.add_argument("--dir", type=Path, default=None, help="where to write (default: temp)")
    ap.add_argument("--keep", action="store_true", help="keep the files")
    args = ap.parse_args()
    formats = [f.strip() for f in args.formats.split(",") if f.strip()]
    tmp = None if args.dir else tempfile.TemporaryDirectory(prefix="rotframes-bench-")
    out = args.dir or Path(tmp.name)  # type: ignore[union-attr]
    out.mkdir(parents=True, exist_ok=True)

    run, wall, _ = _timed(lambda: rotframes.simulate(SCENARIO, steps=args.steps))
    for name in run.names():  # S' components: part of the Run's cost, not the recorder's
        run.in_Sp(name)
    base_rss = _rss_mib("VmRSS")
    print(f"{SCENARIO}: {run.n:,} steps, {len(list(run.names()))} vectors, simulated in "
          f"{wall:.2f} s; {_load_avg()}", flush=True)
    rates = {fmt: bench_format(fmt, run, out, base_rss) for fmt in formats}
    if "rrd" in rates:
        base = per_row_rrd_baseline(run[:args.baseline_steps], out / "baseline.rrd")
        print(f"per-row rr.log baseline ({args.baseline_steps:,} steps, float64 entities "
              f"only): {base:,.0f} steps/s; .rrd recorder / baseline = "
              f"{rates['rrd'] / base:,.0f}x", flush=True)
    if not args.keep:
        for p in out.glob("*.*"):
            if p.suffix in (".rrd", ".mcap"):
                p.unlink()
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
