"""Parameter sweeps and fleet checks on a Dask cluster (``rotframes sweep``, ``check --workers``).

:func:`sweep` simulates, records and checks every point of a parameter grid, one task per
run, into ``OUT/index.parquet``; :func:`check_files` checks many logs, one task per file,
with the verdicts of a serial :func:`rotframes.check`.  :func:`cluster_client` starts or
joins the cluster.  Dask, pandas and pyarrow are the optional ``rotframes[dask]`` extra.
"""

from __future__ import annotations

import hashlib
import itertools
import logging
import math
import os
import re
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rotframes.api import check
from rotframes.errors import ParameterError, RecordError, RotframesError
from rotframes.exitcodes import EXIT_FAIL, EXIT_NOTHING, EXIT_OK, EXIT_USAGE
from rotframes.formats.files import write_output
from rotframes.formats.registry import FORMATS as REGISTRY
from rotframes.formats.selection import Selection
from rotframes.progress import ProgressBar
from rotframes.recorders import record
from rotframes.replay.checks import Report
from rotframes.replay.checks.classes import registered
from rotframes.scenarios import coerce_param, get, parse_params, simulate

if TYPE_CHECKING:  # pragma: no cover
    import pandas as pd
    from distributed import Client

__all__ = [
    "FileCheck",
    "FleetResult",
    "check_files",
    "cluster_client",
    "parse_grid",
    "run_filename",
    "sweep",
]

#: the formats a sweep records, by name (those of the registry rotframes writes)
FORMATS = tuple(sorted(f.name for f in REGISTRY if f.writer is not None))
_INSTALL = "install it with: pip install 'rotframes[dask]'"
_SAFE = re.compile(r"[^A-Za-z0-9._+-]")
_MAX_NAME = 180

#: Dask settings for the workers of a local cluster: without Dask's
#: ``MALLOC_TRIM_THRESHOLD_=65536`` (glibc would hand every large numpy temporary back to
#: the kernel) and the statistical profiler, a check costs what it does in a plain process
#: (docs/performance.md).
LOCAL_WORKER_CONFIG: dict[str, Any] = {
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    "distributed.worker.profile.enabled": False,
}


def _need(module: str) -> Any:
    """Import an optional dependency or explain how to install it.

    Raises
    ------
    RotframesError
        The module is not installed.
    """
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise RotframesError(f"{module} is not installed ({exc}); {_INSTALL}") from None


# -- the cluster ---------------------------------------------------------------------------
@contextmanager
def cluster_client(workers: int | None = None,
                   scheduler: str | None = None) -> Iterator[Client | None]:
    """Open a Dask client for the duration of a ``with`` block; close it (and its cluster) after.

    Parameters
    ----------
    workers : int, optional
        ``N >= 1`` starts a ``LocalCluster(n_workers=N, threads_per_worker=1,
        processes=True)`` whose workers run with :data:`LOCAL_WORKER_CONFIG`; ``0`` yields
        ``None``: the caller runs its tasks in this process.
    scheduler : str, optional
        Address of a running scheduler (``tcp://host:8786``) to connect to; its workers keep
        their own settings.  With neither, a local cluster sized to the machine
        (``os.cpu_count()``) is started.  The dashboard is off.

    Yields
    ------
    distributed.Client or None

    Raises
    ------
    ParameterError
        Both given, or a bad ``workers``.
    RotframesError
        Dask is not installed, or the scheduler cannot be reached.
    """
    if workers is not None and scheduler is not None:
        raise ParameterError("give --workers or --scheduler, not both")
    if workers is not None and (isinstance(workers, bool) or int(workers) != workers
                                or workers < 0):
        raise ParameterError(f"--workers {workers!r} must be an integer >= 1")
    if workers == 0:
        yield None
        return
    _need("distributed")
    from distributed import Client, LocalCluster

    if scheduler is not None:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise RotframesError(f"cannot connect to the Dask scheduler {scheduler}: "
                                 f"{_one_line(exc)}") from None
        with client:
            yield client
        return
    n = int(workers) if workers is not None else (os.cpu_count() or 1)
    import dask

    with (dask.config.set(LOCAL_WORKER_CONFIG),
          LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                       dashboard_address=None, silence_logs=logging.ERROR) as cluster,
          Client(cluster) as client):
        yield client


