"""The .mcap recorder and reader: real files, the mcap library, the official protobuf
decoder and the rerun CLI as independent judges."""

from __future__ import annotations

import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.decoder import DecoderFactory

import rotframes
from rotframes.errors import FileFormatError, RecordError
from rotframes.recorders import mcap as rec_mcap
from rotframes.recorders.mcap import log_times, write_mcap
from rotframes.recorders.mcap_schema import (
    file_descriptor,
    file_descriptor_set,
    state_message_class,
)
from rotframes.replay.mcap import iter_mcap_windows, read_mcap
from rotframes.run import Run

RERUN = Path(sys.executable).with_name("rerun")


@pytest.fixture(scope="module")
def spiral() -> Run:
    return rotframes.simulate("turntable-spiral", steps=2001)


@pytest.fixture(scope="module")
def with_scalars() -> Run:
    """Forces logged, plus scalar extras: every optional part of the layout."""
    base = rotframes.simulate("turntable-projectiles", steps=501)
    scalars = {"tension": np.sin(base.t), "energy": np.cos(base.t) * 1e-300}
    return Run(base.t, base.R, base.vectors, base.meta, scalars=scalars)


@pytest.fixture(scope="module")
def spiral_file(spiral: Run, tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("mcap") / "spiral.mcap"
    write_mcap(spiral, path)
    return path


def _messages(path: Path, topic: str) -> list:
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True, decoder_factories=[DecoderFactory()])
        return list(reader.iter_decoded_messages(topics=[topic]))


# -- schema ------------------------------------------------------------------------------
def test_runtime_descriptor_equals_protoc(tmp_path: Path) -> None:
    pytest.importorskip("grpc_tools")
    src = Path(rotframes.__file__).parent / "schemas" / "kinematic_state.proto"
    (tmp_path / "rotframes").mkdir()
    shutil.copy(src, tmp_path / "rotframes" / "kinematic_state.proto")
    out = tmp_path / "set.pb"
    subprocess.run([sys.executable, "-m", "grpc_tools.protoc", f"-I{tmp_path}",
                    f"--descriptor_set_out={out}", "rotframes/kinematic_state.proto"],
                   check=True, capture_output=True, timeout=60)
    protoc = descriptor_pb2.FileDescriptorSet.FromString(out.read_bytes()).file[0]
    assert protoc == file_descriptor()


# -- round trips -------------------------------------------------------------------------
@pytest.mark.parametrize("fixture", ["spiral", "with_scalars"])
def test_round_trip_fast_path_bit_exact(fixture: str, request: pytest.FixtureRequest,
                                        tmp_path: Path) -> None:
    run = request.getfixturevalue(fixture)
    path = tmp_path / "run.mcap"
    write_mcap(run, path, chunk_size=64 * 1024)
    loaded, info = read_mcap(path)
    assert info["complete"] and info["decoder"] == "fast" and info["steps"] == run.n
    assert loaded == run
    assert list(loaded.scalars) == list(run.scalars)
    for name in run.names():  # S' components come from the file, as logged
        assert np.array_equal(loaded.vectors_Sp[name], run.in_Sp(name))


