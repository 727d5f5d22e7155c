"""``--json -``: the JSON document on standard output and nothing else there (``jq`` reads
it), the text report on standard error, a ``schema`` key in every document; for one log, many,
a fleet, ``inspect`` and ``info``."""

from __future__ import annotations

import json
import logging
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rotframes.cli import main
from tests.replay.foreign.motions import Sampling
from tests.replay.foreign.test_foreign_cli import write_log


@pytest.fixture(scope="module")
def logs(tmp_path_factory: pytest.TempPathFactory) -> Path:
    d = tmp_path_factory.mktemp("json")
    assert main(["record", "turntable-ant", "--steps", "201", "-o", str(d / "a.mcap"),
                 "-o", str(d / "a.rrd")]) == 0
    write_log(d / "robot.mcap", "diff-drive", Sampling(duration=5.0))  # mcap_ros2's writer
    return d


def test_check_json_stdout_is_the_report_alone(logs: Path,
                                               capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["check", str(logs / "robot.mcap"), "--json", "-"]) == 0
    out, err = capsys.readouterr()
    doc = json.loads(out)  # the whole of stdout is one JSON document
    assert doc["schema"] == "rotframes.check/1" and doc["verdict"] == "pass"
    assert "robot.mcap: 500 samples" in err and "PASS  measured" in err
    assert not (logs / "-").exists()
    # without --json - the text goes to stdout, as before
    assert main(["check", str(logs / "robot.mcap")]) == 0
    out, err = capsys.readouterr()
    assert "PASS  measured" in out and err == ""


def test_check_json_stdout_of_many_logs(logs: Path, capsys: pytest.CaptureFixture[str],
                                        tmp_path: Path) -> None:
    """One document per log (a list), each with its schema; an unreadable one an error entry."""
    junk = tmp_path / "junk.txt"
    junk.write_text("not a log\n")
    code = main(["check", str(logs / "a.rrd"), str(logs / "a.mcap"), str(junk), "--json", "-"])
    out, err = capsys.readouterr()
    assert code == 2
    docs = json.loads(out)
    assert [d["schema"] for d in docs] == ["rotframes.check/1"] * 3
    assert [d["verdict"] for d in docs] == ["pass", "pass", "error"]
    assert "junk.txt: not a recognised log" in docs[2]["error"]
    assert err.count("-> PASS") == 2 and "rotframes check: error:" in err


def test_inspect_and_info_json_stdout(logs: Path, capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["inspect", logs / "a.mcap", "--at", "1", "--json"],
                 ["inspect", logs / "a.mcap", "--at", "1", "--json", "-"],
                 ["info", logs / "robot.mcap", "--json"]):
        assert main([str(a) for a in argv]) == 0
        out, _err = capsys.readouterr()
        doc = json.loads(out)
        assert doc["schema"] == f"rotframes.{argv[0]}/1"
    assert doc["check"]["pose"] == "/odom pose.pose"


def test_fleet_json_stdout(logs: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster:
        code = main(["check", str(logs / "a.mcap"), str(logs / "robot.mcap"),
                     "--scheduler", cluster.scheduler_address, "--json", "-"])
    out, err = capsys.readouterr()
    assert code == 0
    doc = json.loads(out)
    assert doc["schema"] == "rotframes.fleet/1" and doc["verdict"] == "pass"
    assert len(doc["files"]) == 2 and "2 files: 2 passed" in err


@pytest.mark.skipif(shutil.which("jq") is None, reason="jq is not installed")
def test_jq_reads_the_pipe(logs: Path) -> None:
    """The console command in a pipe into ``jq``: stdout parses, the text is on stderr."""
    cmd = [sys.executable, "-m", "rotframes.cli", "check", str(logs / "robot.mcap"), "--json",
           "-"]
    check = subprocess.run(cmd, capture_output=True, timeout=300, check=False)
    jq = subprocess.run(["jq", "-r", ".schema, .verdict, (.checks | length)"],
                        input=check.stdout, capture_output=True, timeout=60, check=True)
    assert check.returncode == 0
    assert jq.stdout.decode().split() == ["rotframes.check/1", "pass", "5"]
    assert b"-> PASS" in check.stderr
