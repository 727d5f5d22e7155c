"""Sweeps and fleet checks on a real 2-process Dask LocalCluster, compared with serial runs."""

from __future__ import annotations

import logging
import math
import pickle
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pd = pytest.importorskip("pandas")

import rotframes  # noqa: E402
from rotframes.distributed import (  # noqa: E402
    LOCAL_WORKER_CONFIG,
    _sweep_task,
    check_files,
    parse_grid,
    run_filename,
    sweep,
)
from rotframes.errors import FileFormatError, ParameterError, RecordError  # noqa: E402
from rotframes.replay.checks import classes  # noqa: E402
from rotframes.replay.checks.classes import CheckClass, registered  # noqa: E402

SCENARIO = "turntable-spiral"
STEPS = 201


@pytest.fixture(scope="module")
def scheduler() -> Iterator[str]:
    """One 2-worker-process cluster for the whole module (start-up is the slow part)."""
    import dask
    from distributed import LocalCluster

    with (dask.config.set(LOCAL_WORKER_CONFIG),
          LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                       dashboard_address=None, silence_logs=logging.ERROR) as cluster):
        yield cluster.scheduler_address


def _serial_worst(report: rotframes.replay.checks.Report) -> dict[str, float]:
    worst = {c: math.nan for c in registered(windowed=True)}
    for r in report.results:
        if r.status != "skip" and not worst[r.cls] >= r.ratio:
            worst[r.cls] = r.ratio
    return worst


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


# -- the grid and names (no cluster) -------------------------------------------------------
def test_parse_grid() -> None:
    assert parse_grid(["omega=0.5,1,3", "V = 0.4"]) == {"omega": ["0.5", "1", "3"],
                                                        "V": ["0.4"]}
    assert parse_grid(None) == {}
    assert parse_grid(['euler=0.3*t, 0.7, sin(t);0,0,t', "mass=1,2"], scenario="custom") == {
        "euler": ["0.3*t, 0.7, sin(t)", "0,0,t"], "mass": ["1", "2"]}
    for bad in (["omega"], ["=1"], ["omega=1,,2"], ["omega=1", "omega=2"]):
        with pytest.raises(ParameterError):
            parse_grid(bad)


def test_run_filename_is_safe_and_unique() -> None:
    assert (run_filename(SCENARIO, {"omega": 0.5, "Omega": 6.0})
            == "turntable-spiral__Omega=6__omega=0.5")
    a = run_filename("custom", {"b": "t/2"})
    b = run_filename("custom", {"b": "t*2"})
    assert a != b and all(c.isalnum() or c in "._+-=_" for c in a + b)


def test_bad_parameters_fail_before_any_cluster(tmp_path: Path) -> None:
    # scheduler points nowhere: reaching it would hang or fail differently
    kw = {"out": tmp_path / "s", "scheduler": "tcp://127.0.0.1:1", "steps": STEPS}
    with pytest.raises(ParameterError, match=r"omegaa.*valid: omega, omega_dot, b"):
        sweep(SCENARIO, {"omegaa": [1, 2]}, **kw)
    with pytest.raises(ParameterError, match="not a number"):
        sweep(SCENARIO, {"omega": ["1", "fast"]}, **kw)
    with pytest.raises(ParameterError, match="format"):
        sweep(SCENARIO, {"omega": [1, 2]}, formats=("mp4",), **kw)
    with pytest.raises(ParameterError, match="steps"):
        sweep(SCENARIO, {"omega": [1, 2]}, out=tmp_path / "s", steps=1, dt=None)
    assert not (tmp_path / "s").exists()


def test_a_failing_run_is_an_error_row_not_an_exception(tmp_path: Path) -> None:
    row = _sweep_task(SCENARIO, {"omega": 1.0}, None, 50, None,
                      [str(tmp_path / "missing" / "x.mcap")], False)
    assert row["status"] == "error" and row["error"].startswith("RecordError: ")
    assert "does not exist" in row["error"]


