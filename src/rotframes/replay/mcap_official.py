"""Generic path: read /rotframes/state with the mcap library and the official protobuf decoder.

For files rotframes did not write (a user's own encoder, where proto3 omits zero scalars
and each vector is present or absent), or any file the fast path declines.  CRC validation
is always on: the library otherwise returns silently corrupted values after a flipped byte.
A file with a summary is read with ``make_reader``; one without (an interrupted recording)
is salvaged with ``NonSeekingReader(..., validate_crcs=True).iter_messages(
log_time_order=False)``, which yields every complete chunk before failing on the cut one.
One Python decode per message is the cost of generality (docs/performance.md).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from mcap.exceptions import EndOfFile, McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.stream_reader import CRCValidationError
from mcap_protobuf.decoder import DecoderFactory

from rotframes.errors import FileFormatError
from rotframes.schemas import NAMES, SCHEMA_VERSION
from rotframes.schemas.mcap import (
    METADATA_NAME,
    STATE_SCHEMA_NAME,
    STATE_TOPIC,
    vector_field_numbers,
)


def _messages(path: Path, f: Any) -> tuple[list[Any], dict[str, str] | None, bool, str]:
    """Decoded state messages, the rotframes Metadata, completeness, and how it ended."""
    decoded: list[Any] = []
    metadata: dict[str, str] | None = None
    try:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        if summary is None or not summary.chunk_indexes:
            raise McapError("no summary")
        for record in reader.iter_metadata():
            if record.name == METADATA_NAME:
                metadata = dict(record.metadata)
        for schema, _ch, _msg, msg in reader.iter_decoded_messages(topics=[STATE_TOPIC]):
            if schema is None or schema.name != STATE_SCHEMA_NAME:
                raise FileFormatError(f"{path}: {STATE_TOPIC} has schema "
                                      f"{schema.name if schema else None!r}, expected "
                                      f"{STATE_SCHEMA_NAME}")
            decoded.append(msg)
        return decoded, metadata, True, ""
    except CRCValidationError as exc:
        raise FileFormatError(f"{path}: {exc} (corrupt file)") from None
    except RuntimeError as exc:  # lz4 on a damaged chunk, before its CRC could be checked
        raise FileFormatError(f"{path}: {exc} (corrupt chunk)") from None
    except (McapError, EndOfFile, ValueError, KeyError, OSError, EOFError):
        pass  # no usable summary: salvage in file order below
    decoded, ended = [], ""
    f.seek(0)
    reader = NonSeekingReader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
    try:
        for record in reader.iter_metadata():
            if record.name == METADATA_NAME:
                metadata = dict(record.metadata)
    except CRCValidationError as exc:
        raise FileFormatError(f"{path}: {exc} (corrupt file)") from None
    except Exception:  # noqa: BLE001 - the salvage reports whatever ended it
        pass
    f.seek(0)
    reader = NonSeekingReader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
    try:
        for schema, _ch, _msg, msg in reader.iter_decoded_messages(
                topics=[STATE_TOPIC], log_time_order=False):
            if schema is None or schema.name != STATE_SCHEMA_NAME:
                raise FileFormatError(f"{path}: {STATE_TOPIC} schema is not "
                                      f"{STATE_SCHEMA_NAME}")
            decoded.append(msg)
        return decoded, metadata, True, ""
    except CRCValidationError as exc:
        raise FileFormatError(f"{path}: {exc} (corrupt file)") from None
    except FileFormatError:
        raise
    except Exception as exc:  # noqa: BLE001 - a cut file ends with any of several errors
        ended = f"{type(exc).__name__} after the last complete chunk"
    return decoded, metadata, False, ended


def read_official(path: Path) -> tuple[dict[str, Any], bool, int | None, str]:
    """Columns {t, R, vectors, vectors_Sp, scalars, meta} via the official decoder, whether
    the file was complete, the steps its metadata announces, and how it ended."""
    try:
        with open(path, "rb") as f:
            msgs, metadata, complete, ended = _messages(path, f)
    except (McapError, EndOfFile) as exc:
        raise FileFormatError(f"{path}: not a readable MCAP file ({exc})") from None
    if not msgs:
        raise FileFormatError(f"{path}: no {STATE_TOPIC} messages "
                              + ("(not a rotframes log)" if complete else f"recovered ({ended})"))
    meta: dict[str, Any] = {}
    scalars_names: list[str] = []
    if metadata is not None:
        if metadata.get("schema_version") != str(SCHEMA_VERSION):
            raise FileFormatError(f"{path}: unknown schema version "
                                  f"{metadata.get('schema_version')} (this rotframes reads "
                                  f"{SCHEMA_VERSION})")
        meta = json.loads(metadata.get("meta", "{}"))
        scalars_names = json.loads(metadata.get("scalars", "[]"))
    versions = {m.schema_version for m in msgs}
    if versions != {SCHEMA_VERSION}:
        raise FileFormatError(f"{path}: unknown schema version(s) {sorted(versions)} in "
                              f"{STATE_TOPIC} (this rotframes reads {SCHEMA_VERSION})")
    numbers = vector_field_numbers()
    first = msgs[0]
    names = [n for n in NAMES if len(getattr(first.S, n)) == 3]
    names_Sp = [n for n in names if len(getattr(first.Sp, n)) == 3]
    cols: dict[str, Any] = {
        "t": np.array([m.t for m in msgs], dtype=np.float64),
        "R": np.array([list(m.R) for m in msgs], dtype=np.float64).reshape(-1, 3, 3),
        "vectors": {}, "vectors_Sp": {}, "scalars": {}, "meta": meta}
    for basis, group in (("S", names), ("Sp", names_Sp)):
        key = "vectors" if basis == "S" else "vectors_Sp"
        for name in group:
            rows = [list(getattr(getattr(m, basis), name)) for m in msgs]
            if any(len(r) != 3 for r in rows):
                i = next(i for i, r in enumerate(rows) if len(r) != 3)
                raise FileFormatError(f"{path}: {name} ({basis} components, field "
                                      f"{numbers[name]}) has {len(rows[i])} entries at "
                                      f"step {msgs[i].step}, expected 3")
            cols[key][name] = np.array(rows, dtype=np.float64)
    sc = [list(m.scalars) for m in msgs]
    k = len(scalars_names)
    if any(len(r) != k for r in sc):
        raise FileFormatError(f"{path}: scalars has {len(sc[0])} entries, Metadata names {k}")
    arr = np.array(sc, dtype=np.float64).reshape(len(msgs), k)
    cols["scalars"] = {name: arr[:, i].copy() for i, name in enumerate(scalars_names)}
    expected = int(metadata["steps"]) if metadata and "steps" in metadata else None
    return cols, complete, expected, ended


__all__ = ["read_official"]
