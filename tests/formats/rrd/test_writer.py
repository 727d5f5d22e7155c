"""Run -> .rrd: the entities, timelines, properties and blueprint the writer logs, read
with rerun's own reader."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from rerun.chunk import RrdReader

import rotframes
from rotframes.formats.rrd import writer as rec_rrd
from rotframes.formats.rrd.layout import LAYOUT
from rotframes.formats.rrd.reader import read_rrd, read_rrd_header
from rotframes.formats.rrd.writer import display_steps
from rotframes.kinematics import cross
from rotframes.recorders import write_rrd
from rotframes.run import Run
from rotframes.schemas.time import ns_from_seconds
from tests.helpers import rrd_chunks, write_rrd_file


def test_multiple_blocks_and_progress(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setattr(rec_rrd, "BLOCK_ROWS", 64)
    run = rotframes.simulate("turntable-ant", steps=300)
    calls: list[tuple[int, int]] = []
    path = tmp_path / "blocks.rrd"
    write_rrd(run, path, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(64, 300), (128, 300), (192, 300), (256, 300), (300, 300)]
    assert read_rrd(path) == run
    assert len(rrd_chunks(path, f"{LAYOUT.vectors_S}/velocities/natural")) == 5

RERUN = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))



# -- layout -------------------------------------------------------------------------------------
def test_rerun_rrd_verify_passes(rrd_spiral_file: Path) -> None:
    out = subprocess.run([RERUN, "rrd", "verify", str(rrd_spiral_file)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stdout + out.stderr


def test_t_timeline_is_rounded_nanoseconds(tmp_path: Path) -> None:
    # 0.1234567896 s is 123456789.6 ns: rounding gives ...790, truncation ...789
    t = np.array([0.0, 0.1234567896, 0.2000000004, 1.0000000006])
    base = rotframes.simulate("turntable-rest", steps=4)
    run = Run(t, base.R, base.vectors, base.meta)
    path = write_rrd_file(run, tmp_path)
    assert list(ns_from_seconds(t)) == [0, 123456790, 200000000, 1000000001]
    for entity in (LAYOUT.t, f"{LAYOUT.vectors_S}/positions", LAYOUT.frame_Sp):
        (rb,) = rrd_chunks(path, entity)
        ns = rb.column("t").cast("int64").to_numpy()
        assert list(ns) == [0, 123456790, 200000000, 1000000001], entity
        assert list(rb.column("step").to_numpy()) == [0, 1, 2, 3]
    (rb,) = rrd_chunks(path, LAYOUT.t)
    assert np.array_equal(rb.column("Scalars:scalars").flatten().to_numpy(), t)


def test_layout_entities_and_values(rrd_spiral: Run, rrd_spiral_file: Path) -> None:
    summary = RrdReader(rrd_spiral_file).store().summary()
    for entity in ("world", "world/Sp", "world/Sp/R", "meta/t", "split",
                   "world/vectors/frame", "world/vectors/positions",
                   "world/vectors/velocities/natural", "world/vectors/velocities/cross",
                   "world/vectors/accelerations/natural", "world/vectors/accelerations/cross",
                   "world/vectors/dynamics", "world/Sp/vectors/velocities/cross",
                   "world/arrows/v_S", "world/Sp/arrows/vp_Sp", "world/particle",
                   "world/Sp/particle", "world/path", "world/Sp/path"):
        assert f"/{entity} " in summary, entity
    assert "ViewCoordinates:xyz" in summary and "Transform3D:mat3x3" in summary
    (rb,) = rrd_chunks(rrd_spiral_file, "world/vectors/velocities/cross")
    packed = rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 6)
    assert np.array_equal(packed[:, :3], rrd_spiral["v_Sp"])
    assert np.array_equal(packed[:, 3:], rrd_spiral["vp_S"])
    (rb,) = rrd_chunks(rrd_spiral_file, "world/Sp/R")
    assert np.array_equal(rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 3, 3),
                          rrd_spiral.R)


def test_frame_transform_is_parent_from_child(rrd_spiral: Run, rrd_spiral_file: Path) -> None:
    """world/Sp maps S' components to S: (p) = Rᵀ (p)' + b (1.1.2, 6.1)."""
    (rb,) = rrd_chunks(rrd_spiral_file, LAYOUT.frame_Sp)
    steps = rb.column("step").to_numpy()
    assert np.array_equal(steps, display_steps(rrd_spiral.n))
    mat = rb.column("Transform3D:mat3x3").flatten().flatten().to_numpy().reshape(-1, 3, 3)
    M = np.transpose(mat, (0, 2, 1))  # stored column-major
    b = rb.column("Transform3D:translation").flatten().flatten().to_numpy().reshape(-1, 3)
    rp_Sp = rrd_spiral.in_Sp("rp")[steps]
    r_S = np.einsum("nij,nj->ni", M, rp_Sp) + b
    assert np.allclose(r_S, rrd_spiral["r"][steps], atol=1e-5)


def test_acceleration_split_sums_to_a(rrd_spiral: Run, rrd_spiral_file: Path) -> None:
    (rb,) = rrd_chunks(rrd_spiral_file, LAYOUT.split)
    terms = rb.column("Scalars:scalars").flatten().to_numpy().reshape(-1, 6, 3)
    a, ap, euler, coriolis, centripetal, frame = np.moveaxis(terms, 1, 0)
    assert np.array_equal(a, rrd_spiral["a_SS"])
    assert np.array_equal(coriolis, 2 * cross(rrd_spiral["omega"], rrd_spiral["vp_Sp"]))
    assert np.allclose(ap + euler + coriolis + centripetal + frame, a, rtol=0, atol=1e-12)


def test_properties_meta_and_end_marker(rrd_spiral: Run, rrd_spiral_file: Path) -> None:
    header = read_rrd_header(rrd_spiral_file)
    assert header.rows == rrd_spiral.n and header.complete
    assert header.meta == rrd_spiral.meta
    props = {c.entity_path: c.to_record_batch() for c in RrdReader(rrd_spiral_file).store().stream()
             if c.entity_path.startswith("/__properties")}
    scen = props["/__properties/scenario"]
    assert scen.column("name")[0].as_py() == ["turntable-spiral"]
    assert scen.column("Omega")[0].as_py() == [rrd_spiral.meta["params"]["Omega"]]
    meta = json.loads(props["/__properties/rotframes"].column("meta_json")[0].as_py()[0])
    assert meta == rrd_spiral.meta


def test_blueprint_is_embedded(rrd_spiral_file: Path) -> None:
    reader = RrdReader(rrd_spiral_file)
    (bp,) = reader.blueprints()
    origins, names = set(), []
    for chunk in reader.stream(store=bp):
        cols = chunk.to_record_batch().to_pydict()
        for value in cols.get("ViewBlueprint:space_origin", []):
            origins.update(value or [])
        for value in cols.get("ViewBlueprint:display_name", []):
            names.extend(value or [])
    assert {"world", "world/Sp", "world/vectors/velocities/natural",
            "world/vectors/velocities/cross", "world/vectors/accelerations/natural",
            "world/vectors/accelerations/cross", "split"} <= origins
    text = " ".join(names)
    assert "a'_S'S" in text and "v'_S" in text  # catalogue labels in the view names


def test_unwritable_path(rrd_spiral: Run, tmp_path: Path) -> None:
    from rotframes.errors import RecordError

    with pytest.raises(RecordError, match="does not exist"):
        write_rrd(rrd_spiral, tmp_path / "no" / "such" / "dir.rrd")
    with pytest.raises(RecordError, match="is a directory"):
        write_rrd(rrd_spiral, tmp_path)
