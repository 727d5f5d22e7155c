"""Detection by content: rotframes' own logs are told apart from foreign ones."""

from __future__ import annotations

import pytest

import rotframes
from rotframes.errors import FileFormatError
from rotframes.formats.read import read_foreign
from rotframes.formats.registry import detect


def test_rotframes_logs_are_reported_as_such(tmp_path):
    run = rotframes.simulate("turntable-spiral", steps=101)
    for name in ("own.mcap", "own.rrd"):
        path = tmp_path / name
        rotframes.record(run, path)
        renamed = tmp_path / (name + ".bin")
        renamed.write_bytes(path.read_bytes())
        want = "rotframes" if name.endswith(".mcap") else "rrd"
        assert detect(path).kind == want and detect(renamed).kind == want
        with pytest.raises(FileFormatError, match="a rotframes log"):
            read_foreign(renamed)


def test_unknown_folder_and_missing_path(tmp_path):
    assert detect(tmp_path).kind == "unknown"
    with pytest.raises(FileFormatError, match="not a recognised log"):
        read_foreign(tmp_path)
    with pytest.raises(FileFormatError, match="cannot open"):
        detect(tmp_path / "nope")
