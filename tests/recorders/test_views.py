"""Display scales per view, view coordinates per frame, story series, the Foxglove layout
(every message path resolves against the file's protobuf schemas), frame names."""

from __future__ import annotations

import importlib
import json
import math
from pathlib import Path

import numpy as np
import pytest
from google.protobuf import descriptor_pb2, descriptor_pool
from google.protobuf.descriptor import FieldDescriptor
from mcap.reader import make_reader

import rotframes
from rotframes import display
from rotframes.cli import main
from rotframes.formats.mcap import plots as foxglove
from rotframes.formats.rrd.blueprint import blueprint
from rotframes.recorders import write_mcap
from rotframes.scenarios import all_scenarios, get

SCENARIOS = [s.name for s in all_scenarios()]


def test_each_view_is_sized_from_what_it_shows() -> None:
    """Foucault: S from r and b (|b| = R_E), S' from r' and the pivot O' (the 67 m string)."""
    run = rotframes.simulate("foucault", steps=300)
    scales = display.view_scales(run)
    assert scales["S"].size == pytest.approx(6.37e6, rel=1e-6)
    l = run.meta["params"]["l"]
    assert scales["Sp"].size == pytest.approx(math.hypot(l / 2, 1.0), rel=0.01)
    # the S' view's v' arrow is a fraction of the lab, not of the Earth
    vp = np.linalg.norm(run.in_Sp("vp_Sp"), axis=1).max()
    k = scales["Sp"].arrows["vp_Sp"]
    assert display.ARROW_FRACTION * scales["Sp"].size / 5 < k * vp <= (
        display.ARROW_FRACTION * scales["Sp"].size)
    # in S, v (≈ 300 m/s of the Earth's turning) sets the velocity scale: v' is a dot there
    v = np.linalg.norm(run["v_S"], axis=1).max()
    assert scales["S"].arrows["vp_Sp"] * vp < 1e-3 * scales["S"].size
    assert scales["S"].arrows["v_S"] * v <= display.ARROW_FRACTION * scales["S"].size
    assert scales["S"].arrows["r"] == scales["Sp"].arrows["rp"] == 1.0


@pytest.mark.parametrize(("scenario", "S", "Sp"), [
    ("foucault", "z-up", "NED"), ("simple-pendulum", "NED", "NED"),
    ("earth-surface", "z-up", "ENU"), ("turntable-spiral", "z-up", "z-up"),
    ("heavy-top", "z-up", "z-up"),
])
def test_view_coordinates_per_frame(scenario: str, S: str, Sp: str) -> None:
    run = rotframes.simulate(scenario, steps=50)
    assert display.coordinates(run) == {"S": S, "Sp": Sp}
    if Sp == "NED":  # the bob hangs along +z' (down) and the view's up is −z'
        assert (run.in_Sp("rp")[:, 2] > 0).all()
        assert display.eye_up("NED") == (0.0, 0.0, -1.0)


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
    groups = display.scale_groups({"v": 300.0, "vp": 0.3, "v_Sp": 0.29, "vp_S": 0.31, "z": 0.0})
    assert groups == [["v"], ["vp_S", "vp", "v_Sp", "z"]]
    assert display.scale_groups({"a": 1.0, "b": 20.0}) == [["b", "a"]]
    assert display.scale_groups({"a": 1.0, "b": 1e-3, "c": 1e-6}) == [["a"], ["b", "c"]]
    assert display.scale_groups({"a": 1.0, "b": 1e-3, "c": 1e-6}, most=3) == [["a"], ["b"], ["c"]]


def test_swing_plane_turns_at_the_foucault_rate() -> None:
    """On the platform (C.8.11: 77 s a turn) the swing plane seen in the turning lab goes
    round at the platform's rate, 2π/77 rad/s, against the closed form of the story plot."""
    run = rotframes.simulate("foucault", steps=4000, t_end=60.0, platform=True)
    (story,) = [s for s in display.story_series(run, np.arange(run.n))
                if s.path.endswith("swing_plane")]
    psi, expected = np.radians(story.values).T
    inner = (run.t > 10.0) & (run.t < 50.0)  # the estimate's window is whole here
    slope = np.polyfit(run.t[inner], psi[inner], 1)[0]
    assert slope == pytest.approx(np.polyfit(run.t, expected, 1)[0], rel=0.02)
    assert abs(slope) == pytest.approx(2 * math.pi / 77.0, rel=0.02)


