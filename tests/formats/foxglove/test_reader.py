"""Foxglove MCAP (protobuf via foxglove_schemas_protobuf + mcap_protobuf, JSON via mcap's
writer): FrameTransform(s), PoseInFrame, PosesInFrame read back exactly."""

from __future__ import annotations

import numpy as np
import pytest

from rotframes.errors import FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect
from tests.formats import writers as wr


@pytest.mark.parametrize("encoding", ["protobuf", "json"])
def test_foxglove_types(tmp_path, motion, encoding):
    m, m2 = motion(120, 60.0), motion(120, 60.0, seed=5)
    fts = [{"transforms": [a, b]} for a, b in zip(
        wr.frame_transform_msgs(m2.t_ns, m2.position, m2.quat, "world", "cart"),
        wr.frame_transform_msgs(m2.t_ns, m2.linear, m2.quat[::-1], "cart", "table"),
        strict=True)]
    topics = {
        "/tf_one": ("foxglove.FrameTransform",
                    wr.frame_transform_msgs(m.t_ns, m.position, m.quat, "map", "robot")),
        "/tfs": ("foxglove.FrameTransforms", fts),
        "/pose": ("foxglove.PoseInFrame",
                  wr.pose_in_frame_msgs(m.t_ns, m.linear, m.quat, "map")),
        "/poses": ("foxglove.PosesInFrame",
                   wr.poses_in_frame_msgs(m2.t_ns, [m.position, m2.position],
                                          [m.quat, m2.quat], "odom")),
    }
    path = wr.write_foxglove_mcap(tmp_path / f"fox.{encoding}", topics, encoding=encoding)
    assert detect(path).kind == "foxglove-mcap"
    log = read_foreign(path)
    assert log.format == "foxglove-mcap"
    assert dict(log.topics)["/tfs"] == "foxglove.FrameTransforms"
    edges = {(e.parent, e.child): e for e in log.tf}
    assert set(edges) == {("map", "robot"), ("world", "cart"), ("cart", "table")}
    e = edges["map", "robot"]
    assert np.array_equal(e.t_ns, m.t_ns) and np.array_equal(e.position, m.position)
    assert np.array_equal(e.quat_xyzw, m.quat)
    assert np.array_equal(edges["cart", "table"].position, m2.linear)
    assert np.array_equal(edges["cart", "table"].quat_xyzw, m2.quat[::-1])
    assert np.array_equal(edges["world", "cart"].t_ns, m2.t_ns)
    poses = {p.source: p for p in log.poses}
    p = poses["/pose pose"]
    assert (p.parent, p.child) == ("map", "/pose")
    assert np.array_equal(p.position, m.linear) and np.array_equal(p.t_ns, m.t_ns)
    p0, p1 = poses["/poses poses[0]"], poses["/poses poses[1]"]
    assert (p0.parent, p0.child, p1.child) == ("odom", "/poses[0]", "/poses[1]")
    assert np.array_equal(p0.position, m.position) and np.array_equal(p1.quat_xyzw, m2.quat)
    assert np.array_equal(p1.t_ns, m2.t_ns)


def test_foxglove_static_topic_and_garbage_payload(tmp_path, motion):
    m = motion(3)
    path = wr.write_foxglove_mcap(tmp_path / "s.mcap", {"/tf_static": (
        "foxglove.FrameTransform",
        wr.frame_transform_msgs(m.t_ns, m.position, m.quat, "base", "imu"))}, encoding="json")
    (st,) = read_foreign(path).tf_static
    assert np.array_equal(st.translation, m.position[-1])
    from mcap.writer import Writer

    bad = tmp_path / "bad.mcap"
    with open(bad, "wb") as f:
        w = Writer(f)
        w.start()
        sid = w.register_schema("foxglove.PoseInFrame", "jsonschema", b"{}")
        cid = w.register_channel("/pose", "json", sid)
        w.add_message(cid, log_time=1, data=b"{not json", publish_time=1)
        w.finish()
    with pytest.raises(FileFormatError, match="/pose") as err:
        read_foreign(bad)
    assert "\n" not in str(err.value)
