"""``rotframes info`` against ``rotframes check`` on the same robot logs (the baseline).

Usage:
    python benchmarks/info.py [--duration S]

Writes a ROS 2 MCAP (mcap_ros2's writer: /odom at 100 Hz, /imu at 400 Hz, /tf_static) and a
PX4 ULog (pyulog's writer) of S seconds, then times, in this process after one warm-up each,
``replay.info.info`` (read and describe: no fit, no check) and ``rotframes.check`` (read, fit,
judge), and prints both with the machine's load.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _best(fn, repeat: int = 3) -> float:  # noqa: ANN001 - a callable
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="seconds of log")
    args = ap.parse_args()

    from tests.formats.ulog_writer import px4_topics, write_ulog
    from tests.replay.foreign.motions import Sampling
    from tests.replay.foreign.test_foreign_cli import write_log

    import rotframes
    from rotframes.replay.info import info

    with tempfile.TemporaryDirectory() as tmp:
        d = Path(tmp)
        logs = {
            "ros2-mcap": write_log(d / "robot.mcap", "turntable-cart",
                                   Sampling(duration=args.duration)),
            "px4-ulog": write_ulog(d / "flight.ulg", px4_topics(seconds=args.duration)),
        }
        print(f"load average {os.getloadavg()[0]:.2f} (cores: {os.cpu_count()}), "
              f"{args.duration:g} s logs")
        print(f"{'log':<10} {'info s':>8} {'check s':>8} {'ratio':>6}")
        for kind, f in logs.items():
            info(f)
            rotframes.check(f)
            ti = _best(lambda f=f: info(f))
            tc = _best(lambda f=f: rotframes.check(f))
            print(f"{kind:<10} {ti:8.3f} {tc:8.3f} {tc / ti:6.1f}")
        print(f"load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
