"""A rosbag2 storage file copied out of its bag folder (no metadata.yaml), written by rosbags'
writer: detected by its content and checked through the same reader as the folder, with the
same verdicts; an SQLite database that is no rosbag2 is not taken for one."""

from __future__ import annotations

import json
import shutil
import sqlite3
from pathlib import Path

import pytest

from rotframes.cli import main
from rotframes.formats.registry import detect
from tests.replay.foreign.motions import Sampling
from tests.replay.foreign.test_foreign_cli import write_log


def _report(capsys: pytest.CaptureFixture[str], path: Path) -> tuple[int, dict]:
    code = main(["check", str(path), "--json", "-"])
    doc = json.loads(capsys.readouterr().out)
    doc.pop("source")
    for c in doc["checks"]:
        c.pop("source", None)
        c["detail"] = c["detail"].replace(str(path), "FILE")
    return code, doc


def test_a_loose_db3_is_read_as_its_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = write_log(tmp_path / "bag", "diff-drive", Sampling(duration=5.0), writer="rosbag2")
    loose = tmp_path / "loose"
    loose.mkdir()
    db3 = Path(shutil.copy(next(bag.glob("*.db3")), loose / "copied.db3"))
    other = Path(shutil.copy(db3, loose / "no_suffix"))
    assert detect(db3).kind == detect(other).kind == "rosbag2"
    code, folder = _report(capsys, bag)
    assert code == 0 and folder["verdict"] == "pass"
    for f in (db3, other):
        assert _report(capsys, f) == (code, folder)
    assert sorted(p.name for p in loose.iterdir()) == ["copied.db3", "no_suffix"]  # no journal


def test_an_sqlite_file_that_is_no_bag(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "notes.db3"
    con = sqlite3.connect(f)
    con.execute("CREATE TABLE notes(id INTEGER, text TEXT)")
    con.commit()
    con.close()
    assert detect(f).format is None
    assert main(["check", str(f)]) == 2
    assert "not a recognised log" in capsys.readouterr().err
