"""Rerun recording (.rrd) -> Run, bit-exact, from the float64 columns only.

Reads the layout of :mod:`rotframes.formats.rrd.layout` (docs/formats.md, ".rrd") through
``rerun.chunk.RrdReader`` -> ``Chunk.to_record_batch()`` (in a child process,
:mod:`rotframes.formats.rrd.child`) -> numpy; the ``rotframes``
property is verified against its ``crc32``, the float32 display entities are never read.
Every problem with the file raises :class:`FileFormatError` with one line naming the file.
"""

from __future__ import annotations

import json
import os
import warnings
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pyarrow as pa

from rotframes.errors import FileFormatError, RecoveredWarning
from rotframes.formats.loaded import Loaded
from rotframes.formats.prefault import Prefault
from rotframes.formats.rrd.child import Source as _Source
from rotframes.formats.rrd.layout import CHECKSUM, LAYOUT, block_checksum
from rotframes.kinematics import Array
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, SCHEMA_VERSION
from rotframes.schemas.integrity import CRC_KEY, metadata_problem

__all__ = ["RrdHeader", "iter_rrd_windows", "read_rrd", "read_rrd_header", "read_rrd_report"]

_SCALARS = "Scalars:scalars"
#: Columns of the ``rotframes`` property (one without ``crc32`` holds only these).
_PROPERTY_KEYS = ("schema_version", "rows", "expected_rows", "columns", "meta_json",
                  "checksum", "checksum_entities", CRC_KEY)
_DATA_CONTENT = [
    f"/{LAYOUT.t}",
    f"/{LAYOUT.R}",
    f"/{LAYOUT.vectors_S}/**",
    f"/{LAYOUT.vectors_Sp}/**",
    f"/{LAYOUT.scalars}",
]


@dataclass(frozen=True)
class RrdHeader:
    """What the ``rotframes`` recording property says about the file.

    ``columns`` maps each packed entity path (no leading slash) to the names it holds, in
    order: catalogue vectors (3 components each) or, for ``scalars``, scalar names.
    """

    path: str
    rows: int
    meta: dict[str, Any]
    columns: dict[str, list[str]]
    complete: bool
    #: Entities covered by the per-block ``sum64`` checksums, in row order (None: a file
    #: written before rotframes logged checksums).
    checksummed: list[str] | None = None
    #: The total the recorder announced (None: not known when it started streaming).
    expected: int | None = None

    def widths(self) -> dict[str, int]:
        """Entity path -> components per row, for every float64 entity of the file."""
        out = {LAYOUT.t: 1, LAYOUT.R: 9}
        for entity, names in self.columns.items():
            if entity == LAYOUT.scalars:
                if names:
                    out[entity] = len(names)
            elif names:
                out[entity] = 3 * len(names)
        return out


def _fail(path: str, problem: str) -> FileFormatError:
    return FileFormatError(f"{path}: {problem}")


#: Preallocation bound, in float64 bytes per byte of file (a whole honest file, ~0.7 file
#: bytes per float64 byte here, is preallocated at once; a lying ``rows`` costs at most 16x
#: the file's size).
PREALLOCATE_RATIO = 16


def _first(rb: pa.RecordBatch, column: str) -> Any:
    """The single value of a one-row property column (list-typed), as a Python object."""
    value = rb.column(column)[0].as_py()
    return value[0] if isinstance(value, list) and len(value) == 1 else value


def _verify_copies(path: str, rb: pa.RecordBatch) -> None:
    """Every copy of the ``rotframes`` property (one per row) must verify its ``crc32``.

    The reader uses the latest copy; the earlier ones (sent with the rows written so far)
    carry the same checksum over their own entries, so a flipped byte in any copy is found.
    """
    for i in range(rb.num_rows):
        row = rb.slice(i, 1)
        try:
            entries = {name: _first(row, name) for name in row.schema.names
                       if not name.startswith("rerun.")}
        except (TypeError, ValueError, pa.ArrowException) as exc:
            raise _fail(path, f"malformed rotframes property: {str(exc)[:80]}") from None
        if all(v is None for v in entries.values()):
            continue  # a row of another chunk layout: nothing of ours in it
        problem = metadata_problem(entries, _PROPERTY_KEYS)
        if problem:
            raise _fail(path, f"rotframes property: {problem}")


