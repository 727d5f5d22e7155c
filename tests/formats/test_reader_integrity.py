"""Reader integrity: every damaged file ends in exact values, one clean FileFormatError line
(exit 2 at the command line), or "recovered k of N" with a bit-exact prefix -- nothing else.

Each test writes a real file, damages it, and reads it back."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.errors import FileFormatError
from rotframes.replay.load import load_file


def _cli(*args: object, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rotframes.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout)


def _one_line_exit_2(proc: subprocess.CompletedProcess[str], needle: str) -> None:
    assert proc.returncode == 2, (proc.returncode, proc.stderr[-2000:])
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stderr.count("\n") == 1, proc.stderr


# -- 6. regular files only -----------------------------------------------------------------
@pytest.mark.parametrize("ext", [".mcap", ".rrd"])
def test_named_pipe_is_refused_not_read(tmp_path: Path, ext: str) -> None:
    fifo = tmp_path / f"pipe{ext}"
    os.mkfifo(fifo)
    with pytest.raises(FileFormatError, match="is a named pipe, not a regular file"):
        load_file(fifo)
    _one_line_exit_2(_cli("check", fifo, timeout=60), "is a named pipe")


def test_device_and_directory_are_refused(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="is a device, not a regular file"):
        load_file("/dev/zero")
    folder = tmp_path / "d.mcap"
    folder.mkdir()
    with pytest.raises(FileFormatError, match="is a directory"):
        load_file(folder)
    from rotframes.formats.mcap.reader import read_mcap
    from rotframes.formats.rrd.reader import read_rrd

    with pytest.raises(FileFormatError, match="is a directory"):
        read_mcap(folder)
    with pytest.raises(FileFormatError, match="is a device"):
        read_rrd("/dev/zero")
    _one_line_exit_2(_cli("inspect", "/dev/zero"), "/dev/zero")


# -- 1. the metadata under a checksum ------------------------------------------------------
@pytest.fixture(scope="module")
def spiral() -> rotframes.Run:
    return rotframes.simulate("turntable-spiral", steps=2001)


@pytest.fixture(scope="module")
def mcap_bytes(spiral: rotframes.Run, tmp_path_factory: pytest.TempPathFactory) -> bytes:
    path = tmp_path_factory.mktemp("m") / "s.mcap"
    rotframes.record(spiral, path)
    return path.read_bytes()


def _meta_offset(data: bytes) -> int:
    """A byte of the ``meta`` JSON value inside the rotframes Metadata record."""
    at = data.index(b'"special_case"')
    assert data.count(b'"special_case"') == 1
    return at + 3


@pytest.mark.parametrize("name, where, needle", [
    ("s.mcap", "meta", "metadata checksum mismatch"),  # the first the reader meets
    ("s.mcap", "name", "data section CRC mismatch"),  # generic path: DataEnd checked too
    ("s.mcap.part", "meta", "Metadata 'rotframes': metadata checksum mismatch"),
    ("s.mcap.part", "name", "without a 'rotframes' Metadata record"),
])
def test_flipped_mcap_metadata_byte_is_an_error(mcap_bytes: bytes, tmp_path: Path, name: str,
                                                where: str, needle: str) -> None:
    data = bytearray(mcap_bytes if name == "s.mcap" else mcap_bytes[:len(mcap_bytes) * 9 // 10])
    at = (_meta_offset(data) if where == "meta"
          else data.index(b"\x09\x00\x00\x00rotframes") + 7)  # the Metadata record's name
    data[at] ^= 0x04
    path = tmp_path / name
    path.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match=needle):
        load_file(path)
    _one_line_exit_2(_cli("check", path), needle)


def test_mcap_metadata_carries_its_checksum(mcap_bytes: bytes, tmp_path: Path) -> None:
    from mcap.reader import make_reader

    from rotframes.schemas.integrity import metadata_crc32

    path = tmp_path / "s.mcap"
    path.write_bytes(mcap_bytes)
    with open(path, "rb") as f:
        (md,) = [m for m in make_reader(f).iter_metadata() if m.name == "rotframes"]
    assert md.metadata["crc32"] == metadata_crc32(md.metadata)
    assert len(md.metadata["crc32"]) == 8


def _rrd_with_property(run: rotframes.Run, path: Path, monkeypatch: pytest.MonkeyPatch,
                       damage) -> Path:  # noqa: ANN001 - entries -> entries
    import rotframes.formats.rrd.writer as rec_rrd

    real = rec_rrd.with_crc32
    monkeypatch.setattr(rec_rrd, "with_crc32", lambda entries: damage(real(entries)))
    rotframes.record(run, path)
    monkeypatch.undo()
    return path


def _mass_flipped(entries: dict) -> dict:
    out = dict(entries)
    out["meta_json"] = out["meta_json"].replace('"turntable-spiral"', '"turntable-spiraL"')
    assert out["meta_json"] != entries["meta_json"]
    return out


def test_rrd_property_under_checksum(spiral: rotframes.Run, tmp_path: Path,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    run = spiral[:300]
    flipped = _rrd_with_property(run, tmp_path / "flip.rrd", monkeypatch, _mass_flipped)
    with pytest.raises(FileFormatError, match="rotframes property: metadata checksum mismatch"):
        load_file(flipped)
    _one_line_exit_2(_cli("check", flipped), "metadata checksum mismatch")
    # a flipped byte in the name of the checksum column cannot pass for an older file
    renamed = _rrd_with_property(run, tmp_path / "renamed.rrd", monkeypatch, lambda e: {
        ("crc33" if k == "crc32" else k): v for k, v in e.items()})
    with pytest.raises(FileFormatError, match="unknown key 'crc33'"):
        load_file(renamed)
    # a file written before the checksum (same schema version) reads exactly as before
    old = _rrd_with_property(run, tmp_path / "old.rrd", monkeypatch,
                             lambda e: {k: v for k, v in e.items() if k != "crc32"})
    assert rotframes.load(old) == run
    assert rotframes.load(_rrd_with_property(run, tmp_path / "new.rrd", monkeypatch,
                                             lambda e: e)) == run


# -- 2. steps and sample count checked on the generic path ---------------------------------
def _user_file(run: rotframes.Run, path: Path, steps: list[int] | None = None,
               log_times: list[int] | None = None, announce: int | None = None,
               cut: float | None = None) -> Path:
    """A file written by another program: the official encoder, small zstd chunks, the
    rotframes Metadata record without checksum."""
    from mcap.writer import CompressionType, Writer

    from rotframes.formats.mcap.layout import file_descriptor_set, state_message_class

    cls = state_message_class()
    order = list(range(run.n)) if steps is None else steps
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=4_000)
        w.start()
        w.add_metadata("rotframes", {"schema_version": "1", "meta": "{}",
                                     "steps": str(run.n if announce is None else announce)})
        sid = w.register_schema("rotframes.KinematicState", "protobuf", file_descriptor_set())
        ch = w.register_channel("/rotframes/state", "protobuf", sid)
        for k, i in enumerate(order):
            m = cls(schema_version=1, step=i, t=run.t[i])
            m.R.extend(run.R[i].ravel())
            m.S.r.extend(run["r"][i])
            ns = int(round(run.t[i] * 1e9)) if log_times is None else log_times[k]
            w.add_message(ch, ns, m.SerializeToString(), ns)
        w.finish()
    if cut is not None:
        data = path.read_bytes()
        path.write_bytes(data[:int(len(data) * cut)])
    return path


def test_generic_path_exact_when_whole(spiral: rotframes.Run, tmp_path: Path) -> None:
    run = spiral[:400]
    loaded = load_file(_user_file(run, tmp_path / "u.mcap"))
    assert loaded.complete and np.array_equal(loaded.run.t, run.t)
    assert np.array_equal(loaded.run.R, run.R) and np.array_equal(loaded.run["r"], run["r"])


@pytest.mark.parametrize("damage, needle", [
    ({"steps": [i for i in range(400) if i != 123]}, "step 123 missing"),
    ({"steps": [*range(200), 199, *range(200, 400)]}, "step 199 logged more than once"),
    ({"steps": [*range(10), 11, 10, *range(12, 400)]}, "step 10 missing"),
    ({"log_times": list(range(400, 0, -1))}, "log_time decreases at step 1"),
    ({"announce": 500}, "400 of 500 steps"),
    ({"announce": 300}, "400 state messages, the metadata announces 300"),
    ({"cut": 0.6}, "truncated or damaged file: only"),
])
def test_generic_path_damage_is_an_error(spiral: rotframes.Run, tmp_path: Path, damage: dict,
                                         needle: str) -> None:
    path = _user_file(spiral[:400], tmp_path / "u.mcap", **damage)
    with pytest.raises(FileFormatError, match=needle):
        load_file(path)
    _one_line_exit_2(_cli("check", path), needle)


def test_generic_part_recovers_an_exact_prefix(spiral: rotframes.Run, tmp_path: Path) -> None:
    run = spiral[:400]
    path = _user_file(run, tmp_path / "u.mcap.part", cut=0.6)
    loaded = load_file(path)
    k = loaded.run.n
    assert not loaded.complete and 0 < k < 400
    assert f"recovered {k} of 400 steps" in loaded.message
    assert np.array_equal(loaded.run.t, run.t[:k]) and np.array_equal(loaded.run.R, run.R[:k])
    assert np.array_equal(loaded.run["r"], run["r"][:k])


def test_check_of_a_part_says_recovered(spiral: rotframes.Run, mcap_bytes: bytes,
                                        tmp_path: Path) -> None:
    import json

    path = tmp_path / "s.mcap.part"
    path.write_bytes(mcap_bytes[:len(mcap_bytes) * 7 // 10])
    k = load_file(path).run.n
    assert 0 < k < spiral.n
    rep = rotframes.check(path)
    assert rep.n == k and rep.recovered is not None
    assert rep.recovered["steps"] == k and rep.recovered["expected"] == spiral.n
    proc = _cli("check", path, "--json", tmp_path / "r.json")
    assert proc.returncode == 0, proc.stderr
    assert f"RECOVERED   only {k} of {spiral.n} steps were recovered" in proc.stdout
    got = json.loads((tmp_path / "r.json").read_text())["recovered"]
    assert (got["steps"], got["expected"]) == (k, spiral.n)
    # the same bytes under the complete name: exit 2, never a PASS on a prefix
    whole = tmp_path / "s.mcap"
    whole.write_bytes(path.read_bytes())
    _one_line_exit_2(_cli("check", whole), f"only {k} of {spiral.n} steps readable")
    assert rotframes.check(spiral).recovered is None


# -- 3. rerun's decoder aborting, forked workers -------------------------------------------
#: a 7 KB .rrd with one byte changed: rerun-sdk 0.41's decoder panics on it and aborts the
#: process that reads it (exit 134: "arrow-ipc ... Type <UNKNOWN 106> not supported")
PANIC_RRD = Path(__file__).parent.parent / "data" / "rerun_decoder_panic.rrd"


def test_decoder_panic_is_a_one_line_error_not_an_abort(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="rerun's reader crashed scanning it"):
        load_file(PANIC_RRD)
    for command in ("check", "inspect"):
        _one_line_exit_2(_cli(command, PANIC_RRD), "corrupt .rrd file")
    # through a pipe: the command returns (no worker left holding the pipe), exit 2
    proc = subprocess.run(["sh", "-c", f'"{sys.executable}" -m rotframes.cli check '
                           f'"{PANIC_RRD}" | cat; exit "${{PIPESTATUS:-0}}"'],
                          capture_output=True, text=True, timeout=120)
    assert "corrupt .rrd file" in proc.stderr and proc.stderr.count("\n") == 1


_KILLED_CHECK = """
import sys, rotframes
run = rotframes.simulate("turntable-spiral", steps=400_000)
print("ready", flush=True)
rotframes.check(run, jobs=2)
"""


def test_forked_workers_die_with_a_killed_parent() -> None:
    """The parent of the check workers is SIGKILLed mid-check (no finally runs): every worker
    dies with it (PR_SET_PDEATHSIG), so a reader of its stdout sees the end of the pipe."""
    import signal
    import time

    proc = subprocess.Popen([sys.executable, "-c", _KILLED_CHECK], stdout=subprocess.PIPE)
    assert proc.stdout is not None
    assert proc.stdout.readline() == b"ready\n"
    children: list[int] = []
    deadline = time.monotonic() + 60
    while len(children) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
        try:
            children = [int(c) for c in Path(f"/proc/{proc.pid}/task/{proc.pid}/children")
                        .read_text().split()]
        except OSError:
            break
    assert len(children) >= 2, "the check forked no workers"
    import select

    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    try:
        readable, _, _ = select.select([proc.stdout], [], [], 30)
        assert readable and proc.stdout.read() == b"", "a worker still holds the pipe"
        time.sleep(0.5)
        alive = [c for c in children if Path(f"/proc/{c}").exists()
                 and Path(f"/proc/{c}/stat").read_text().split()[2] != "Z"]
        assert not alive
    finally:  # never leave a worker behind, even when the test fails
        proc.stdout.close()
        for c in children:
            try:
                os.kill(c, signal.SIGKILL)
            except ProcessLookupError:
                pass


# -- 4. decompression bounded by the declared size ------------------------------------------
def _records(data: bytes) -> list[tuple[int, int, int]]:
    """(offset, opcode, length) of the top-level MCAP records up to DataEnd."""
    import struct

    out, pos = [], 8
    while pos + 9 <= len(data):
        opcode, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        out.append((pos, opcode, length))
        if opcode == 0x0F:
            break
        pos += 9 + length
    return out


def _first_state_chunk(data: bytes) -> int:
    return next(off for off, op, _ in _records(data) if op == 0x06)


def test_chunk_declaring_a_huge_size_is_refused_before_allocating(mcap_bytes: bytes,
                                                                  tmp_path: Path) -> None:
    import struct

    data = bytearray(mcap_bytes)
    at = _first_state_chunk(data) + 9 + 16  # start u64, end u64, then uncompressed size
    struct.pack_into("<Q", data, at, 1 << 40)
    path = tmp_path / "huge.mcap"
    path.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match="declares 1099511627776 uncompressed bytes"):
        load_file(path)
    from rotframes.formats.mcap.official import read_official

    with pytest.raises(FileFormatError, match="declares 1099511627776 uncompressed bytes"):
        read_official(path)  # the generic path validates before the mcap library decodes


_BOMB_CHILD = """
import sys
from rotframes.errors import FileFormatError
from rotframes.formats.mcap.official import read_official
from rotframes.replay.load import load_file
for read in (load_file, read_official):
    try:
        read(sys.argv[1])
        print("loaded")
    except FileFormatError as exc:
        print(str(exc).split(": ", 1)[1])