def test_default_foucault_run_shows_the_swing_plane_turning() -> None:
    """The default run at the Pantheon (C.5.35) is long enough for the rosette: the swing
    plane the story plot draws turns by more than 20° at Ω sin λ, Ω = 2π/(23.9344699 h)."""
    run = rotframes.simulate("foucault")
    (story,) = [s for s in display.story_series(run, np.arange(run.n))
                if s.path.endswith("swing_plane")]
    psi = np.radians(story.values[:, 0])
    rate = 2 * math.pi / (23.9344699 * 3600) * math.sin(math.radians(48.8468))
    inner = (run.t > 20.0) & (run.t < run.t[-1] - 20.0)  # the estimate's window is whole
    slope = np.polyfit(run.t[inner], psi[inner], 1)[0]
    assert slope == pytest.approx(rate, rel=5e-3)
    turned = math.degrees(psi[inner][-1] - psi[inner][0])
    assert turned > 20.0 and turned == pytest.approx(math.degrees(rate * 7160.0), abs=0.5)
    assert run.n >= 16 * run.t[-1] / 16.42  # ≥ 16 samples a swing: the rosette is drawn


def test_larmor_story_draws_the_larmor_rate() -> None:
    """Larmor's theorem: the orbit in S is the S' orbit turning at ω_L = −qB/2m, so its line
    of apsides (found from r alone) follows the rate line, ω_L from the parameters here."""
    run = rotframes.simulate("larmor")
    p = run.meta["params"]
    spec = {d["key"]: d for d in run.meta["view"]["story"]}["orbit_axis"]
    assert spec["compare"] and [ln[1] for ln in spec["lines"]] == ["apsis:S:r",
                                                                   "rate:larmor_rate"]
    plots = {s.path.rsplit("/", 1)[1]: s for s in display.story_series(run, np.arange(run.n))}
    apsis, line = np.radians(plots["orbit_axis"].values).T
    wL = -p["q"] * p["B"] / (2 * p["mass"])
    assert np.polyfit(run.t, apsis, 1)[0] == pytest.approx(wL, rel=1e-6)
    assert np.polyfit(run.t, line, 1)[0] == pytest.approx(wL, rel=1e-12)
    assert abs(math.degrees(apsis[-1] - apsis[0])) > 200.0  # −0.2 rad/s over 20 s
    assert math.degrees(np.abs(apsis - line).max()) < 1e-4  # they agree to 2e-6°
    assert plots["orbit_axis_diff"].unit == "1e-6 deg"
    assert "orbit_axis" not in {s.path.rsplit("/", 1)[1] for s in display.story_series(
        rotframes.simulate("larmor", mode="rotor"), np.arange(50))}


def test_every_plot_has_a_unit() -> None:
    for name in ("foucault", "heavy-top", "dumbbell-satellite", "turntable-ant"):
        run = rotframes.simulate(name, steps=60)
        for s in display.story_series(run, np.arange(run.n)):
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
    from rotframes.formats.mcap.foxglove_layout import message_paths

    paths = message_paths(layout)
    assert len(paths) >= 30
    for p in paths:
        _resolve(p, descriptors, md)
    (three_d,) = [c for k, c in layout["configById"].items() if k.startswith("3D!")]
    assert three_d["followTf"] == "lab_up"
    size = display.view_scales(run)["Sp"].size  # the camera sees the S' view's scene
    cam = three_d["cameraState"]
    assert cam["distance"] == pytest.approx(3.0 * size)
    assert cam["near"] == pytest.approx(1e-3 * size, rel=0.01)  # near/far from the scene
    assert cam["far"] == pytest.approx(1e3 * size, rel=0.01)
    axes = three_d["scene"]["transforms"]  # the frame axes: half the scene, as in Rerun
    assert axes["axisScale"] * 0.154 == pytest.approx(foxglove.FOXGLOVE_AXIS * size, rel=0.01)
    for topic in three_d["topics"]:
        assert schema_names[topic] in ("foxglove.SceneUpdate", "foxglove.FrameTransform")
    assert three_d["topics"]["/rotframes/arrows_Sp"]["visible"]
    plots = [c for k, c in layout["configById"].items() if k.startswith("Plot!")]
    titles = [c["foxglovePanelTitle"] for c in plots]
    assert any(t.startswith("v:") for t in titles)
    assert any("(7.6a)" in t for t in titles) == ("F_coriolis" in run)
    for c in plots:  # at most 6 series, the unit in the title, a sane y range if given
        assert 1 <= len(c["paths"]) <= display.MAX_SERIES, c["foxglovePanelTitle"]
        assert c["foxglovePanelTitle"].endswith("]"), c["foxglovePanelTitle"]
        if "minYValue" in c:
            assert c["minYValue"] < c["maxYValue"]
    tabs = {t["title"] for c in layout["configById"].values() for t in c.get("tabs", [])}
    assert {"velocities", "accelerations", "scalars" if run.scalars else "velocities"} <= tabs
    if scenario == "heavy-top":  # the story plot, of the logged scalar θ
        assert "story" in tabs and any(t.startswith("nutation") for t in titles)


