"""Rerun recording (.rrd) -> Run, bit-exact, from the float64 columns only.

Reads what :mod:`rotframes.recorders.rrd` writes (its ``LAYOUT`` and ``GROUPS``) through
``rerun.chunk.RrdReader(path).store().stream()`` -> ``Chunk.to_record_batch()`` -> numpy:
``meta/t`` (the exact t), ``world/Sp/R`` (R row-major, (1.1.2)), ``world/vectors/<group>``
(S components), ``world/Sp/vectors/<group>`` (S' components as logged, kept in
``Run.vectors_Sp`` for the bases check), ``scalars`` and the ``rotframes`` recording
property (``meta_json``, ``columns``, ``rows``, ``schema_version``).  The float32 display
entities (arrows, points, the transform) are never read.

Every problem with the file — missing, not an .rrd, truncated (no footer), not a rotframes
recording, another schema version, unfinished (no end marker), a column missing, short or
repeated — raises :class:`FileFormatError` with one line naming the file.
The returned Run is built with ``strict=False`` so that a damaged log can still be checked.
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

from rotframes.errors import FileFormatError
from rotframes.kinematics import Array
from rotframes.recorders.rrd import LAYOUT
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, SCHEMA_VERSION

__all__ = ["RrdHeader", "iter_rrd_windows", "read_rrd", "read_rrd_header"]

_SCALARS = "Scalars:scalars"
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


def _open_store(path: str) -> Any:
    """``RrdReader(path).store()``, every failure as a one-line FileFormatError."""
    from rerun.chunk import RrdReader

    if not os.path.exists(path):
        raise _fail(path, "no such file")
    if os.path.isdir(path):
        raise _fail(path, "is a directory, not an .rrd file")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            reader = RrdReader(path)
        if any("no footer" in str(w.message) for w in caught):
            raise _fail(path, "truncated or unfinished .rrd file (no footer)")
        return reader.store()
    except (RuntimeError, ValueError, OSError) as exc:
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if "Not an RRD file" in msg or "FourCC" in msg:
            raise _fail(path, "not a Rerun .rrd file") from None
        if "exceeds file size" in msg or "footer" in msg or "No recording store" in msg:
            raise _fail(path, "truncated .rrd file") from None
        raise _fail(path, f"unreadable .rrd file: {msg}") from None


def _first(rb: pa.RecordBatch, column: str) -> Any:
    """The single value of a one-row property column (list-typed), as a Python object."""
    value = rb.column(column)[0].as_py()
    return value[0] if isinstance(value, list) and len(value) == 1 else value


def _header_from(path: str, store: Any) -> RrdHeader:
    props: dict[str, pa.RecordBatch] = {}
    try:
        for chunk in store.stream().filter(content="/__properties/**"):
            props[chunk.entity_path.strip("/")] = chunk.to_record_batch()
    except (RuntimeError, ValueError) as exc:
        raise _fail(path, f"corrupt .rrd file: {str(exc).splitlines()[0]}") from None
    key = f"__properties/{LAYOUT.prop_rotframes}"
    if key not in props:
        raise _fail(path, "not a rotframes recording (no 'rotframes' recording property)")
    rb = props[key]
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
    if not isinstance(meta, dict) or not isinstance(columns, dict) or rows < 1:
        raise _fail(path, "malformed rotframes property (meta, columns or rows)")
    for entity, names in columns.items():
        if entity != LAYOUT.scalars:
            unknown = [n for n in names if n not in CATALOGUE]
            if unknown:
                raise _fail(path, f"{entity}: unknown quantity {unknown[0]!r}")
    complete_key = f"__properties/{LAYOUT.prop_complete}"
    complete = complete_key in props
    if complete:
        try:
            complete = int(_first(props[complete_key], "rows")) == rows
        except (KeyError, TypeError, ValueError):
            complete = False
    return RrdHeader(path, rows, meta, columns, complete)


def read_rrd_header(path: str | os.PathLike[str]) -> RrdHeader:
    """The recording's header (rows, meta, packed columns) without reading its data."""
    path = os.fspath(path)
    return _header_from(path, _open_store(path))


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


