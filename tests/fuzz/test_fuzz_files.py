"""Damaged files in both formats: every load ends in exact values, one clean error, or a
"recovered k of N" warning with a bit-exact prefix, never anything else.

Property-based (hypothesis): byte flips anywhere, truncations, record reorderings and
metadata rewrites of small real files.  Each load runs in a forked, time- and
memory-limited child (:mod:`tests.fuzz.sandbox`), so an abort, a hang or a runaway
allocation is reported as the defect it is instead of taking the test run down.
"""

from __future__ import annotations

import re
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import rotframes
from rotframes.run import Run

from .sandbox import Outcome, sandboxed

FUZZ = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture,
                                       HealthCheck.too_slow])
RECOVERED = re.compile(r"recovered (\d+) of (\d+) steps")


def _load_digest(path: Path) -> Run:
    return rotframes.load(path)


def _judge(out: Outcome, run: Run, what: str) -> str:
    """Assert ``out`` is one of the three allowed endings; return which."""
    assert out.kind in ("value", "error"), f"{what}: {out.kind}: {out.value} {out.detail}"
    if out.kind == "error":
        msg = str(out.value)
        assert msg and "\n" not in msg, f"{what}: error is not one line: {msg!r}"
        assert msg.isprintable(), f"{what}: error carries raw bytes: {msg!r}"
        assert "Traceback" not in msg
        return "error"
    loaded = out.value
    recovered = [m for w in out.warnings for m in [RECOVERED.search(w)] if m]
    if recovered:
        k, n = int(recovered[-1].group(1)), int(recovered[-1].group(2))
        assert n == run.n, f"{what}: recovered {k} of {n}, but the run has {run.n} steps"
        assert loaded.n == k <= run.n, f"{what}: says {k} steps, loaded {loaded.n}"
        assert loaded == run[:k], f"{what}: the recovered prefix is not bit-exact"
        return "recovered"
    assert loaded == run, f"{what}: loaded a run that differs from the recorded one " \
                          f"(n={loaded.n} of {run.n}, meta equal: {loaded.meta == run.meta})"
    return "exact"


def _records_mcap(data: bytes) -> list[tuple[int, int, int]]:
    """(opcode, start, end) of every record after the magic, up to the footer."""
    out, pos = [], 8
    while pos + 9 <= len(data) - 8:
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        end = pos + 9 + length
        if end > len(data):
            break
        out.append((op, pos, end))
        pos = end
    return out


def _records_rrd(data: bytes) -> list[tuple[int, int, int]]:
    """(kind, start, end) of every message of an .rrd stream after its 12-byte header."""
    out, pos = [], 12
    while pos + 16 <= len(data):
        kind, length = struct.unpack_from("<QQ", data, pos)
        end = pos + 16 + length
        if end > len(data):
            break
        out.append((kind, pos, end))
        pos = end
    return out


#: the .rrd sweeps decode each damaged file first in a child process (~1 s a read): long
KINDS = ["mcap", pytest.param("rrd", marks=pytest.mark.slow)]


@pytest.fixture(scope="module")
def files(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Run, Path]]:
    """A small run (2 .rrd blocks, ~10 MCAP chunks) in both formats."""
    from rotframes.recorders import write_mcap, write_rrd

    run = rotframes.simulate("turntable-spiral", steps=300)
    folder = tmp_path_factory.mktemp("fuzz")
    mcap, rrd = folder / "run.mcap", folder / "run.rrd"
    write_mcap(run, mcap, chunk_size=4096)
    mp = pytest.MonkeyPatch()
    import rotframes.formats.rrd.writer as rec_rrd
    for module in (rec_rrd, *_schema_rrd()):
        if hasattr(module, "BLOCK_ROWS"):
            mp.setattr(module, "BLOCK_ROWS", 128)
    try:
        write_rrd(run, rrd)
    finally:
        mp.undo()
    return {"mcap": (run, mcap), "rrd": (run, rrd)}


