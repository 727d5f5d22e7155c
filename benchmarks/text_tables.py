"""TUM text read throughput: the validating parser against the loadtxt baseline, same run.

Usage:
    python benchmarks/text_tables.py [--n N]

Writes N TUM lines (stamps with 9 decimals, ``%.17g`` values) once, then, each in a fresh
child process (time and peak RSS above the imports): ``rotframes.formats.tum.read_tum`` (every line
validated, exact stamps: ``formats/textlines.py``) and, as the baseline, what the reader did
before, ``np.loadtxt(dtype=str)`` and its string-to-number conversion (no validation).  A
second file has one 5000-character number in it: the parser refuses it at once, the baseline
builds a (lines x 5000) string table.  Prints lines/s and peak RSS of each.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

CHILD = r"""
import json, resource, sys, time, warnings
import numpy as np
path, how = sys.argv[1], sys.argv[2]
from rotframes.formats.tum import read_tum  # imports outside the time and the memory
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
t0 = time.perf_counter()
try:
    if how == "parser":
        n = len(read_tum(path).poses[0].t_ns)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            table = np.loadtxt(path, dtype=str, comments="#", ndmin=2)
        table[:, 1:].astype(np.float64)
        n = table.shape[0]
    status = "read"
except Exception as exc:
    n, status = 0, type(exc).__name__
dt = time.perf_counter() - t0
print(json.dumps({"seconds": dt, "lines": n, "status": status,
                  "maxrss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024 - base}))
"""


def write(path: Path, n: int, huge: bool = False) -> None:
    rng = np.random.default_rng(0)
    t = 1305031102_000_000_000 + np.arange(n, dtype=np.int64) * 10_000_000
    v = rng.normal(size=(n, 7))
    with open(path, "w") as f:
        for i in range(n):
            cells = [f"{t[i] // 10**9}.{t[i] % 10**9:09d}", *(f"{x:.17g}" for x in v[i])]
            if huge and i == n // 2:
                cells[3] = "1" * 5000
            f.write(" ".join(cells) + "\n")


def run(path: Path, how: str) -> dict[str, float]:
    out = subprocess.run([sys.executable, "-c", CHILD, str(path), how], capture_output=True,
                         text=True, check=True, timeout=600)
    return json.loads(out.stdout)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=200_000)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        good, huge = Path(tmp) / "traj.txt", Path(tmp) / "huge.txt"
        write(good, args.n)
        write(huge, min(args.n, 50_000), huge=True)
        for name, path in (("clean", good), ("one 5000-char number", huge)):
            for how in ("parser", "loadtxt"):
                r = run(path, how)
                rate = r["lines"] / r["seconds"] if r["lines"] else 0.0
                print(f"{name:>21} {how:>7}: {r['status']:>17} {r['lines']:>7} lines in "
                      f"{r['seconds']:.2f} s ({rate:,.0f} lines/s), peak RSS "
                      f"+{r['maxrss_mib']:.0f} MiB over the imports")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
