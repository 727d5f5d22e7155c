"""Display scales per view, view coordinates per frame, story series, the Foxglove layout
(every message path resolves against the file's protobuf schemas), frame names."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool
from google.protobuf.descriptor import FieldDescriptor
from mcap.reader import make_reader

import rotframes
from rotframes.cli import main
from rotframes.recorders import views, write_mcap


def test_each_view_is_sized_from_what_it_shows() -> None:
    """Foucault: S from r and b (|b| = R_E), S' from r' and the pivot O' (the 67 m string)."""
    run = rotframes.simulate("foucault", steps=300)
    scales = views.view_scales(run)
    assert scales["S"].size == pytest.approx(6.37e6, rel=1e-6)
    l = run.meta["params"]["l"]
    assert scales["Sp"].size == pytest.approx(math.hypot(l / 2, 1.0), rel=0.01)
    # the S' view's v' arrow is a fraction of the lab, not of the Earth
    vp = np.linalg.norm(run.in_Sp("vp_Sp"), axis=1).max()
    k = scales["Sp"].arrows["vp_Sp"]
    assert views.ARROW_FRACTION * scales["Sp"].size / 5 < k * vp <= (
        views.ARROW_FRACTION * scales["Sp"].size)
    # in S, v (≈ 300 m/s of the Earth's turning) sets the velocity scale: v' is a dot there
    v = np.linalg.norm(run["v_S"], axis=1).max()
    assert scales["S"].arrows["vp_Sp"] * vp < 1e-3 * scales["S"].size
    assert scales["S"].arrows["v_S"] * v <= views.ARROW_FRACTION * scales["S"].size
    assert scales["S"].arrows["r"] == scales["Sp"].arrows["rp"] == 1.0


@pytest.mark.parametrize(("scenario", "S", "Sp"), [
    ("foucault", "z-up", "NED"), ("simple-pendulum", "NED", "NED"),
    ("earth-surface", "z-up", "ENU"), ("turntable-spiral", "z-up", "z-up"),
    ("heavy-top", "z-up", "z-up"),
])
def test_view_coordinates_per_frame(scenario: str, S: str, Sp: str) -> None:
    run = rotframes.simulate(scenario, steps=50)
    assert views.coordinates(run) == {"S": S, "Sp": Sp}
    if Sp == "NED":  # the bob hangs along +z' (down) and the view's up is −z'
        assert (run.in_Sp("rp")[:, 2] > 0).all()
        assert views.eye_up("NED") == (0.0, 0.0, -1.0)


def test_view_coordinates_are_in_both_formats(tmp_path: Path) -> None:
    run = rotframes.simulate("foucault", steps=50)
    write_mcap(run, tmp_path / "f.mcap")
    with open(tmp_path / "f.mcap", "rb") as f:
        md = next(r for r in make_reader(f).iter_metadata() if r.name == "rotframes")
    assert json.loads(md.metadata["view_coordinates"]) == {"S": "z-up", "Sp": "NED"}
    from rerun.chunk import RrdReader

    from rotframes.recorders import write_rrd

    write_rrd(run, tmp_path / "f.rrd")
    coords = {c.entity_path: c.to_record_batch().column("ViewCoordinates:xyz").to_pylist()
              for c in RrdReader(tmp_path / "f.rrd").store().stream()
              if c.is_static and c.entity_path in ("/world", "/world/Sp")}
    # Rerun's ViewDir codes: 1 up, 2 down, 3 right, 5 forward: S is RFU (z up), S' FRD (NED)
    assert coords == {"/world": [[[3, 5, 1]]], "/world/Sp": [[[5, 3, 2]]]}
    assert rotframes.load(tmp_path / "f.rrd").meta["view"]["coordinates"]["Sp"] == "NED"


def test_scale_groups_keep_small_series_off_the_axis() -> None:
    groups = views.scale_groups({"v": 300.0, "vp": 0.3, "v_Sp": 0.29, "vp_S": 0.31, "z": 0.0})
    assert groups == [["v"], ["vp_S", "vp", "v_Sp", "z"]]
    assert views.scale_groups({"a": 1.0, "b": 20.0}) == [["b", "a"]]
    assert views.scale_groups({"a": 1.0, "b": 1e-3, "c": 1e-6}) == [["a"], ["b", "c"]]
    assert views.scale_groups({"a": 1.0, "b": 1e-3, "c": 1e-6}, most=3) == [["a"], ["b"], ["c"]]


def test_swing_plane_turns_at_the_foucault_rate() -> None:
    """On the platform (C.8.11: 77 s a turn) the swing plane seen in the turning lab goes
    round at the platform's rate, 2π/77 rad/s, against the closed form of the story plot."""
    run = rotframes.simulate("foucault", steps=4000, t_end=60.0, platform=True)
    (story,) = [s for s in views.story_series(run, np.arange(run.n))
                if s.path.endswith("swing_plane")]
    psi, expected = np.radians(story.values).T
    inner = (run.t > 10.0) & (run.t < 50.0)  # the estimate's window is whole here
    slope = np.polyfit(run.t[inner], psi[inner], 1)[0]
    assert slope == pytest.approx(np.polyfit(run.t, expected, 1)[0], rel=0.02)
    assert abs(slope) == pytest.approx(2 * math.pi / 77.0, rel=0.02)


def test_every_plot_has_a_unit() -> None:
    for name in ("foucault", "heavy-top", "dumbbell-satellite", "turntable-ant"):
        run = rotframes.simulate(name, steps=60)
        for s in views.story_series(run, np.arange(run.n)):
            assert s.title.endswith("]") or "[" in s.title, s.title
            assert s.values.shape == (run.n, len(s.names))