def _plot_fields(plot: dict) -> list[tuple[str, str]]:
    """(basis or "scalar", name) of each line of a Foxglove plot of foxglove.foxglove_plots."""
    return [(line["of"][0], line["of"][1]) for line in plot["lines"]]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_foxglove_plots_one_unit_six_series(scenario: str) -> None:
    """Every scenario has a story plot in Foxglove; every Foxglove plot: at most six series of
    one unit (one vector's components, or scalars of one declared unit), and a sane y range."""
    run = rotframes.simulate(scenario, steps=120)
    units = run.meta["view"].get("units", {})
    plots = foxglove.foxglove_plots(run, np.arange(run.n))
    assert any(p["tab"] == "story" for p in plots)  # every scenario has a story there too
    for plot in plots:
        fields = _plot_fields(plot)
        assert 1 <= len(fields) <= display.MAX_SERIES, plot["title"]
        vectors = {n for b, n in fields if b != "scalar"}
        scalars = [n for b, n in fields if b == "scalar"]
        if plot["tab"] != "story":
            assert len(vectors) <= 1 and not (vectors and scalars), plot["title"]
        assert len({units.get(n, "1") for n in scalars}) <= 1, plot["title"]
        assert len({display.unit(n) for n in vectors}) <= 1, plot["title"]
        if plot["range"] is not None:
            lo, hi = plot["range"]
            assert hi > lo


def test_foxglove_arrows_are_sized_per_scene(tmp_path: Path) -> None:
    """The arrows' shafts are a fixed fraction of their view (not 0.02 m everywhere): thick
    enough to see on Foucault's 67 m string, thin enough on the 0.25 m dipole."""
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    for scenario in ("foucault", "dipole-dumbbell"):
        run = rotframes.simulate(scenario, steps=80)
        log = tmp_path / f"{scenario}.mcap"
        write_mcap(run, log)
        with open(log, "rb") as f:
            _, _, msg = next(make_reader(f).iter_messages(topics=["/rotframes/arrows_Sp"]))
        update = SceneUpdate.FromString(msg.data)
        size = display.view_scales(run)["Sp"].size
        for entity in update.entities:
            for arrow in entity.arrows:
                assert arrow.shaft_diameter == pytest.approx(foxglove.FOXGLOVE_SHAFT * size)
                assert arrow.head_diameter == pytest.approx(3 * foxglove.FOXGLOVE_SHAFT * size)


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
    assert display.coordinates(run) == {"S": "z-up", "Sp": "z-up"}
    scales = display.view_scales(run)
    assert scales["S"].size > 0 and scales["Sp"].size > 0
    assert blueprint(run) is not None
    write_rrd(run, tmp_path / "odom.rrd")
    assert rotframes.load(tmp_path / "odom.rrd").n == run.n


# -- the plots: floors, series, units, the story (pure Python: no viewer) --------------------
def _plots(run) -> dict[str, tuple[str, object, str]]:
    """Every plot of the blueprint: origin -> (tab, the view's y range or None, title)."""
    bp = blueprint(run)
    out = {}
    tabs = bp.root_container.contents[1]
    for tab in tabs.contents:
        for view in tab.contents:
            axis = view.properties.get("ScalarAxis")
            rng = None if axis is None else axis.range.as_arrow_array().to_pylist()[0]
            out[view.origin] = (tab.name, rng, view.name)
    return out


