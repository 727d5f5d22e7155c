"""Generic path: read /rotframes/state with the mcap library and the official protobuf decoder.

For files rotframes did not write, or any file the fast path declines: every record is
validated first (:func:`~rotframes.formats.mcap.scan.validate_file`, bounded decompression,
all CRCs), then ``StreamReader(..., validate_crcs=True)`` decodes in file order.  ``step``
must run 0, 1, 2, ...; one Python decode per message is the cost (docs/performance.md).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
from google.protobuf.message import DecodeError
from mcap.exceptions import EndOfFile, McapError
from mcap.records import Channel, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from rotframes.errors import FileFormatError
from rotframes.formats.mcap.layout import (
    METADATA_NAME,
    STATE_SCHEMA_NAME,
    STATE_TOPIC,
    vector_field_numbers,
)
from rotframes.formats.mcap.scan import METADATA_KEYS, validate_file
from rotframes.schemas import NAMES, SCHEMA_VERSION
from rotframes.schemas.integrity import metadata_problem


def _fail(path: Path, problem: str) -> FileFormatError:
    return FileFormatError(f"{path}: {problem}")


def _messages(path: Path, f: Any, complete: bool
              ) -> tuple[list[Any], list[int], dict[str, str] | None, bool]:
    """The decoded state messages and their log times in file order.

    The ``rotframes`` Metadata, and whether a state channel exists. A cut file's reading ends at
    the cut.
    """
    decoded: list[Any] = []
    log_times: list[int] = []
    metadata: dict[str, str] | None = None
    schemas: dict[int, Schema] = {}
    state_channels: dict[int, Any] = {}
    factory = DecoderFactory()
    reader = StreamReader(f, validate_crcs=True)
    try:
        for record in reader.records:
            if isinstance(record, Message):
                decode = state_channels.get(record.channel_id)
                if decode is not None:
                    try:
                        decoded.append(decode(record.data))
                    except DecodeError:
                        raise _fail(path, f"{STATE_TOPIC} message {len(decoded)} cannot be "
                                          "decoded (corrupt message)") from None
                    log_times.append(record.log_time)
            elif isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel) and record.topic == STATE_TOPIC:
                schema = schemas.get(record.schema_id)
                if schema is None or schema.name != STATE_SCHEMA_NAME:
                    raise _fail(path, f"{STATE_TOPIC} has schema "
                                      f"{schema.name[:60] if schema else None!r}, expected "
                                      f"{STATE_SCHEMA_NAME}")
                decoder = factory.decoder_for(record.message_encoding, schema)
                if decoder is None:
                    raise _fail(path, f"{STATE_TOPIC} is not protobuf-encoded")
                state_channels[record.id] = decoder
            elif isinstance(record, Metadata) and record.name == METADATA_NAME:
                if metadata is not None and dict(record.metadata) != metadata:
                    raise _fail(path, f"two different '{METADATA_NAME}' Metadata records")
                metadata = dict(record.metadata)
    except (EndOfFile, McapError, ValueError, UnicodeDecodeError, struct.error) as exc:
        if complete:  # the validating pass read this file whole: the library must too
            raise _fail(path, f"not a readable MCAP file ({type(exc).__name__})") from None
        # a cut file: the reading ends at the cut, after the last whole chunk
    return decoded, log_times, metadata, bool(state_channels)


def _metadata(path: Path, metadata: dict[str, str]) -> tuple[dict[str, Any], list[str], int | None]:
    """meta, scalar names and announced steps of a checked ``rotframes`` Metadata record."""
    problem = metadata_problem(metadata, METADATA_KEYS)
    if problem:
        raise _fail(path, f"Metadata '{METADATA_NAME}': {problem}")
    if metadata.get("schema_version") != str(SCHEMA_VERSION):
        raise _fail(path, f"unknown schema version {metadata.get('schema_version', '?')[:20]} "
                          f"(this rotframes reads {SCHEMA_VERSION})")
    try:
        meta = json.loads(metadata.get("meta", "{}"))
        scalars = json.loads(metadata.get("scalars", "[]"))
        steps = int(metadata["steps"]) if "steps" in metadata else None
    except ValueError as exc:
        raise _fail(path, f"Metadata '{METADATA_NAME}' malformed ({str(exc)[:80]})") from None
    if not isinstance(meta, dict) or not isinstance(scalars, list) or not all(
            isinstance(s, str) for s in scalars) or (steps is not None and steps < 0):
        raise _fail(path, f"Metadata '{METADATA_NAME}' malformed (meta, scalars or steps)")
    return meta, scalars, steps


def _check_steps(path: Path, msgs: list[Any], log_times: list[int]) -> None:
    """``step`` is 0, 1, 2, ... in file order and log times do not decrease."""
    steps = np.array([m.step for m in msgs], dtype=np.uint64)
    expected = np.arange(len(msgs), dtype=np.uint64)
    if (steps != expected).any():
        i = int(np.flatnonzero(steps != expected)[0])
        s = int(steps[i])
        if s < i:
            why = f"step {s} logged more than once" if s in steps[:i] else f"step {s} out of order"
        else:
            why = f"step {i} missing (the next message is step {s})"
        raise _fail(path, f"{STATE_TOPIC}: {why} (message {i})")
    t_ns = np.array(log_times, dtype=np.uint64)
    back = np.flatnonzero(t_ns[1:] < t_ns[:-1])
    if back.size:
        raise _fail(path, f"{STATE_TOPIC}: log_time decreases at step {int(back[0]) + 1}")


def read_official(path: Path) -> tuple[dict[str, Any], dict[str, Any]]:
    """Columns {t, R, vectors, vectors_Sp, scalars, meta} and info, via the official decoder.

    The info is that of :func:`~rotframes.formats.mcap.reader.read_mcap`: ``complete`` (the file
    has its summary and holds every step its metadata announces), ``steps``,
    ``expected_steps``, ``decoder`` ("protobuf"), ``why`` (how a cut file ends).

    Parameters
    ----------
    path : Path
        An MCAP log with a ``/rotframes/state`` channel.

    Returns
    -------
    columns : dict
        ``t`` (N,) float64, ``R`` (N, 3, 3) float64, ``vectors`` and ``vectors_Sp`` (name ->
        (N, 3) float64), ``scalars`` (name -> (N,) float64), ``meta``.
    info : dict
        As above.

    Raises
    ------
    FileFormatError
        One line naming the file.
    """
    try:
        with open(path, "rb") as f:
            state = validate_file(path, f)
            f.seek(0)
            msgs, log_times, metadata, has_state = _messages(path, f, state.complete)
    except OSError as exc:
        raise _fail(path, f"cannot read ({exc.strerror})") from None
    if has_state and metadata is None:
        raise _fail(path, f"{STATE_TOPIC} without a '{METADATA_NAME}' Metadata record "
                          "(missing or corrupt)")
    if not msgs:
        raise _fail(path, f"no {STATE_TOPIC} messages " + (
            "(not a rotframes log)" if state.complete and not has_state
            else f"recovered ({state.ended or 'no state messages'})"))
    assert metadata is not None
    meta, scalars_names, expected = _metadata(path, metadata)
    _check_steps(path, msgs, log_times)
    n = len(msgs)
    if expected is not None and n > expected:
        raise _fail(path, f"{n} state messages, the metadata announces {expected} steps")
    if state.complete and expected is not None and n < expected:
        raise _fail(path, f"{STATE_TOPIC}: {n} of {expected} steps (steps {n}.."
                          f"{expected - 1} missing from a complete file)")
    versions = {m.schema_version for m in msgs}
    if versions != {SCHEMA_VERSION}:
        raise _fail(path, f"unknown schema version(s) {sorted(versions)[:3]} in "
                          f"{STATE_TOPIC} (this rotframes reads {SCHEMA_VERSION})")
    cols = _columns(path, msgs, scalars_names)
    cols["meta"] = meta
    info = {"complete": state.complete, "steps": n, "expected_steps": expected,
            "decoder": "protobuf", "why": state.ended}
    return cols, info


def _columns(path: Path, msgs: list[Any], scalars_names: list[str]) -> dict[str, Any]:
    numbers = vector_field_numbers()
    first = msgs[0]
    names = [n for n in NAMES if len(getattr(first.S, n)) == 3]
    names_Sp = [n for n in names if len(getattr(first.Sp, n)) == 3]
    bad = next((i for i, m in enumerate(msgs) if len(m.R) != 9), None)
    if bad is not None:
        raise _fail(path, f"R has {len(msgs[bad].R)} entries at step {bad}, expected 9")
    cols: dict[str, Any] = {
        "t": np.array([m.t for m in msgs], dtype=np.float64),
        "R": np.array([list(m.R) for m in msgs], dtype=np.float64).reshape(-1, 3, 3),
        "vectors": {}, "vectors_Sp": {}, "scalars": {}}
    for basis, group in (("S", names), ("Sp", names_Sp)):
        key = "vectors" if basis == "S" else "vectors_Sp"
        for name in group:
            rows = [list(getattr(getattr(m, basis), name)) for m in msgs]
            if any(len(r) != 3 for r in rows):
                i = next(i for i, r in enumerate(rows) if len(r) != 3)
                raise _fail(path, f"{name} ({basis} components, field {numbers[name]}) has "
                                  f"{len(rows[i])} entries at step {i}, expected 3")
            cols[key][name] = np.array(rows, dtype=np.float64)
    sc = [list(m.scalars) for m in msgs]
    k = len(scalars_names)
    bad = next((i for i, r in enumerate(sc) if len(r) != k), None)
    if bad is not None:
        raise _fail(path, f"scalars has {len(sc[bad])} entries at step {bad}, the Metadata "
                          f"names {k}")
    arr = np.array(sc, dtype=np.float64).reshape(len(msgs), k)
    cols["scalars"] = {name: arr[:, i].copy() for i, name in enumerate(scalars_names)}
    return cols


__all__ = ["read_official"]
