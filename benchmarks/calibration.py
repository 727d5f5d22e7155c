"""Calibration of the ``measured`` checks: false alarms, detection, causes, estimate errors.

Usage:
    python benchmarks/calibration.py [--seeds K] [--duration S] [--kinds K1,K2] [--write-docs]
    python benchmarks/calibration.py --real [CACHE] [--python PY] [--real-logs N1,N2]
                                     [--write-docs]

``--real``: the real rows instead (benchmarks/real_logs/harness.py): the public logs of
tests/data/real/MANIFEST.toml from the cache (benchmarks/real_logs/get.py; CACHE, else
$ROTFRAMES_REAL_LOGS, else ~/.cache/rotframes-real-logs), clean and with planted mistakes written
by the format's own writer, each measured line of ``rotframes check --json`` (run by ``--python``,
default this interpreter) against the expected verdict of benchmarks/real_logs/truth.py.

Logs from independent writers (tests/replay/foreign/realistic.py: ``mcap_ros2`` for ROS 2
MCAP, rosbags for ROS 1 bags and rosbag2 .db3 folders, pyulog's writer for PX4 ULog,
foxglove schemas + mcap_protobuf for Foxglove MCAP, plain text for EuRoC and TUM), each clean
or with one planted mistake (``PLANTS``), K seeds each, read back and checked (read_foreign,
map_log, the measured check class; PX4's mix-ups included).  Foxglove and TUM logs carry no
measured stream: their row holds the verdict (``nothing to check``) and ``check``'s exit code.
For each kind of log and mistake it counts:

- ``fail``: logs where some line fails (for a clean log: a false alarm);
- ``named``: logs where a line the mistake shows on fails with the planted cause;
- ``wrong``: logs where some failing line names another cause (not ``unknown``);

and the estimates' errors (the largest over the seeds), where the stream they come from is
right: time offset (the gyro's τ̂ minus the planted offset plus the pose's known lag, half an
odometry step for a pose integrated from its twist), scale (k̂ minus the planted scale; 1 for a
clean log's twist.linear) and the mount's angle (the data's IMU rotation against the true
one; not for a gyro whose sign is flipped or in FLU axes, or an accelerometer without gravity).
``--write-docs`` puts the table into docs/checks.md between its calibration markers; with
``--kinds`` only those kinds are run and the other kinds' rows already in the table are kept.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.replay.foreign.realistic import (  # noqa: E402
    PLANTS,
    Plant,
    euroc_log,
    pose_only_log,
    px4_log,
    robot_log,
    rosbag2_log,
    target_streams,
    true_mount,
)

KINDS = {"ros2": ("robot", "ROS 2 MCAP (mcap_ros2), odometry 50 Hz"),
         "ros1": ("robot", "ROS 1 bag (rosbags), odometry 20 Hz"),
         "euroc": ("euroc", "EuRoC text, ground truth 200 Hz"),
         "rosbag2": ("robot", "rosbag2 .db3 (rosbags), odometry 50 Hz"),
         "px4": ("px4", "PX4 ULog (pyulog), position 50 Hz, attitude 100 Hz, IMU 250 Hz"),
         "foxglove": ("none", "Foxglove PoseInFrame MCAP (foxglove schemas), pose only"),
         "tum": ("none", "TUM text, pose only")}
BEGIN = "<!-- calibration table: benchmarks/calibration.py --write-docs -->"
END = "<!-- end of calibration table -->"
REAL_BEGIN = "<!-- real calibration table: benchmarks/calibration.py --real --write-docs -->"
REAL_END = "<!-- end of real calibration table -->"


def _write(kind: str, plant: Plant, root: Path, seed: int, duration: float) -> Path:
    if kind == "euroc":
        return euroc_log(root, plant, duration=duration, seed=seed)
    if kind == "rosbag2":
        return rosbag2_log(root / "bag", plant, duration=duration, seed=seed)
    if kind == "px4":
        return px4_log(root / "log.ulg", plant, duration=duration, seed=seed)
    if kind in ("foxglove", "tum"):
        return pose_only_log(root / ("log.mcap" if kind == "foxglove" else "log.txt"), kind,
                             duration=duration, seed=seed)
    rate = 50.0 if kind == "ros2" else 20.0
    path = root / ("log.mcap" if kind == "ros2" else "log.bag")
    return robot_log(path, plant, odom_rate=rate, writer=kind, duration=duration, seed=seed)


def _lag(kind: str) -> float:
    """The pose's lag behind the truth the IMU measures: half a step of Euler odometry."""
    return {"ros2": 0.5 / 50.0, "ros1": 0.5 / 20.0, "rosbag2": 0.5 / 50.0}.get(kind, 0.0)