def _runs() -> list[tuple[str, dict]]:
    return [(name, {}) for name in SCENARIOS] + [("larmor", {"mode": "rotor"})]


@pytest.mark.parametrize(("scenario", "params"), _runs())
def test_every_plot_keeps_its_floor_six_series_one_unit(scenario: str, params: dict) -> None:
    """From the blueprint and the series it plots, for every scenario: the displayed y range
    (the blueprint's ScalarAxis, or the data's own span where it has none) is never below the
    plot's floor, holds every value, and the floor is taken from the physics' scale (a fixed
    fraction of the largest value of the plot or of its family), not from round-off; at most
    six series a plot, one unit, in the title."""
    run = rotframes.simulate(scenario, steps=240, **params)
    plan = display.story_series(run, display.sample_indices(run.n))
    shown = _plots(run)
    assert {s.path for s in plan} == set(shown)
    for s in plan:
        tab, rng, title = shown[s.path]
        assert tab == s.tab
        v = s.values[np.isfinite(s.values)]
        lo, hi = (rng if rng is not None else (v.min(), v.max()))
        assert s.floor > 0 and hi - lo >= s.floor * (1 - 1e-12), (s.title, lo, hi, s.floor)
        assert lo <= v.min() and v.max() <= hi, s.title
        if s.names != ["difference"] and "/drift/" not in s.path:
            assert s.floor >= display.FLOOR_FRACTION * np.abs(v).max() * (1 - 1e-12), s.title
        assert 1 <= len(s.names) <= display.MAX_SERIES, s.title
        assert s.title.count("[") == 1 and s.title.endswith(f"[{s.unit}]"), s.title
        assert title.startswith(s.title.rpartition(" [")[0]) and title.endswith(f"[{s.unit}]")


@pytest.mark.parametrize(("scenario", "params"), _runs())
def test_every_scenario_has_a_story_plot(scenario: str, params: dict) -> None:
    """The story tab comes first and holds the scenario's own plot(s), declared with it."""
    run = rotframes.simulate(scenario, steps=120, **params)
    declared = {p.key for p in get(scenario).display.story}
    story = [s for s in display.story_series(run, display.sample_indices(run.n))
             if s.tab == "story"]
    assert story and {s.path.rpartition("/")[2].removesuffix("_diff") for s in story} <= declared
    tabs = blueprint(run).root_container.contents[1]
    assert tabs.contents[0].name == "story" and tabs.active_tab is not None


def test_a_constant_is_drawn_constant_with_its_scale() -> None:
    """tethered-pair: the tension and 3mω²Δr agree to ~1e-13 N on 2.1e-3 N; the pair is drawn
    flat mid-plot on a range of 1e-3 of the tension (not zoomed into round-off), and their
    difference on its own plot, in fN, with its size in the title."""
    run = rotframes.simulate("tethered-pair", steps=240)
    plan = {s.path: s for s in display.story_series(run, display.sample_indices(run.n))}
    pair, diff = plan["views/story/tension"], plan["views/story/tension_diff"]
    T = run.scalars["tension"]
    lo, hi = pair.display_range()
    assert hi - lo == pytest.approx(1e-3 * T.max())
    assert lo < T.min() and T.max() < hi
    worst = np.abs(T - run.scalars["tension_linear"]).max()
    assert diff.unit == "fN" and f"at most {worst:.2g} N" in diff.title
    idx = display.sample_indices(run.n)
    assert np.allclose(diff.values[:, 0] * 1e-15,
                       (T - run.scalars["tension_linear"])[idx], rtol=1e-12, atol=0)


