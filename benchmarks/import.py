"""Foreign-log import throughput: 10^6 nav_msgs/Odometry messages in a ROS 2 MCAP.

Usage:
    python benchmarks/import.py [--n N] [--repeat K] [--library-n M] [--fixture PATH]

1. :func:`write_fixture` writes N Odometry messages (a differential-drive robot at 100 Hz,
   noisy twist) with mcap-ros2-support's own writer, once: the file is cached under
   ``/tmp/rotframes-bench/`` and reused while it exists (the time writing took is printed
   when it is written).
2. :func:`time_read` times ``read_foreign`` on it, each run in a fresh child process (so its
   peak RSS is the read's alone, imports excluded from the time): messages/s of the best of
   K runs, with the median beside it, and the child's peak RSS.
3. :func:`time_library_decode` gives, in the same run, the library's own figure: mcap's
   reader with mcap_ros2's decoder over the first M messages (messages/s).

4. :func:`time_check` times the check of the read log (``rotframes check``'s work after
   the read: the mapping onto the catalogue, i.e. the smoothing splines of b and of the
   quaternion with λ by GCV and the quaternion kinematics (the full Run, forward's catalogue,
   is built only when asked for: a check does not need it), then the ``measured`` checks of
   twist.linear and twist.angular, with their diagnoses), each run in a fresh
   child process: samples/s of wall time (best of K, median) and per CPU-second, with the
   split between mapping and measured.

Targets: read >= 100,000 messages/s, check >= 200,000 samples/s.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

CACHE = Path("/tmp/rotframes-bench")
ODOM = "nav_msgs/msg/Odometry"
RATE_HZ = 100.0
T0_NS = 1_700_000_000_000_000_000


def fixture_path(n: int) -> Path:
    return CACHE / f"odometry-{n}.mcap"


def drive(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """A differential-drive robot: (n,) stamps, (n, 3) positions, (n, 4) quaternions,
    (n, 3) twist linear / angular in the body frame, with noise."""
    rng = np.random.default_rng(seed)
    dt = 1.0 / RATE_HZ
    k = np.arange(n)
    v = 0.5 + 0.3 * np.sin(2 * np.pi * k * dt / 60.0)
    w = 0.4 * np.sin(2 * np.pi * k * dt / 17.0)
    yaw = np.cumsum(w) * dt
    x = np.cumsum(v * np.cos(yaw)) * dt
    y = np.cumsum(v * np.sin(yaw)) * dt
    t_ns = T0_NS + k.astype(np.int64) * 10_000_000 + rng.integers(-200_000, 200_000, n)
    pos = np.stack([x, y, np.zeros(n)], 1) + rng.normal(0, 1e-3, (n, 3))
    quat = np.stack([np.zeros(n), np.zeros(n), np.sin(yaw / 2), np.cos(yaw / 2)], 1)
    lin = np.stack([v, np.zeros(n), np.zeros(n)], 1) + rng.normal(0, 5e-3, (n, 3))
    ang = np.stack([np.zeros(n), np.zeros(n), w], 1) + rng.normal(0, 5e-3, (n, 3))
    return {"t_ns": t_ns, "position": pos, "quat": quat, "linear": lin, "angular": ang}


def write_fixture(n: int = 10**6, path: Path | None = None) -> dict[str, object]:
    """Write (or reuse) the N-message fixture; returns {path, written, seconds, bytes}."""
    from mcap_ros2.writer import Writer
    from rosbags.typesys import Stores, get_typestore

    path = path or fixture_path(n)
    if path.exists():
        return {"path": str(path), "written": False, "seconds": 0.0,
                "bytes": path.stat().st_size}
    path.parent.mkdir(parents=True, exist_ok=True)
    d = drive(n)
    msgdef = get_typestore(Stores.ROS2_HUMBLE).generate_msgdef(ODOM, ros_version=2)[0]
    cov = [0.0] * 36
    tmp = path.with_suffix(".part")
    t0 = time.perf_counter()
    with open(tmp, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef(ODOM, msgdef)
        tl = d["t_ns"].tolist()
        pos, q = d["position"].tolist(), d["quat"].tolist()
        lin, ang = d["linear"].tolist(), d["angular"].tolist()
        for i in range(n):
            t = tl[i]
            p, qi, li, ai = pos[i], q[i], lin[i], ang[i]
            msg = {"header": {"stamp": {"sec": t // 10**9, "nanosec": t % 10**9},
                              "frame_id": "odom"},
                   "child_frame_id": "base_link",
                   "pose": {"pose": {"position": {"x": p[0], "y": p[1], "z": p[2]},
                                     "orientation": {"x": qi[0], "y": qi[1], "z": qi[2],
                                                     "w": qi[3]}},
                            "covariance": cov},
                   "twist": {"twist": {"linear": {"x": li[0], "y": li[1], "z": li[2]},
                                       "angular": {"x": ai[0], "y": ai[1], "z": ai[2]}},
                             "covariance": cov}}
            w.write_message("/odom", schema, msg, log_time=t + 2_000_000,
                            publish_time=t + 2_000_000)
        w.finish()
    seconds = time.perf_counter() - t0
    os.replace(tmp, path)
    return {"path": str(path), "written": True, "seconds": seconds, "bytes": path.stat().st_size}


def _read_child(path: str) -> None:
    """In the child: read once, print {seconds, messages, maxrss_mib} as JSON (VmHWM: the
    resident high-water mark of this process image; ru_maxrss would carry the parent's
    over the exec)."""
    from rotframes.formats.read import read_foreign

    t0 = time.perf_counter()
    log = read_foreign(path)
    seconds = time.perf_counter() - t0
    n = len(log.poses[0].t_ns)
    assert len(log.twists[0].t_ns) == n
    rss = 0.0
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmHWM:"):
                rss = int(line.split()[1]) / 1024
    print(json.dumps({"seconds": seconds, "messages": n, "maxrss_mib": rss}))


def time_read(path: str | Path, repeat: int = 3) -> dict[str, float]:
    """read_foreign on ``path``, each run in a fresh process: best and median msg/s, peak RSS."""
    runs = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, __file__, "--read-child", str(path)],
                             check=True, capture_output=True, text=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    n = runs[0]["messages"]
    best = min(r["seconds"] for r in runs)
    med = float(np.median([r["seconds"] for r in runs]))
    return {"messages": n, "best_s": best, "median_s": med, "best_msg_s": n / best,
            "median_msg_s": n / med, "maxrss_mib": max(r["maxrss_mib"] for r in runs)}


def _check_child(path: str) -> None:
    """In the child: read, then time the mapping and the measured checks (wall and CPU)."""
    from rotframes.formats.read import read_foreign
    from rotframes.replay.foreign.mapping import map_log
    from rotframes.replay.foreign.measured import check_measured

    log = read_foreign(path)
    w0, c0 = time.perf_counter(), time.process_time()
    mp = map_log(log)
    w1, c1 = time.perf_counter(), time.process_time()
    lines = check_measured(mp)
    w2, c2 = time.perf_counter(), time.process_time()
    assert all(r.status == "pass" for r in lines), [r.line() for r in lines]
    print(json.dumps({"samples": mp.run.n, "seconds": w2 - w0, "cpu": c2 - c0,
                      "map_s": w1 - w0, "map_cpu": c1 - c0, "measured_s": w2 - w1,
                      "measured_cpu": c2 - c1}))


def time_check(path: str | Path, repeat: int = 3) -> dict[str, float]:
    """The check of the read log, each run in a fresh process: best and median samples/s."""
    runs = []
    for _ in range(repeat):
        out = subprocess.run([sys.executable, __file__, "--check-child", str(path)],
                             check=True, capture_output=True, text=True)
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    n = runs[0]["samples"]
    best = min(runs, key=lambda r: r["seconds"])
    med = float(np.median([r["seconds"] for r in runs]))
    return {"samples": n, "best_s": best["seconds"], "median_s": med,
            "best_samples_s": n / best["seconds"], "median_samples_s": n / med,
            "cpu_samples_s": n / min(r["cpu"] for r in runs),
            "map_s": best["map_s"], "measured_s": best["measured_s"],
            "map_cpu": best["map_cpu"], "measured_cpu": best["measured_cpu"]}


def time_library_decode(path: str | Path, n: int = 10**5) -> dict[str, float]:
    """mcap's reader + mcap_ros2's DecoderFactory over the first ``n`` messages."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    k = 0
    t0 = time.perf_counter()
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _s, _c, _m, msg in reader.iter_decoded_messages(log_time_order=False):
            _ = msg.pose.pose.position.x
            k += 1
            if k >= n:
                break
    seconds = time.perf_counter() - t0
    return {"messages": k, "seconds": seconds, "msg_s": k / seconds}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=10**6)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--library-n", type=int, default=10**5)
    ap.add_argument("--fixture", type=Path, default=None)
    ap.add_argument("--read-child", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--check-child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.read_child:
        _read_child(args.read_child)
        return 0
    if args.check_child:
        _check_child(args.check_child)
        return 0
    fx = write_fixture(args.n, args.fixture)
    mib = fx["bytes"] / 2**20
    if fx["written"]:
        print(f"fixture: wrote {args.n} Odometry messages with mcap_ros2.writer in "
              f"{fx['seconds']:.1f} s ({args.n / fx['seconds']:,.0f} msg/s), {mib:.0f} MiB: "
              f"{fx['path']}")
    else:
        print(f"fixture: cached {fx['path']} ({mib:.0f} MiB)")
    r = time_read(fx["path"], args.repeat)
    print(f"read_foreign: {r['messages']} messages in {r['best_s']:.2f} s best of "
          f"{args.repeat} (median {r['median_s']:.2f} s): {r['best_msg_s']:,.0f} msg/s "
          f"(median {r['median_msg_s']:,.0f}), peak RSS {r['maxrss_mib']:.0f} MiB")
    lib = time_library_decode(fx["path"], args.library_n)
    print(f"library decoder (mcap reader + mcap_ros2): {lib['messages']} messages in "
          f"{lib['seconds']:.2f} s: {lib['msg_s']:,.0f} msg/s "
          f"(read_foreign is {r['best_msg_s'] / lib['msg_s']:.0f}x faster)")
    c = time_check(fx["path"], args.repeat)
    print(f"check (map + measured): {c['samples']} samples in {c['best_s']:.2f} s best of "
          f"{args.repeat} (median {c['median_s']:.2f} s): {c['best_samples_s']:,.0f} samples/s "
          f"(median {c['median_samples_s']:,.0f}; {c['cpu_samples_s']:,.0f} per CPU-second); "
          f"mapping {c['map_s']:.2f} s ({c['map_cpu']:.2f} s CPU: smoothing splines with GCV, "
          f"attitude), measured {c['measured_s']:.2f} s ({c['measured_cpu']:.2f} s CPU)")
    ok = r["best_msg_s"] >= 100_000
    ok_c = c["best_samples_s"] >= 200_000
    print(f"target read >= 100,000 msg/s: {'met' if ok else 'NOT met'}; "
          f"target check >= 200,000 samples/s: {'met' if ok_c else 'NOT met'}")
    return 0 if ok and ok_c else 1


if __name__ == "__main__":
    sys.exit(main())
