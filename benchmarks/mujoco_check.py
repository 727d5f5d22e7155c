"""The check of a long MuJoCo log (its integrator's step relations and its sensors) against the
ordinary check of a scenario log of the same length, in the same run.

    .venv/bin/python benchmarks/mujoco_check.py [--steps 100000] [--model ant|biped]
                                                [--dir DIR] [--jobs J]

The MuJoCo log: Gymnasium's ant.xml (RK4, 0.01 s, ``--ctrl random``, frame torso, point
aux_1) or the test biped (damped Euler, 0.003 s), recorded once into ``--dir`` (cached).  The
baseline: turntable-spiral of the same number of steps, recorded to .mcap beside it (its
derivative checks are finite differences).  Each is checked by :func:`rotframes.check` in this
process, best of ``--repeat``; steps/s of each and their ratio are printed with the load
average (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import rotframes

ROOT = Path(__file__).resolve().parents[1]
MODELS = {"ant": (ROOT / "tests/data/mujoco/ant.xml", "torso", "aux_1"),
          "biped": (ROOT / "tests/data/mujoco/biped.xml", "torso", "toe_r")}


def _load() -> str:
    return "load average " + " ".join(f"{x:.2f}" for x in os.getloadavg())


def _check(path: Path, repeat: int, jobs: int | None) -> tuple[float, rotframes.Report]:
    best, rep = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        rep = rotframes.check(path, jobs=jobs)
        best = min(best, time.perf_counter() - t0)
    assert rep is not None
    return best, rep


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=100_000)
    ap.add_argument("--model", choices=sorted(MODELS), default="ant")
    ap.add_argument("--dir", type=Path, default=Path(tempfile.gettempdir()) / "rf_mujoco_bench")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=None)
    a = ap.parse_args()
    a.dir.mkdir(parents=True, exist_ok=True)
    model, frame, point = MODELS[a.model]
    mj_path = a.dir / f"{a.model}_{a.steps}.mcap"
    if not mj_path.exists():
        from rotframes.sources.mujoco import record_mujoco

        t0 = time.perf_counter()
        record_mujoco(model, frame, point, a.steps, mj_path, ctrl="random")
        print(f"recorded {mj_path} in {time.perf_counter() - t0:.1f} s")
    sc_path = a.dir / f"turntable_{a.steps}.mcap"
    if not sc_path.exists():
        rotframes.record(rotframes.simulate("turntable-spiral", steps=a.steps), sc_path)
    t_sc, rep_sc = _check(sc_path, a.repeat, a.jobs)
    t_mj, rep_mj = _check(mj_path, a.repeat, a.jobs)
    der = [r for r in rep_mj.results if r.cls == "derivatives"]
    print(f"baseline turntable-spiral, {a.steps} steps: check {t_sc:.2f} s = "
          f"{a.steps / t_sc:,.0f} steps/s ({len(rep_sc.results)} checks, {rep_sc.verdict})")
    print(f"MuJoCo {a.model}, {a.steps} steps: check {t_mj:.2f} s = {a.steps / t_mj:,.0f} "
          f"steps/s ({len(rep_mj.results)} checks, "
          f"{sum(r.status == 'pass' for r in der)} of {len(der)} derivative relations judged "
          f"and passing, {sum(r.cls == 'measured' for r in rep_mj.results)} sensor lines, "
          f"{rep_mj.verdict}); ratio {t_sc / t_mj:.2f} of the baseline's speed; {_load()}")


if __name__ == "__main__":
    main()