def test_official_decoder_reads_exactly_the_values_written(with_scalars: Run,
                                                           tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_mcap(with_scalars, path)
    msgs = _messages(path, "/rotframes/state")
    assert len(msgs) == with_scalars.n
    t = np.array([m.decoded_message.t for m in msgs])
    assert np.array_equal(t, with_scalars.t)
    assert [m.decoded_message.step for m in msgs] == list(range(with_scalars.n))
    assert all(m.decoded_message.schema_version == 1 for m in msgs)
    R = np.array([list(m.decoded_message.R) for m in msgs]).reshape(-1, 3, 3)
    assert np.array_equal(R, with_scalars.R)
    for name in with_scalars.names():
        S = np.array([list(getattr(m.decoded_message.S, name)) for m in msgs])
        Sp = np.array([list(getattr(m.decoded_message.Sp, name)) for m in msgs])
        assert np.array_equal(S, with_scalars[name]), name
        assert np.array_equal(Sp, with_scalars.in_Sp(name)), name
    sc = np.array([list(m.decoded_message.scalars) for m in msgs])
    assert np.array_equal(sc[:, 0], with_scalars.scalars["tension"])
    assert np.array_equal(sc[:, 1], with_scalars.scalars["energy"])
    assert [m.message.log_time for m in msgs] == log_times(with_scalars.t).tolist()
    assert all(m.message.publish_time == m.message.log_time for m in msgs)
    # the generic reader (official decoder) gives the same Run
    from rotframes.replay.mcap import _read_generic
    loaded, info = _read_generic(path)
    assert info["decoder"] == "protobuf" and info["complete"]
    assert loaded == with_scalars


def test_unlogged_vectors_are_absent(spiral_file: Path, spiral: Run) -> None:
    msg = _messages(spiral_file, "/rotframes/state")[7].decoded_message
    assert "F" not in set(spiral.names())
    assert len(msg.S.F) == 0 and len(msg.Sp.F) == 0 and len(msg.S.r) == 3


def test_file_written_by_the_official_encoder(spiral: Run, tmp_path: Path) -> None:
    """A user's file: official encoder (zeros omitted), zstd, no rotframes Metadata."""
    cls = state_message_class()
    path = tmp_path / "user.mcap"
    run = spiral[:300]
    with open(path, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD, chunk_size=20_000)
        w.start()
        sid = w.register_schema("rotframes.KinematicState", "protobuf", file_descriptor_set())
        ch = w.register_channel("/rotframes/state", "protobuf", sid)
        for i in range(run.n):
            m = cls(schema_version=1, step=i, t=run.t[i])
            m.R.extend(run.R[i].ravel())
            for name in ("r", "v_S", "omega"):
                getattr(m.S, name).extend(run[name][i])
            m.Sp.r.extend(run.in_Sp("r")[i])
            ns = int(round(run.t[i] * 1e9))
            w.add_message(ch, ns, m.SerializeToString(), ns)
        w.finish()
    loaded, info = read_mcap(path)
    assert info["decoder"] == "protobuf" and info["complete"] and loaded.n == run.n
    assert set(loaded.names()) == {"r", "v_S", "omega"} and set(loaded.vectors_Sp) == {"r"}
    assert np.array_equal(loaded.t, run.t) and np.array_equal(loaded.R, run.R)
    assert np.array_equal(loaded["v_S"], run["v_S"])  # zeros in z were omitted, read as 0
    assert np.array_equal(loaded.in_Sp("r"), run.in_Sp("r"))


def test_windows_are_consecutive_slices(spiral_file: Path, spiral: Run) -> None:
    windows = list(iter_mcap_windows(spiral_file, 333))
    assert [w.n for w in windows] == [333] * 6 + [3]
    for i, w in enumerate(windows):
        assert w == spiral[i * 333:(i + 1) * 333]


def test_abandoned_windows_stop_the_reading_thread(spiral_file: Path, spiral: Run) -> None:
    import threading

    windows = iter_mcap_windows(spiral_file, 100)
    assert next(windows) == spiral[:100]
    windows.close()
    assert not [t for t in threading.enumerate() if t.name == "mcap-read"]



def test_log_time_is_rounded_not_truncated(tmp_path: Path, spiral: Run) -> None:
    t = np.array([0.0, 1.9999999996e-9, 0.3, 0.7 + 1e-10])
    run = Run(t, spiral.R[:4], {"r": spiral["r"][:4]}, {})
    path = tmp_path / "t.mcap"
    write_mcap(run, path)
    got = [m.message.log_time for m in _messages(path, "/rotframes/state")]
    assert got == [0, 2, 300_000_000, 700_000_000]
    assert read_mcap(path)[0] == run


def test_negative_time_is_refused(tmp_path: Path, spiral: Run) -> None:
    run = Run(spiral.t[:5] - 1.0, spiral.R[:5], {"r": spiral["r"][:5]}, {})
    with pytest.raises(RecordError, match="t must lie in"):
        write_mcap(run, tmp_path / "neg.mcap")


# -- the viewers' messages ---------------------------------------------------------------
def test_channels_and_foxglove_schema_names(spiral_file: Path) -> None:
    with open(spiral_file, "rb") as f:
        summary = make_reader(f, validate_crcs=True).get_summary()
    assert summary is not None
    topics = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
    assert topics == {"/rotframes/state": "rotframes.KinematicState",
                      "/tf": "foxglove.FrameTransform",
                      "/tf_static": "foxglove.FrameTransform",
                      "/rotframes/arrows": "foxglove.SceneUpdate",
                      "/rotframes/arrows_Sp": "foxglove.SceneUpdate"}
    assert all(c.message_encoding == "protobuf" for c in summary.channels.values())
    assert all(s.encoding == "protobuf" for s in summary.schemas.values())
    assert all(ci.compression == "lz4" for ci in summary.chunk_indexes)


def test_tf_is_b_and_the_quaternion_of_R_transposed(spiral_file: Path, spiral: Run) -> None:
    msgs = _messages(spiral_file, "/tf")
    assert len(msgs) == spiral.n
    q = np.array([[m.decoded_message.rotation.x, m.decoded_message.rotation.y,
                   m.decoded_message.rotation.z, m.decoded_message.rotation.w] for m in msgs])
    x, y, z, w = q.T
    M = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                  2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                  2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                 axis=1).reshape(-1, 3, 3)
    assert np.abs(M - np.swapaxes(spiral.R, 1, 2)).max() < 1e-12
    b = np.array([[m.decoded_message.translation.x, m.decoded_message.translation.y,
                   m.decoded_message.translation.z] for m in msgs])
    assert np.array_equal(b, spiral["b"])
    first = msgs[1001].decoded_message
    assert (first.parent_frame_id, first.child_frame_id) == ("S", "Sp")
    stamp = [m.decoded_message.timestamp.seconds * 10**9 + m.decoded_message.timestamp.nanos
             for m in msgs]
    assert stamp == [m.message.log_time for m in msgs] == log_times(spiral.t).tolist()


