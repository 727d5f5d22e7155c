"""The scenarios go through the Recorder block by block: a closed-form scenario simulated on
slices of its grid is the slice of the whole run, bit for bit (so `record` may make it
block by block), and `rotframes record` writes the run of `simulate`."""

from __future__ import annotations

from pathlib import Path

import pytest

import rotframes
from rotframes.cli import main
from rotframes.scenarios.base import all_scenarios, simulate_blocks


@pytest.mark.parametrize("name", [s.name for s in all_scenarios()
                                  if s.sliceable])
def test_closed_form_blocks_are_slices_of_the_whole_run(name: str) -> None:
    whole = rotframes.simulate(name, steps=1001)
    n, blocks = simulate_blocks(name, steps=1001, block=333)
    parts = list(blocks)
    assert n == 1001 and [p.n for p in parts] == [333, 333, 333, 2]
    start = 0
    for p in parts:
        assert p == whole[start:start + p.n]
        start += p.n


def test_integrated_scenarios_are_cut_after_simulating() -> None:
    name = next(s.name for s in all_scenarios() if not s.sliceable)  # as registered
    n, blocks = simulate_blocks(name, steps=501, block=200)
    whole = rotframes.simulate(name, steps=501)
    assert n == 501 and [b == whole[i * 200:i * 200 + b.n] for i, b in enumerate(blocks)] \
        == [True] * 3


def test_cli_record_writes_the_simulated_run(tmp_path: Path, capsys) -> None:
    out = [tmp_path / "r.rrd", tmp_path / "r.mcap"]
    assert main(["record", "turntable-ant", "--steps", "25001", "-o", str(out[0]),
                 "-o", str(out[1])]) == 0
    whole = rotframes.simulate("turntable-ant", steps=25_001)
    for p in out:
        assert rotframes.load(p) == whole
    assert main(["record", "turntable-ant"]) == 2
    assert "no output file given" in capsys.readouterr().err
