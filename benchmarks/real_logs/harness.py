"""The real rows of the calibration: each cached real log, clean and planted, against its truth.

For each log of tests/data/real/MANIFEST.toml in the cache (benchmarks/real_logs/get.py) and each
planted mistake of ``truth.PLANTS`` (written by plant.py with the format's own writer), this runs
``rotframes check FILE --json`` with the interpreter given (``--python``: e.g. another worktree's
venv), and compares every measured line with the expected verdict that truth.py computes from
the written file alone (numpy/scipy and the format's library, nothing from rotframes).  A line is

- **right** when its outcome (``pass``, ``not judged``, or ``fail CAUSE``) is one the truth
  allows;
- a **false alarm** when it fails where the truth allows no failure;
- a **false PASS** when it passes (or is not judged, or is absent) where the truth requires a
  failure;
- a **wrong cause** when it fails naming a cause the truth does not allow (``unknown`` included)
  where a failure is required.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import truth  # noqa: E402
from get import cache_dir, manifest  # noqa: E402
from plant import write_planted  # noqa: E402

CHECK = "import sys; from rotframes.cli import main; sys.exit(main())"


def rotframes_lines(python: str, path: Path, out_json: Path, timeout: float = 600) -> list[dict]:
    """The measured lines of ``rotframes check path --json`` run by ``python``."""
    r = subprocess.run([python, "-c", CHECK, "check", str(path), "--json", str(out_json),
                        "--force"], capture_output=True, text=True, timeout=timeout)
    if not out_json.exists():
        return [{"cls": "measured", "status": "error", "source": "*", "cause": None,
                 "detail": (r.stderr.strip().splitlines() or ["no output"])[-1]}]
    return [c for c in json.loads(out_json.read_text()).get("checks", [])
            if c.get("cls") == "measured"]


def _norm(source: str) -> str:
    return source.replace("twist.twist.", "twist.")


def line_for(stream: str, lines: list[dict]) -> dict | None:
    """The rotframes line of a truth stream (every word of the stream's name in its source)."""
    words = stream.split()
    for ln in lines:
        src = _norm(str(ln.get("source") or ln.get("name") or ""))
        if all(w in src for w in words):
            return ln
    return None


def outcome(ln: dict | None) -> str:
    """``pass``, ``not judged``, ``fail CAUSE``, ``absent`` or ``error``."""
    if ln is None:
        return "absent"
    st = ln.get("status")
    if st == "fail":
        return f"fail {ln.get('cause') or 'unknown'}"
    if st == "pass":
        return "pass"
    if st == "error":
        return "error"
    return "not judged"


def score(expected: str, got: str) -> str:
    """``right``, ``false alarm``, ``false PASS``, ``wrong cause`` (or ``error``)."""
    allowed = expected.split("|")
    if got in allowed:
        return "right"
    if got == "error":
        return "error"
    if got == "absent" and "not judged" not in allowed and not any(
            a.startswith("fail") for a in allowed):
        return "absent"
    fails = [a for a in allowed if a.startswith("fail")]
    if got.startswith("fail"):
        return "false alarm" if not fails else "wrong cause"
    return "false PASS" if fails and len(fails) == len(allowed) else "right"


class Truth:
    """The clean log's figures and base verdicts, and the expected verdicts of its copies."""

    def __init__(self, lg: dict, path: Path):
        self.lg, self.path = lg, path
        self.log = truth.load(path, lg["name"])
        self.plants = truth.log_plants(self.log)
        self.clean = {n: truth.stream_figures(self.log, n) for n in self.log.streams}
        self.base = {n: truth.base_verdict(self.log, n, self.clean[n],
                                           truth.offset(self.log, n)
                                           if self.clean[n].axes.any() else None)
                     for n in self.log.streams}

    def copy(self, plant: truth.Plant, d: Path) -> tuple[Path, truth.Log]:
        """The (planted) copy's path under ``d`` and its truth log, read back from the file."""
        if plant.cause == "clean":
            return self.path, self.log
        p = write_planted(self.path, self.lg["kind"], plant, d / "log", self.log)
        return p, truth.load(p, self.lg["name"])

    def expected(self, plant: truth.Plant, log: truth.Log) -> dict[str, tuple[str, str]]:
        out = {}
        taus = {name: truth.offset(log, name) for name in self.log.streams
                if name in log.streams and plant.cause == "time offset"
                and truth.hits(self.log, plant, name) and self.clean[name].axes.any()}
        for name in self.log.streams:
            if name not in log.streams:
                continue
            got_f = truth.stream_figures(log, name)
            tau = taus.get(name)
            if tau is None and plant.cause == "time offset" and truth.hits(self.log, plant, name):
                tau = truth.offset(log, name)
            out[name] = truth.expect(self.log, plant, name, self.clean[name], got_f, tau,
                                     self.base[name],
                                     truth.device_offset(self.log, name, taus, self.base))
        return out


def run_copy(tr: Truth, plant: truth.Plant, python: str, echo: bool = True) -> list[dict]:
    """One (planted) copy of a log: its rows (stream, expected, got, score, figure)."""
    lg = tr.lg
    rows = []
    with tempfile.TemporaryDirectory(prefix="rotframes-real-") as d:
        p, log = tr.copy(plant, Path(d))
        t0 = time.perf_counter()
        lines = rotframes_lines(python, p, Path(d) / "out.json")
        secs = time.perf_counter() - t0
        for name, (exp, fig) in tr.expected(plant, log).items():
            ln = line_for(name, lines)
            got = outcome(ln)
            row = {"log": lg["name"], "kind": lg["kind"], "plant": plant.label,
                   "cause": plant.cause, "stream": name, "expect": exp, "figure": fig,
                   "got": got, "score": score(exp, got),
                   "line": (ln or {}).get("detail", ""), "secs": secs,
                   "planted": plant.cause != "clean" and truth.hits(tr.log, plant, name)}
            rows.append(row)
            if echo and row["score"] != "right":
                print(f"  {lg['name']:18} {plant.label:36} {name:40} expect {exp!r} "
                      f"got {got!r} [{row['score']}]  truth: {fig}", flush=True)
    if echo:
        print(f"{lg['name']:18} {plant.label:36} ({secs:.0f} s)", flush=True)
    return rows


def run_log(lg: dict, path: Path, python: str, plants: list[truth.Plant] | None = None,
            echo: bool = True) -> list[dict]:
    """Every plant of one log, one after the other."""
    tr = Truth(lg, path)
    return [r for plant in plants or tr.plants for r in run_copy(tr, plant, python, echo)]


def rescore(rows: list[dict], cache: str | None = None) -> list[dict]:
    """The rows of an earlier run (``--json``) with today's truth: the copies written again and
    judged by truth.py; rotframes is not run (its outcomes are the rows')."""
    root = cache_dir(cache)
    out = []
    for lg in manifest({r["log"] for r in rows}):
        mine = [r for r in rows if r["log"] == lg["name"]]
        if not mine:
            continue
        tr = Truth(lg, root / lg["name"] / lg["place"])
        for plant in tr.plants:
            got = {r["stream"]: r for r in mine if r["plant"] == plant.label}
            if not got:
                continue
            with tempfile.TemporaryDirectory(prefix="rotframes-real-") as d:
                _p, log = tr.copy(plant, Path(d))
                for name, (exp, fig) in tr.expected(plant, log).items():
                    if name in got:
                        r = dict(got[name], expect=exp, figure=fig)
                        r["score"] = score(exp, r["got"])
                        r["planted"] = plant.cause != "clean" and truth.hits(tr.log, plant, name)
                        out.append(r)
    return out


def run(cache: str | None, python: str, only: list[str] | None = None, jobs: int = 1
        ) -> list[dict]:
    """All the cached logs' rows (``jobs`` copies checked at once); logs missing from the cache
    are said and skipped."""
    from concurrent.futures import ThreadPoolExecutor

    root = cache_dir(cache)
    tasks = []
    for lg in manifest(only):
        path = root / lg["name"] / lg["place"]
        if not path.exists():
            print(f"{lg['name']}: not in {root}: run benchmarks/real_logs/get.py SRC", flush=True)
            continue
        tr = Truth(lg, path)
        tasks += [(tr, plant) for plant in tr.plants]
    with ThreadPoolExecutor(max(1, jobs)) as ex:
        done = list(ex.map(lambda tp: run_copy(tp[0], tp[1], python), tasks))
    return [r for rows in done for r in rows]


def table(rows: list[dict]) -> str:
    """The real rows as markdown: per log and plant, then detection per mistake kind."""
    head = ("| log | planted | lines right | false alarms | false PASS | wrong cause | "
            "what went wrong (got, expected: truth figure) |\n|---|---|---|---|---|---|---|")
    body = []
    keys = []
    for r in rows:
        if (r["log"], r["plant"]) not in keys:
            keys.append((r["log"], r["plant"]))
    for log, plant in keys:
        rr = [r for r in rows if r["log"] == log and r["plant"] == plant]
        n = {s: sum(r["score"] == s for r in rr) for s in ("right", "false alarm",
                                                           "false PASS", "wrong cause")}
        bad = "; ".join(f"{r['stream']}: {r['got']}, want {r['expect']} ({r['figure']})"
                        for r in rr if r["score"] != "right")
        body.append(f"| {log} | {plant} | {n['right']}/{len(rr)} | {n['false alarm']} | "
                    f"{n['false PASS']} | {n['wrong cause']} | {bad.replace('|', '/')} |")
    return head + "\n" + "\n".join(body)


def detection(rows: list[dict]) -> str:
    """Per mistake (plant label): planted lines where the truth requires a failure, named."""
    head = ("| planted | lines that must fail | named | wrong cause | false PASS | "
            "lines the truth cannot resolve (either answer right) |\n|---|---|---|---|---|---|")
    labels = []
    for r in rows:
        if r["planted"] and r["plant"] not in labels:
            labels.append(r["plant"])
    out = []
    for lab in labels:
        rr = [r for r in rows if r["plant"] == lab and r["planted"]]
        must = [r for r in rr if all(a.startswith("fail") for a in r["expect"].split("|"))
                and r["cause"] in r["expect"]]
        named = sum(r["got"] == f"fail {r['cause']}" or (r["score"] == "right" and
                                                        r["got"].startswith("fail"))
                    for r in must)
        wrong = sum(r["score"] == "wrong cause" for r in must)
        fp = sum(r["score"] == "false PASS" for r in must)
        grey = len(rr) - len(must)
        out.append(f"| {lab} | {len(must)} | {named} | {wrong} | {fp} | {grey} |")
    return head + "\n" + "\n".join(out)


def totals(rows: list[dict]) -> dict[str, int]:
    return {s: sum(r["score"] == s for r in rows)
            for s in ("right", "false alarm", "false PASS", "wrong cause", "absent", "error")} | {
        "lines": len(rows)}
