"""Helpers of the format tests: look inside written files with the libraries' own readers."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from rerun.chunk import RrdReader

from rotframes.recorders.rrd import write_rrd
from rotframes.run import Run


# -- .mcap -----------------------------------------------------------------------------------
def mcap_messages(path: Path, topic: str) -> list:
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        return list(reader.iter_decoded_messages(topics=[topic]))


# -- damage --------------------------------------------------------------------------------
def mcap_chunk_offsets(path: Path) -> list[int]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return [ci.chunk_start_offset for ci in summary.chunk_indexes]


# -- .rrd ------------------------------------------------------------------------------------
def write_rrd_file(run: Run, tmp_path: Path, name: str = "run.rrd") -> Path:
    path = tmp_path / name
    write_rrd(run, path)
    return path


def rrd_chunks(path: Path, entity: str) -> list:
    """Temporal record batches of one entity."""
    return [c.to_record_batch() for c in RrdReader(path).store().stream()
            if c.entity_path == "/" + entity and not c.is_static]


def rrd_data_offsets(path: Path) -> list[tuple[int, int]]:
    """(start, end) byte ranges of the ArrowMsg payloads of a float64 data chunk."""
    import struct

    data = path.read_bytes()
    out, pos = [], 12
    while pos + 16 <= len(data):
        kind, length = struct.unpack_from("<QQ", data, pos)
        if kind == 0:
            break
        if kind == 2 and b"world/vectors/velocities" in data[pos + 16:pos + 16 + length]:
            out.append((pos + 16, pos + 16 + length))
        pos += 16 + length
    return out


