"""What a reader returns: the Run and how much of the file it holds."""

from __future__ import annotations

from dataclasses import dataclass

from rotframes.run import Run


@dataclass(frozen=True)
class Loaded:
    """A loaded log.

    ``complete``: the file was whole (an interrupted recording reads as far as its finished
    chunks or blocks go); ``steps``: the samples recovered; ``expected_steps``: the samples
    the file announces (None when a streamed recording did not know); ``message``: one line
    ("complete: N steps" or "incomplete recording: recovered k of N steps (why)");
    ``decoder``: "fast" or "protobuf" for MCAP, "" for .rrd; ``chunks``: MCAP chunks read.
    """

    run: Run
    complete: bool = True
    message: str = ""
    steps: int = 0
    expected_steps: int | None = None
    decoder: str = ""
    chunks: int = 0


__all__ = ["Loaded"]