def test_the_sweep_columns_are_the_registered_classes(monkeypatch: pytest.MonkeyPatch
                                                       ) -> None:
    """The windowed check classes, each registered in its module, in docs/checks.md order;
    a class registered anew gets its worst_<class> column with no list to edit."""
    assert registered(windowed=True) == ("structure", "bases", "identities", "derivatives",
                                         "dynamics")
    from rotframes.distributed import _summarise

    monkeypatch.setitem(classes._CLASSES, "toy", CheckClass("toy", 9))
    report = rotframes.check(rotframes.simulate(SCENARIO, steps=50))
    row = _summarise([report])
    assert math.isnan(row["worst_toy"]) and row["worst_structure"] >= 0
    assert list(row)[-1] == "worst_toy"


def test_reports_pickle(tmp_path: Path) -> None:
    report = rotframes.check(rotframes.simulate(SCENARIO, steps=50))
    assert pickle.loads(pickle.dumps(report)).to_dict() == report.to_dict()


# -- on the cluster ------------------------------------------------------------------------
def test_sweep_matches_serial(tmp_path: Path, scheduler: str) -> None:
    grid = parse_grid(["omega=0.5,1", "Omega=6,10", "V=0.4,0.3", "r0=2"])
    out = tmp_path / "sweep"
    df = sweep(SCENARIO, grid, out=out, steps=STEPS, scheduler=scheduler, csv=True,
               progress=True)

    assert len(df) == 8 and list(df["run"]) == list(range(8))
    assert {"omega", "Omega", "V", "r0", "path_mcap", "size_mcap", "status", "error",
            *(f"worst_{c}" for c in registered(windowed=True))} <= set(df.columns)
    assert (df["r0"] == 2.0).all() and "r0" not in df["path_mcap"][0]
    stored = pd.read_parquet(out / "index.parquet")
    pd.testing.assert_frame_equal(stored, df)
    assert len(pd.read_csv(out / "index.csv")) == 8
    serial_dir = tmp_path / "serial"
    serial_dir.mkdir()

    for row in df.itertuples():
        params = {"omega": row.omega, "Omega": row.Omega, "V": row.V, "r0": row.r0}
        path = out / row.path_mcap
        assert path.name == run_filename(SCENARIO, {k: params[k] for k in ("omega", "Omega",
                                                                          "V")}) + ".mcap"
        assert path.stat().st_size == row.size_mcap and row.steps == STEPS
        # serially, here: simulate -> record -> check the file, as each task does
        run = rotframes.simulate(SCENARIO, steps=STEPS, **params)
        rec, = rotframes.record(run, serial_dir / path.name)
        assert rec.size == row.size_mcap
        report = rotframes.check(rec.path)
        assert row.status == ("pass" if report.ok else "fail") and row.error == ""
        for cls, value in _serial_worst(report).items():
            assert _same(getattr(row, f"worst_{cls}"), value), (cls, row)
        # and the in-memory Run gives the same verdicts (it has no logged S' components,
        # so only its bases check is skipped)
        memory = _serial_worst(rotframes.check(run))
        assert math.isnan(memory.pop("bases"))
        for cls, value in memory.items():
            assert _same(getattr(row, f"worst_{cls}"), value), (cls, row)
    assert set(df["status"]) == {"pass"}
    assert df["worst_identities"].gt(0).all()

    # a second sweep into the same folder refuses to overwrite, before any work
    with pytest.raises(RecordError, match="exist"):
        sweep(SCENARIO, grid, out=out, steps=STEPS, scheduler=scheduler)
    # so does one whose runs are new but whose index would replace the last one's
    with pytest.raises(RecordError, match="index.parquet"):
        sweep(SCENARIO, {"omega": [7.5]}, out=out, steps=STEPS, scheduler=scheduler)


