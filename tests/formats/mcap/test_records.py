"""The one MCAP walk's bounds, on files crafted from independent writers (mcap_ros2).

Each file is written by ``mcap_ros2.writer`` and then altered record by record by the small
parser below (not rotframes'): a chunk whose lz4 frame holds more than the chunk declares, a
zstd frame whose header declares 16 GiB, a chunk declaring a ratio no codec reaches, a
Statistics record claiming 10^15 messages, 20 000 channels in one chunk, a file cut short.
The hostile reads run in a forked child capped at 1 GiB more address space
(:mod:`tests.fuzz.sandbox`), so an unbounded allocation fails the test instead of the machine.
"""

from __future__ import annotations

import struct
import warnings
import zlib
from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.errors import FileFormatError, RecoveredWarning
from rotframes.formats.mcap.decoding import by_channel, message_counts
from rotframes.formats.read import read_foreign
from tests.formats import writers as wr
from tests.formats.conftest import make_motion
from tests.fuzz.sandbox import sandboxed

MAGIC = b"\x89MCAP0\r\n"
ODOM = "nav_msgs/msg/Odometry"
OP_CHUNK, OP_STATISTICS, OP_FOOTER = 0x06, 0x0B, 0x02


def _records(data: bytes) -> list[tuple[int, int, int]]:
    """(opcode, offset, body length) of every top-level record, magic to magic."""
    assert data[:8] == MAGIC
    out, pos = [], 8
    while pos < len(data) - 8:
        op, ln = struct.unpack_from("<BQ", data, pos)
        out.append((op, pos, ln))
        pos += 9 + ln
    return out


def _odometry_mcap(tmp_path: Path, compression: str = "lz4", n: int = 300) -> Path:
    m = make_motion(n)
    return wr.write_ros2_mcap(tmp_path / f"odom-{compression}.mcap", {
        "/odom": (ODOM, wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear, m.angular))},
        compression=compression, chunk_size=8_000)


def _replace_chunk_data(data: bytes, data_new: bytes, size: int | None = None) -> bytes:
    """The file with its first chunk's compressed records replaced (and its size field)."""
    op, off, ln = next(r for r in _records(data) if r[0] == OP_CHUNK)
    body = data[off + 9:off + 9 + ln]
    start, end, usize, _crc = struct.unpack_from("<QQQI", body, 0)
    (clen,) = struct.unpack_from("<I", body, 28)
    head = struct.pack("<QQQI", start, end, usize if size is None else size, 0) + \
        body[28:32 + clen]
    new = head + struct.pack("<Q", len(data_new)) + data_new
    return data[:off] + struct.pack("<BQ", OP_CHUNK, len(new)) + new + data[off + 9 + ln:]


def _first_chunk(data: bytes) -> tuple[str, int, bytes]:
    """(compression, declared uncompressed size, compressed records) of the first chunk."""
    _op, off, _ln = next(r for r in _records(data) if r[0] == OP_CHUNK)
    body = data[off + 9:]
    (usize,) = struct.unpack_from("<Q", body, 16)
    (clen,) = struct.unpack_from("<I", body, 28)
    comp = body[32:32 + clen].decode()
    (rlen,) = struct.unpack_from("<Q", body, 32 + clen)
    return comp, usize, body[40 + clen:40 + clen + rlen]


def _read_in_sandbox(path: Path):  # noqa: ANN202 - an Outcome
    return sandboxed(lambda: len(read_foreign(path).poses[0].t_ns))


def test_lz4_frame_longer_than_its_chunk_is_refused_in_bounded_memory(tmp_path: Path) -> None:
    """An lz4 frame of 2 GiB of zeros (8 MB) under a chunk declaring a few KB: one error
    line, decompressed no further than the declared size (an unbounded decompression
    exceeds the child's 1 GiB cap)."""
    import lz4.frame

    data = _odometry_mcap(tmp_path).read_bytes()
    comp = lz4.frame.LZ4FrameCompressor()
    zeros = bytes(1 << 20)
    bomb = comp.begin() + b"".join(comp.compress(zeros) for _ in range(2048)) + comp.flush()
    bad = tmp_path / "lz4-bomb.mcap"
    bad.write_bytes(_replace_chunk_data(data, bomb))
    out = _read_in_sandbox(bad)
    assert out.kind == "error", out
    assert str(bad) in out.value and "lz4 data do not end at the declared size" in out.value