def _run_tasks(client: Client | None, func: Callable[..., dict[str, Any]],
               calls: Sequence[tuple[Any, ...]], *, label: str, progress: bool,
               on_crash: Callable[[int, BaseException], dict[str, Any]],
               is_bad: Callable[[dict[str, Any]], bool]) -> list[dict[str, Any]]:
    """Run ``func(*call)`` for every call, on the cluster (one task each) or here; in order.

    A task that dies (its worker killed, say) becomes ``on_crash(i, exc)``; the progress line
    on stderr counts finished tasks and those ``is_bad`` flags.
    """
    n = len(calls)
    results: list[dict[str, Any] | None] = [None] * n
    bar = ProgressBar(label, progress, n, count=True)
    if client is None:
        for i, call in enumerate(calls):
            try:
                results[i] = func(*call)
            except Exception as exc:  # noqa: BLE001  (the task's own errors are caught)
                results[i] = on_crash(i, exc)
            bar.step(is_bad(results[i]))
    else:
        from distributed import as_completed

        token = hashlib.sha1(f"{time.time_ns()}-{os.getpid()}".encode()).hexdigest()[:10]
        futures = [client.submit(func, *call, key=f"rotframes-{label}-{token}-{i}", pure=False)
                   for i, call in enumerate(calls)]
        index = {f.key: i for i, f in enumerate(futures)}
        try:
            for fut in as_completed(futures):
                i = index[fut.key]
                try:
                    results[i] = fut.result()
                except Exception as exc:  # noqa: BLE001  (KilledWorker, lost data, ...)
                    results[i] = on_crash(i, exc)
                bar.step(is_bad(results[i]))
                fut.release()
        finally:
            for fut in futures:
                fut.cancel()
    bar.close()
    assert all(r is not None for r in results)
    return results  # type: ignore[return-value]


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _error_text(exc: BaseException) -> str:
    """Format an exception as one line: its type (unless obvious) and message.

    E.g. ``FileFormatError: x.mcap: ...``.
    """
    return f"{type(exc).__name__}: {_one_line(exc)}"


# -- the grid ------------------------------------------------------------------------------
def parse_grid(items: Sequence[str] | None, scenario: str | None = None) -> dict[str, list[str]]:
    """Parse ``["omega=0.5,1,3", "V=0.4"]`` into ``{"omega": ["0.5", "1", "3"], "V": ["0.4"]}``.

    Values stay strings (:func:`sweep` converts them with the scenario registry); a single
    value is a fixed parameter.

    Parameters
    ----------
    items : sequence of str, optional
        ``key=v1,v2,...`` items.
    scenario : str, optional
        When given, an expression parameter (whose value itself has commas, e.g.
        ``euler="0.3*t, 0.7, sin(t)"``) is split on ``;`` instead.

    Returns
    -------
    dict of str to list of str

    Raises
    ------
    ParameterError
        A malformed item, a key given twice or an empty value.
    """
    expr: set[str] = set()
    if scenario is not None:
        expr = {p.name for p in get(scenario).params if p.kind == "expr"}
    out: dict[str, list[str]] = {}
    for key, value in parse_params(items).items():
        values = [v.strip() for v in value.split(";" if key in expr else ",")]
        if any(not v for v in values):
            raise ParameterError(f"-p {key}={value}: empty value in the list")
        out[key] = values
    return out