def _true_C(kind: str, plant: Plant) -> np.ndarray:
    if kind == "px4":
        return np.eye(3)  # the IMU's axes are the vehicle's FRD
    if kind == "euroc":
        if plant.kind == "imu rotation":
            return Rotation.from_euler("z" if plant.size == 90 else "x", plant.size,
                                       degrees=True).as_matrix()
        return np.eye(3)
    return true_mount(plant).as_matrix()


def run_one(kind: str, plant: Plant, seed: int, duration: float) -> dict[str, object]:
    """Write, read and check one log; its outcome and estimate errors."""
    from rotframes.formats.read import read_foreign
    from rotframes.replay.foreign import report as measured_checks
    from rotframes.replay.foreign.mapping import map_log
    from rotframes.replay.foreign.measured import MeasuredResult, check_measured

    with tempfile.TemporaryDirectory(prefix="rotframes-calib-") as d:
        path = _write(kind, plant, Path(d), seed, duration)
        if KINDS[kind][0] == "none":
            return _nothing(path)
        mp = map_log(read_foreign(path))
        # the measured class's lines (PX4's mix-ups too) for the new kinds; the first three
        # kinds' rows were measured with check_measured alone (the same lines off PX4)
        found = (check_measured(mp) if kind in ("ros2", "ros1", "euroc")
                 else measured_checks.check(mp))
        lines = [r for r in found if isinstance(r, MeasuredResult)]
    targets = target_streams(plant, KINDS[kind][0])
    hit = [r for r in lines if any(r.source.endswith(t) for t in targets)]
    failed = [r for r in lines if r.status == "fail"]
    out: dict[str, object] = {
        "fail": bool(failed),
        "named": any(r.status == "fail" and r.cause == plant.kind for r in hit),
        "wrong": any(r.cause not in (plant.kind, "unknown") for r in failed),
        "unknown": any(r.cause == "unknown" for r in failed),
        "causes": sorted({f"{r.source.split()[-1]}: {r.cause}" for r in failed}),
    }
    gyro = next((r for r in lines if r.source.endswith(("angular_velocity", "w_RS_S_z",
                                                         "gyro_rad"))), None)
    # the estimates are judged where the stream they come from is right
    gyro_wrong = plant.kind in ("sign", "imu rotation") or (
        plant.kind in ("scale", "basis") and plant.stream in ("gyro", "FRD/FLU"))
    imu_ok = not gyro_wrong
    if gyro is not None and gyro.time_offset is not None and imu_ok:
        want = (plant.size if plant.kind == "time offset" else 0.0) - _lag(kind)
        out["offset_err"] = abs(gyro.time_offset["value"] - want)
    if plant.kind == "scale" and hit and hit[0].scale is not None:
        out["scale_err"] = abs(hit[0].scale - plant.size)
    elif plant.kind == "clean":
        lin = next((r for r in lines if r.source.endswith(("twist.linear", "v_RS_R_z",
                                                           "vx vy vz (timestamp_sample)"))),
                   None)
        if lin is not None and lin.scale is not None:
            out["scale_err"] = abs(lin.scale - 1.0)
    if gyro is not None and gyro.imu_rotation is not None and plant.kind not in (
            "sign", "gravity missing", "gravity sign") and plant.stream != "FRD/FLU":
        C = Rotation.from_quat(gyro.imu_rotation).as_matrix()
        out["mount_err_deg"] = float(np.degrees(
            Rotation.from_matrix(C.T @ _true_C(kind, plant)).magnitude()))
    return out


