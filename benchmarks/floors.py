"""Every load, record and streamed check against the least work its file needs (its floor).

    .venv/bin/python benchmarks/floors.py [--steps 1e6] [--repeat 3] [--paths ...]
                                          [--memory 1e6,1e7] [--parts]

For each path, rotframes' figure and its floor, measured in the same run, alternated A/B
(rotframes, floor, rotframes, floor, ...) so the machine's other work weighs on both alike:

=====================  ===================================================================
load .mcap             every chunk read and lz4-decompressed, located by the summary's
                       chunk index (the ``mcap`` library's summary reader, ``lz4.frame``)
load .rrd              rerun's own chunk read: ``RrdReader(path).store()``, every chunk to
                       an Arrow record batch
check .mcap streamed   the in-memory check of the same Run (``check_run``, all cores)
check .rrd streamed    the same
record .mcap           the lz4 compression and the write of the same bytes: the file's
                       chunks recompressed with the writer's options, every other record
                       copied (the result is checked equal to the file, byte for byte)
record .rrd            rerun's own ``send_columns`` of the same float64 columns (the
                       file's t, R, vector groups and scalars, ``Scalars.columns``) in the
                       same blocks, to a file
=====================  ===================================================================

The loads are also timed against the floor *keeping* the loaded Run's bytes ("kept": the
decompressed chunks copied into one fresh output of the Run's size; for .rrd rerun's read,
then that many bytes of fresh memory written once), with the cost of writing those bytes
once printed first: a reader that returns the Run must populate them, the floor keeps
nothing (docs/performance.md, "Floors").

Each figure is the best of ``--repeat`` runs, the median beside it, in steps/s of wall time
and per CPU-second (this process's threads and its reaped children: the forked checkers and
the .rrd reader's scan process); the share is floor time / rotframes time, of wall and of
CPU.  ``--memory N1,N2`` also checks an N-step .mcap and .rrd streamed in a fresh process
each and prints the peak resident memory (VmHWM) of each, for memory flat in N.
``--parts`` also times the pieces of a checked .mcap load one at a time on one thread
(read, lz4, CRCs, the constant bytes, the copy into the Run's arrays, warm) and prints what
70 % of the floor leaves for them, and the share of a streamed check the read leaves.  The
machine's load average is printed with every figure: on a shared machine the CPU seconds
are the steadier measure.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time
import uuid
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import rotframes
from rotframes.replay.checks import check_run
from rotframes.run import Run

SCENARIO = "turntable-spiral"
PATHS = ("load.mcap", "load.rrd", "check.mcap", "check.rrd", "record.mcap", "record.rrd")


def _cpu() -> float:
    """CPU seconds of this process (every thread) and of its reaped children."""
    me, ch = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def _load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


class Timing:
    """Wall and CPU seconds of repeated calls."""

    def __init__(self) -> None:
        self.runs: list[tuple[float, float]] = []
        self.last: Any = None

    def __call__(self, fn: Callable[[], Any]) -> None:
        self.last = None  # freed before the next call
        c0, t0 = _cpu(), time.perf_counter()
        out = fn()
        self.runs.append((time.perf_counter() - t0, _cpu() - c0))
        self.last = out

    @property
    def wall(self) -> float:
        return min(w for w, _ in self.runs)

    @property
    def cpu(self) -> float:
        return min(c for _, c in self.runs)

    @property
    def median(self) -> float:
        return statistics.median(w for w, _ in self.runs)


def _rate(n: int, t: Timing) -> str:
    return (f"{n / t.wall:>10,.0f} wall (median {n / t.median:>10,.0f})"
            f" {n / t.cpu:>10,.0f} per CPU-s")


def ab(label: str, n: int, ours: Callable[[], Any], floor: Callable[[], Any], repeat: int,
       same: Callable[[Any, Any], str] | None = None,
       kept: Callable[[], Any] | None = None) -> dict[str, float]:
    """Alternate ``ours`` and ``floor`` (and ``kept``) ``repeat`` times; print all and the shares.

    ``same(ours' result, the floor's)`` says how the results compare (printed); ``kept`` is
    the floor that also keeps what it reads in fresh memory of the Run's size (the loads:
    see :func:`populated`), printed with its share beside the floor's."""
    a, b, c = Timing(), Timing(), Timing()
    for _ in range(repeat):
        a(ours)
        b(floor)
        if kept is not None:
            c(kept)
    note = f", {same(a.last, b.last)}" if same is not None else ""
    a.last = b.last = c.last = None
    share, share_cpu = b.wall / a.wall, b.cpu / a.cpu
    print(f"{label:<20} rotframes {_rate(n, a)}\n{'':<20} floor     {_rate(n, b)}\n"
          f"{'':<20} share {100 * share:4.0f} % of wall, {100 * share_cpu:4.0f} % per CPU-s"
          f"   [{_load()}]{note}", flush=True)
    row = {"path": label, "ours": n / a.wall, "floor": n / b.wall, "share": share,
           "ours_cpu": n / a.cpu, "floor_cpu": n / b.cpu, "share_cpu": share_cpu}
    if kept is not None:
        row["kept_share"], row["kept_share_cpu"] = c.wall / a.wall, c.cpu / a.cpu
        print(f"{'':<20} kept      {_rate(n, c)}\n"
              f"{'':<20} share {100 * row['kept_share']:4.0f} % of wall, "
              f"{100 * row['kept_share_cpu']:4.0f} % per CPU-s of the floor keeping the "
              f"Run's bytes   [{_load()}]", flush=True)
    return row


