"""Cost of the derivative checks in their spline form (replay/checks/spline.py).

Usage:
    python benchmarks/spline_checks.py [--n N] [--repeat K] [--jobs J]

A mapped robot trajectory of N pose samples at 100 Hz (a 3D path with rotation, 1 mm and 1
mrad noise, mapped in memory as ``rotframes import`` writes it) is checked with
``check_run``: every class, the derivatives by increments over 1, 4 and 16 steps because the
metadata declares ``spline_derived``.  Baseline in the same run: the same Run with the
declaration removed, the derivatives by 7-point finite differences.  Samples/s, best of K.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.formats.streams import ForeignLog, PoseStream
from rotframes.replay.checks import check_run
from rotframes.replay.foreign.mapping import map_log
from rotframes.run import Run


def trajectory(n: int, seed: int = 0) -> ForeignLog:
    """A 3D path with roll, pitch and yaw at 100 Hz, noisy like a motion-capture pose."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 100.0
    pos = np.c_[2 * np.sin(0.5 * t), 2 * np.sin(0.7 * t), 3 + 0.5 * np.sin(0.3 * t)]
    ang = np.c_[0.3 * np.sin(0.9 * t), 0.25 * np.sin(0.7 * t), 0.3 * t]
    rot = Rotation.from_euler("ZYX", ang[:, ::-1]) * Rotation.from_rotvec(
        1e-3 * rng.standard_normal((n, 3)))
    pos = pos + 1e-3 * rng.standard_normal(pos.shape)
    t_ns = 1_700_000_000_000_000_000 + np.arange(n, dtype=np.int64) * 10_000_000
    return ForeignLog("<bench>", "tum", poses=(PoseStream("traj", "world", "body", t_ns, pos,
                                                          rot.as_quat()),))


def best(f, k: int) -> float:  # noqa: ANN001 - a callable
    times = []
    for _ in range(k):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--jobs", type=int, default=1)
    a = ap.parse_args()
    run = map_log(trajectory(a.n)).run
    meta = {k: v for k, v in run.meta.items() if k != "spline_derived"}
    plain = Run(run.t, run.R, run.vectors, meta)
    rep = check_run(run, jobs=a.jobs)
    assert rep.ok, rep.table()
    t_spline = best(lambda: check_run(run, jobs=a.jobs), a.repeat)
    t_fd = best(lambda: check_run(plain, jobs=a.jobs), a.repeat)
    judged = sum(r.samples for r in rep.results if r.cls == "derivatives")
    print(f"{a.n} pose samples, jobs={a.jobs}, best of {a.repeat}")
    print(f"  every class, derivatives by increments (spline form): {t_spline:.2f} s "
          f"({a.n / t_spline:,.0f} samples/s); {judged:,} derivative samples judged")
    print(f"  baseline, derivatives by finite differences:          {t_fd:.2f} s "
          f"({a.n / t_fd:,.0f} samples/s)")


if __name__ == "__main__":
    main()