def _schema_rrd() -> tuple:
    try:
        import rotframes.formats.rrd.layout as s
    except ImportError:
        return ()
    return (s,)


def _write(tmp_path: Path, name: str, data: bytes) -> Path:
    path = tmp_path / name
    path.write_bytes(data)
    return path


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(pos=st.floats(0, 1, exclude_max=True), bit=st.integers(0, 7))
def test_a_flipped_bit_anywhere(files, tmp_path, kind, pos, bit) -> None:
    run, path = files[kind]
    data = bytearray(path.read_bytes())
    i = int(pos * len(data))
    data[i] ^= 1 << bit
    bad = _write(tmp_path, f"flip.{kind}", bytes(data))
    _judge(sandboxed(lambda: _load_digest(bad)), run, f"{kind} bit {bit} of byte {i}")


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(frac=st.floats(0, 1, exclude_max=True))
def test_a_truncation_anywhere(files, tmp_path, kind, frac) -> None:
    run, path = files[kind]
    data = path.read_bytes()
    cut = int(frac * len(data))
    for name in (f"cut.{kind}", f"cut.{kind}.part"):
        bad = _write(tmp_path, name, data[:cut])
        how = _judge(sandboxed(lambda bad=bad: _load_digest(bad)), run,
                     f"{name} cut at {cut} of {len(data)}")
        assert how != "exact", f"{name}: a file cut at byte {cut} loaded as the whole run"


@pytest.mark.parametrize("kind", KINDS)
@FUZZ
@given(a=st.floats(0, 1, exclude_max=True), b=st.floats(0, 1, exclude_max=True))
def test_two_records_swapped(files, tmp_path, kind, a, b) -> None:
    run, path = files[kind]
    data = path.read_bytes()
    recs = (_records_mcap if kind == "mcap" else _records_rrd)(data)
    i, j = sorted((int(a * len(recs)), int(b * len(recs))))
    if i == j or data[recs[i][1]:recs[i][2]] == data[recs[j][1]:recs[j][2]]:
        return
    (_, si, ei), (_, sj, ej) = recs[i], recs[j]
    swapped = data[:si] + data[sj:ej] + data[ei:sj] + data[si:ei] + data[ej:]
    bad = _write(tmp_path, f"swap.{kind}", swapped)
    # a reader may put reordered data back in order (each .rrd chunk carries its own
    # time column; MCAP state messages their step): exact values are fine, others are not
    _judge(sandboxed(lambda: _load_digest(bad)), run, f"{kind} records {i} <-> {j}")


_META_REWRITES = {
    "mass changed": lambda m: {**m, "meta": m["meta"].replace('"mass": ', '"mass": 1', 1)},
    "meta emptied": lambda m: {**m, "meta": "{}"},
    "steps lies (huge)": lambda m: {**m, "steps": str(10**12)},
    "steps lies (fewer)": lambda m: {**m, "steps": "10"},
    "steps not a number": lambda m: {**m, "steps": "many"},
    "vectors not a list": lambda m: {**m, "vectors": '{"r": 1}'},
    "scalars not a list": lambda m: {**m, "scalars": "7"},
    "meta broken JSON": lambda m: {**m, "meta": m["meta"][:-3]},
    "meta a list": lambda m: {**m, "meta": "[1, 2]"},
    "params wrong type": lambda m: {**m, "meta": _json_set(m["meta"], "params", 5)},
    "mass a string": lambda m: {**m, "meta": _json_set(m["meta"], "mass", "heavy")},
    "record renamed": None,
}


def _json_set(text: str, key: str, value: object) -> str:
    import json

    d = json.loads(text)
    d[key] = value
    return json.dumps(d)