# -- the floors ------------------------------------------------------------------------
def mcap_chunks(path: Path) -> list[tuple[int, int]]:
    """(offset, length) of every Chunk record, from the summary's chunk index."""
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return [(c.chunk_start_offset, c.chunk_length) for c in summary.chunk_indexes]


def _chunk_records(f: Any, offset: int, length: int) -> tuple[bytes, bytes, int]:
    """A Chunk record's head (up to its compressed records), its records, uncompressed size."""
    f.seek(offset)
    raw = f.read(length)
    (size,) = struct.unpack_from("<Q", raw, 1 + 8 + 16)
    (clen,) = struct.unpack_from("<I", raw, 1 + 8 + 28)
    at = 1 + 8 + 28 + 4 + clen + 8
    return raw[:at], raw[at:], size


def floor_load_mcap(path: Path, chunks: list[tuple[int, int]]) -> int:
    """Read and lz4-decompress every chunk the index names; the decompressed bytes."""
    import lz4.frame

    total = 0
    with open(path, "rb", buffering=0) as f:
        for offset, length in chunks:
            f.seek(offset)
            raw = f.read(length)
            (clen,) = struct.unpack_from("<I", raw, 1 + 8 + 28)
            total += len(lz4.frame.decompress(memoryview(raw)[1 + 8 + 28 + 4 + clen + 8:]))
    return total


def run_bytes(run: Run) -> int:
    """Bytes of a Run's arrays: what a reader returning it writes to fresh memory."""
    arrays = [run.t, run.R, *run.vectors.values(), *run.vectors_Sp.values(),
              *run.scalars.values()]
    return sum(a.nbytes for a in arrays)


def floor_load_mcap_kept(path: Path, chunks: list[tuple[int, int]], nbytes: int) -> int:
    """:func:`floor_load_mcap`, each chunk's records copied into one fresh ``nbytes`` output.

    The least a reader that returns what it reads must do: the floor, plus populating the
    Run's bytes of fresh memory (on the project's virtual machines the first write to a
    page costs more than decompressing what goes there: docs/performance.md, "Floors")."""
    import lz4.frame

    out, pos = np.empty(nbytes, np.uint8), 0
    with open(path, "rb", buffering=0) as f:
        for offset, length in chunks:
            f.seek(offset)
            raw = f.read(length)
            (clen,) = struct.unpack_from("<I", raw, 1 + 8 + 28)
            data = lz4.frame.decompress(memoryview(raw)[1 + 8 + 28 + 4 + clen + 8:])
            k = min(len(data), nbytes - pos)
            out[pos:pos + k] = np.frombuffer(data, np.uint8, k)
            pos += k
    return pos