# -- Foxglove layout ---------------------------------------------------------------------------
def _descriptors(path: Path) -> tuple[dict[str, object], dict[str, str], dict[str, str]]:
    """Topic -> message descriptor, topic -> schema name, and the rotframes metadata."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        md = next(r for r in reader.iter_metadata() if r.name == "rotframes").metadata
    out, names = {}, {}
    for ch in summary.channels.values():
        schema = summary.schemas[ch.schema_id]
        fds = descriptor_pb2.FileDescriptorSet.FromString(schema.data)
        pool = descriptor_pool.DescriptorPool()
        for fdp in fds.file:
            pool.Add(fdp)
        out[ch.topic] = pool.FindMessageTypeByName(schema.name)
        names[ch.topic] = schema.name
    return out, names, dict(md)


def _resolve(path: str, descriptors: dict[str, object], md: dict[str, str]) -> None:
    """Walk ``/topic.field.sub[k]`` through the channel's protobuf descriptor: every field
    exists, an index only on a repeated field, a number at the end, and a vector the log
    holds (an unlogged vector is an empty repeated field)."""
    topic = max((t for t in descriptors if path.startswith(t + ".")), key=len)
    desc = descriptors[topic]
    parts = path[len(topic) + 1:].split(".")
    for i, part in enumerate(parts):
        name, _, index = part.partition("[")
        field = desc.fields_by_name[name]  # KeyError: no such field
        if index:
            assert field.is_repeated, path
            k = int(index.rstrip("]"))
            if name == "scalars":
                assert k < len(json.loads(md["scalars"])), path
            else:
                assert 0 <= k < 3 and name in json.loads(md["vectors"]), path
        if i < len(parts) - 1:
            desc = field.message_type
            assert desc is not None, path
        else:
            assert field.message_type is None and field.type == FieldDescriptor.TYPE_DOUBLE


@pytest.mark.parametrize("scenario", ["foucault", "turntable-spiral", "heavy-top"])
def test_foxglove_layout_paths_resolve(scenario: str, tmp_path: Path, capsys) -> None:
    run = rotframes.simulate(scenario, steps=120)
    log = tmp_path / "run.mcap"
    write_mcap(run, log, frames=("world", "lab"))
    out = tmp_path / "layout.json"
    assert main(["foxglove-layout", str(log), "-o", str(out)]) == 0
    layout = json.loads(out.read_text())
    descriptors, schema_names, md = _descriptors(log)
    from rotframes.recorders.foxglove_layout import message_paths

    paths = message_paths(layout)
    assert len(paths) >= 30
    for p in paths:
        _resolve(p, descriptors, md)
    (three_d,) = [c for k, c in layout["configById"].items() if k.startswith("3D!")]
    assert three_d["followTf"] == "lab_up"
    size = views.view_scales(run)["Sp"].size  # the camera sees the S' view's scene
    assert three_d["cameraState"]["distance"] == pytest.approx(3.0 * size)
    for topic in three_d["topics"]:
        assert schema_names[topic] in ("foxglove.SceneUpdate", "foxglove.FrameTransform")
    assert three_d["topics"]["/rotframes/arrows_Sp"]["visible"]
    titles = [c.get("foxglovePanelTitle", "") for c in layout["configById"].values()]
    assert any("natural vs" in t for t in titles) and any("(7.6a)" in t for t in titles)
    assert all("[" in p["label"] for c in layout["configById"].values()
               for p in c.get("paths", []))  # units on every series


def test_foxglove_layout_of_a_foreign_file_is_one_line(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "x.mcap"
    bad.write_bytes(b"not an mcap")
    assert main(["foxglove-layout", str(bad), "-o", str(tmp_path / "l.json")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "x.mcap" in err


def test_record_frames_option(tmp_path: Path, capsys) -> None:
    out = tmp_path / "r.mcap"
    assert main(["record", "turntable-ant", "--steps", "50", "-o", str(out),
                 "--frames", "table:ant"]) == 0
    with open(out, "rb") as f:
        reader = make_reader(f)
        md = next(r for r in reader.iter_metadata() if r.name == "rotframes").metadata
        tf = next(reader.iter_messages(topics=["/tf"]))
    assert json.loads(md["frames"]) == {"S": "table", "Sp": "ant"}
    assert b"table" in tf[2].data and b"ant" in tf[2].data
    assert main(["record", "turntable-ant", "--steps", "50", "-o", str(tmp_path / "x.mcap"),
                 "--frames", "nocolon"]) == 2
    assert "PARENT:CHILD" in capsys.readouterr().err


def test_view_of_a_missing_file_is_one_line(tmp_path: Path, capsys) -> None:
    assert main(["view", str(tmp_path / "none.mcap")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "none.mcap" in err


def test_a_foreign_log_gets_the_views(tmp_path: Path) -> None:
    """A ROS 2 odometry log (no rotframes metadata) loads into a Run that the views, the
    blueprint and the .rrd writer take as they are (z up, no story of its own)."""
    from rotframes.recorders import write_rrd
    from rotframes.replay.load import load_file
    from tests.formats.conftest import make_motion
    from tests.formats.writers import odometry_msgs, write_ros2_mcap

    m = make_motion(300, 50.0)
    path = write_ros2_mcap(tmp_path / "odom.mcap", {"/odom": (
        "nav_msgs/msg/Odometry", odometry_msgs(m.t_ns, m.position, m.quat, m.linear,
                                              m.angular, "odom", "base_link"))})
    run = load_file(path).run
    assert views.coordinates(run) == {"S": "z-up", "Sp": "z-up"}
    scales = views.view_scales(run)
    assert scales["S"].size > 0 and scales["Sp"].size > 0
    assert views.blueprint(run) is not None
    write_rrd(run, tmp_path / "odom.rrd")
    assert rotframes.load(tmp_path / "odom.rrd").n == run.n