def _verify_scenario(path: str, rb: pa.RecordBatch, meta: dict[str, Any]) -> None:
    """The display-only ``scenario`` property must repeat the (verified) metadata.

    It is written from ``meta`` (its name and scalar parameters) and has no checksum of its
    own: a value that disagrees is a flipped byte, an error like any other.
    """
    try:
        entries = {n: _first(rb, n) for n in rb.schema.names if not n.startswith("rerun.")}
    except (TypeError, ValueError, pa.ArrowException):
        raise _fail(path, "malformed scenario property (corrupt file)") from None
    params = meta.get("params") if isinstance(meta.get("params"), dict) else {}
    want = {k: v for k, v in params.items()
            if isinstance(v, (bool, int, float, str)) and k != "name"}
    want["name"] = str(meta.get("scenario", "run"))
    for key, value in entries.items():
        if key not in want or not (value == want[key] and type(value) is type(want[key])
                                   or isinstance(value, float) and isinstance(want[key], int)
                                   and not isinstance(want[key], bool)
                                   and value == want[key]):
            raise _fail(path, f"scenario property {key[:40]!r} disagrees with the metadata "
                              "(corrupt file)")


def _header(path: str, source: _Source) -> RrdHeader:
    """:func:`_header_from`; on a bad header, a crash of rerun's decoder on any chunk the
    readers decode is the error reported (as when the child scanned the whole file first)."""
    try:
        return _header_from(path, source)
    except FileFormatError:
        source.survives([*_DATA_CONTENT, f"/{LAYOUT.checksums}"])
        raise