def populated(nbytes: int) -> int:
    """Write ``nbytes`` of fresh memory once (a fresh array filled): the pages' cost alone."""
    out = np.empty(nbytes, np.uint8)
    out.fill(1)
    return int(out[-1])


def mcap_parts(path: Path, chunks: list[tuple[int, int]], rounds: int = 2) -> dict[str, float]:
    """Thread CPU seconds of each piece of a checked load of ``path``, one at a time, warm.

    One thread, the pieces in sequence over the chunks the index names (what the fast reader
    overlaps on two threads): the floor's read and lz4, the two CRCs (the chunk's and the
    data section's), the constant bytes of the state records, and the copy of their values
    into the Run's arrays (the reader's own :class:`_Columns`, populated once before, so the
    figure is the copy, not the pages).  The best of ``rounds`` passes for each piece."""
    import lz4.frame

    from rotframes.formats.mcap.reader import _Columns
    from rotframes.formats.mcap.records import crc32
    from rotframes.formats.mcap.scan import FastScan, _ConstantBytes

    with open(path, "rb") as f:
        scan = FastScan(path, f)
        next(iter(scan.chunks()))
        layout = scan.state.layout
    assert layout is not None
    best: dict[str, float] = {}
    constant, acc = _ConstantBytes(layout), None
    for _ in range(rounds):
        took = dict.fromkeys(("read", "lz4", "crc", "constant", "copy"), 0.0)
        steps = 0
        with open(path, "rb", buffering=0) as f:
            for offset, length in chunks:
                t0 = time.thread_time()
                f.seek(offset)
                raw = f.read(length)
                t1 = time.thread_time()
                (clen,) = struct.unpack_from("<I", raw, 1 + 8 + 28)
                data = lz4.frame.decompress(memoryview(raw)[1 + 8 + 28 + 4 + clen + 8:])
                t2 = time.thread_time()
                crc32(data)
                crc32(raw)
                t3 = time.thread_time()
                took["read"] += t1 - t0
                took["lz4"] += t2 - t1
                took["crc"] += t3 - t2
                if struct.unpack_from("<H", data, 9)[0] != layout.channel_id:
                    continue
                rec = np.frombuffer(data, np.uint8)
                t3 = time.thread_time()
                assert constant.match(rec)
                t4 = time.thread_time()
                if acc is None:
                    acc = _Columns(layout, scan.state.expected_steps or 1)
                    acc.stop()
                    for a in acc._slabs():  # every page written once: the copy, not the pages
                        a.fill(0.0)
                if steps == 0:
                    acc.n = 0
                t5 = time.thread_time()
                acc.add(rec.view(layout.dtype))
                t6 = time.thread_time()
                steps += len(rec) // layout.record_size
                took["constant"] += t4 - t3
                took["copy"] += t6 - t5
        best = {k: min(v, best.get(k, v)) for k, v in took.items()}
    return best


