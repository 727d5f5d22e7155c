"""record / inspect / check / compare / plot on real files, through the CLI."""

from __future__ import annotations

import json
import re
import unicodedata

import numpy as np
import pytest

import rotframes
from rotframes.cli import main


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    assert main(["record", "turntable-ant", "-p", "omega_dot=0.1", "--steps", "301",
                 "-o", str(d / "a.rrd"), "-o", str(d / "a.mcap")]) == 0
    return d


def test_record_writes_both_and_loads_back_equal(files):
    run = rotframes.simulate("turntable-ant", omega_dot=0.1, steps=301)
    assert rotframes.load(files / "a.rrd") == run
    assert rotframes.load(files / "a.mcap") == run
    assert not list(files.glob("*.part"))


@pytest.mark.parametrize("argv, needle", [
    (["-o", "{d}/x.txt"], "unknown extension '.txt'"),
    (["-o", "{d}/a.mcap"], "exists (use --force"),
    (["-o", "{d}/nope/x.mcap"], "does not exist"),
])
def test_record_refuses_bad_outputs_before_writing(capsys, files, argv, needle):
    argv = [a.format(d=files) for a in argv]
    before = sorted(p.name for p in files.iterdir())
    code, _, err = _run(capsys, "record", "turntable-ant", "--steps", "11", *argv)
    assert code == 2 and needle in err and err.count("\n") == 1
    assert sorted(p.name for p in files.iterdir()) == before


def test_check_passes_and_writes_json(capsys, files, tmp_path):
    code, out, _ = _run(capsys, "check", files / "a.rrd", files / "a.mcap", "--json",
                        tmp_path / "r.json")
    assert code == 0, out
    assert out.count("-> PASS") == 2
    rep = json.loads((tmp_path / "r.json").read_text())
    assert [r["ok"] for r in rep] == [True, True]


def test_check_jobs_and_windows_give_the_same_report(capsys, files):
    reports = []
    for extra in (("--jobs", "1", "--window", "40"), ("--jobs", "3", "--window", "40"),
                  ()):
        code, out, _ = _run(capsys, "check", files / "a.mcap", *extra)
        assert code == 0, out
        reports.append(out)
    assert reports[0] == reports[1]  # jobs change nothing, to the last digit
    # other windows: the same checks and verdicts (the grid spacing of each window rounds
    # differently, so residuals may differ in the last digits)
    verdicts = [[line.split(":")[0] for line in r.splitlines()[1:]] for r in reports]
    assert verdicts[0] == verdicts[2]
    for bad in (("--jobs", "0"), ("--window", "-5")):
        code, _, err = _run(capsys, "check", files / "a.mcap", *bad)
        assert code == 2 and "must be >= 1" in err and err.count("\n") == 1


def test_check_fails_a_wrong_log_and_records_residuals(capsys, tmp_path):
    good = rotframes.simulate("turntable-spiral", steps=301)
    vec = dict(good.vectors)
    vec["a_SpS"] = vec["a_SpS"] * np.array([1.0, -1.0, 1.0])  # a wrong sign in y
    bad = rotframes.Run(good.t, good.R, vec, good.meta)
    rotframes.record(bad, tmp_path / "bad.mcap")
    code, out, _ = _run(capsys, "check", tmp_path / "bad.mcap", "--residuals",
                        tmp_path / "res.rrd")
    assert code == 1
    assert "FAIL  identities  (2.1) G rule on v: a − a_S'S = ω×v" in out
    assert (tmp_path / "res.rrd").stat().st_size > 1000


@pytest.mark.parametrize("content, needle", [
    (None, "no such file"),
    (b"hello, not a log\n", ""),
    (b"\x89MCAP0\r\n" + b"\x00" * 20, ""),
])
def test_check_unreadable_file_exit_2_one_line(capsys, tmp_path, content, needle):
    path = tmp_path / "broken.mcap"
    if content is not None:
        path.write_bytes(content)
    code, _, err = _run(capsys, "check", path)
    assert code == 2 and str(path) in err and needle in err
    assert "Traceback" not in err and err.count("\n") == 1


def test_check_goes_on_after_an_unreadable_file(capsys, files, tmp_path):
    (tmp_path / "x.rrd").write_bytes(b"junk")
    code, out, err = _run(capsys, "check", tmp_path / "x.rrd", files / "a.mcap")
    assert code == 2 and "-> PASS" in out and "x.rrd" in err