def read_rrd(path: str | os.PathLike[str]) -> Run:
    """Read a rotframes .rrd into a Run equal, bit for bit, to the one recorded.

    The whole file's float64 columns are assembled in memory (N rows); for bounded memory
    use :func:`iter_rrd_windows`.  Raises :class:`FileFormatError` (one line, naming the
    file) for a missing, foreign, truncated, unfinished or other-schema file.
    """
    path = os.fspath(path)
    store = _open_store(path)
    header = _header_from(path, store)
    if not header.complete:
        raise _fail(path, "unfinished recording (no end marker; the recorder was interrupted)")
    n = header.rows
    entities = {e: _Entity(w, np.empty((n, w)), np.zeros(n, np.uint8))
                for e, w in header.widths().items()}
    try:
        for chunk in store.stream().filter(content=_DATA_CONTENT, is_static=False):
            entity = chunk.entity_path.strip("/")
            ent = entities.get(entity)
            if ent is None:
                continue
            steps, values = _values(path, entity, chunk.to_record_batch(), ent.width)
            if steps.size == 0:
                continue
            lo, hi = int(steps[0]), int(steps[-1])
            if lo < 0 or hi >= n or steps.min() < 0 or steps.max() >= n:
                raise _fail(path, f"{entity}: step outside 0..{n - 1}")
            if hi - lo + 1 == steps.size and (np.diff(steps) == 1).all():
                ent.data[lo:hi + 1] = values
                ent.count[lo:hi + 1] += 1
            else:
                ent.data[steps] = values
                np.add.at(ent.count, steps, 1)
    except (RuntimeError, ValueError) as exc:
        raise _fail(path, f"corrupt .rrd file: {str(exc).splitlines()[0]}") from None
    for entity, ent in entities.items():
        if not (ent.count == 1).all():
            missing = int((ent.count == 0).sum())
            if missing:
                first = int(np.flatnonzero(ent.count == 0)[0])
                raise _fail(path, f"{entity}: {missing} of {n} samples missing "
                                  f"(first at step {first})")
            first = int(np.flatnonzero(ent.count > 1)[0])
            raise _fail(path, f"{entity}: step {first} logged more than once")
    return _run_from(header, {e: ent.data for e, ent in entities.items()})


def iter_rrd_windows(path: str | os.PathLike[str], size: int) -> Iterator[Run]:
    """Consecutive Runs of ``size`` samples (the last one shorter) covering the recording,
    for bounded-memory checks of logs larger than RAM.

    Chunks are streamed lazily in file order; a window is yielded as soon as every float64
    entity has delivered its samples.  Memory is bounded by ``size`` plus the spread of the
    entities in the file: rotframes writes every entity's block k before any block k+1, so
    at most one block (``BLOCK_ROWS`` rows) per entity is held back.  (The footer's chunk
    manifest is read in full; it is small, one row per chunk.)
    """
    if size < 1:
        raise ValueError(f"window size must be >= 1, got {size}")
    path = os.fspath(path)
    store = _open_store(path)
    header = _header_from(path, store)
    if not header.complete:
        raise _fail(path, "unfinished recording (no end marker; the recorder was interrupted)")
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

    def windows(limit: int) -> Iterator[Run]:
        nonlocal start
        while start < n and (limit - start >= size or limit == n):
            stop = min(start + size, n)
            arrays = {e: take(e, stop) for e in widths}
            run = _run_from(header, arrays)
            start = stop
            yield run

    try:
        for chunk in store.stream().filter(content=_DATA_CONTENT, is_static=False):
            entity = chunk.entity_path.strip("/")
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
            yield from windows(min(done.values()))
    except (RuntimeError, ValueError) as exc:
        raise _fail(path, f"corrupt .rrd file: {str(exc).splitlines()[0]}") from None
    if min(done.values()) < n:
        entity = min(done, key=done.__getitem__)
        raise _fail(path, f"{entity}: samples missing from step {done[entity]}")
    yield from windows(n)