def _rewrite_mcap_metadata(src: Path, dst: Path, change) -> None:
    """Copy every record with the mcap library's own reader and writer, the ``rotframes``
    Metadata record changed (or renamed when ``change`` is None)."""
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer

    with open(src, "rb") as f, open(dst, "wb") as g:
        reader = make_reader(f)
        w = Writer(g, compression=CompressionType.LZ4, chunk_size=4096)
        w.start(profile="", library="fuzz")
        summary = reader.get_summary()
        assert summary is not None
        sid = {s.id: w.register_schema(s.name, s.encoding, s.data)
               for s in summary.schemas.values()}
        cid = {c.id: w.register_channel(c.topic, c.message_encoding, sid[c.schema_id],
                                        dict(c.metadata))
               for c in summary.channels.values()}
        for md in reader.iter_metadata():
            if md.name == "rotframes":
                if change is None:
                    w.add_metadata("rotframez", dict(md.metadata))
                    continue
                w.add_metadata(md.name, change(dict(md.metadata)))
            else:
                w.add_metadata(md.name, dict(md.metadata))
        for _s, ch, msg in reader.iter_messages(log_time_order=False):
            w.add_message(cid[ch.id], msg.log_time, msg.data, msg.publish_time, msg.sequence)
        w.finish()


@pytest.mark.parametrize("name", sorted(_META_REWRITES))
def test_metadata_rewritten_by_another_writer(files, tmp_path, name) -> None:
    run, path = files["mcap"]
    bad = tmp_path / "meta.mcap"
    _rewrite_mcap_metadata(path, bad, _META_REWRITES[name])
    _judge(sandboxed(lambda: _load_digest(bad)), run, f"metadata {name}")
    # the streamed check reads the same file: the same three endings, never a traceback
    out = sandboxed(lambda: rotframes.check(bad).ok)
    assert out.kind in ("value", "error"), f"check, metadata {name}: {out.value} {out.detail}"


