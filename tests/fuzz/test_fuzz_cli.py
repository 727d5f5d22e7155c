"""Hostile command lines: every one ends in its exit code with at most one line on stderr
(no traceback, no raw warning, no hang), and nothing already written is lost."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

import rotframes

from .sandbox import sandboxed

LONG = "a" * 300


def _main(argv: list[str], out: Path, err: Path) -> int:
    """``rotframes.cli.main(argv)`` with stdout and stderr sent to files."""
    from rotframes.cli import main

    sys.stdout.flush()
    sys.stderr.flush()
    with open(out, "wb") as o, open(err, "wb") as e:
        os.dup2(o.fileno(), 1)
        os.dup2(e.fileno(), 2)
        sys.stdout = open(1, "w", closefd=False)  # noqa: SIM115 - the fork's own streams
        sys.stderr = open(2, "w", closefd=False)  # noqa: SIM115
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's --help / usage
            code = exc.code if isinstance(exc.code, int) else 2
        sys.stdout.flush()
        sys.stderr.flush()
    return code


def run_cli(argv: list[str], tmp_path: Path, timeout: float = 60) -> tuple[int, str, str]:
    out, err = tmp_path / "stdout", tmp_path / "stderr"
    res = sandboxed(lambda: _main(argv, out, err), timeout=timeout)
    assert res.kind == "value", f"{argv}: {res.kind}: {res.value} {res.detail}"
    return res.value, out.read_text(errors="replace"), err.read_text(errors="replace")


@pytest.fixture(scope="module")
def log(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("cli") / "run.mcap"
    rotframes.record(rotframes.simulate("turntable-spiral", steps=201), path)
    return path


def _one_line_error(code: int, err: str, argv: list[str]) -> None:
    lines = [x for x in err.splitlines() if x.strip()]
    assert code == 2, f"{argv}: exit {code}, stderr {err[-500:]!r}"
    assert len(lines) == 1, f"{argv}: stderr is not one line: {err[-800:]!r}"
    assert "Traceback" not in err and lines[0].isprintable()


SIMULATE_BAD = [
    ["--dt", "1e300"], ["--t-end", "1e300"], ["--t-end", "nan"],
    ["--t-end", "inf"], ["--t-end", "-1"], ["--dt", "1e-300"], ["--dt", "nan"],
    ["--steps", "100000000000"], ["--steps", "1"], ["--steps", "-5"], ["--steps", "0"],
    ["-p", "Omega=1e308"], ["-p", "Omega=nan"], ["-p", "omega"], ["-p", "nosuch=1"],
    ["-p", "Omega=" + "9" * 5000],
]


@pytest.mark.parametrize("extra", SIMULATE_BAD, ids=lambda a: " ".join(a)[:40])
def test_simulate_bad_values(tmp_path, extra) -> None:
    argv = ["simulate", "turntable-spiral", *extra]
    code, _out, err = run_cli(argv, tmp_path)
    _one_line_error(code, err, argv)


CUSTOM_BAD = [
    "euler=9**9**9, 0, 0", "euler=t**99999999, 0, 0", "euler=t**(10**10), 0, 0",
    "euler=" + "-" * 3000 + "t, 0, 0", "euler=" + "(" * 400 + "t" + ")" * 400 + ", 0, 0",
    "euler=" + "1" * 3000 + ", 0, 0", "euler=" + "+".join(["t"] * 3000) + ", 0, 0",
    "euler=exp(exp(exp(t*100))), 0, 0", "euler=1/(t-t), 0, 0", "euler=sqrt(-1-t), 0, 0",
    "euler=t, 0", "euler=__import__('os'), 0, 0", "euler=t.real, 0, 0",
    "file=/nonexistent.toml", "file=/etc",
]


@pytest.mark.parametrize("param", CUSTOM_BAD, ids=lambda a: a[:30])
def test_custom_hostile_expressions(tmp_path, param) -> None:
    argv = ["simulate", "custom", "-p", param, "-p", "b=0, 0, 0", "-p", "rp=1, 0, 0",
            "--steps", "11"]
    code, _out, err = run_cli(argv, tmp_path, timeout=30)
    _one_line_error(code, err, argv)


@pytest.mark.parametrize("source", ["/dev/zero", "fifo"])
def test_custom_file_that_never_ends(tmp_path, source) -> None:
    if source == "fifo":
        source = str(tmp_path / "params.toml")
        os.mkfifo(source)
    argv = ["simulate", "custom", "-p", f"file={source}"]
    code, _out, err = run_cli(argv, tmp_path, timeout=30)
    _one_line_error(code, err, argv)


def test_check_a_named_pipe(tmp_path) -> None:
    fifo = tmp_path / "run.mcap"
    os.mkfifo(fifo)
    argv = ["check", str(fifo)]
    code, _out, err = run_cli(argv, tmp_path, timeout=30)
    _one_line_error(code, err, argv)


def test_out_of_range_parameter(tmp_path) -> None:
    argv = ["simulate", "earth-surface", "-p", "latitude_deg=1000", "--steps", "11"]
    code, _out, err = run_cli(argv, tmp_path)
    _one_line_error(code, err, argv)


@pytest.mark.parametrize("opts", [
    ["--json", "/nonexistent/dir/r.json"], ["--residuals", "/nonexistent/dir/r.rrd"],
    ["--window", str(10**12)], ["--jobs", "100000"], ["--window", "0"], ["--jobs", "-1"],
], ids=lambda a: " ".join(a)[:40])
def test_check_bad_options(tmp_path, log, opts) -> None:
    argv = ["check", str(log), *opts]
    code, out, err = run_cli(argv, tmp_path)
    _one_line_error(code, err, argv)
    assert "PASS" not in out, "the options are refused before the report is printed"


@pytest.mark.parametrize("argv_fn", [
    lambda log, tmp: ["plot", str(log), "-o", "/nonexistent/dir/p.png"],
    lambda log, tmp: ["demo", "--out", "/proc/nonexistent/x"],
    lambda log, tmp: ["check", str(tmp / (LONG + ".mcap"))],
    lambda log, tmp: ["inspect", str(log), "--at", "nan"],
    lambda log, tmp: ["inspect", str(log), "--at", "1e300"],
    lambda log, tmp: ["record", "turntable-spiral", "--steps", "11",
                      "-o", str(tmp / (LONG + ".mcap"))],
    lambda log, tmp: ["check", "/dev/zero"],
    lambda log, tmp: ["compare", str(log), "/dev/null"],
], ids=["plot-missing-dir", "demo-unwritable", "long-name", "inspect-nan", "inspect-far",
        "record-long-name", "check-device", "compare-device"])
def test_file_command_errors(tmp_path, log, argv_fn) -> None:
    argv = argv_fn(log, tmp_path)
    code, _out, err = run_cli(argv, tmp_path)
    _one_line_error(code, err, argv)


def test_recovered_warning_is_one_line(tmp_path, log) -> None:
    data = log.read_bytes()
    cut = tmp_path / "cut.mcap.part"
    cut.write_bytes(data[:int(len(data) * 0.7)])
    for argv in (["inspect", str(cut)], ["check", str(cut)]):
        code, out, err = run_cli(argv, tmp_path)
        assert "Warning" not in err and "warnings.warn" not in err, err
        assert len([x for x in err.splitlines() if x.strip()]) <= 1, err


def test_check_through_a_closed_pipe_keeps_its_exit_code(tmp_path) -> None:
    """``rotframes check BAD | head -1``: the failure's exit code survives the pipe."""
    import subprocess

    run = rotframes.simulate("turntable-spiral", steps=201)
    vectors = dict(run.vectors)
    vectors["a_SS"] = vectors["a_SS"] * (1 + 1e-6)
    bad = rotframes.Run(run.t, run.R, vectors, run.meta)
    path = tmp_path / "bad.mcap"
    rotframes.record(bad, path)
    exe = Path(sys.executable).with_name("rotframes")
    proc = subprocess.run(f"'{exe}' check '{path}' | head -1; exit ${{PIPESTATUS[0]}}",
                          shell=True, executable="/bin/bash", capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 1, (proc.returncode, proc.stderr[-500:])
    assert "Traceback" not in proc.stderr
