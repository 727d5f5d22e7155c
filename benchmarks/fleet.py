"""Check a fleet of logs serially and on a 2-worker Dask LocalCluster; print files/s.

    .venv/bin/python benchmarks/fleet.py [--files 100] [--steps 20000] [--workers 2]

Records ``--files`` turntable-spiral logs (.mcap, ``--steps`` samples each, omega and Omega
varied) into a temporary folder, then checks them (1) serially in this process with
``rotframes.check`` and (2) with :func:`rotframes.distributed.check_files` on a fresh
``LocalCluster(n_workers=--workers, threads_per_worker=1)``.  Prints files/s of each, the
cluster's start-up time (reported apart; the speed-up is given with and without it), the
speed-up, and confirms both give the same Reports.  The machine's cores are used by
others: the load average is printed so the figures can be judged.
"""

from __future__ import annotations

import argparse
import logging
import os
import tempfile
import time
from pathlib import Path

import rotframes
from rotframes.distributed import LOCAL_WORKER_CONFIG, check_files


def main() -> None:
    """Record, check serially, check on the cluster, print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--files", type=int, default=100)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=None, help="folder for the logs (default: a temp dir)")
    args = ap.parse_args()

    with tempfile.TemporaryDirectory(dir=args.out) as tmp:
        folder = Path(tmp)
        start = time.perf_counter()
        paths, size = [], 0
        for i in range(args.files):
            run = rotframes.simulate("turntable-spiral", steps=args.steps,
                                     omega=0.5 + 0.05 * (i % 10), Omega=6.0 + 0.5 * (i // 10))
            rec, = rotframes.record(run, folder / f"log_{i:03d}.mcap")
            paths.append(str(rec.path))
            size += rec.size
        t_rec = time.perf_counter() - start
        print(f"recorded {args.files} logs x {args.steps} steps ({size / 1e6:.0f} MB) "
              f"in {t_rec:.1f} s; load average {os.getloadavg()[0]:.2f}, "
              f"{os.cpu_count()} cores")

        start, cpu = time.perf_counter(), time.process_time()
        serial = [rotframes.check(p) for p in paths]
        t_serial = time.perf_counter() - start
        cpu_serial = time.process_time() - cpu
        print(f"serial:    {t_serial:7.1f} s  {args.files / t_serial:6.2f} files/s  "
              f"({cpu_serial:.1f} CPU s, load {os.getloadavg()[0]:.2f})")

        import dask
        from distributed import Client, LocalCluster

        start = time.perf_counter()
        with (dask.config.set(LOCAL_WORKER_CONFIG),
              LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, silence_logs=logging.ERROR) as cluster,
              Client(cluster) as client):
            # workers import the reader
            client.run(lambda: __import__("rotframes.formats.mcap.reader"))
            t_up = time.perf_counter() - start
            fleet = check_files(paths, scheduler=cluster.scheduler_address)
            t_fleet = fleet.seconds
        print(f"{args.workers} workers: {t_fleet:7.1f} s  {args.files / t_fleet:6.2f} files/s  "
              f"(cluster start-up {t_up:.1f} s, not included; load {os.getloadavg()[0]:.2f})")
        busy = sum(f.seconds for f in fleet.files)
        cpu_workers = sum(f.cpu_seconds for f in fleet.files)
        print(f"           tasks: {busy:.1f} s wall, {cpu_workers:.1f} CPU s in total "
              f"(serial: {cpu_serial:.1f} CPU s)")
        print(f"speed-up:  {t_serial / t_fleet:.2f}x  "
              f"({t_serial / (t_fleet + t_up):.2f}x counting start-up)")

        same = all(f.report is not None and f.report.to_dict() == s.to_dict()
                   for f, s in zip(fleet.files, serial, strict=True))
        print(f"statuses: {fleet.passed} passed, {fleet.failed} failed, "
              f"{fleet.unreadable} unreadable; reports identical to serial: {same}")


if __name__ == "__main__":
    main()
