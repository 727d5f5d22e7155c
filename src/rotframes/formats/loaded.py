"""What a reader returns: the Run and how much of the file it holds."""

from __future__ import annotations

from dataclasses import dataclass

from rotframes.run import Run


@dataclass(frozen=True)
class Loaded:
    """A loaded log: the Run and how much of the file it holds.

    Attributes
    ----------
    run : Run
        The samples read.
    complete : bool
        The file was whole (an interrupted recording reads as far as its finished chunks or
        blocks go).
    message : str
        One line: "complete: N steps" or "incomplete recording: recovered k of N steps (why)".
    steps : int
        The samples recovered.
    expected_steps : int or None
        The samples the file announces (None when a streamed recording did not know).
    decoder : str
        "fast" or "protobuf" for MCAP, "" for .rrd.
    chunks : int
        MCAP chunks read.
    why : str
        How an incomplete file ends ("" when complete).
    """

    run: Run
    complete: bool = True
    message: str = ""
    steps: int = 0
    expected_steps: int | None = None
    decoder: str = ""
    chunks: int = 0
    #: how an incomplete file ends ("" when complete)
    why: str = ""


__all__ = ["Loaded"]
