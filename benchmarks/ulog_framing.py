"""The cost of walking a ULog's framing before pyulog reads it (issue 30).

    .venv/bin/python benchmarks/ulog_framing.py [--minutes 1] [--imu-hz 250] [--dir DIR]

A log of the known flight of tests/formats/ulog_writer.py, written once by pyulog's own writer
into ``--dir`` (cached), then, in this process: ``formats.ulog.framing.validate`` alone, and
pyulog's ``ULog`` load of the topics rotframes reads (the baseline, in the same run): wall
seconds of each, messages per second of the walk, and the walk as a share of pyulog's load.
The machine is shared: the load average is printed with the figures.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # the tests' PX4 writer


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--minutes", type=float, default=1.0)
    ap.add_argument("--imu-hz", type=float, default=250.0)
    ap.add_argument("--dir", default=None)
    args = ap.parse_args()
    from pyulog import ULog
    from tests.formats.ulog_writer import px4_topics, write_ulog

    from rotframes.formats.ulog.framing import validate
    from rotframes.formats.ulog.topics import TOPICS

    folder = Path(args.dir or tempfile.gettempdir())
    path = folder / f"px4_{args.minutes:g}min_{args.imu_hz:g}hz.ulg"
    if not path.exists():
        write_ulog(path, px4_topics(seconds=60 * args.minutes, rates=(50, 100, args.imu_hz)))
    t0 = time.perf_counter()
    fr = validate(str(path), frozenset(TOPICS))
    walk = time.perf_counter() - t0
    t0 = time.perf_counter()
    with open(path, "rb") as f, contextlib.redirect_stdout(io.StringIO()):
        ULog(f, message_name_filter_list=list(TOPICS), disable_str_exceptions=True)
    load = time.perf_counter() - t0
    load_avg = " ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"{path.name}: {path.stat().st_size / 1e6:.1f} MB, {fr.messages} messages")
    print(f"  framing walk  {walk:7.3f} s  ({fr.messages / max(walk, 1e-9):,.0f} messages/s)")
    print(f"  pyulog load   {load:7.3f} s  (baseline)")
    print(f"  walk / load   {walk / max(load, 1e-9):7.1%}   (load average {load_avg})")


if __name__ == "__main__":
    main()