def test_fleet_check(tmp_path: Path, scheduler: str) -> None:
    good = []
    for omega in (0.5, 1.0, 2.0):
        path = tmp_path / f"good_{omega}.mcap"
        rotframes.record(rotframes.simulate(SCENARIO, steps=STEPS, omega=omega), path)
        good.append(path)

    run = rotframes.simulate(SCENARIO, steps=STEPS)
    vectors = dict(run.vectors)
    vectors["a_SS"] = -vectors["a_SS"]  # a wrong sign in a
    wrong = tmp_path / "wrong_sign.mcap"
    rotframes.record(rotframes.Run(run.t, run.R, vectors, run.meta), wrong)

    flipped = tmp_path / "flipped.mcap"
    data = bytearray(good[0].read_bytes())
    for k in range(8):
        data[len(data) // 2 + 97 * k] ^= 0x5A
    flipped.write_bytes(bytes(data))
    text = tmp_path / "notes.mcap"
    text.write_text("this is not an MCAP file\n")
    shutil.copy(good[1], tmp_path / "copy.mcap")

    files = [str(p) for p in (good[0], flipped, good[1], wrong, text, good[2],
                              tmp_path / "copy.mcap")]
    fleet = check_files(files, scheduler=scheduler)

    expected = ["pass", "unreadable", "pass", "fail", "unreadable", "pass", "pass"]
    assert [f.status for f in fleet.files] == expected
    assert [f.path for f in fleet.files] == files
    assert (fleet.passed, fleet.failed, fleet.unreadable) == (4, 1, 2)
    assert fleet.exit_code == 2
    assert "flipped.mcap" in fleet.files[1].error and "\n" not in fleet.files[1].error
    assert {r.quantity for r in fleet.files[3].report.failed} == {"a_SS"}

    for f in fleet.files:  # identical to a serial check
        try:
            serial = rotframes.check(f.path)
        except FileFormatError as exc:
            assert f.status == "unreadable" and f.report is None
            assert f.error == " ".join(str(exc).split())
            continue
        assert f.report.to_dict() == serial.to_dict()

    table = fleet.summary_table()
    assert table.splitlines()[0].startswith("7 files: 4 passed, 1 failed, 2 unreadable")
    assert len(table.splitlines()) == 2 + len(files) and "UNREADABLE" in table

    without_bad = check_files([files[0], files[3]], scheduler=scheduler)
    assert without_bad.exit_code == 1
    missing = check_files([files[0], str(tmp_path / "gone.mcap")], workers=0)
    assert [f.status for f in missing.files] == ["pass", "unreadable"]
    assert missing.exit_code == 2 and "gone.mcap" in missing.files[1].error
    assert check_files(files[:1], scheduler=scheduler).exit_code == 0


def test_fleet_of_robot_logs_forwards_the_selection(tmp_path: Path, scheduler: str,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    """``check --scheduler`` of robot logs without /tf_static: --lever-arm and --imu-rotation
    reach every task; one row a log (verdict, failed checks, causes); the verdicts are those
    of ``rotframes check`` file by file, and --json holds them all."""
    import json

    from rotframes.cli import main
    from tests.replay.foreign.motions import MOTIONS, Sampling
    from tests.replay.foreign.test_foreign_cli import write_log

    m = MOTIONS["flying-camera"]()  # its IMU turned from base_link: the option decides
    arm = ",".join(repr(float(x)) for x in m.lever_arm)
    rpy = ",".join(repr(float(x)) for x in m.imu_axes.as_euler("xyz", degrees=True))
    files = [str(write_log(tmp_path / "a.mcap", "flying-camera", static=False)),
             str(write_log(tmp_path / "b.bag", "flying-camera", static=False, writer="ros1",
                           s=Sampling(mistakes=frozenset({"gyro_sign"}))))]
    opts = ["--lever-arm", arm, "--imu-rotation", rpy]
    out = tmp_path / "fleet.json"
    assert main(["check", *files, "--scheduler", scheduler, *opts, "--json", str(out)]) == 1
    rows = capsys.readouterr().out.splitlines()
    assert rows[0].startswith("2 files: 1 passed, 1 failed, 0 unreadable")
    assert rows[2].startswith("PASS") and rows[3].startswith("FAIL") and "b.bag" in rows[3]
    fleet = json.loads(out.read_text())
    assert fleet["verdict"] == "fail" and fleet["exit_code"] == 1
    for f, row in zip(files, fleet["files"], strict=True):
        serial = rotframes.check(f, lever_arm=arm, imu_rotation=rpy)
        assert row["verdict"] == serial.verdict
        assert row["failed_checks"] == [r.name for r in serial.failed]
        assert row["report"] == json.loads(json.dumps(serial.to_dict()))
