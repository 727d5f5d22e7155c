"""Run -> .mcap: what the writer puts in the file (channels, times, /tf, arrows), read with the
mcap library and the official decoder."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from rotframes.errors import RecordError
from rotframes.formats.mcap import writer as rec_mcap
from rotframes.formats.mcap.reader import read_mcap
from rotframes.recorders import write_mcap
from rotframes.run import Run
from rotframes.schemas.time import ns_from_seconds
from tests.helpers import mcap_messages


def test_official_decoder_reads_exactly_the_values_written(mcap_with_scalars: Run,
                                                           tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    write_mcap(mcap_with_scalars, path)
    msgs = mcap_messages(path, "/rotframes/state")
    assert len(msgs) == mcap_with_scalars.n
    t = np.array([m.decoded_message.t for m in msgs])
    assert np.array_equal(t, mcap_with_scalars.t)
    assert [m.decoded_message.step for m in msgs] == list(range(mcap_with_scalars.n))
    assert all(m.decoded_message.schema_version == 1 for m in msgs)
    R = np.array([list(m.decoded_message.R) for m in msgs]).reshape(-1, 3, 3)
    assert np.array_equal(R, mcap_with_scalars.R)
    for name in mcap_with_scalars.names():
        S = np.array([list(getattr(m.decoded_message.S, name)) for m in msgs])
        Sp = np.array([list(getattr(m.decoded_message.Sp, name)) for m in msgs])
        assert np.array_equal(S, mcap_with_scalars[name]), name
        assert np.array_equal(Sp, mcap_with_scalars.in_Sp(name)), name
    sc = np.array([list(m.decoded_message.scalars) for m in msgs])
    assert np.array_equal(sc[:, 0], mcap_with_scalars.scalars["tension"])
    assert np.array_equal(sc[:, 1], mcap_with_scalars.scalars["energy"])
    assert [m.message.log_time for m in msgs] == ns_from_seconds(mcap_with_scalars.t).tolist()
    assert all(m.message.publish_time == m.message.log_time for m in msgs)
    # the generic reader (official decoder) gives the same Run
    from rotframes.formats.mcap.reader import _read_generic
    info = _read_generic(path)
    loaded = info.run
    assert info.decoder == "protobuf" and info.complete
    assert loaded == mcap_with_scalars

RERUN = Path(sys.executable).with_name("rerun")



def test_unlogged_vectors_are_absent(mcap_spiral_file: Path, mcap_spiral: Run) -> None:
    msg = mcap_messages(mcap_spiral_file, "/rotframes/state")[7].decoded_message
    assert "F" not in set(mcap_spiral.names())
    assert len(msg.S.F) == 0 and len(msg.Sp.F) == 0 and len(msg.S.r) == 3


def test_log_time_is_rounded_not_truncated(tmp_path: Path, mcap_spiral: Run) -> None:
    t = np.array([0.0, 1.9999999996e-9, 0.3, 0.7 + 1e-10])
    run = Run(t, mcap_spiral.R[:4], {"r": mcap_spiral["r"][:4]}, {})
    path = tmp_path / "t.mcap"
    write_mcap(run, path)
    got = [m.message.log_time for m in mcap_messages(path, "/rotframes/state")]
    assert got == [0, 2, 300_000_000, 700_000_000]
    assert read_mcap(path).run == run


def test_negative_time_is_refused(tmp_path: Path, mcap_spiral: Run) -> None:
    run = Run(mcap_spiral.t[:5] - 1.0, mcap_spiral.R[:5], {"r": mcap_spiral["r"][:5]}, {})
    with pytest.raises(RecordError, match="t must lie in"):
        write_mcap(run, tmp_path / "neg.mcap")


# -- the viewers' messages ---------------------------------------------------------------
def test_channels_and_foxglove_schema_names(mcap_spiral_file: Path) -> None:
    with open(mcap_spiral_file, "rb") as f:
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


def test_tf_is_b_and_the_quaternion_of_R_transposed(mcap_spiral_file: Path,
                                                    mcap_spiral: Run) -> None:
    msgs = mcap_messages(mcap_spiral_file, "/tf")
    assert len(msgs) == mcap_spiral.n
    q = np.array([[m.decoded_message.rotation.x, m.decoded_message.rotation.y,
                   m.decoded_message.rotation.z, m.decoded_message.rotation.w] for m in msgs])
    x, y, z, w = q.T
    M = np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w),
                  2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w),
                  2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
                 axis=1).reshape(-1, 3, 3)
    assert np.abs(M - np.swapaxes(mcap_spiral.R, 1, 2)).max() < 1e-12
    b = np.array([[m.decoded_message.translation.x, m.decoded_message.translation.y,
                   m.decoded_message.translation.z] for m in msgs])
    assert np.array_equal(b, mcap_spiral["b"])
    first = msgs[1001].decoded_message
    assert (first.parent_frame_id, first.child_frame_id) == ("S", "Sp")
    stamp = [m.decoded_message.timestamp.seconds * 10**9 + m.decoded_message.timestamp.nanos
             for m in msgs]
    assert stamp == [m.message.log_time for m in msgs] == ns_from_seconds(mcap_spiral.t).tolist()


def test_scene_update_arrows(mcap_spiral_file: Path, mcap_spiral: Run) -> None:
    spiral = mcap_spiral
    msgs = mcap_messages(mcap_spiral_file, "/rotframes/arrows")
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
    i = int(np.searchsorted(ns_from_seconds(spiral.t), msgs[5].message.log_time))
    r_arrow = ents[0].arrows[0]
    length = r_arrow.shaft_length + r_arrow.head_length
    assert length == pytest.approx(np.linalg.norm(spiral["r"][i]), rel=1e-12)
    tip = ents[0].texts[0].pose.position
    assert [tip.x, tip.y, tip.z] == pytest.approx(list(spiral["r"][i]), rel=1e-12)


def test_the_S_prime_arrows_are_in_frame_Sp_at_its_own_scale(tmp_path: Path) -> None:
    """Foucault: the S' view's arrows are sized from r' (67 m), not from |b| = 6.4e6 m."""
    import rotframes

    run = rotframes.simulate("foucault", steps=400, t_end=100.0)  # a few swings, resolved
    path = tmp_path / "f.mcap"
    write_mcap(run, path, frames=("earth", "lab"))
    ents = mcap_messages(path, "/rotframes/arrows_Sp")[10].decoded_message.entities
    assert {e.frame_id for e in ents} == {"lab"}
    by_id = {e.id: e.arrows[0] for e in ents}
    lengths = {k: a.shaft_length + a.head_length for k, a in by_id.items()}
    assert lengths["Sp/rp"] == pytest.approx(67.0, rel=0.02)
    assert 1.0 < lengths["Sp/vp_Sp"] < 67.0  # v' scaled to the lab, visible
    tf = mcap_messages(path, "/tf")[0].decoded_message
    assert (tf.parent_frame_id, tf.child_frame_id) == ("earth", "lab")
    (up,) = mcap_messages(path, "/tf_static")
    q = up.decoded_message.rotation
    assert (up.decoded_message.parent_frame_id, up.decoded_message.child_frame_id) == (
        "lab", "lab_up")
    assert [q.x, q.y, q.z, q.w] == [1.0, 0.0, 0.0, 0.0]  # NED lab: half turn about north


def test_rerun_mcap_check_accepts_the_file(mcap_spiral_file: Path) -> None:
    if not RERUN.exists():
        pytest.skip("rerun CLI not installed")
    out = subprocess.run([str(RERUN), "mcap", "check", str(mcap_spiral_file)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    for topic in ("/rotframes/state", "/tf", "/rotframes/arrows"):
        line = next(ln for ln in out.stdout.splitlines() if topic in ln)
        assert line.split()[0] == "ok", line