def _nothing(path: Path) -> dict[str, object]:
    """A log without measured streams: its verdict and ``rotframes check``'s exit code."""
    import contextlib
    import io

    from rotframes.cli import main
    from rotframes.replay.foreign.frontend import check_foreign

    verdict = check_foreign(path).verdict
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        code = main(["check", str(path)])
    return {"fail": verdict == "fail", "named": False, "wrong": False, "unknown": False,
            "causes": [f"verdict {verdict}, exit {code}"]}


def calibrate(seeds: int, duration: float, kinds: list[str]) -> list[dict[str, object]]:
    rows = []
    for kind in kinds:
        family = KINDS[kind][0]
        for plant in PLANTS[family]:
            runs = [run_one(kind, plant, s, duration) for s in range(seeds)]
            row: dict[str, object] = {"kind": kind, "plant": plant.label, "n": seeds}
            for key in ("fail", "named", "wrong", "unknown"):
                row[key] = sum(bool(r[key]) for r in runs)
            for key in ("offset_err", "scale_err", "mount_err_deg"):
                vals = [float(r[key]) for r in runs if key in r]  # type: ignore[arg-type]
                row[key] = max(vals) if vals else None
            row["causes"] = sorted({c for r in runs for c in r["causes"]})  # type: ignore[attr-defined]
            rows.append(row)
            print(f"{kind:5} {plant.label:28} fail {row['fail']}/{seeds} named {row['named']} "
                  f"wrong {row['wrong']} unknown {row['unknown']}  {row['causes']}",
                  flush=True)
    return rows


def _f(x: object, scale: float = 1.0, fmt: str = ".2g") -> str:
    return "–" if x is None else format(float(x) * scale, fmt)  # type: ignore[arg-type]


def _old_rows(kinds: list[str]) -> list[str]:
    """The table's rows in docs/checks.md of the kinds not in ``kinds`` (kept as they are)."""
    s = (ROOT / "docs" / "checks.md").read_text()
    if BEGIN not in s or END not in s:
        return []
    part = s[s.index(BEGIN):s.index(END)]
    return [ln for ln in part.splitlines() if ln.startswith("| ")
            and ln.split("|")[1].strip() in KINDS and ln.split("|")[1].strip() not in kinds]


def table(rows: list[dict[str, object]], duration: float, kept: list[str] | None = None
          ) -> str:
    head = ("| log | planted | failed | cause named | wrong cause | unknown | "
            "offset error (ms) | scale error | mount error (°) |\n"
            "|---|---|---|---|---|---|---|---|---|")
    body = []
    seeds: dict[str, int] = {}
    kept = kept or []
    for ln in kept:
        cells = [c.strip() for c in ln.split("|")[1:-1]]
        seeds[cells[0]] = int(cells[2].split("/")[1])
    new = {str(r["kind"]): r for r in rows}
    for r in rows:
        seeds[str(r["kind"])] = int(r["n"])  # type: ignore[call-overload]
    for kind in KINDS:  # in the order of KINDS: the kept rows, then the new ones
        body.extend(ln for ln in kept if ln.split("|")[1].strip() == kind)
        if kind not in new:
            continue
        for r in (x for x in rows if x["kind"] == kind):
            body.append(_row(r))
    kinds = "; ".join(f"`{k}`: {d}, {seeds[k]} seeds" for k, (_f2, d) in KINDS.items()
                      if k in seeds)
    return (f"Logs of {duration:g} s each ({kinds}); errors are the largest over the seeds. "
            "Foxglove and TUM logs hold a pose only: their row is the verdict and "
            "`rotframes check`'s exit code.\n\n" + head + "\n" + "\n".join(body))


