"""Outputs never destroy inputs, and bad inputs are one line (issue 22), through the CLI.

Every output option (``-o``, ``--json``, ``--residuals``, a layout, a figure) goes through one
guard (``rotframes.formats.files.output_path``): an output that is an input is refused even
with ``--force`` (also under another name: a symlink, a hard link), an existing file only with
``--force``.  Logs come from ``rotframes record``, the schemaless / malformed MCAP files from
the ``mcap`` library's own writer.
"""

from __future__ import annotations

import json
import os
import time

import pytest

from rotframes.cli import main
from rotframes.formats.mcap.layout import METADATA_NAME


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture()
def logs(tmp_path):
    assert main(["record", "turntable-spiral", "--steps", "301", "-o", str(tmp_path / "r.rrd"),
                 "-o", str(tmp_path / "r.mcap")]) == 0
    return tmp_path


def _same(logs, names):
    return {n: (logs / n).read_bytes() for n in names}


@pytest.mark.parametrize("argv", [
    ["foxglove-layout", "{d}/r.mcap", "-o", "{d}/r.mcap"],
    ["foxglove-layout", "{d}/r.mcap", "-o", "{d}/link.mcap", "--force"],
    ["check", "{d}/r.mcap", "--json", "{d}/r.mcap", "--force"],
    ["check", "{d}/r.rrd", "--residuals", "{d}/r.rrd", "--force"],
    ["check", "{d}/r.rrd", "{d}/r.mcap", "--json", "{d}/hard.mcap", "--force"],
    ["import", "{d}/r.mcap", "-o", "{d}/r.mcap", "--force"],
    ["plot", "{d}/r.rrd", "-o", "{d}/png.png", "--force"],
])
def test_an_output_that_is_an_input_is_refused(capsys, logs, argv):
    (logs / "link.mcap").symlink_to(logs / "r.mcap")
    os.link(logs / "r.mcap", logs / "hard.mcap")
    (logs / "png.png").symlink_to(logs / "r.rrd")
    before = _same(logs, ["r.rrd", "r.mcap"])
    code, _out, err = _run(capsys, *[a.format(d=logs) for a in argv])
    assert code == 2 and "is the input" in err and len(err.strip().splitlines()) == 1, err
    assert _same(logs, ["r.rrd", "r.mcap"]) == before


@pytest.mark.parametrize("argv,out", [
    (["check", "{d}/r.mcap", "--json", "{d}/x.json"], "x.json"),
    (["check", "{d}/r.rrd", "--residuals", "{d}/x.rrd"], "x.rrd"),
    (["foxglove-layout", "{d}/r.mcap", "-o", "{d}/x.json"], "x.json"),
    (["plot", "{d}/r.mcap", "-o", "{d}/x.png"], "x.png"),
])
def test_an_existing_output_needs_force(capsys, logs, argv, out):
    target = logs / out
    target.write_bytes(b"keep me")
    code, _o, err = _run(capsys, *[a.format(d=logs) for a in argv])
    assert code == 2 and "exists (use --force" in err
    assert target.read_bytes() == b"keep me"
    code, _o, err = _run(capsys, *[a.format(d=logs) for a in argv], "--force")
    assert code in (0, 1), err
    assert target.read_bytes() != b"keep me" and not (logs / (out + ".part")).exists()


def test_json_output_never_follows_a_symlink_into_another_file(capsys, logs):
    victim = logs / "victim.txt"
    victim.write_text("precious")
    (logs / "x.json").symlink_to(victim)
    code, _o, _e = _run(capsys, "check", logs / "r.mcap", "--json", logs / "x.json", "--force")
    assert code == 0 and victim.read_text() == "precious"
    assert json.loads((logs / "x.json").read_text())["ok"] is True  # the link was replaced
    assert not (logs / "x.json").is_symlink()


def test_record_again_after_a_kill_keeps_the_part(capsys, tmp_path):
    part = tmp_path / "run.mcap.part"
    part.write_bytes(b"recoverable")
    code, _o, err = _run(capsys, "record", "turntable-spiral", "--steps", "50", "-o",
                         tmp_path / "run.mcap", "--force")
    assert code == 2 and "run.mcap.part: exists" in err and part.read_bytes() == b"recoverable"


def test_record_dt_subnormal_is_one_line(capsys):
    code, _o, err = _run(capsys, "record", "turntable-spiral", "--dt", "1e-320", "-o", "x.mcap")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "more than" in err


def _fifo_cases(tmp_path):
    os.mkfifo(tmp_path / "f.mcap")
    os.mkfifo(tmp_path / "t.txt")
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    os.mkfifo(bag / "bag_0.mcap")
    return [["import", tmp_path / "t.txt", "-o", tmp_path / "o.mcap"],
            ["import", bag, "-o", tmp_path / "o.mcap"],
            ["foxglove-layout", tmp_path / "f.mcap", "-o", tmp_path / "l.json"],
            ["check", tmp_path / "f.mcap"]]


def test_fifos_are_refused_at_once(capsys, tmp_path):
    for argv in _fifo_cases(tmp_path):
        t0 = time.monotonic()
        code, _o, err = _run(capsys, *argv)
        assert code == 2 and "named pipe" in err and time.monotonic() - t0 < 10, argv


def _mcap(path, metadata=None, schemaless=False):
    from mcap.writer import Writer

    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        sid = 0 if schemaless else w.register_schema("rotframes.KinematicState", "protobuf",
                                                      b"")
        ch = w.register_channel("/rotframes/state", "protobuf", sid)
        w.add_message(ch, 0, b"", 0)
        if metadata is not None:
            w.add_metadata(METADATA_NAME, metadata)
        w.finish()
    return path


@pytest.mark.parametrize("metadata,schemaless", [
    ({"vectors": '["r"]'}, True),
    ({"vectors": "[not json"}, False),
    ({"vectors": "[" * 5000 + "]" * 5000}, False),
    ({"vectors": '{"r": 1}'}, False),
    ({"vectors": '["r", 3]'}, False),
    ({"frames": '["S", "Sp"]'}, False),
    ({"frames": '{"S": 1, "Sp": "b"}'}, False),
    ({"view_sizes": '{"S": "big", "Sp": 1}'}, False),
    ({"meta": "[]"}, False),
    ({"scalars": "null"}, False),
])
def test_foxglove_layout_on_malformed_logs_is_one_line(capsys, tmp_path, metadata, schemaless):
    path = _mcap(tmp_path / "m.mcap", {"schema_version": "1", **metadata}, schemaless)
    code, _o, err = _run(capsys, "foxglove-layout", path, "-o", tmp_path / "l.json")
    if metadata == {"vectors": '["r"]'}:  # schemaless but well-formed: a layout
        assert code == 0, err
        return
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    assert "rotframes metadata" in err