def test_scene_update_arrows(spiral_file: Path, spiral: Run) -> None:
    msgs = _messages(spiral_file, "/rotframes/arrows")
    stride = rec_mcap.scene_stride(spiral.n)
    assert 100 <= len(msgs) <= spiral.n // stride + 1
    # at the rate of /tf (one per step) up to SCENE_HZ per simulated second
    hz = (len(msgs) - 1) / (spiral.t[-1] - spiral.t[0])
    assert hz == pytest.approx(min(rec_mcap.SCENE_HZ, (spiral.n - 1) / spiral.t[-1]), rel=0.05)
    ents = msgs[5].decoded_message.entities
    # one entity per arrow: r b rp omega v_S vp_Sp a_SS ap_SpSp, each with id and label
    assert [e.id for e in ents] == [f"S/{n}" for n in ("r", "b", "rp", "omega", "v_S", "vp_Sp",
                                                       "a_SS", "ap_SpSp")]
    assert all(e.frame_id == "S" and len(e.arrows) == 1 and len(e.texts) == 1 for e in ents)
    assert [(m.key, m.value) for m in ents[0].metadata] == [("label", "r")]
    assert ents[4].texts[0].text.startswith("v ×")  # v at its display scale
    i = int(np.searchsorted(log_times(spiral.t), msgs[5].message.log_time))
    r_arrow = ents[0].arrows[0]
    length = r_arrow.shaft_length + r_arrow.head_length
    assert length == pytest.approx(np.linalg.norm(spiral["r"][i]), rel=1e-12)
    tip = ents[0].texts[0].pose.position
    assert [tip.x, tip.y, tip.z] == pytest.approx(list(spiral["r"][i]), rel=1e-12)


def test_the_S_prime_arrows_are_in_frame_Sp_at_its_own_scale(tmp_path: Path) -> None:
    """Foucault: the S' view's arrows are sized from r' (67 m), not from |b| = 6.4e6 m."""
    run = rotframes.simulate("foucault", steps=400)
    path = tmp_path / "f.mcap"
    write_mcap(run, path, frames=("earth", "lab"))
    ents = _messages(path, "/rotframes/arrows_Sp")[10].decoded_message.entities
    assert {e.frame_id for e in ents} == {"lab"}
    by_id = {e.id: e.arrows[0] for e in ents}
    lengths = {k: a.shaft_length + a.head_length for k, a in by_id.items()}
    assert lengths["Sp/rp"] == pytest.approx(67.0, rel=0.02)
    assert 1.0 < lengths["Sp/vp_Sp"] < 67.0  # v' scaled to the lab, visible
    tf = _messages(path, "/tf")[0].decoded_message
    assert (tf.parent_frame_id, tf.child_frame_id) == ("earth", "lab")
    (up,) = _messages(path, "/tf_static")
    q = up.decoded_message.rotation
    assert (up.decoded_message.parent_frame_id, up.decoded_message.child_frame_id) == (
        "lab", "lab_up")
    assert [q.x, q.y, q.z, q.w] == [1.0, 0.0, 0.0, 0.0]  # NED lab: half turn about north