def _row(r: dict[str, object]) -> str:
    n = r["n"]
    if KINDS[str(r["kind"])][0] == "none":
        said = ", ".join(r["causes"])  # type: ignore[arg-type]
        return (f"| {r['kind']} | clean: {said} | {r['fail']}/{n} | – | {r['wrong']}/{n} | "
                f"{r['unknown']}/{n} | – | – | – |")
    named = "–" if r["plant"] == "clean" else f"{r['named']}/{n}"
    return (f"| {r['kind']} | {r['plant']} | {r['fail']}/{n} | {named} | "
            f"{r['wrong']}/{n} | {r['unknown']}/{n} | {_f(r['offset_err'], 1e3)} | "
            f"{_f(r['scale_err'])} | {_f(r['mount_err_deg'])} |")


def write_docs(text: str, begin: str = BEGIN, end: str = END) -> None:
    doc = ROOT / "docs" / "checks.md"
    s = doc.read_text()
    if begin not in s or end not in s:
        raise SystemExit(f"{doc}: no calibration markers {begin}")
    a, b = s.index(begin) + len(begin), s.index(end)
    doc.write_text(s[:a] + "\n" + text + "\n" + s[b:])


def real(args: argparse.Namespace) -> int:
    """The real rows: every cached real log, clean and planted, against truth.py."""
    import os

    sys.path.insert(0, str(ROOT / "benchmarks" / "real_logs"))
    from harness import detection, rescore, run, table, totals

    t0 = time.perf_counter()
    only = args.real_logs.split(",") if args.real_logs else None
    if args.rescore:
        import json

        rows = rescore(json.loads(Path(args.rescore).read_text()), args.real or None)
    else:
        rows = run(args.real or None, args.python, only, args.jobs)
    if not rows:
        print("calibration.py --real: no log in the cache (benchmarks/real_logs/get.py SRC)",
              file=sys.stderr)
        return 2
    tot = totals(rows)
    load = os.getloadavg()
    text = (f"{tot['lines']} measured lines on {len({r['log'] for r in rows})} real logs "
            f"({len({(r['log'], r['plant']) for r in rows})} clean and planted copies): "
            f"{tot['right']} right, {tot['false alarm']} false alarms, {tot['false PASS']} "
            f"false PASS, {tot['wrong cause']} wrong causes"
            + (f", {tot['absent']} absent" if tot["absent"] else "")
            + (f", {tot['error']} errors" if tot["error"] else "")
            + f" ({time.perf_counter() - t0:.0f} s, load {load[0]:.1f}).\n\n"
            + table(rows) + "\n\nDetection per planted mistake (all real logs):\n\n"
            + detection(rows))
    print(text)
    if args.json:
        import json

        Path(args.json).write_text(json.dumps(rows, indent=1, default=str))
    if args.write_docs:
        write_docs(text, REAL_BEGIN, REAL_END)
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--kinds", default=",".join(KINDS),
                    help=f"comma-separated kinds of log to run, of {', '.join(KINDS)} (the "
                    "others' rows in docs/checks.md are kept)")
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--real", nargs="?", const="", default=None, metavar="CACHE",
                    help="the real rows: the cached real logs (default $ROTFRAMES_REAL_LOGS or "
                    "~/.cache/rotframes-real-logs)")
    ap.add_argument("--python", default=sys.executable,
                    help="the interpreter that runs rotframes for --real (another worktree's)")
    ap.add_argument("--real-logs", help="comma-separated manifest names for --real")
    ap.add_argument("--jobs", type=int, default=1, help="--real: copies checked at once")
    ap.add_argument("--json", help="--real: the rows as JSON")
    ap.add_argument("--rescore", metavar="JSON", help="--real: an earlier run's rows (--json) "
                    "judged again by today's truth, rotframes not run")
    args = ap.parse_args(argv)
    if args.real is not None:
        return real(args)
    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    if not kinds or any(k not in KINDS for k in kinds):
        ap.error(f"--kinds: each of {', '.join(KINDS)}")
    t0 = time.perf_counter()
    rows = calibrate(args.seeds, args.duration, kinds)
    text = table(rows, args.duration, _old_rows(kinds))
    print(text)
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.write_docs:
        write_docs(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