def test_zstd_frame_content_size_is_never_trusted(tmp_path: Path) -> None:
    """A zstd frame whose header declares 16 GiB of content (the chunk declares its real
    size): refused before anything is allocated, whatever zstd would reserve for it."""
    import zstandard

    data = _odometry_mcap(tmp_path, "zstd").read_bytes()
    compression, usize, frame = _first_chunk(data)
    assert compression == "zstd"
    raw = zstandard.ZstdDecompressor().decompress(frame)
    assert len(raw) == usize
    small = zstandard.ZstdCompressor(write_content_size=False, write_checksum=False).compress(raw)
    fhd = small[4]
    assert fhd >> 6 == 0 and not fhd & 0x20  # no content size, a window descriptor
    # the same frame with an 8-byte Frame_Content_Size of 16 GiB after the window descriptor
    lying = small[:4] + bytes([fhd | 0xC0]) + small[5:6] + struct.pack("<Q", 16 << 30) + \
        small[6:]
    assert zstandard.frame_content_size(lying) == 16 << 30
    bad = tmp_path / "zstd-lies.mcap"
    bad.write_bytes(_replace_chunk_data(data, lying))
    out = _read_in_sandbox(bad)
    assert out.kind == "error", out
    assert f"zstd frame declares {16 << 30} bytes, the chunk {usize}" in out.value


def test_zstd_frame_without_size_is_read_no_further_than_the_chunk(tmp_path: Path) -> None:
    """A zstd frame of 2 GiB of zeros with no content size under a chunk declaring the
    original few KB: an error, read as a stream to at most the declared size."""
    import zstandard

    data = _odometry_mcap(tmp_path, "zstd").read_bytes()
    c = zstandard.ZstdCompressor(level=1, write_content_size=False).compressobj()
    zeros = bytes(1 << 24)
    bomb = b"".join(c.compress(zeros) for _ in range(128)) + c.flush()
    bad = tmp_path / "zstd-bomb.mcap"
    bad.write_bytes(_replace_chunk_data(data, bomb))
    out = _read_in_sandbox(bad)
    assert out.kind == "error", out
    assert "zstd data do not end at the declared size" in out.value


@pytest.mark.parametrize("compression", ["lz4", "zstd"])
def test_a_ratio_no_codec_reaches_is_refused_before_allocating(tmp_path: Path,
                                                             compression: str) -> None:
    """A chunk declaring 1 GiB from its few KB of compressed records."""
    data = _odometry_mcap(tmp_path, compression).read_bytes()
    _c, _size, frame = _first_chunk(data)
    bad = tmp_path / f"ratio-{compression}.mcap"
    bad.write_bytes(_replace_chunk_data(data, frame, size=1 << 30))
    out = _read_in_sandbox(bad)
    assert out.kind == "error", out
    assert f"declares {1 << 30} uncompressed bytes from {len(frame)} compressed" in out.value