def test_rerun_mcap_check_accepts_the_file(spiral_file: Path) -> None:
    if not RERUN.exists():
        pytest.skip("rerun CLI not installed")
    out = subprocess.run([str(RERUN), "mcap", "check", str(spiral_file)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for topic in ("/rotframes/state", "/tf", "/rotframes/arrows"):
        line = next(ln for ln in out.stdout.splitlines() if topic in ln)
        assert line.split()[0] == "ok", line


# -- damage --------------------------------------------------------------------------------
def _chunk_offsets(path: Path) -> list[int]:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    return [ci.chunk_start_offset for ci in summary.chunk_indexes]


@pytest.mark.parametrize("where", ["chunk", "metadata", "message_index", "summary"])
def test_a_flipped_byte_is_an_error_not_a_wrong_value(spiral_file: Path, tmp_path: Path,
                                                      where: str) -> None:
    data = bytearray(spiral_file.read_bytes())
    chunks = _chunk_offsets(spiral_file)
    pos = {"chunk": chunks[3] + 500,
           "metadata": data.index(b"turntable-spiral"),
           "message_index": chunks[4] - 20,
           "summary": len(data) - 200}[where]
    data[pos] ^= 0x10
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match=r"bad\.mcap: .*(corrupt|CRC)"):
        read_mcap(bad)


def test_flipped_byte_via_the_official_path(spiral_file: Path, tmp_path: Path) -> None:
    from rotframes.replay.mcap import _read_generic
    data = bytearray(spiral_file.read_bytes())
    data[_chunk_offsets(spiral_file)[2] + 300] ^= 0x01
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.raises(FileFormatError, match="bad.mcap"):
        _read_generic(bad)


def test_truncated_file_is_salvaged(spiral_file: Path, spiral: Run, tmp_path: Path) -> None:
    from rotframes.replay.mcap import _read_generic
    data = spiral_file.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:int(len(data) * 0.6)])
    loaded, info = read_mcap(cut)
    assert not info["complete"] and 0 < info["steps"] < spiral.n
    assert info["expected_steps"] == spiral.n
    assert f"recovered {info['steps']} of {spiral.n} steps" in info["message"]
    assert loaded == spiral[:info["steps"]]
    generic, ginfo = _read_generic(cut)  # the library's stream reader recovers the same
    assert not ginfo["complete"] and generic == loaded
    from rotframes.replay.load import RecoveredWarning

    with pytest.warns(RecoveredWarning, match=f"recovered {info['steps']} of {spiral.n}"):
        windows = list(iter_mcap_windows(cut, 100))
    assert sum(w.n for w in windows) == info["steps"] and windows[0] == spiral[:100]


def test_file_cut_before_any_chunk(spiral_file: Path, tmp_path: Path) -> None:
    cut = tmp_path / "cut.mcap"
    first_chunk = _chunk_offsets(spiral_file)[0]
    cut.write_bytes(spiral_file.read_bytes()[:first_chunk + 1000])
    with pytest.raises(FileFormatError, match="cut.mcap: no complete chunk"):
        read_mcap(cut)
    cut.write_bytes(spiral_file.read_bytes()[:first_chunk // 2])  # inside the schemas
    with pytest.raises(FileFormatError, match="cut.mcap: no /rotframes/state messages"):
        read_mcap(cut)


_KILLED_WRITER = """
import sys, time, rotframes
from rotframes.recorders.mcap import write_mcap
run = rotframes.simulate("turntable-spiral", steps=200_000)
write_mcap(run, sys.argv[1], progress=lambda done, total: time.sleep(0.05))
"""


def test_sigkill_leaves_readable_finished_chunks(tmp_path: Path, sigkill_when_ready) -> None:
    part = tmp_path / "X.mcap.part"
    proc = subprocess.Popen([sys.executable, "-c", _KILLED_WRITER, str(part)])

    def ready() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if part.exists() and part.stat().st_size > 8 * 2**20 or proc.poll() is not None:
                break
            time.sleep(0.02)

    sigkill_when_ready(proc, ready)
    loaded, info = read_mcap(part)
    assert not info["complete"] and 1000 < info["steps"] < 200_000
    full = rotframes.simulate("turntable-spiral", steps=200_000)
    assert loaded == full[:info["steps"]]
    if RERUN.exists():  # rerun's own reader agrees the data is structurally sound
        out = subprocess.run([str(RERUN), "mcap", "check", "--recover", str(part)],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 0, out.stderr


# -- not ours ------------------------------------------------------------------------------
def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FileFormatError, match="nope.mcap: no such file"):
        read_mcap(tmp_path / "nope.mcap")


def test_foreign_file(tmp_path: Path) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("hello, not an mcap file\n" * 10)
    with pytest.raises(FileFormatError, match="notes.mcap: not an MCAP"):
        read_mcap(text)
    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f, compression=CompressionType.LZ4)
        w.start()
        ch = w.register_channel("/chatter", "json", w.register_schema("x", "jsonschema", b"{}"))
        w.add_message(ch, 1, b"{}", 1)
        w.finish()
    with pytest.raises(FileFormatError, match="other.mcap: no /rotframes/state"):
        read_mcap(other)


def test_unknown_schema_version(tmp_path: Path, spiral: Run,
                                monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(rec_mcap, "SCHEMA_VERSION", 99)
    path = tmp_path / "future.mcap"
    write_mcap(spiral[:50], path)
    with pytest.raises(FileFormatError, match="future.mcap: unknown schema version 99"):
        read_mcap(path)