def _header_from(path: str, store: Any) -> RrdHeader:
    props: dict[str, pa.RecordBatch] = {}
    try:
        for chunk in store.stream().filter(content="/__properties/**"):
            entity, rb = chunk.entity_path.strip("/"), chunk.to_record_batch()
            if entity == f"__properties/{LAYOUT.prop_rotframes}":
                _verify_copies(path, rb)  # a flip in a superseded copy is a flip too
            if "rows" in rb.schema.names:  # the rotframes property is sent again after
                try:  # each block with the rows so far: the largest is the latest
                    rows = [_first(rb.slice(i, 1), "rows") for i in range(rb.num_rows)]
                    i = max(range(len(rows)), key=lambda j: int(rows[j]))
                    rb = rb.slice(i, 1)
                    if entity in props and int(rows[i]) < int(_first(props[entity], "rows")):
                        continue
                except (KeyError, TypeError, ValueError):
                    pass
            props[entity] = rb
    except (RuntimeError, ValueError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "No recording store" not in msg:
            raise _fail(path, f"corrupt .rrd file: {msg}") from None
    key = f"__properties/{LAYOUT.prop_rotframes}"
    if key not in props:
        if getattr(store, "cut", ""):
            raise _fail(path, f"truncated .rrd file: nothing to recover ({store.cut} and "
                              "before the rotframes header)")
        raise _fail(path, "not a rotframes recording (no 'rotframes' recording property)")
    rb = props[key]
    try:
        entries = {name: _first(rb, name) for name in rb.schema.names
                   if not name.startswith("rerun.")}
    except (TypeError, ValueError, pa.ArrowException) as exc:
        raise _fail(path, f"malformed rotframes property: {str(exc)[:80]}") from None
    problem = metadata_problem(entries, _PROPERTY_KEYS)
    if problem:
        raise _fail(path, f"rotframes property: {problem}")
    try:
        version = int(_first(rb, "schema_version"))
    except (KeyError, TypeError, ValueError):
        raise _fail(path, "rotframes property without a schema_version") from None
    if version != SCHEMA_VERSION:
        raise _fail(path, f"schema version {version}, this rotframes reads version "
                          f"{SCHEMA_VERSION}")
    try:
        rows = int(_first(rb, "rows"))
        meta = json.loads(_first(rb, "meta_json"))
        columns = json.loads(_first(rb, "columns"))
    except (KeyError, TypeError, ValueError) as exc:
        raise _fail(path, f"malformed rotframes property: {exc}") from None
    expected = None
    if "expected_rows" in rb.schema.names:
        try:
            expected = int(_first(rb, "expected_rows")) or None
        except (TypeError, ValueError):
            raise _fail(path, "malformed rotframes property (expected_rows)") from None
    if not isinstance(meta, dict) or not isinstance(columns, dict) or rows < 0:
        raise _fail(path, "malformed rotframes property (meta, columns or rows)")
    scenario_key = f"__properties/{LAYOUT.prop_scenario}"
    if scenario_key in props:
        _verify_scenario(path, props[scenario_key], meta)
    for entity, names in columns.items():
        if entity != LAYOUT.scalars:
            unknown = [n for n in names if n not in CATALOGUE]
            if unknown:
                raise _fail(path, f"{entity}: unknown quantity {unknown[0]!r}")
    checksummed = None
    if "checksum_entities" in rb.schema.names:
        try:
            kind = _first(rb, "checksum")
            checksummed = json.loads(_first(rb, "checksum_entities"))
        except (KeyError, TypeError, ValueError) as exc:
            raise _fail(path, f"malformed rotframes property: {exc}") from None
        if kind != CHECKSUM or not isinstance(checksummed, list):
            raise _fail(path, f"unknown block checksum {kind!r}")
    complete_key = f"__properties/{LAYOUT.prop_complete}"
    complete = complete_key in props
    if complete:
        try:
            complete = int(_first(props[complete_key], "rows")) == rows
        except (KeyError, TypeError, ValueError):
            complete = False
    if complete and rows < 1:
        raise _fail(path, "malformed rotframes property (rows)")
    if not complete and checksummed is not None:
        rows = max(rows, _blocks_end(path, store, len(checksummed)))
    return RrdHeader(path, rows, meta, columns, complete, checksummed, expected)


def _blocks_end(path: str, store: Any, width: int) -> int:
    """The end of the last block whose checksum row an unfinished recording holds.

    The ``rows`` updates are small logged properties that the SDK may still hold in its batcher
    when the recorder is killed, the blocks and checksums are sent at once.
    """
    end = 0
    try:
        for chunk in store.stream().filter(content=f"/{LAYOUT.checksums}", is_static=False):
            for _, stop, _ in _checksum_rows(path, chunk.to_record_batch(), width):
                end = max(end, stop)
    except (RuntimeError, ValueError):
        return end  # the data pass reports what is wrong
    return end


def read_rrd_header(path: str | os.PathLike[str]) -> RrdHeader:
    """The recording's header (rows, meta, packed columns) without reading its data.

    Parameters
    ----------
    path : str or os.PathLike
        A rotframes .rrd.

    Returns
    -------
    RrdHeader

    Raises
    ------
    FileFormatError
        Not a readable rotframes recording; one line naming the file.
    """
    path = os.fspath(path)
    with _Source(path) as source:
        return _header(path, source)


def _values(path: str, entity: str, rb: pa.RecordBatch, width: int) -> tuple[np.ndarray, Array]:
    """(steps (M,), values (M, width) float64) of one data chunk's record batch."""
    try:
        steps = rb.column(LAYOUT.timeline_step).to_numpy()
        col = rb.column(_SCALARS)
    except KeyError:
        raise _fail(path, f"{entity}: chunk without a step timeline or Scalars") from None
    if col.null_count or not pa.types.is_list(col.type) or col.type.value_type != pa.float64():
        raise _fail(path, f"{entity}: Scalars column is not list<float64> without nulls")
    offsets = np.asarray(col.offsets)
    m = len(col)
    if offsets[-1] - offsets[0] != m * width or (np.diff(offsets) != width).any():
        raise _fail(path, f"{entity}: rows of other than {width} components")
    flat = col.values.to_numpy(zero_copy_only=False)[offsets[0]:offsets[-1]]
    values = flat.reshape(m, width)
    return np.asarray(steps, dtype=np.int64), values


@dataclass
class _Entity:
    """One float64 entity being assembled: the whole (N, width) array."""

    width: int
    data: np.ndarray
    count: np.ndarray = field(default_factory=lambda: np.zeros(0, np.uint8))


def _run_from(header: RrdHeader, arrays: dict[str, np.ndarray]) -> Run:
    """Unpack the grouped arrays into a Run (strict=False)."""
    L = LAYOUT
    vectors: dict[str, Array] = {}
    vectors_Sp: dict[str, Array] = {}
    scalars: dict[str, Array] = {}
    for entity, names in header.columns.items():
        if not names:
            continue
        arr = arrays[entity]
        if entity == L.scalars:
            for k, name in enumerate(names):
                scalars[name] = arr[:, k]
            continue
        target = vectors_Sp if entity.startswith(L.vectors_Sp + "/") else vectors
        for k, name in enumerate(names):
            target[name] = arr[:, 3 * k:3 * k + 3]
    t = arrays[L.t][:, 0]
    R = arrays[L.R].reshape(-1, 3, 3)
    return Run(t, R, vectors, header.meta, vectors_Sp=vectors_Sp, scalars=scalars,
               strict=False)


def _checksum_rows(path: str, rb: pa.RecordBatch, width: int
                   ) -> list[tuple[int, int, np.ndarray]]:
    """(start, end, sums (width,) uint64) of each ``meta/checksums`` row of a chunk."""
    try:
        starts = rb.column(LAYOUT.timeline_step).to_numpy()
        ends = rb.column("block_end").to_pylist()
        sums = rb.column("sum64").to_pylist()
    except KeyError:
        raise _fail(path, f"{LAYOUT.checksums}: malformed checksum rows") from None
    out = []
    for start, end, row in zip(starts, ends, sums, strict=True):
        end = end[0] if isinstance(end, list) and len(end) == 1 else end
        if not isinstance(end, int) or row is None or len(row) != width:
            raise _fail(path, f"{LAYOUT.checksums}: malformed checksum row at step {start}")
        out.append((int(start), end, np.array(row, dtype=np.uint64)))
    return out


def _verified_prefix(path: str, header: RrdHeader, data: dict[str, np.ndarray], have: int,
                     rows: list[tuple[int, int, np.ndarray]]) -> int:
    """Samples [0, k) whose blocks all arrived and verify.

    Samples [0, k) whose blocks all arrived (checksum row present) and verify; a block whose
    data disagrees with its checksum is a FileFormatError naming entity and steps.
    """
    assert header.checksummed is not None
    by_start = {start: (end, sums) for start, end, sums in rows}
    k = 0
    while k in by_start and by_start[k][0] <= have:
        end, sums = by_start[k]
        if end <= k:
            raise _fail(path, f"{LAYOUT.checksums}: empty block at step {k}")
        for entity, expected in zip(header.checksummed, sums, strict=True):
            if block_checksum(data[entity][k:end]) != int(expected):
                raise _fail(path, f"{entity}: steps {k}..{end - 1} do not match their "
                                  "checksum (corrupt file)")
        k = end
    return k


def _assemble(path: str, source: _Source, header: RrdHeader
              ) -> tuple[dict[str, np.ndarray], int, list[tuple[int, int, np.ndarray]]]:
    """Every float64 entity as an (N, width) array, and what every entity holds.

    Every float64 entity as an (N, width) array; the samples [0, have) that every entity holds
    exactly once; the checksum rows.
    """
    n = header.rows
    widths = header.widths()
    if header.checksummed is not None and set(header.checksummed) != set(widths):
        raise _fail(path, "checksum_entities do not name the file's float64 entities")
    # preallocate at most what PREALLOCATE_RATIO times the file's bytes hold as float64
    # rows, not a ``rows`` that lies (tens of GiB); grown up to ``rows`` if the file holds more
    cap = min(n, PREALLOCATE_RATIO * os.path.getsize(path) // (8 * sum(widths.values())) + 1)
    entities = {e: _Entity(w, np.empty((cap, w)), np.zeros(cap, np.uint8))
                for e, w in widths.items()}
    # faulted in on another core ahead of the copies, up to what the file's bytes can hold
    plausible = 2 * os.path.getsize(path) // (8 * sum(widths.values()))
    prefault = Prefault([ent.data for ent in entities.values()], plausible / max(cap, 1))

    def grow(need: int) -> None:
        nonlocal cap
        prefault.stop()
        new_cap = min(n, max(need, 2 * cap))
        for ent in entities.values():
            data = np.empty((new_cap, ent.width))
            data[:cap] = ent.data
            count = np.zeros(new_cap, np.uint8)
            count[:cap] = ent.count
            ent.data, ent.count = data, count
        cap = new_cap

    rows: list[tuple[int, int, np.ndarray]] = []
    content = [*_DATA_CONTENT, f"/{LAYOUT.checksums}"]
    try:
        for chunk in source.stream().filter(content=content, is_static=False):
            entity = chunk.entity_path.strip("/")
            if entity == LAYOUT.checksums:
                if header.checksummed is not None:
                    rows += _checksum_rows(path, chunk.to_record_batch(),
                                           len(header.checksummed))
                continue
            ent = entities.get(entity)
            if ent is None:
                continue
            steps, values = _values(path, entity, chunk.to_record_batch(), ent.width)
            if steps.size == 0:
                continue
            if not header.complete and steps.max() >= n:  # a block after the last rows
                values, steps = values[steps < n], steps[steps < n]  # property update
                if steps.size == 0:
                    continue
            lo, hi = int(steps[0]), int(steps[-1])
            if lo < 0 or hi >= n or steps.min() < 0 or steps.max() >= n:
                raise _fail(path, f"{entity}: step outside 0..{n - 1}")
            if int(steps.max()) >= cap:
                grow(int(steps.max()) + 1)
            if hi - lo + 1 == steps.size and (np.diff(steps) == 1).all():
                ent.data[lo:hi + 1] = values
                ent.count[lo:hi + 1] += 1
            else:
                ent.data[steps] = values
                np.add.at(ent.count, steps, 1)
    except (RuntimeError, ValueError) as exc:
        raise _fail(path, f"corrupt .rrd file: {str(exc).splitlines()[0]}") from None
    finally:
        prefault.stop()
    have = n
    if cap < n:
        if header.complete:
            raise _fail(path, f"rows says {n} samples, the file holds at most {cap} "
                              "(corrupt file)")
        have = cap
    for entity, ent in entities.items():
        if (ent.count > 1).any():
            first = int(np.flatnonzero(ent.count > 1)[0])
            raise _fail(path, f"{entity}: step {first} logged more than once")
        missing = np.flatnonzero(ent.count == 0)
        if missing.size:
            if header.complete:
                raise _fail(path, f"{entity}: {missing.size} of {n} samples missing "
                                  f"(first at step {int(missing[0])})")
            have = min(have, int(missing[0]))
    return {e: ent.data for e, ent in entities.items()}, have, rows


def read_rrd_report(path: str | os.PathLike[str]) -> Loaded:
    """Read a rotframes .rrd into a Run bit-exact as recorded, also an interrupted one.

    A recording without its end marker — the recorder was killed (a ``NAME.rrd.part`` cut
    inside a message), or the file was cut at any byte — yields the samples whose blocks
    arrived whole for every float64 entity (the common prefix, verified against the
    block checksums).  The result says so, as that of
    :func:`~rotframes.formats.mcap.reader.read_mcap`
    (:class:`~rotframes.formats.loaded.Loaded`: ``complete``, ``steps``, ``expected_steps``,
    ``message`` "recovered k of N steps").
    A value that disagrees with its block checksum (a flipped byte) and a file with nothing
    to recover raise :class:`FileFormatError`, one line naming the file.

    Parameters
    ----------
    path : str or os.PathLike
        A rotframes .rrd or .rrd.part.

    Returns
    -------
    Loaded
        The Run and how much of the file it holds.
    """
    path = os.fspath(path)
    with _Source(path) as source:
        header = _header(path, source)
        data, have, rows = _assemble(path, source, header)
    n = header.rows
    k = have if header.checksummed is None else _verified_prefix(path, header, data, have,
                                                                 rows)
    if header.complete and not source.cut and k == n:
        return Loaded(_run_from(header, data), True, f"complete: {n} steps", n, n)
    if header.complete and not source.cut:
        raise _fail(path, f"{LAYOUT.checksums}: checksums missing from step {k}")
    why = source.cut or "no end marker: the recorder was interrupted"
    if k == 0:
        raise _fail(path, f"truncated or unfinished .rrd file: no complete block of samples "
                          f"to recover ({why})")
    run = _run_from(header, {e: arr[:k] for e, arr in data.items()})
    return Loaded(run, False, f"incomplete recording: {_recovered(k, header)} ({why})", k,
                  _claimed(header), why=why)


def _claimed(header: RrdHeader) -> int | None:
    """The steps the file says it should hold: the announced total, or the rows its last
    property claims if more (None when neither is known)."""
    return max(header.rows, header.expected or 0) or None


def _recovered(k: int, header: RrdHeader) -> str:
    n = _claimed(header)
    return f"recovered {k} of {n} steps" if n else f"recovered {k} steps"


def read_rrd(path: str | os.PathLike[str]) -> Run:
    """Read a complete rotframes .rrd into a Run equal, bit for bit, to the one recorded.

    The whole file's float64 columns are assembled in memory (N rows); for bounded memory
    use :func:`iter_rrd_windows`, for an interrupted recording :func:`read_rrd_report`.
    Raises :class:`FileFormatError` (one line, naming the file) for a missing, foreign,
    truncated, unfinished, corrupt or other-schema file.

    Parameters
    ----------
    path : str or os.PathLike
        A complete rotframes .rrd.

    Returns
    -------
    Run
    """
    loaded = read_rrd_report(path)
    if not loaded.complete:
        raise _fail(os.fspath(path), f"unfinished recording ({loaded.message})")
    return loaded.run


def iter_rrd_windows(path: str | os.PathLike[str], size: int,
                     report: dict[str, Any] | None = None) -> Iterator[Run]:
    """Consecutive Runs of ``size`` samples (the last one shorter) covering the recording.

    For bounded-memory checks of logs larger than RAM.

    Chunks are streamed lazily in file order; a window is yielded as soon as every float64
    entity has delivered its samples.  Memory is bounded by ``size`` plus the spread of the
    entities in the file: rotframes writes every entity's block k before any block k+1, so
    at most one block (``BLOCK_ROWS`` rows) per entity is held back.  (The footer's chunk
    manifest is read in full; it is small, one row per chunk.)  Samples are handed out once
    their block checksums agree; an interrupted recording yields its verified prefix (the
    samples :func:`read_rrd_report` recovers) and a ``RecoveredWarning`` saying how many,
    or, when ``report`` is given, fills it with the read's info (that of
    :func:`read_rrd_report`) instead.

    Parameters
    ----------
    path : str or os.PathLike
        A rotframes .rrd or .rrd.part.
    size : int
        Samples per window.
    report : dict, optional
        Filled with the read's info instead of warning.

    Yields
    ------
    Run
        The next window.

    Raises
    ------
    FileFormatError
        A damaged file; one line naming it.
    """
    if size < 1:
        raise ValueError(f"window size must be >= 1, got {size}")
    path = os.fspath(path)
    with _Source(path) as source:
        yield from _windows(path, source, size, report)


def _windows(path: str, source: _Source, size: int,
             report: dict[str, Any] | None = None) -> Iterator[Run]:
    header = _header(path, source)
    partial = not header.complete or bool(source.cut)
    n = header.rows
    widths = header.widths()
    pending: dict[str, list[tuple[int, np.ndarray]]] = {e: [] for e in widths}
    done: dict[str, int] = dict.fromkeys(widths, 0)  # samples delivered contiguously from 0
    start = 0

    def take(entity: str, stop: int) -> np.ndarray:
        """Samples start..stop-1 of ``entity`` from its pending pieces (consumed)."""
        parts = []
        pieces = pending[entity]
        while pieces and pieces[0][0] < stop:
            lo, arr = pieces[0]
            cut = stop - lo
            parts.append(arr[:cut])
            if cut < arr.shape[0]:
                pieces[0] = (stop, arr[cut:])
                break
            pieces.pop(0)
        return np.concatenate(parts) if len(parts) > 1 else parts[0]

    def windows(limit: int, last: bool = False) -> Iterator[Run]:
        nonlocal start
        while start < limit and (limit - start >= size or limit == n or last):
            stop = min(start + size, limit)
            arrays = {e: take(e, stop) for e in widths}
            run = _run_from(header, arrays)
            start = stop
            yield run

    # samples are handed out only once their block's checksum row has arrived and agrees
    checked = header.checksummed
    verified = 0 if checked is not None else n
    queued: dict[int, tuple[int, np.ndarray]] = {}

    def verify() -> None:
        nonlocal verified
        assert checked is not None
        while verified in queued and queued[verified][0] <= min(done.values()):
            end, sums = queued.pop(verified)
            for entity, expected in zip(checked, sums, strict=True):
                if _pieces_checksum(pending[entity], verified, end) != int(expected):
                    raise _fail(path, f"{entity}: steps {verified}..{end - 1} do not match "
                                      "their checksum (corrupt file)")
            verified = end

    content = [*_DATA_CONTENT, f"/{LAYOUT.checksums}"]
    try:
        for chunk in source.stream().filter(content=content, is_static=False):
            entity = chunk.entity_path.strip("/")
            if entity == LAYOUT.checksums and checked is not None:
                for lo, end, sums in _checksum_rows(path, chunk.to_record_batch(),
                                                    len(checked)):
                    queued[lo] = (end, sums)
                verify()
                yield from windows(min(min(done.values()), verified, n))
                continue
            if entity not in widths:
                continue
            steps, values = _values(path, entity, chunk.to_record_batch(), widths[entity])
            if steps.size == 0:
                continue
            lo = int(steps[0])
            if not (np.diff(steps) == 1).all():
                raise _fail(path, f"{entity}: steps not consecutive in a chunk near step {lo}")
            if lo < done[entity]:
                raise _fail(path, f"{entity}: step {lo} logged more than once")
            pieces = pending[entity]
            pieces.append((lo, values))
            pieces.sort(key=lambda p: p[0])
            for (a_lo, a_arr), (b_lo, _) in zip(pieces, pieces[1:], strict=False):
                if b_lo < a_lo + a_arr.shape[0]:
                    raise _fail(path, f"{entity}: step {b_lo} logged more than once")
            frontier = done[entity]  # advance the contiguous frontier of this entity
            for p_lo, p_arr in pieces:
                if p_lo > frontier:
                    break
                frontier = max(frontier, p_lo + p_arr.shape[0])
            done[entity] = frontier
            if checked is not None:
                verify()
            yield from windows(min(min(done.values()), verified, n))
    except (RuntimeError, ValueError) as exc:
        raise _fail(path, f"corrupt .rrd file: {str(exc).splitlines()[0]}") from None
    have = min(min(done.values()), verified, n)
    if partial:  # an interrupted recording: its verified prefix, as read_rrd_report
        why = source.cut or "no end marker: the recorder was interrupted"
        if have == 0:
            raise _fail(path, f"truncated or unfinished .rrd file: no complete block of "
                              f"samples to recover ({why})")
        message = f"incomplete recording: {_recovered(have, header)} ({why})"
        yield from windows(have, last=True)
        if report is not None:
            report.update({"complete": False, "steps": have, "expected_steps": _claimed(header),
                           "why": why,
                           "message": message})
        else:
            warnings.warn(f"{path}: {message}", RecoveredWarning, stacklevel=2)
        return
    if min(done.values()) < n:
        entity = min(done, key=done.__getitem__)
        raise _fail(path, f"{entity}: samples missing from step {done[entity]}")
    if verified < n:
        raise _fail(path, f"{LAYOUT.checksums}: checksums missing from step {verified}")
    yield from windows(n)
    if report is not None:
        report.update({"complete": True, "steps": n, "expected_steps": n, "why": "",
                       "message": f"complete: {n} steps"})


def _pieces_checksum(pieces: list[tuple[int, np.ndarray]], start: int, stop: int) -> int:
    """:func:`block_checksum` of samples start..stop-1 held in (first step, rows) pieces."""
    total = 0
    for lo, arr in pieces:
        a, b = max(start, lo), min(stop, lo + arr.shape[0])
        if a < b:
            total += block_checksum(arr[a - lo:b - lo])
    return total % (1 << 64)
