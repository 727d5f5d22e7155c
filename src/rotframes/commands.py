"""The subcommands that read and write files: record, inspect, check, compare, plot, demo,
sweep.  Each returns an exit code; bad input raises RotframesError (the CLI prints one line
and exits 2)."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from rotframes.errors import ParameterError, RotframesError

EXIT_OK, EXIT_FAIL, EXIT_USAGE = 0, 1, 2


class _Bar:
    """A progress bar on stderr for long recordings (only on a terminal)."""

    def __init__(self, label: str, enabled: bool) -> None:
        self.label, self.enabled, self.last = label, enabled, 0.0

    def __call__(self, done: int, total: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if done < total and now - self.last < 0.1:
            return
        self.last = now
        frac = done / max(total, 1)
        bar = "#" * int(30 * frac)
        end = "\n" if done >= total else ""
        sys.stderr.write(f"\r{self.label:<24} [{bar:<30}] {100 * frac:5.1f}% {end}")
        sys.stderr.flush()


def cmd_record(args: argparse.Namespace) -> int:
    from rotframes.cli import parse_params
    from rotframes.recorders import validate_paths
    from rotframes.recorders.rrd import BLOCK_ROWS
    from rotframes.recorders.stream import Recorder
    from rotframes.scenarios.base import simulate_blocks

    outputs = tuple(args.output or ())
    if not outputs and not (args.spawn or args.connect):
        raise RotframesError("no output file given (-o FILE), and no viewer (--spawn, "
                             "--connect URL)")
    if outputs:
        validate_paths(outputs, args.force)  # before simulating
    n, blocks = simulate_blocks(args.scenario, t_end=args.t_end, steps=args.steps, dt=args.dt,
                                block=BLOCK_ROWS, **parse_params(args.param))
    show = not args.no_progress and sys.stderr.isatty() and n >= 50_000
    with Recorder(*outputs, force=args.force, steps=n, spawn=args.spawn,
                  connect=args.connect, progress=lambda p: _Bar(p.name, show)) as rec:
        for block in blocks:  # each block is written (and shown) before the next is made
            rec.append(block)
    for done in rec.recorded:
        print(done.line())
    if args.spawn or args.connect:
        print(f"streamed {n} steps to {', '.join(rec.urls)}")
    return EXIT_OK


def cmd_inspect(args: argparse.Namespace) -> int:
    from rotframes.replay.inspect import format_snapshot, snapshot
    from rotframes.replay.load import load_file

    loaded = load_file(args.file)
    if not loaded.complete:
        print(f"rotframes inspect: {args.file}: {loaded.message}", file=sys.stderr)
    snap = snapshot(loaded.run, args.at)
    print(json.dumps(snap, indent=2, ensure_ascii=False) if args.json else format_snapshot(snap))
    return EXIT_OK


def _check_one(path: str, window: int | None, keep: bool,
               jobs: int | None = None) -> tuple[Any, str | None]:
    from rotframes.api import check

    try:
        return check(path, window=window, keep_residuals=keep, jobs=jobs), None
    except RotframesError as exc:
        return None, str(exc)


def cmd_check(args: argparse.Namespace) -> int:
    for opt in ("window", "jobs"):
        value = getattr(args, opt)
        if value is not None and value < 1:
            raise ParameterError(f"--{opt} {value}: must be >= 1")
    if args.workers is not None or args.scheduler is not None:
        return _fleet_check(args)
    reports, dicts, code = [], [], EXIT_OK
    for path in args.files:
        rep, err = _check_one(path, args.window, bool(args.residuals), args.jobs)
        if err is not None:
            print(f"rotframes check: error: {err}", file=sys.stderr)
            dicts.append({"source": path, "ok": False, "error": err})
            code = EXIT_USAGE
            continue
        print(rep.table())
        reports.append(rep)
        dicts.append(rep.to_dict())
        if not rep.ok and code == EXIT_OK:
            code = EXIT_FAIL
    if args.json:
        Path(args.json).write_text(json.dumps(dicts if len(dicts) > 1 else dicts[0], indent=2,
                                              ensure_ascii=False))
    if args.residuals and reports:
        from rotframes.replay.residuals import write_residuals

        write_residuals(reports[0], args.residuals)
        print(f"residuals of {reports[0].source} recorded to {args.residuals}")
    return code


def _fleet_check(args: argparse.Namespace) -> int:
    try:
        from rotframes.distributed import check_files
    except ImportError as exc:
        raise RotframesError(f"fleet checks need Dask ({exc}); install it with: "
                             "pip install 'rotframes[dask]'") from None
    result = check_files(list(args.files), workers=args.workers, scheduler=args.scheduler,
                         window=args.window)
    print(result.summary_table())
    if args.json:
        Path(args.json).write_text(json.dumps(result.to_dict(), indent=2, ensure_ascii=False))
    return int(result.exit_code)


def cmd_compare(args: argparse.Namespace) -> int:
    from rotframes.replay.compare import differences
    from rotframes.replay.load import load_file

    a, b = load_file(args.a).run, load_file(args.b).run
    diffs = differences(a, b)
    if not diffs:
        print(f"{args.a} == {args.b}: {a.n} samples, t, R, {len(list(a.names()))} vectors in "
              "both bases, scalars and metadata equal bit for bit")
        return EXIT_OK
    print(f"{args.a} != {args.b}:")
    for d in diffs:
        print(f"  {d.line()}")
    return EXIT_FAIL


def cmd_plot(args: argparse.Namespace) -> int:
    from rotframes.replay.load import load_file
    from rotframes.replay.plot import plot_paths

    out = Path(args.output)
    if out.suffix.lower() != ".png":
        raise RotframesError(f"{out}: the figure must be a .png")
    plot_paths(load_file(args.file).run, out)
    print(f"wrote {out}")
    return EXIT_OK


def cmd_demo(args: argparse.Namespace) -> int:
    import rotframes
    from rotframes.cli import summary
    from rotframes.replay.compare import differences

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    run = rotframes.simulate(args.scenario)
    print(summary(run))
    paths = [out / "demo.rrd", out / "demo.mcap"]
    for rec in rotframes.record(run, *paths, force=True):
        print("recorded", rec.line())
    code = EXIT_OK
    for p in paths:
        loaded = rotframes.load(p)
        same = loaded == run
        print(f"loaded {p}: {loaded.n} samples, equal to the simulated run bit for bit: {same}")
        rep = rotframes.check(p)
        print(rep.table())
        if not (same and rep.ok):
            code = EXIT_FAIL
    diffs = differences(rotframes.load(paths[0]), rotframes.load(paths[1]))
    print(f"compare {paths[0]} {paths[1]}: " + ("equal bit for bit" if not diffs else
                                               "; ".join(d.line() for d in diffs)))
    from rotframes.replay.plot import plot_paths

    plot_paths(run, out / "demo.png")
    print(f"\nOpen them:\n  .venv/bin/rerun {paths[0]}      # Rerun viewer (3D views of S and S', "
          f"plots)\n  .venv/bin/rerun {paths[1]}     # Rerun reads MCAP too\n"
          f"  Foxglove: open {paths[1]} (3D panel: /tf and /rotframes/arrows)\n"
          f"  figure: {out / 'demo.png'}")
    return code if not diffs else EXIT_FAIL


def cmd_sweep(args: argparse.Namespace) -> int:
    try:
        from rotframes.distributed import parse_grid, sweep
    except ImportError as exc:
        raise RotframesError(f"sweeps need Dask ({exc}); install it with: "
                             "pip install 'rotframes[dask]'") from None
    grid = parse_grid(args.param or [], args.scenario)
    formats = tuple(f.strip() for f in args.format.split(",") if f.strip())
    table = sweep(args.scenario, grid, out=args.out, formats=formats, t_end=args.t_end,
                  steps=args.steps, dt=args.dt, workers=args.workers, scheduler=args.scheduler,
                  progress=sys.stderr.isatty(), csv=args.csv, force=args.force)
    print(table.to_string(index=False))
    return EXIT_OK if (table["status"] == "pass").all() else EXIT_FAIL