def test_small_offsets_and_round_off_sizes() -> None:
    """dumbbell-cog's r_cog − b0 = 0.0285 m is drawn on a range of its own size, not ±1 m;
    turntable-flying-ant's |a| ≈ 1e-16 m/s² (a free particle) shares the plot of the cross
    accelerations, drawn as zero, and gets no plot of its own."""
    run = rotframes.simulate("dumbbell-cog", steps=240)
    idx = display.sample_indices(run.n)
    (cog,) = [s for s in display.story_series(run, idx) if s.path.endswith("cog")]
    lo, hi = cog.display_range()
    d = run.scalars["dr_cog"]
    assert lo < d.min() <= d.max() < hi and hi - lo < 0.01 * d.max()
    assert f"constant: {d[0]:.6g} [m]" in display.plot_title(cog)  # a flat line says its value
    run = rotframes.simulate("turntable-flying-ant", steps=240)
    assert np.abs(run["a_SS"]).max() < 1e-12
    accel = [s for s in display.story_series(run, display.sample_indices(run.n))
             if s.path.startswith("views/accelerations/r") and "|a|" in s.names]
    (plot,) = accel
    assert len(plot.names) > 1 and not plot.path.endswith("/1")


def test_conserved_quantities_are_shown_as_their_drift() -> None:
    """heavy-top: E (conserved; the kinetic energy T is not) appears only as ΔE/|E0| (floor
    1e-12: ulp noise stays flat), with E0 in the title; the spin ψ is wrapped to ±180°, the
    precession φ unwrapped."""
    run = rotframes.simulate("heavy-top", steps=400)
    plan = display.story_series(run, display.sample_indices(run.n))
    drift = {s.path.rpartition("/")[2]: s for s in plan if "/drift/" in s.path}
    assert set(drift) == {"E"} and "E" in run.meta["conserved"]
    E = run.scalars["E"][display.sample_indices(run.n)]
    assert np.allclose(drift["E"].values[:, 0], (E - E[0]) / abs(E[0]), rtol=0, atol=1e-15)
    assert drift["E"].floor == display.ROUNDOFF and f"{E[0]:.7g}" in drift["E"].title
    scalar_names = [n for s in plan if s.tab == "scalars" and "/drift/" not in s.path
                    for n in s.names]
    assert "E" not in scalar_names and "T" in scalar_names
    (spin,) = [s for s in plan if s.path.endswith("deg_spin")]
    assert spin.values.min() >= -180 and spin.values.max() < 180
    assert np.abs(np.degrees(run.scalars["psi"])).max() > 1000  # it did turn many times
    (az,) = [s for s in plan if s.path.endswith("deg_azimuth")]
    assert (np.diff(az.values[:, 0]) > -1.0).all()  # precession: unwrapped, no jumps


def test_angle_kinds_closed_forms() -> None:
    """Spin angles wrap to [−π, π); azimuths unwrap; a line's direction unwraps mod π; the
    unwrapping continues from block to block."""
    assert display.angle_shown(np.array([3.5 * math.pi]), "spin")[0] == pytest.approx(-math.pi / 2)
    az = display.angle_shown(np.array([3.1, -3.1]), "azimuth")
    assert az[1] == pytest.approx(2 * math.pi - 3.1)
    line = display.angle_shown(np.array([math.pi / 2 - 0.01, -math.pi / 2 + 0.01]), "axial")
    assert line[1] == pytest.approx(math.pi / 2 + 0.01)
    state: dict = {}
    theta = np.linspace(0.0, 20.0, 401)  # turning at 1 rad per unit
    wrapped = (theta + math.pi) % (2 * math.pi) - math.pi
    a = display.angle_shown(wrapped[:200], "azimuth", state, "k")
    b = display.angle_shown(wrapped[200:], "azimuth", state, "k")
    assert np.allclose(np.concatenate([a, b]), theta, atol=1e-12)


def test_scaled_units() -> None:
    assert display.scaled_unit(1.6e-13, "N") == (1e-15, "fN")
    assert display.scaled_unit(0.017, "deg") == (1e-3, "1e-3 deg")
    assert display.scaled_unit(5.0, "m") == (1.0, "m")
    assert display.scaled_unit(0.0, "m") == (1.0, "m")


