"""Every public exception and warning of rotframes, in one hierarchy.

Every message is one line that names the file, quantity, sample or parameter; the CLI turns
any :class:`RotframesError` into that line on stderr and exit code 2.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the choices closest to ``word``, or ``""``.

    Parameters
    ----------
    word : str
        What was typed (a topic, frame, scenario, parameter, choice).
    choices : iterable of str
        The valid names.

    Returns
    -------
    str
        Up to three close matches (:func:`difflib.get_close_matches`, cutoff 0.6; a topic's
        leading slash ignored), to end an error line with; ``""`` when none is close.
    """
    names = [str(c) for c in choices]
    bare = {n.lstrip("/"): n for n in names}
    close = difflib.get_close_matches(str(word).lstrip("/"), list(bare), n=3, cutoff=0.6)
    if not close:
        return ""
    return "; did you mean " + " or ".join(repr(bare[c]) for c in close) + "?"


class RotframesError(Exception):
    """Base class of every error rotframes raises on bad input."""


class RunValidationError(RotframesError, ValueError):
    """A Run's arrays are malformed (shape, dtype, NaN, t not increasing, R not a rotation)."""


class ScenarioError(RotframesError, ValueError):
    """An unknown scenario name."""


class ParameterError(RotframesError, ValueError):
    """An unknown, missing, non-finite or impossible parameter value."""


class FileFormatError(RotframesError):
    """A file that cannot be read: missing, foreign, truncated, corrupt, unknown schema."""


class RecordError(RotframesError):
    """A recording that cannot be written (unwritable path, unknown extension, exists)."""


class RecoveredWarning(UserWarning):
    """A log without a summary (an interrupted recording) was read as far as it goes."""


class DataLossWarning(UserWarning):
    """Samples an input announces or holds that are not read: fewer messages than a file's
    metadata announces, stamps dropped by the mapping (repeats, steps back, short segments),
    a live viewer lost during a recording.  The command line prints it as one line."""