def _with_lying_statistics(data: bytes, count: int) -> bytes:
    """The file with every channel_message_counts entry of its Statistics set to ``count``,
    the summary CRC recomputed (so only the count lies)."""
    out = bytearray(data)
    footer_at = len(data) - 8 - 29
    assert data[footer_at] == OP_FOOTER
    summary_start, _offsets = struct.unpack_from("<QQ", data, footer_at + 9)
    pos = summary_start
    while pos < footer_at:
        op, ln = struct.unpack_from("<BQ", data, pos)
        if op == OP_STATISTICS:
            at = pos + 9 + 42  # the fixed fields before channel_message_counts
            (size,) = struct.unpack_from("<I", data, at)
            for k in range(size // 10):
                struct.pack_into("<Q", out, at + 4 + 10 * k + 2, count)
        pos += 9 + ln
    crc = zlib.crc32(bytes(out[summary_start:footer_at + 9 + 16]))
    struct.pack_into("<I", out, footer_at + 9 + 16, crc)
    return bytes(out)


def test_a_lying_message_count_allocates_nothing_beyond_the_file(tmp_path: Path) -> None:
    """Statistics claiming 10^15 messages on /odom: the arrays are sized by what the file
    holds, the read is whole and exact."""
    good = _odometry_mcap(tmp_path)
    honest = message_counts(str(good))
    assert list(honest.values()) == [300]
    bad = tmp_path / "lying-statistics.mcap"
    bad.write_bytes(_with_lying_statistics(good.read_bytes(), 10 ** 15))
    assert message_counts(str(bad)) == {}
    out = _read_in_sandbox(bad)
    assert out.kind == "value" and out.value == 300, out
    a, b = read_foreign(good).poses[0], read_foreign(bad).poses[0]
    assert np.array_equal(a.t_ns, b.t_ns) and np.array_equal(a.position, b.position)


def test_by_channel_is_the_per_channel_selection() -> None:
    """The stable sort gives each channel its messages in file order."""
    rng = np.random.default_rng(7)
    channel = rng.integers(0, 50, 10_000).astype(np.int64)
    got = by_channel(channel)
    want = [(int(c), np.flatnonzero(channel == c)) for c in np.unique(channel)]
    assert [c for c, _ in got] == [c for c, _ in want]
    assert all(np.array_equal(g, w) for (_, g), (_, w) in zip(got, want, strict=True))
    assert by_channel(np.zeros(0, np.int64)) == []


def test_twenty_thousand_channels_in_one_chunk(tmp_path: Path) -> None:
    """20 000 channels of an unmapped type with one message each beside /odom, all in one
    chunk: every topic is listed and /odom read whole (one pass per channel would take
    20 000 x 20 000 comparisons)."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    m = make_motion(50)
    path = tmp_path / "channels.mcap"
    with open(path, "wb") as f:
        w = Writer(f, chunk_size=1 << 26, compression=CompressionType.LZ4)
        string = w.register_msgdef("std_msgs/msg/String", "string data")
        ts = wr._typestore()
        odom = w.register_msgdef(ODOM, ts.generate_msgdef(ODOM, ros_version=2)[0])
        for k in range(20_000):
            w.write_message(f"/chatter{k}", string, {"data": "x"}, log_time=k, publish_time=k)
        for k, msg in enumerate(wr.odometry_msgs(m.t_ns, m.position, m.quat, m.linear,
                                                 m.angular)):
            t = 20_000 + k
            w.write_message("/odom", odom, msg, log_time=t, publish_time=t)
        w.finish()
    log = read_foreign(path)
    assert len(log.topics) == 20_001
    assert np.array_equal(log.poses[0].t_ns, m.t_ns)


def _cut_inside_a_chunk(data: bytes) -> int:
    """A byte inside the middle chunk record."""
    chunks = [r for r in _records(data) if r[0] == OP_CHUNK]
    _op, off, ln = chunks[len(chunks) // 2]
    return off + 9 + ln // 2


def test_a_cut_file_reads_as_its_prefix_natively_and_foreign_alike(tmp_path: Path) -> None:
    """A recording cut inside a chunk: the native reader (under its .part name) and the
    foreign reader both read the messages before the cut and warn the same way."""
    pattern = (r"incomplete recording: recovered \d+ .*\(file ends inside a record after "
               r"byte \d+\)")
    native = tmp_path / "native.mcap"
    rotframes.record(rotframes.simulate("turntable-spiral", steps=4001), native)
    data = native.read_bytes()
    cut = tmp_path / "native.mcap.part"
    cut.write_bytes(data[:_cut_inside_a_chunk(data)])
    with pytest.warns(RecoveredWarning, match=pattern):
        run = rotframes.load(cut)
    assert 0 < run.n < 4001
    foreign = _odometry_mcap(tmp_path, n=2000)
    data = foreign.read_bytes()
    fcut = tmp_path / "foreign-cut.mcap"
    fcut.write_bytes(data[:_cut_inside_a_chunk(data)])
    with pytest.warns(RecoveredWarning, match=pattern):
        poses = read_foreign(fcut).poses[0]
    whole = read_foreign(foreign).poses[0]
    k = len(poses.t_ns)
    assert 0 < k < len(whole.t_ns) and np.array_equal(poses.t_ns, whole.t_ns[:k])
    # loading it maps the prefix (the same warning reaches the caller of load)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        rotframes.load(fcut)
    assert any(issubclass(w.category, RecoveredWarning) for w in seen)


def test_a_cut_before_any_message_is_one_error(tmp_path: Path) -> None:
    data = _odometry_mcap(tmp_path).read_bytes()
    bad = tmp_path / "header-only.mcap"
    bad.write_bytes(data[:40])
    with pytest.raises(FileFormatError, match="nothing to recover"):
        read_foreign(bad)
