"""The README's streaming example (a bead on a rotating hoop, integrated with scipy and
streamed to both formats by a Recorder) runs as printed and its checks pass."""

from __future__ import annotations

import os
import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _example() -> str:
    text = README.read_text()
    match = re.search(r"<!-- streaming-example -->\s*```python\n(.*?)```", text, re.S)
    assert match, "the README's streaming example is missing"
    return match.group(1)


def test_readme_streaming_example_runs_and_checks(tmp_path: Path, capsys) -> None:
    code = _example()
    assert "rotframes.Recorder(" in code and "rec.append(" in code
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(code, str(README), "exec"), {"__name__": "readme_example"})  # noqa: S102
    finally:
        os.chdir(cwd)
    assert (tmp_path / "hoop.rrd").exists() and (tmp_path / "hoop.mcap").exists()
    assert not list(tmp_path.glob("*.part"))
    assert "FAIL" not in capsys.readouterr().out
