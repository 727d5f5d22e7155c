"""Helpers of the format tests: look inside written files with the libraries' own readers."""

from __future__ import annotations

from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
from rerun.chunk import RrdReader

from rotframes.recorders import write_rrd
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


_SCALE_ROWS = ("TransformAxes3D:", "Arrows3D:labels", "Points3D:radii")


def rrd_chunks(path: Path, entity: str) -> list:
    """Temporal record batches of one entity (not the rows of the running display scale)."""
    out = []
    for c in RrdReader(path).store().stream():
        if c.entity_path == "/" + entity and not c.is_static:
            rb = c.to_record_batch()
            if not any(n.startswith(_SCALE_ROWS) for n in rb.schema.names):
                out.append(rb)
    return out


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


