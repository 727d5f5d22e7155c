"""The registry: one list of formats and extensions, detection once per file, a new format
joining with one entry."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import rotframes
from rotframes.errors import FileFormatError, RecordError
from rotframes.formats import registry
from rotframes.formats.base import Detected, Format
from rotframes.formats.read import read_foreign
from rotframes.formats.selection import Selection
from rotframes.formats.streams import ForeignLog, PoseStream


def test_the_extensions_are_those_of_the_formats_rotframes_writes() -> None:
    assert registry.EXTENSIONS == (".rrd", ".mcap")
    for fmt in registry.FORMATS:
        if fmt.extensions:  # a format rotframes writes reads its own logs back
            assert fmt.writer is not None and fmt.native is not None and fmt.native_kinds
    assert [f.name for f in registry.FORMATS if f.viewers] == ["rrd"]
    assert registry.output_format("a/b.mcap").name == "mcap"
    assert registry.output_format("a/b.mcap.part") is None
    assert registry.by_extension("a/b.mcap.part").name == "mcap"
    assert registry.by_extension("b.txt") is None


def test_detection_names_format_and_kind(tmp_path: Path) -> None:
    run = rotframes.simulate("turntable-spiral", steps=101)
    for name, fmt, kind in (("own.mcap", "mcap", "rotframes"), ("own.rrd", "rrd", "rrd")):
        path = tmp_path / name
        rotframes.record(run, path)
        found = registry.detect(path)
        assert (found.format.name, found.kind, found.native, found.foreign) == \
            (fmt, kind, True, False)
    text = tmp_path / "traj.txt"
    text.write_text("1.0 0 0 0 0 0 0 1\n2.0 1 0 0 0 0 0 1\n")
    found = registry.detect(text)
    assert (found.format.name, found.kind, found.native, found.foreign) == \
        ("tum", "tum", False, True)
    empty = tmp_path / "empty.bin"
    empty.write_bytes(b"")
    assert registry.detect(empty).format is None and registry.detect(empty).kind == "unknown"


def test_detection_is_remembered_for_the_file_as_it_is(tmp_path: Path,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """Detected once per file: a second call does not sniff again; a rewritten file does."""
    path = tmp_path / "traj.txt"
    path.write_text("1.0 0 0 0 0 0 0 1\n")
    calls = []
    tum = registry.by_name("tum")
    counting = Format("tum", lambda p, h: calls.append(p) or tum.sniff(p, h),
                      foreign=tum.foreign)
    monkeypatch.setattr(registry, "FORMATS", tuple(
        counting if f.name == "tum" else f for f in registry.FORMATS))
    registry._SEEN.clear()
    assert registry.detect(path).kind == "tum"
    assert registry.detect(str(path)).kind == "tum"
    assert len(calls) == 1
    path.write_text("not a trajectory at all\n")
    assert registry.detect(path).kind == "unknown" and len(calls) == 2


def test_a_new_foreign_format_is_one_entry(tmp_path: Path,
                                           monkeypatch: pytest.MonkeyPatch) -> None:
    """A format the registry did not know: its sniff and reader in one Format line, and
    read_foreign and rotframes.load take it (what a PX4 ULog or KITTI reader adds)."""
    magic = b"TOYPOSE1"

    def sniff(path: Path, head: bytes) -> str | None:
        return "toy" if head.startswith(magic) else None

    def read_toy(found: Detected, selection: Selection) -> ForeignLog:
        path, kind = str(found.path), found.kind
        values = np.frombuffer(found.path.read_bytes()[len(magic):], dtype="<f8")
        t_s = values.reshape(-1, 1)
        n = len(t_s)
        position = np.hstack([t_s, np.zeros((n, 2))])
        quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
        t_ns = np.round(t_s[:, 0] * 1e9).astype(np.int64)
        return ForeignLog(path, kind, (("toy", "toy/Pose"),),
                          poses=(PoseStream("toy x", "world", "body", t_ns, position, quat),))

    toy = Format("toy", sniff, foreign=lambda: read_toy)
    monkeypatch.setattr(registry, "FORMATS", (*registry.FORMATS, toy))
    path = tmp_path / "walk.toy"
    path.write_bytes(magic + np.linspace(0.0, 2.0, 201).astype("<f8").tobytes())
    found = registry.detect(path)
    assert found.format is toy and found.foreign
    log = read_foreign(found)
    assert log.format == "toy" and len(log.poses[0].t_ns) == 201
    run = rotframes.load(path)
    assert run.n == 201 and np.allclose(run["b"][:, 0], np.linspace(0.0, 2.0, 201))


def test_outputs_take_only_the_registry_extensions(tmp_path: Path) -> None:
    run = rotframes.simulate("turntable-spiral", steps=11)
    with pytest.raises(RecordError, match=r"unknown extension '\.txt'; use \.rrd or \.mcap"):
        rotframes.record(run, tmp_path / "run.txt")
    with pytest.raises(FileFormatError, match=r"expected \.rrd or \.mcap"):
        from rotframes.replay.load import load_file

        (tmp_path / "x.bin").write_bytes(b"RRF2" + bytes(100))
        load_file(tmp_path / "x.bin")


def test_the_light_mcap_constants_are_the_layout_s() -> None:
    """The MCAP sniff's magic and state topic (kept light: no protobuf import to detect a
    file) are the layout's."""
    from rotframes.formats.mcap import layout, sniff

    assert sniff.MCAP_MAGIC == layout.MCAP0_MAGIC and sniff.STATE_TOPIC == layout.STATE_TOPIC