def print_parts(parts: dict[str, float], floor_cpu: float, fresh_cpu: float,
                check_cpu: float | None = None) -> None:
    """The pieces of a checked load against the floor: what 70 % of it leaves for them."""
    floor_part = parts["read"] + parts["lz4"]
    extra = parts["crc"] + parts["constant"] + parts["copy"]
    print(f"{'pieces, 1 thread':<20} read {parts['read']:.3f}  lz4 {parts['lz4']:.3f}  CRCs "
          f"{parts['crc']:.3f}  constant bytes {parts['constant']:.3f}  copy into the Run's "
          f"arrays (warm) {parts['copy']:.3f}  fresh pages {fresh_cpu:.3f} CPU s"
          f"   [{_load()}]", flush=True)
    least = floor_part + extra + fresh_cpu
    print(f"{'':<20} least checked load {least:.3f} CPU s: the floor ({floor_cpu:.3f} CPU s)"
          f" is {100 * floor_cpu / least:.0f} % of it; 70 % leaves {0.43 * floor_cpu:.3f} s "
          f"beyond the floor, the pieces take {extra:.3f} s warm + {fresh_cpu:.3f} s of pages",
          flush=True)
    if check_cpu is not None:
        read = floor_part + extra
        print(f"{'':<20} streamed check: the in-memory check {check_cpu:.3f} CPU s + the "
              f"read's pieces (warm) {read:.3f} s: the check is at most "
              f"{100 * check_cpu / (check_cpu + read):.0f} % of a streamed check's CPU",
              flush=True)


def floor_load_rrd(path: Path) -> int:
    """rerun's own read: every chunk of the store to an Arrow record batch; the rows."""
    from rerun.chunk import RrdReader

    rows = 0
    for chunk in RrdReader(str(path)).store().stream():
        rows += chunk.to_record_batch().num_rows
    return rows


class McapRewrite:
    """The bytes of an .mcap: its chunks' uncompressed records and everything else as is."""

    def __init__(self, path: Path) -> None:
        import lz4.frame

        self.pieces: list[bytes] = []  # alternately verbatim bytes and a chunk's records
        self.heads: list[bytes] = []
        data = path.read_bytes()
        pos = 0
        with open(path, "rb") as f:
            for offset, length in mcap_chunks(path):
                head, body, _ = _chunk_records(f, offset, length)
                self.pieces.append(data[pos:offset])
                self.heads.append(head)
                self.pieces.append(lz4.frame.decompress(body))
                pos = offset + length
        self.tail = data[pos:]
        self.size = len(data)

    def write(self, out: Path) -> None:
        """Compress every chunk with the writer's options and write the file."""
        import lz4.frame

        from rotframes.formats.mcap.file import LZ4_OPTIONS

        with open(out, "wb") as f:
            for k in range(len(self.heads)):
                f.write(self.pieces[2 * k])
                f.write(self.heads[k])
                f.write(lz4.frame.compress(self.pieces[2 * k + 1], **LZ4_OPTIONS))
            f.write(self.tail)


def floor_record_rrd(columns: dict[str, np.ndarray], ns: np.ndarray, out: Path) -> None:
    """rerun's own ``send_columns`` of the float64 entities, in the writer's blocks."""
    import rerun as rr

    from rotframes.formats.rrd.writer import BLOCK_ROWS

    rec = rr.RecordingStream("rotframes-floor", recording_id=uuid.uuid4())
    rec.save(str(out))
    n = len(ns)
    for s in range(0, n, BLOCK_ROWS):
        e = min(n, s + BLOCK_ROWS)
        idx = [rr.TimeColumn("t", duration=ns[s:e].view("timedelta64[ns]")),
               rr.TimeColumn("step", sequence=np.arange(s, e, dtype=np.int64))]
        for entity, values in columns.items():
            block = values[s:e]
            rec.send_columns(entity, idx, rr.Scalars.columns(
                scalars=block.reshape(-1)).partition(np.full(e - s, block.shape[1])))
    rec.flush()
    rec.disconnect()


def rrd_columns(run: Run) -> dict[str, np.ndarray]:
    """The float64 entities a rotframes .rrd holds, as (N, width) arrays."""
    from rotframes.formats.rrd.layout import LAYOUT, group_columns

    cols = {LAYOUT.t: run.t[:, None], LAYOUT.R: run.R.reshape(-1, 9)}
    for sub, names in group_columns(set(run.names())).items():
        cols[f"{LAYOUT.vectors_S}/{sub}"] = np.concatenate([run[k] for k in names], axis=1)
        cols[f"{LAYOUT.vectors_Sp}/{sub}"] = np.concatenate([run.in_Sp(k) for k in names],
                                                            axis=1)
    if run.scalars:
        cols[LAYOUT.scalars] = np.stack(list(run.scalars.values()), axis=1)
    return {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in cols.items()}