# this process's own peak (ru_maxrss would count the forking parent's pages)
print(next(int(line.split()[1]) // 1024 for line in open("/proc/self/status")
           if line.startswith("VmHWM:")))
"""


def test_lz4_bomb_is_decompressed_no_further_than_declared(mcap_bytes: bytes,
                                                           tmp_path: Path) -> None:
    """A chunk whose lz4 frame holds 1 GiB of zeros (4 MB compressed) under its declared
    size of a few hundred KB: an error, with the memory of a normal read."""
    import struct

    import lz4.frame

    data = bytes(mcap_bytes)
    off = _first_state_chunk(data)
    length = struct.unpack_from("<Q", data, off + 1)[0]
    body = data[off + 9:off + 9 + length]
    (n_comp,) = struct.unpack_from("<I", body, 28)
    head = body[:28 + 4 + n_comp]  # start, end, size, crc, compression
    comp = lz4.frame.LZ4FrameCompressor()
    zeros = bytes(1 << 20)
    bomb = comp.begin() + b"".join(comp.compress(zeros) for _ in range(1024)) + comp.flush()
    new_body = head + struct.pack("<Q", len(bomb)) + bomb
    damaged = data[:off + 1] + struct.pack("<Q", len(new_body)) + new_body + \
        data[off + 9 + length:]
    path = tmp_path / "bomb.mcap"
    path.write_bytes(damaged)
    out = subprocess.run([sys.executable, "-c", _BOMB_CHILD, str(path)], capture_output=True,
                         text=True, timeout=120)
    lines = out.stdout.split("\n")
    assert out.returncode == 0, out.stderr
    assert lines[0].startswith("chunk at byte") and "do not end at the declared size" in lines[0]
    assert lines[1] == lines[0]
    assert int(lines[2]) < 400, f"peak RSS {lines[2]} MiB"


# -- 5. allocations bounded by the file's size ----------------------------------------------
def test_steps_that_lie_allocate_nothing_large(spiral: rotframes.Run, tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    import rotframes.formats.mcap.writer as rec_mcap

    run = spiral[:300]
    real = rec_mcap.with_crc32
    monkeypatch.setattr(rec_mcap, "with_crc32", lambda md: real({**md, "steps": "10" + "0" * 11}))
    from rotframes.recorders import write_mcap

    write_mcap(run, tmp_path / "lie.mcap")
    monkeypatch.undo()
    with pytest.raises(FileFormatError, match="only 300 of 1000000000000 steps readable"):
        load_file(tmp_path / "lie.mcap")
    (tmp_path / "lie.mcap").rename(tmp_path / "lie.mcap.part")
    loaded = load_file(tmp_path / "lie.mcap.part")
    assert loaded.run == run and "recovered 300 of 1000000000000 steps" in loaded.message


def test_rows_that_lie_allocate_nothing_large(spiral: rotframes.Run, tmp_path: Path,
                                              monkeypatch: pytest.MonkeyPatch) -> None:
    from rotframes.schemas.integrity import with_crc32 as real_crc

    run = spiral[:300]
    path = _rrd_with_property(run, tmp_path / "lie.rrd", monkeypatch,
                              lambda e: real_crc({**e, "rows": 10**11}))
    with pytest.raises(FileFormatError, match="truncated or damaged file: only 300 of "
                                              "100000000000 steps"):
        load_file(path)
    part = path.rename(tmp_path / "lie.rrd.part")
    loaded = load_file(part)
    assert loaded.run == run and "recovered 300 of 100000000000 steps" in loaded.message


def _property_messages(data: bytes) -> list[tuple[int, int]]:
    """(start, end) of the payload of every .rrd message that holds a recording property,
    found by decoding each message alone after the store-info messages (rerun's reader)."""
    import struct
    import tempfile
    import warnings as _w

    from rerun.chunk import RrdReader

    pos, msgs = 12, []
    while pos + 16 <= len(data):
        kind, length = struct.unpack_from("<QQ", data, pos)
        msgs.append((pos, kind, length))
        if kind == 0:
            break
        pos += 16 + length
    info = b"".join(data[p:p + 16 + n] for p, k, n in msgs if k == 1)
    found = []
    with tempfile.TemporaryDirectory() as tmp:
        one = Path(tmp) / "one.rrd"
        for p, kind, n in msgs:
            if kind != 2:
                continue
            one.write_bytes(data[:12] + info + data[p:p + 16 + n])
            try:
                with _w.catch_warnings():
                    _w.simplefilter("ignore")
                    ents = {c.entity_path for c in RrdReader(one).stream()}
            except Exception:  # noqa: BLE001 - a message that does not stand alone
                continue
            if any(e.startswith("/__properties/") for e in ents):
                found.append((p + 16, p + 16 + n))
    return found


def test_a_flipped_byte_in_any_copy_of_the_rrd_metadata_is_an_error(tmp_path: Path) -> None:
    """The rotframes property (every copy, the superseded ones too) and the scenario property:
    a flipped byte in the metadata they carry never loads silently."""
    run = rotframes.simulate("turntable-spiral", steps=300)
    path = tmp_path / "run.rrd"
    rotframes.record(run, path)
    data = path.read_bytes()
    props = _property_messages(data)
    assert len(props) >= 3  # the rotframes copies and the scenario property
    flipped = 0
    for lit in (b"turntable-spi", b"positions", b"angular_momentum"):
        for a, b in props:
            j = data.find(lit, a, b)
            if j < 0:
                continue
            bad = bytearray(data)
            bad[j + 3] ^= 0x01
            target = tmp_path / f"flip{j}.rrd"
            target.write_bytes(bytes(bad))
            with pytest.raises(FileFormatError, match="corrupt"):
                rotframes.load(target)
            flipped += 1
    assert flipped >= 4