def _validate(scenario: str, grid: Mapping[str, Sequence[Any]],
              fixed: Mapping[str, Any] | None) -> tuple[Any, dict[str, list[Any]], dict[str, Any]]:
    """Check every name and value with the registry (ParameterError naming the valid ones)."""
    scen = get(scenario)
    valid = ", ".join(p.name for p in scen.params)
    swept: dict[str, list[Any]] = {}
    constant: dict[str, Any] = {}
    for key, value in (fixed or {}).items():
        constant[key] = coerce_param(scen, scen.param(key), value)
    for key, values in grid.items():
        if key in constant:
            raise ParameterError(f"{scenario}: parameter {key} is both swept and fixed")
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence):
            values = [values]
        if not values:
            raise ParameterError(f"{scenario}: parameter {key}: no values to sweep "
                                 f"(valid parameters: {valid})")
        p = scen.param(key)
        coerced = [coerce_param(scen, p, v) for v in values]
        unique = list(dict.fromkeys(map(_hashable, coerced)))
        if len(unique) != len(coerced):
            raise ParameterError(f"{scenario}: parameter {key}: a value is listed twice")
        if len(coerced) == 1:
            constant[key] = coerced[0]
        else:
            swept[key] = coerced
    return scen, swept, constant


def _hashable(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def _validate_time(t_end: float | None, steps: int | None, dt: float | None) -> None:
    if steps is not None and dt is not None:
        raise ParameterError("give steps or dt, not both")
    if t_end is not None and (isinstance(t_end, bool) or not isinstance(t_end, (int, float))
                              or not math.isfinite(t_end) or t_end <= 0):
        raise ParameterError(f"t_end = {t_end!r} must be a finite number > 0")
    if steps is not None and (isinstance(steps, bool) or not isinstance(steps, int)
                              or steps < 2):
        raise ParameterError(f"steps = {steps!r} must be an integer >= 2")
    if dt is not None and (isinstance(dt, bool) or not isinstance(dt, (int, float))
                           or not math.isfinite(dt) or dt <= 0):
        raise ParameterError(f"dt = {dt!r} must be a finite number > 0")


def _formats(formats: str | Sequence[str]) -> list[str]:
    items = formats.split(",") if isinstance(formats, str) else list(formats)
    out: list[str] = []
    for f in items:
        f = str(f).strip().lower().lstrip(".")
        if f not in FORMATS:
            raise ParameterError(f"format {f!r}: choose from {', '.join(FORMATS)}")
        if f not in out:
            out.append(f)
    if not out:
        raise ParameterError("no output format given")
    return out


def _fmt_value(v: Any) -> str:
    """Format a parameter value as it appears in a file name: 6.0 -> ``6``, 0.5 -> ``0.5``."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return str(int(v)) if v.is_integer() and abs(v) < 1e15 else repr(v)
    if isinstance(v, (list, tuple)):
        return ",".join(map(_fmt_value, v))
    return str(v)


def run_filename(scenario: str, params: Mapping[str, Any]) -> str:
    """Return the stem of a sweep run's files: ``turntable-spiral__Omega=6__omega=0.5``.

    Parameters in sorted order, only ``[A-Za-z0-9._+-=]`` (others become ``_``); a name that
    had to be altered or would be too long gets a short hash of the exact values, so two runs
    never share a file.
    """
    raw = "__".join([scenario] + [f"{k}={_fmt_value(params[k])}" for k in sorted(params)])
    parts = [_SAFE.sub("_", scenario)] + [
        f"{_SAFE.sub('_', k)}={_SAFE.sub('_', _fmt_value(params[k]))}" for k in sorted(params)]
    name = "__".join(parts)
    if name != raw or len(name) > _MAX_NAME:
        digest = hashlib.sha1(raw.encode()).hexdigest()[:8]
        name = f"{name[:_MAX_NAME]}__{digest}"
    return name


# -- one sweep run (executed on a worker) --------------------------------------------------
def _summarise(reports: Sequence[Report]) -> dict[str, Any]:
    """Summarise the reports: status, failed checks and the worst ratio of each class."""
    # one worst ratio of each windowed check class, as the classes register themselves
    worst: dict[str, float] = {str(c): math.nan for c in registered(windowed=True)}
    failed: list[str] = []
    for rep in reports:
        for r in rep.results:
            if r.status == "skip":
                continue
            if r.cls in worst and not (worst[r.cls] >= r.ratio):  # NaN-aware max
                worst[r.cls] = float(r.ratio)
            if r.status == "fail" and r.name not in failed:
                failed.append(r.name)
    return {"status": "fail" if failed else "pass", "failed_checks": len(failed),
            "first_failure": failed[0] if failed else "",
            **{f"worst_{c}": v for c, v in worst.items()}}


def _sweep_task(scenario: str, params: dict[str, Any], t_end: float | None,
                steps: int | None, dt: float | None, paths: list[str], force: bool
                ) -> dict[str, Any]:
    """Simulate, record and check the recorded files of one run.

    Returns a small dict, never raises.
    """
    start = time.perf_counter()
    row: dict[str, Any] = {"status": "error", "error": "", "steps": 0,
                           **{f"size_{Path(p).suffix[1:]}": 0 for p in paths}}
    try:
        run = simulate(scenario, t_end=t_end, steps=steps, dt=dt, **params)
        row["steps"] = int(run.n)
        recorded = record(run, *paths, force=force)
        for rec in recorded:
            row[f"size_{rec.path.suffix[1:]}"] = int(rec.size)
        row.update(_summarise([check(rec.path, jobs=1) for rec in recorded]))
    except Exception as exc:  # noqa: BLE001  (reported in the index, the sweep goes on)
        row["status"] = "error"
        row["error"] = _error_text(exc)
    row["seconds"] = time.perf_counter() - start
    return row


def sweep(scenario: str, grid: Mapping[str, Sequence[Any]], *, out: str | os.PathLike[str],
          formats: str | Sequence[str] = ("mcap",), fixed: Mapping[str, Any] | None = None,
          t_end: float | None = None, steps: int | None = None, dt: float | None = None,
          workers: int | None = None, scheduler: str | None = None, progress: bool = False,
          csv: bool = False, force: bool = False) -> pd.DataFrame:
    """Simulate, record and check every point of the cartesian product of ``grid``.

    Names and values are validated with the scenario registry before any cluster starts.  One
    task per run does simulate -> record (``OUT/<run_filename>.<fmt>`` for each of
    ``formats``) -> check of the recorded files.

    Parameters
    ----------
    scenario : str
        A registered scenario.
    grid : mapping of str to sequence
        Parameter name -> values to sweep (strings or numbers; a one-value list is a fixed
        parameter).
    out : str or os.PathLike
        The output folder ``OUT``.
    formats : str or sequence of {"mcap", "rrd"}
        The formats to record.
    fixed : mapping, optional
        Parameters held fixed.
    t_end, steps, dt : optional
        Duration (s), samples or sample spacing (s), as :func:`rotframes.simulate`.
    workers, scheduler : optional
        As :func:`cluster_client`.
    progress : bool
        Show a progress line on stderr.
    csv : bool
        Also write ``OUT/index.csv``.
    force : bool
        Overwrite existing run files.

    Returns
    -------
    pandas.DataFrame
        Also written to ``OUT/index.parquet``: one row per run, with ``run``, the swept then
        the fixed parameters (converted values), ``steps``, ``path_<fmt>`` (file name relative
        to ``OUT``) and ``size_<fmt>`` (bytes), ``status`` (pass | fail | error),
        ``failed_checks``, ``first_failure``, ``worst_<class>`` (largest residual/tolerance
        ratio of each check class over the run's files; NaN when every check of the class was
        skipped or the run errored), ``error`` (one line, or empty) and ``seconds`` (task wall
        time).

    Raises
    ------
    ParameterError
        An unknown name, a bad value, or a bad duration, step count or format.
    RecordError
        ``OUT`` is not a folder, or holds run files or an index and ``force`` is not given.
    """
    pd = _need("pandas")
    _need("pyarrow")
    _validate_time(t_end, steps, dt)
    fmts = _formats(formats)
    _scen, swept, constant = _validate(scenario, grid, fixed)
    out_dir = Path(out)
    if out_dir.exists() and not out_dir.is_dir():
        raise RecordError(f"{out_dir}: exists and is not a folder")
    keys = list(swept)
    combos = [dict(zip(keys, values, strict=True))
              for values in itertools.product(*(swept[k] for k in keys))]
    stems = [run_filename(scenario, c) for c in combos]
    indexes = ["index.parquet", *(["index.csv"] if csv else [])]
    for name in indexes:  # an index's .part is made exclusively: refuse one before the runs
        part = out_dir / f"{name}.part"
        if part.exists() or part.is_symlink():
            what = "a symlink" if part.is_symlink() else "an interrupted sweep"
            raise RecordError(f"{part}: exists ({what}); move it away or remove it, then "
                              "sweep again")
    if not force and out_dir.is_dir():
        names = [f"{s}.{f}" for s in stems for f in fmts]
        names += indexes
        existing = [n for n in names if (out_dir / n).exists()]
        if existing:
            raise RecordError(f"{out_dir}: {len(existing)} output file(s) exist, e.g. "
                              f"{existing[0]} (use force=True / --force to overwrite)")
    reserved = {"run", "steps", "status", "failed_checks", "first_failure", "error",
                "seconds", *(f"worst_{c}" for c in registered(windowed=True)),
                *(f"{p}_{f}" for p in ("path", "size") for f in FORMATS)}
    col = {k: (f"param_{k}" if k in reserved else k) for k in [*keys, *constant]}
    out_dir.mkdir(parents=True, exist_ok=True)

    calls = [(scenario, {**constant, **c}, t_end, steps, dt,
              [str(out_dir / f"{s}.{f}") for f in fmts], force)
             for c, s in zip(combos, stems, strict=True)]

    def crashed(i: int, exc: BaseException) -> dict[str, Any]:
        return {"status": "error", "error": _error_text(exc), "steps": 0,
                **{f"size_{f}": 0 for f in fmts}}

    with cluster_client(workers, scheduler) as client:
        rows = _run_tasks(client, _sweep_task, calls, label="sweep", progress=progress,
                          on_crash=crashed, is_bad=lambda r: r.get("status") != "pass")

    records = []
    for i, (combo, stem, row) in enumerate(zip(combos, stems, rows, strict=True)):
        rec: dict[str, Any] = {"run": i}
        rec.update({col[k]: _cell(v) for k, v in combo.items()})
        rec.update({col[k]: _cell(v) for k, v in constant.items()})
        rec["steps"] = row.get("steps", 0)
        for f in fmts:
            rec[f"path_{f}"] = f"{stem}.{f}"
            rec[f"size_{f}"] = row.get(f"size_{f}", 0)
        rec["status"] = row["status"]
        rec["failed_checks"] = row.get("failed_checks", 0)
        rec["first_failure"] = row.get("first_failure", "")
        for c in registered(windowed=True):
            rec[f"worst_{c}"] = row.get(f"worst_{c}", math.nan)
        rec["error"] = row.get("error", "")
        rec["seconds"] = row.get("seconds", math.nan)
        records.append(rec)
    df = pd.DataFrame.from_records(records)
    if not records:
        df = pd.DataFrame(columns=["run"])
    _write_atomic(out_dir / "index.parquet", lambda p: df.to_parquet(p, index=False))
    if csv:
        _write_atomic(out_dir / "index.csv", lambda p: df.to_csv(p, index=False))
    return df


def _cell(v: Any) -> Any:
    """Format a parameter value as a table cell (expressions and vectors become one string)."""
    return _fmt_value(v) if isinstance(v, (list, tuple)) else v


def _write_atomic(path: Path, write: Callable[[Path], None]) -> None:
    """Write an index through an exclusive ``.part`` (never through a planted symlink)."""
    write_output(path, write)


# -- fleet checks --------------------------------------------------------------------------
@dataclass
class FileCheck:
    """The verdict on one file.

    Attributes
    ----------
    path : str
    status : {"pass", "fail", "nothing to check", "unreadable", "error"}
        The report's verdict; ``unreadable``: the file could not be read (or the selection
        does not fit it: no such topic); ``error``: the checker itself raised something
        unexpected (a bug, reported rather than hidden).
    error : str
        The one-line FileFormatError, OS error or exception.
    report : Report or None
        The full report when the file was read.
    seconds, cpu_seconds : float
        The task's wall and CPU time, s.
    """

    path: str
    status: str
    error: str = ""
    report: Report | None = None
    seconds: float = 0.0
    cpu_seconds: float = 0.0

    @property
    def causes(self) -> list[str]:
        """The causes named by the failed measured checks, each once, in report order."""
        if self.report is None:
            return []
        found = [getattr(r, "cause", None) for r in self.report.failed]
        return list(dict.fromkeys(c for c in found if c))

    def to_dict(self) -> dict[str, Any]:
        return {"path": self.path, "status": self.status, "verdict": self.status,
                "error": self.error,
                "failed_checks": [r.name for r in self.report.failed] if self.report else [],
                "causes": self.causes,
                "report": self.report.to_dict() if self.report is not None else None}


@dataclass
class FleetResult:
    """Every file's verdict, in the order the files were given."""

    files: list[FileCheck] = field(default_factory=list)
    seconds: float = 0.0

    def count(self, status: str) -> int:
        """Count the files with ``status``."""
        return sum(f.status == status for f in self.files)

    @property
    def passed(self) -> int:
        return self.count("pass")

    @property
    def failed(self) -> int:
        return self.count("fail")

    @property
    def nothing(self) -> int:
        return self.count("nothing to check")

    @property
    def unreadable(self) -> int:
        return self.count("unreadable") + self.count("error")

    @property
    def reports(self) -> dict[str, Report]:
        """Map each file that was read to its Report."""
        return {f.path: f.report for f in self.files if f.report is not None}

    @property
    def exit_code(self) -> int:
        """Return the exit code of the fleet.

        2 if some file is unreadable, else 1 if some file fails its checks, else 3 if some
        file holds nothing to check, else 0 (as ``rotframes check`` file by file).
        """
        if self.unreadable:
            return EXIT_USAGE
        if self.failed:
            return EXIT_FAIL
        return EXIT_NOTHING if self.nothing else EXIT_OK

    def to_dict(self) -> dict[str, Any]:
        verdict = ("error" if self.unreadable else "fail" if self.failed else
                   "nothing to check" if self.nothing else "pass")
        return {"verdict": verdict, "files": [f.to_dict() for f in self.files],
                "passed": self.passed, "failed": self.failed, "nothing_to_check": self.nothing,
                "unreadable": self.unreadable, "exit_code": self.exit_code}

    def summary_table(self) -> str:
        """Format the counts, then a row per log: verdict, samples, failed checks, causes."""
        width = max([len(f.path) for f in self.files] + [4])
        lines = [f"{len(self.files)} files: {self.passed} passed, {self.failed} failed, "
                 f"{self.unreadable} unreadable, {self.nothing} nothing to check "
                 f"({self.seconds:.1f} s)",
                 f"{'VERDICT':<16} {'file':<{width}} {'samples':>8} {'failed':>6}  detail"]
        for f in self.files:
            if f.report is None:
                lines.append(f"{f.status.upper():<16} {f.path:<{width}} {'-':>8} {'-':>6}  "
                             f"{f.error}")
                continue
            rep = f.report
            bad = rep.failed
            if bad:
                causes = f.causes
                worst = max(bad, key=lambda r: r.ratio)
                detail = (f"causes: {', '.join(causes)}; " if causes else "") + (
                    f"failed: {', '.join(r.name for r in bad[:3])}"
                    + (f" (+{len(bad) - 3})" if len(bad) > 3 else "")
                    + f"; worst {worst.ratio:.3g} x tol")
            else:
                ratios = [r.ratio for r in rep.results if r.status == "pass"]
                detail = f"worst ratio {max(ratios):.3g}" if ratios else ""
            lines.append(f"{f.status.upper():<16} {f.path:<{width}} {rep.n:>8} "
                         f"{len(bad):>6}  {detail}")
        return "\n".join(lines)