def test_compare_equal_and_different(capsys, files, tmp_path):
    code, out, _ = _run(capsys, "compare", files / "a.rrd", files / "a.mcap")
    assert code == 0 and "equal bit for bit" in out
    other = rotframes.simulate("turntable-ant", omega_dot=0.1, steps=301, omega=1.0000001)
    rotframes.record(other, tmp_path / "b.mcap")
    code, out, _ = _run(capsys, "compare", files / "a.rrd", tmp_path / "b.mcap")
    assert code == 1 and "omega (S)" in out and "meta params" in out


def test_inspect_table_and_json(capsys, files):
    code, out, _ = _run(capsys, "inspect", files / "a.mcap", "--at", "5.01")
    assert code == 0
    assert "t = 5 s" in out and "a'_S'S" in out and "Coriolis 2ω×v'" in out
    # columns line up in a terminal: combining dots (ω̇, b̈) take no column; no "-0"
    def col(line: str) -> int:  # the terminal column where the S components start
        head = line[:re.search(r"\( ?-?\d\.\d{6}e", line).start()]
        return sum(1 for c in head if not unicodedata.combining(c))

    rows = [ln for ln in out.splitlines() if re.search(r"\( ?-?\d\.\d{6}e", ln)]
    named = [ln for ln in rows if ln.split()[0] in rotframes.schemas.CATALOGUE]
    terms = [ln for ln in rows if ln not in named]
    assert len(named) > 20 and len(terms) > 5
    assert len({col(ln) for ln in named}) == 1 and len({col(ln) for ln in terms}) == 1
    assert "-0.000000e+00" not in out
    code, out, _ = _run(capsys, "inspect", files / "a.rrd", "--at", "5", "--json")
    snap = json.loads(out)
    run = rotframes.simulate("turntable-ant", omega_dot=0.1, steps=301)
    i = run.index_at(5.0)
    q = {x["name"]: x for x in snap["quantities"]}
    assert q["a_SpS"]["S"] == run["a_SpS"][i].tolist()
    assert q["a_SpS"]["Sp"] == run.in_Sp("a_SpS")[i].tolist()
    assert q["vp_S"]["nature"] == "cross" and q["vp_Sp"]["nature"] == "natural"
    split = snap["split_7_6a"]
    assert split["residual"] < 1e-12


def test_plot_writes_a_png(capsys, files, tmp_path):
    code, _, _ = _run(capsys, "plot", files / "a.mcap", "-o", tmp_path / "f.png")
    assert code == 0 and (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    code, _, err = _run(capsys, "plot", files / "a.mcap", "-o", tmp_path / "f.jpg")
    assert code == 2 and "must be a .png" in err


def test_cli_sweep_and_fleet_check_on_a_local_cluster(capsys, tmp_path):
    pytest.importorskip("dask.distributed")
    code, out, _ = _run(capsys, "sweep", "turntable-spiral", "-p", "omega=0.5,1", "-p",
                        "Omega=6", "--steps", "101", "--out", tmp_path, "--workers", "2")
    assert code == 0 and out.count(" pass ") == 2
    assert (tmp_path / "index.parquet").exists()
    files = sorted(tmp_path.glob("*.mcap"))
    (tmp_path / "junk.mcap").write_bytes(b"junk")
    code, out, _ = _run(capsys, "check", *files, tmp_path / "junk.mcap", "--workers", "2")
    assert code == 2 and out.count("PASS") >= 2 and "junk.mcap" in out


def test_cli_sweep_refuses_to_overwrite_without_force(capsys, tmp_path):
    args = ("sweep", "turntable-spiral", "-p", "omega=0.5,1", "--steps", "101", "--out",
            tmp_path, "--workers", "0")
    code, out, _ = _run(capsys, *args)
    assert code == 0 and out.count(" pass ") == 2
    before = {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.mcap")}
    code, _, err = _run(capsys, *args)
    assert code == 2 and "--force" in err and len(err.strip().splitlines()) == 1
    assert {p.name: p.stat().st_mtime_ns for p in tmp_path.glob("*.mcap")} == before
    code, out, _ = _run(capsys, *args, "--force")
    assert code == 0 and out.count(" pass ") == 2
