"""rerun decodes an .rrd only in a child process: its crash mid-answer, or a child that never
answers, is a one-line FileFormatError in the reader, never a hang or a dead interpreter."""

from __future__ import annotations

from pathlib import Path

import pytest

from rotframes.errors import FileFormatError
from rotframes.formats.rrd import child as rrd_child
from rotframes.formats.rrd.reader import iter_rrd_windows, read_rrd


def test_a_child_dying_mid_answer_is_a_one_line_error(monkeypatch: pytest.MonkeyPatch,
                                                       rrd_spiral_file: Path) -> None:
    # the real child up to its first chunk, then an abort (as rerun's decoder thread did)
    crash = rrd_child._SCAN.replace("            rb = chunk.to_record_batch()\n",
                                    "            os.abort()\n")
    assert crash != rrd_child._SCAN
    monkeypatch.setattr(rrd_child, "_SCAN", crash)
    with pytest.raises(FileFormatError, match="rerun's reader crashed scanning it"):
        read_rrd(rrd_spiral_file)
    with pytest.raises(FileFormatError, match="rerun's reader crashed scanning it"):
        list(iter_rrd_windows(rrd_spiral_file, 100))


def test_a_child_that_never_answers_times_out(monkeypatch: pytest.MonkeyPatch,
                                              rrd_spiral_file: Path) -> None:
    monkeypatch.setattr(rrd_child, "_SCAN", "import time; time.sleep(60)")
    monkeypatch.setattr(rrd_child, "SCAN_TIMEOUT_S", 1)
    with pytest.raises(FileFormatError, match="did not finish scanning it in 1 s"):
        read_rrd(rrd_spiral_file)


def test_the_child_is_gone_after_a_read(rrd_spiral_file: Path) -> None:
    started: list[rrd_child._Child] = []
    real = rrd_child._Child.__init__

    def spy(self: rrd_child._Child, *args: object) -> None:
        real(self, *args)  # type: ignore[arg-type]
        started.append(self)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(rrd_child._Child, "__init__", spy)
        read_rrd(rrd_spiral_file)
    assert started and all(c.proc.poll() is not None for c in started)


def test_the_bindings_decode_what_rerun_chunk_decodes(monkeypatch: pytest.MonkeyPatch,
                                                      rrd_spiral_file: Path) -> None:
    """The child's default decoder (``rerun_bindings`` alone) against ``rerun.chunk.RrdReader``
    (the SDK, the reference): the same chunks, record batch for record batch, in order."""
    def chunks(decoder: str) -> list[tuple[str, object]]:
        monkeypatch.setattr(rrd_child, "DECODER", decoder)
        with rrd_child.Source(str(rrd_spiral_file)) as source:
            return [(c.entity_path, c.to_record_batch())
                    for c in source.stream().filter(content="/**", is_static=False)]

    assert rrd_child.DECODER == "bindings"
    fast, sdk = chunks("bindings"), chunks("sdk")
    assert len(fast) == len(sdk) > 10
    for (path_a, rb_a), (path_b, rb_b) in zip(fast, sdk, strict=True):
        assert path_a == path_b
        assert rb_a.equals(rb_b) and rb_a.schema.equals(rb_b.schema, check_metadata=True)
    monkeypatch.setattr(rrd_child, "DECODER", "sdk")
    reference = read_rrd(rrd_spiral_file)
    monkeypatch.setattr(rrd_child, "DECODER", "bindings")
    assert read_rrd(rrd_spiral_file) == reference