@pytest.mark.parametrize("kind", KINDS)
def test_every_flip_in_the_metadata_is_caught(files, tmp_path, kind) -> None:
    """Each byte of the stored metadata, flipped: the load fails or is exact (a flip in
    the metadata's framing may leave the values intact), never different values."""
    run, path = files[kind]
    data = path.read_bytes()
    if kind == "mcap":  # the Metadata record is plain text
        spot = data.index(b'"mass"')
        where = range(spot - 8, spot + 24)
    else:  # the recording properties message (its payload is compressed)
        _k, start, end = next(r for r in _records_rrd(data) if b"/__properties" in
                              data[r[1]:r[2]])
        where = range(start + 16, end, max(1, (end - start) // 48))
    assert len(where) > 20
    for i in where:
        bad_bytes = bytearray(data)
        bad_bytes[i] ^= 0x01
        bad = _write(tmp_path, f"mflip.{kind}", bytes(bad_bytes))
        _judge(sandboxed(lambda bad=bad: _load_digest(bad)), run, f"{kind} byte {i}")


@pytest.mark.parametrize("content", [b"", b"\x89MCAP0\r\n", b"\x89MCAP0\r\n" + b"\xff" * 64,
                                     b"RRF2" + b"\x00" * 60, b"hello world\n" * 10,
                                     bytes(range(256)) * 4])
@pytest.mark.parametrize("ext", [".mcap", ".rrd", ".mcap.part", ".rrd.part"])
def test_garbage_is_one_clean_line(tmp_path, content, ext) -> None:
    bad = _write(tmp_path, "garbage" + ext, content)
    out = sandboxed(lambda: _load_digest(bad))
    assert out.kind == "error", f"{ext} {content[:12]!r}: {out.kind} {out.value} {out.detail}"
    assert "\n" not in out.value and out.value.isprintable()


def _xxh32(data: bytes, seed: int = 0) -> int:
    """xxHash32 (for the few bytes of an lz4 frame descriptor's header checksum)."""
    p1, p2, p3, p4, p5 = 2654435761, 2246822519, 3266489917, 668265263, 374761393
    m = 0xFFFFFFFF

    def rotl(x: int, r: int) -> int:
        return ((x << r) | (x >> (32 - r))) & m

    n, i = len(data), 0
    if n >= 16:
        v = [(seed + p1 + p2) & m, (seed + p2) & m, seed & m, (seed - p1) & m]
        while i + 16 <= n:
            for k in range(4):
                (lane,) = struct.unpack_from("<I", data, i + 4 * k)
                v[k] = (rotl((v[k] + lane * p2) & m, 13) * p1) & m
            i += 16
        h = (rotl(v[0], 1) + rotl(v[1], 7) + rotl(v[2], 12) + rotl(v[3], 18)) & m
    else:
        h = (seed + p5) & m
    h = (h + n) & m
    while i + 4 <= n:
        (lane,) = struct.unpack_from("<I", data, i)
        h = (rotl((h + lane * p3) & m, 17) * p4) & m
        i += 4
    while i < n:
        h = (rotl((h + data[i] * p5) & m, 11) * p1) & m
        i += 1
    h ^= h >> 15
    h = (h * p2) & m
    h ^= h >> 13
    h = (h * p3) & m
    return h ^ (h >> 16)


def test_lz4_frame_declaring_a_huge_size(files, tmp_path) -> None:
    """A chunk whose lz4 frame header declares 2^40 bytes of content: a clean error in
    bounded memory (the sandbox caps the child at 1 GiB more than the test process)."""
    import lz4.frame

    run, path = files["mcap"]
    data = path.read_bytes()
    op, start, end = next(r for r in _records_mcap(data) if r[0] == 0x06)
    body = data[start + 9:end]
    (n_comp,) = struct.unpack_from("<I", body, 28)
    pos = 28 + 4 + n_comp
    frame = bytearray(lz4.frame.compress(b"\x00" * 4096, store_size=True))
    assert frame[4] & 0x08, "the frame carries no content size"
    frame[6:14] = struct.pack("<Q", 1 << 40)
    frame[14] = (_xxh32(bytes(frame[4:14])) >> 8) & 0xFF
    new_body = body[:pos] + struct.pack("<Q", len(frame)) + bytes(frame)
    rec = bytes([op]) + struct.pack("<Q", len(new_body)) + new_body
    bad = _write(tmp_path, "bomb.mcap", data[:start] + rec + data[end:])
    # the frame really is a bomb: lz4.frame.decompress asks for its declared 2^40 bytes
    probe = sandboxed(lambda: lz4.frame.decompress(bytes(frame)) and None)
    assert probe.kind == "exception" and "MemoryError" in probe.value, probe
    out = sandboxed(lambda: _load_digest(bad))
    _judge(out, run, "lz4 bomb")
    assert out.kind == "error"


def test_bytes_are_never_printed_raw(tmp_path) -> None:
    bad = _write(tmp_path, "x.mcap", b"\x89MCAP0\r\n\x01" + struct.pack("<Q", 40)
                 + b"\x05\x00\x00\x00\xff\xfe\x00\x1b[31m" + b"\x00" * 40)
    out = sandboxed(lambda: _load_digest(bad))
    assert out.kind == "error" and out.value.isprintable(), out


def test_named_pipe_is_refused(tmp_path) -> None:
    import os

    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    out = sandboxed(lambda: _load_digest(fifo), timeout=20)
    assert out.kind == "error", out


def test_a_device_is_refused() -> None:
    out = sandboxed(lambda: _load_digest(Path("/dev/zero")), timeout=20)
    assert out.kind == "error", out


def test_the_prefix_of_a_cut_mcap_is_exact(files, tmp_path) -> None:
    """The recovered prefix of a .part cut mid-chunk is the recording's first k steps."""
    run, path = files["mcap"]
    data = path.read_bytes()
    bad = _write(tmp_path, "run.mcap.part", data[:int(len(data) * 0.6)])
    out = sandboxed(lambda: _load_digest(bad))
    assert _judge(out, run, "cut .part") == "recovered"
    assert 0 < out.value.n < run.n
    np.testing.assert_array_equal(out.value.t, run.t[:out.value.n])