def _check_task(path: str, window: int | None,
                selection: Selection | None = None) -> dict[str, Any]:
    """Run ``rotframes.check(path, selection=selection)``; return a dict holding the Report;
    never raise."""
    start, cpu = time.perf_counter(), time.process_time()
    out: dict[str, Any] = {"status": "", "error": "", "report": None}
    try:
        report = check(path, window=window, jobs=1, selection=selection)  # 1 thread a worker
        out.update(status=report.verdict, report=report)
    except (RotframesError, OSError) as exc:  # unreadable, or a selection it cannot take
        out.update(status="unreadable", error=_one_line(exc))
    except Exception as exc:  # noqa: BLE001  (reported, the fleet goes on)
        out.update(status="error", error=_error_text(exc))
    out.update(seconds=time.perf_counter() - start, cpu_seconds=time.process_time() - cpu)
    return out


def check_files(paths: Sequence[str | os.PathLike[str]], *, workers: int | None = None,
                scheduler: str | None = None, window: int | None = None,
                progress: bool = False,
                selection: Selection | Mapping[str, Any] | None = None) -> FleetResult:
    """Check every file with :func:`rotframes.check`, one task per file on the cluster.

    An unreadable file gets status ``unreadable`` and its one-line error; every other file is
    still checked.  The Reports are those a serial check gives (the tasks run exactly that and
    ship the Report back).

    Parameters
    ----------
    paths : sequence of str or os.PathLike
        The .rrd and .mcap logs.
    workers, scheduler : optional
        As :func:`cluster_client` (``workers=0``: serially, here).
    window : int, optional
        Samples per check window.
    progress : bool
        Show a progress line on stderr.
    selection : Selection or mapping, optional
        For robot logs, what to map, passed to every task's :func:`rotframes.check`
        (options by name are parsed here, :meth:`Selection.of`, before any cluster starts).

    Returns
    -------
    FleetResult

    Raises
    ------
    ParameterError
        No files, or a bad ``window``.
    """
    if window is not None and (isinstance(window, bool) or not isinstance(window, int)
                               or window < 1):
        raise ParameterError(f"window = {window!r} must be an integer >= 1")
    names = [str(p) for p in paths]
    if not names:
        raise ParameterError("no files to check")
    sel = Selection.of(selection)  # a bad value: one line now, not one per task
    start = time.perf_counter()

    def crashed(i: int, exc: BaseException) -> dict[str, Any]:
        return {"status": "error", "error": _error_text(exc), "report": None}

    with cluster_client(workers, scheduler) as client:
        rows = _run_tasks(client, _check_task, [(p, window, sel) for p in names],
                          label="check",
                          progress=progress, on_crash=crashed,
                          is_bad=lambda r: r["status"] != "pass")
    files = [FileCheck(p, r["status"], r["error"], r["report"], r.get("seconds", 0.0),
                       r.get("cpu_seconds", 0.0))
             for p, r in zip(names, rows, strict=True)]
    return FleetResult(files, time.perf_counter() - start)