def _same_verdicts(streamed: Any, in_memory: Any) -> str:
    """Whether a streamed check's report says what the in-memory one says, line by line."""
    same = [r.line() for r in streamed.results] == [r.line() for r in in_memory.results]
    return f"report as in memory: {same}"


# -- memory of streamed checks ---------------------------------------------------------
_CHILD = """
import json, sys, time, resource, rotframes
def hwm():
    for line in open('/proc/self/status'):
        if line.startswith('VmHWM:'):
            return int(line.split()[1]) / 1024
base = hwm(); t0 = time.perf_counter()
rep = rotframes.check(sys.argv[1])
ch = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
print(json.dumps({'wall': time.perf_counter() - t0, 'ok': rep.ok, 'n': rep.n, 'rss': hwm(),
                  'import': base, 'worker': ch}))
"""


def streamed_memory(n: int, fmt: str, d: Path) -> dict[str, float]:
    """Peak RSS of a fresh process checking an n-step file written slice by slice."""
    from rotframes.scenarios.base import get, resolve_params

    scenario = get(SCENARIO)
    values = resolve_params(scenario, {})
    grid = np.linspace(0.0, float(scenario.default_t_end(values)), n)
    path = d / f"mem{n}.{fmt}"
    with rotframes.Recorder(path, steps=n) as rec:
        for i in range(0, n, 200_000):
            rec.append(scenario.func(grid[i:i + 200_000], **values))
    out = subprocess.run([sys.executable, "-c", _CHILD, str(path)], capture_output=True,
                         text=True, check=True)
    res = json.loads(out.stdout.strip().splitlines()[-1])
    print(f"check .{fmt} streamed, {n:>12,} steps ({path.stat().st_size / 2**30:.2f} GiB): "
          f"{res['n'] / res['wall']:>9,.0f} steps/s, peak RSS {res['rss']:,.0f} MiB "
          f"({res['import']:,.0f} importing), forked checker {res['worker']:,.0f} MiB"
          f"   [{_load()}]", flush=True)
    path.unlink()
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=float, default=1e6)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--paths", default=",".join(PATHS), help=",".join(PATHS))
    ap.add_argument("--memory", default="", help="N1,N2: peak RSS of streamed checks")
    ap.add_argument("--parts", action="store_true",
                    help="also the pieces of a checked .mcap load, one thread, warm")
    args = ap.parse_args()
    n, repeat = int(args.steps), args.repeat
    paths = args.paths.split(",")
    print(f"{SCENARIO}, {n:,} steps, best of {repeat} (median beside it), A/B alternated;"
          f" {os.cpu_count()} cores; {_load()}", flush=True)
    run = rotframes.simulate(SCENARIO, steps=n)
    d = Path(tempfile.mkdtemp(prefix="rotframes-floors-"))
    rows = []
    try:
        files = {}
        for fmt in ("mcap", "rrd"):
            if any(p.endswith(fmt) for p in paths):
                files[fmt] = d / f"bench.{fmt}"
                rotframes.record(run, files[fmt])
        # what a load returns: the file's S' components too (a simulated Run computes them)
        nbytes = run_bytes(rotframes.load(next(iter(files.values())))) if files else 0
        fresh_cpu = 0.0
        if any(p.startswith("load.") for p in paths) or args.parts:
            t = Timing()
            for _ in range(repeat):
                t(lambda: populated(nbytes))
            print(f"{'fresh memory':<20} {nbytes / 2**30:.2f} GiB (the Run's bytes) written once:"
                  f" {t.wall:.2f} s wall (median {t.median:.2f}), {t.cpu:.2f} CPU s"
                  f"   [{_load()}]", flush=True)
            fresh_cpu = t.cpu
        if "load.mcap" in paths:
            chunks = mcap_chunks(files["mcap"])
            rows.append(ab("load .mcap", n, lambda: rotframes.load(files["mcap"]),
                           lambda: floor_load_mcap(files["mcap"], chunks), repeat,
                           lambda r, _: f"bit-exact: {r == run}",
                           lambda: floor_load_mcap_kept(files["mcap"], chunks, nbytes)))
        if args.parts and "mcap" in files:
            chunks = mcap_chunks(files["mcap"])
            floor_t = Timing()
            for _ in range(repeat):
                floor_t(lambda: floor_load_mcap(files["mcap"], chunks))
            check_t = None
            if "check.mcap" in paths:
                loaded = rotframes.load(files["mcap"])
                check_t = Timing()
                for _ in range(repeat):
                    check_t(lambda r=loaded: check_run(r))
                del loaded
            print_parts(mcap_parts(files["mcap"], chunks, repeat), floor_t.cpu, fresh_cpu,
                        None if check_t is None else check_t.cpu)
        if "load.rrd" in paths:
            rows.append(ab("load .rrd", n, lambda: rotframes.load(files["rrd"]),
                           lambda: floor_load_rrd(files["rrd"]), repeat,
                           lambda r, _: f"bit-exact: {r == run}",
                           lambda: (floor_load_rrd(files["rrd"]), populated(nbytes))))
        for fmt in ("mcap", "rrd"):
            if f"check.{fmt}" in paths:
                loaded = rotframes.load(files[fmt])
                rows.append(ab(f"check .{fmt} streamed", n,
                               lambda f=files[fmt]: rotframes.check(f),
                               lambda r=loaded: check_run(r), repeat, _same_verdicts))
                del loaded
        if "record.mcap" in paths:
            rewrite = McapRewrite(files["mcap"])
            out, again = d / "floor.mcap", d / "again.mcap"
            rewrite.write(out)
            same = out.read_bytes() == files["mcap"].read_bytes()
            out.unlink()

            def record_mcap() -> None:
                again.unlink(missing_ok=True)
                rotframes.record(run, again)

            rows.append(ab("record .mcap", n, record_mcap, lambda: rewrite.write(out), repeat,
                           lambda *_: f"floor bytes = the file's: {same}"))
            del rewrite
        if "record.rrd" in paths:
            cols = rrd_columns(run)
            from rotframes.schemas.time import ns_from_seconds

            ns = ns_from_seconds(run.t)
            again, out = d / "again.rrd", d / "floor.rrd"

            def record_rrd() -> None:
                again.unlink(missing_ok=True)
                rotframes.record(run, again)

            rows.append(ab("record .rrd", n, record_rrd,
                           lambda: floor_record_rrd(cols, ns, out), repeat))
        if args.memory:
            for fmt in ("mcap", "rrd"):
                for m in args.memory.split(","):
                    streamed_memory(int(float(m)), fmt, d)
    finally:
        shutil.rmtree(d, ignore_errors=True)
    print("\n| path | rotframes steps/s | floor steps/s | share (wall) | share (per CPU-s) |"
          " share of the floor keeping the Run (wall, per CPU-s) |")
    print("|---|---:|---:|---:|---:|---:|")
    for r in rows:
        kept = (f"{100 * r['kept_share']:.0f} %, {100 * r['kept_share_cpu']:.0f} %"
                if "kept_share" in r else "")
        print(f"| {r['path']} | {r['ours']:,.0f} | {r['floor']:,.0f} | {100 * r['share']:.0f} %"
              f" | {100 * r['share_cpu']:.0f} % | {kept} |")
    print(f"[{_load()}]")


if __name__ == "__main__":
    main()
