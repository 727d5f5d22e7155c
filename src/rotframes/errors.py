"""Every public exception and warning of rotframes, in one hierarchy.

Every message is one line that names the file, quantity, sample or parameter; the CLI turns
any :class:`RotframesError` into that line on stderr and exit code 2.
"""

from __future__ import annotations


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
