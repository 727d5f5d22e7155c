"""Calibration of the ``measured`` checks: false alarms, detection, causes, estimate errors.

Usage:
    python benchmarks/calibration.py [--seeds K] [--duration S] [--write-docs]

Logs from independent writers (tests/replay/foreign/realistic.py: ``mcap_ros2`` for ROS 2
MCAP, rosbags for ROS 1 bags, plain text for EuRoC), each clean or with one planted mistake
(``PLANTS``), K seeds each, read back and checked (read_foreign, map_log, check_measured).
For each kind of log and mistake it counts:

- ``fail``: logs where some line fails (for a clean log: a false alarm);
- ``named``: logs where a line the mistake shows on fails with the planted cause;
- ``wrong``: logs where some failing line names another cause (not ``unknown``);

and the estimates' errors (the largest over the seeds), where the stream they come from is
right: time offset (the gyro's τ̂ minus the planted offset plus the pose's known lag, half an
odometry step for a pose integrated from its twist), scale (k̂ minus the planted scale; 1 for a
clean log's twist.linear) and the mount's angle (the data's IMU rotation against the true
one; not for a gyro whose sign is flipped or an accelerometer without gravity).
``--write-docs`` puts the table into docs/checks.md between its calibration markers.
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
    robot_log,
    target_streams,
    true_mount,
)

KINDS = {"ros2": ("robot", "ROS 2 MCAP (mcap_ros2), odometry 50 Hz"),
         "ros1": ("robot", "ROS 1 bag (rosbags), odometry 20 Hz"),
         "euroc": ("euroc", "EuRoC text, ground truth 200 Hz")}
BEGIN = "<!-- calibration table: benchmarks/calibration.py --write-docs -->"
END = "<!-- end of calibration table -->"


def _write(kind: str, plant: Plant, root: Path, seed: int, duration: float) -> Path:
    if kind == "euroc":
        return euroc_log(root, plant, duration=duration, seed=seed)
    rate = 50.0 if kind == "ros2" else 20.0
    path = root / ("log.mcap" if kind == "ros2" else "log.bag")
    return robot_log(path, plant, odom_rate=rate, writer=kind, duration=duration, seed=seed)


def _lag(kind: str) -> float:
    """The pose's lag behind the truth the IMU measures: half a step of Euler odometry."""
    return {"ros2": 0.5 / 50.0, "ros1": 0.5 / 20.0}.get(kind, 0.0)


def _true_C(kind: str, plant: Plant) -> np.ndarray:
    if kind == "euroc":
        if plant.kind == "imu rotation":
            return Rotation.from_euler("z" if plant.size == 90 else "x", plant.size,
                                       degrees=True).as_matrix()
        return np.eye(3)
    return true_mount(plant).as_matrix()


def run_one(kind: str, plant: Plant, seed: int, duration: float) -> dict[str, object]:
    """Write, read and check one log; its outcome and estimate errors."""
    from rotframes.formats.read import read_foreign
    from rotframes.replay.foreign.mapping import map_log
    from rotframes.replay.foreign.measured import MeasuredResult, check_measured

    with tempfile.TemporaryDirectory(prefix="rotframes-calib-") as d:
        path = _write(kind, plant, Path(d), seed, duration)
        lines = [r for r in check_measured(map_log(read_foreign(path)))
                 if isinstance(r, MeasuredResult)]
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
    gyro = next((r for r in lines if r.source.endswith(("angular_velocity", "w_RS_S_z"))), None)
    # the estimates are judged where the stream they come from is right
    imu_ok = plant.kind not in ("sign", "imu rotation") and not (
        plant.kind == "scale" and plant.stream == "gyro")
    if gyro is not None and gyro.time_offset is not None and imu_ok:
        want = (plant.size if plant.kind == "time offset" else 0.0) - _lag(kind)
        out["offset_err"] = abs(gyro.time_offset["value"] - want)
    if plant.kind == "scale" and hit and hit[0].scale is not None:
        out["scale_err"] = abs(hit[0].scale - plant.size)
    elif plant.kind == "clean":
        lin = next((r for r in lines if r.source.endswith(("twist.linear", "v_RS_R_z"))), None)
        if lin is not None and lin.scale is not None:
            out["scale_err"] = abs(lin.scale - 1.0)
    if gyro is not None and gyro.imu_rotation is not None and plant.kind not in (
            "sign", "gravity missing", "gravity sign"):
        C = Rotation.from_quat(gyro.imu_rotation).as_matrix()
        out["mount_err_deg"] = float(np.degrees(
            Rotation.from_matrix(C.T @ _true_C(kind, plant)).magnitude()))
    return out


def calibrate(seeds: int, duration: float) -> list[dict[str, object]]:
    rows = []
    for kind, (family, _desc) in KINDS.items():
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


def table(rows: list[dict[str, object]], seeds: int, duration: float) -> str:
    head = ("| log | planted | failed | cause named | wrong cause | unknown | "
            "offset error (ms) | scale error | mount error (°) |\n"
            "|---|---|---|---|---|---|---|---|---|")
    body = []
    for r in rows:
        n = r["n"]
        named = "–" if r["plant"] == "clean" else f"{r['named']}/{n}"
        body.append(f"| {r['kind']} | {r['plant']} | {r['fail']}/{n} | {named} | "
                    f"{r['wrong']}/{n} | {r['unknown']}/{n} | {_f(r['offset_err'], 1e3)} | "
                    f"{_f(r['scale_err'])} | {_f(r['mount_err_deg'])} |")
    kinds = "; ".join(f"`{k}`: {d}" for k, (_f2, d) in KINDS.items())
    return (f"{seeds} seeds of {duration:g} s each ({kinds}); errors are the largest over the "
            "seeds.\n\n" + head + "\n" + "\n".join(body))


def write_docs(text: str) -> None:
    doc = ROOT / "docs" / "checks.md"
    s = doc.read_text()
    if BEGIN not in s or END not in s:
        raise SystemExit(f"{doc}: no calibration markers")
    a, b = s.index(BEGIN) + len(BEGIN), s.index(END)
    doc.write_text(s[:a] + "\n" + text + "\n" + s[b:])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--duration", type=float, default=40.0)
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    rows = calibrate(args.seeds, args.duration)
    text = table(rows, args.seeds, args.duration)
    print(text)
    print(f"({time.perf_counter() - t0:.0f} s)")
    if args.write_docs:
        write_docs(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