def test_equinox_precession_at_the_source_rate() -> None:
    """The story plot of equinoxes shows λ of the spin axis against the line of the source's
    rate, Ω_p ≈ −(3/2)(n²/ω_s) H cos ε (I.8.7): over one whole orbit (the default run), where
    the semi-annual nutation comes back to zero, λ turns by Ω_p T to 0.5%; the nutation in
    between is the difference plot."""
    run = rotframes.simulate("equinoxes", steps=2001)
    (story,) = [s for s in display.story_series(run, np.arange(run.n))
                if s.path.endswith("story/precession")]
    p = run.meta["params"]
    rate = -1.5 * p["n"] ** 2 / p["omega_s"] * p["H"] * math.cos(math.radians(p["epsilon"]))
    lam = np.radians(story.values[:, 0])
    assert (lam[-1] - lam[0]) / run.t[-1] == pytest.approx(rate, rel=5e-3)
    turned = abs(story.values[-1, 1] - story.values[0, 1])
    assert turned == pytest.approx(abs(np.degrees(rate) * run.t[-1]), rel=1e-9)
    assert turned > 0.2  # degrees: visible on a plot whose floor is 1e-3 of 90°


def test_display_is_declared_not_keyed_by_name() -> None:
    """The display layer names no scenario: the story, the top views and the units come from the
    registration (meta["view"]), so a run renamed keeps its plots."""
    import inspect
    import pkgutil

    from rotframes.run import Run

    source = "".join(inspect.getsource(importlib.import_module(f"rotframes.display.{m.name}"))
                     for m in pkgutil.iter_modules(display.__path__))
    source += inspect.getsource(foxglove) + inspect.getsource(importlib.import_module(
        "rotframes.formats.rrd.blueprint"))
    for s in all_scenarios():
        assert f'"{s.name}"' not in source, s.name
    run = rotframes.simulate("spherical-pendulum", steps=120)
    meta = run.meta
    meta["scenario"] = "someone-elses-pendulum"
    renamed = Run(run.t, run.R, run.vectors, meta, scalars=run.scalars)
    assert [s.path for s in display.story_series(renamed, np.arange(renamed.n))] == [
        s.path for s in display.story_series(run, np.arange(run.n))]
    assert [t.title for t in display.top_views(renamed, np.arange(renamed.n))] == [
        "the bob seen from above (N up) [m]"]
    # streaming ability is the registration's ``sliceable`` (tests/cli/test_stream.py holds
    # every scenario registered so to its slices), never a list of names here


def test_recorded_story_data_lies_in_its_plot(tmp_path: Path) -> None:
    """From the recorded .rrd: the values of a story entity are those of the plan, inside the
    y range the embedded blueprint gives it (tethered-pair: a constant drawn flat)."""
    from rotframes.formats.rrd.writer import display_mask
    from rotframes.recorders import write_rrd
    from tests.helpers import rrd_chunks

    run = rotframes.simulate("tethered-pair", steps=240)
    write_rrd(run, tmp_path / "t.rrd")
    (rb,) = rrd_chunks(tmp_path / "t.rrd", "views/story/tension")
    values = rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 2)
    shown = np.flatnonzero(display_mask(np.arange(run.n)))
    assert np.array_equal(values[:, 0], run.scalars["tension"][shown])
    assert np.array_equal(values[:, 1], run.scalars["tension_linear"][shown])
    _, rng, title = _plots(run)["views/story/tension"]
    assert rng is not None and rng[0] < values.min() and values.max() < rng[1]


@pytest.mark.parametrize("scenario", SCENARIOS)
def test_drifts_only_of_conserved_quantities(scenario: str) -> None:
    """A scalar is drawn as a relative drift only if the scenario's physics conserves it (its
    ``meta["conserved"]``, which the checks hold it to)."""
    run = rotframes.simulate(scenario, steps=60)
    declared = get(scenario).display.conserved
    assert set(declared) <= set(run.meta.get("conserved") or {}), declared


def test_top_views_of_a_last_lone_sample(tmp_path: Path) -> None:
    """The top views are decided from the first block: a last sample written alone at close
    (not a display sample) still has its points, though one point does not 'move'."""
    from rotframes.formats.rrd.writer import DISPLAY_DENSE, display_mask
    from rotframes.recorders import write_rrd

    n = 2 * DISPLAY_DENSE + 2
    assert not display_mask(np.array([n - 1]))[0]
    run = rotframes.simulate("turntable-spiral", steps=n)
    write_rrd(run, tmp_path / "s.rrd")
    assert rotframes.load(tmp_path / "s.rrd").n == n
