"""rotframes: record and replay experiments in rotating frames of reference.

The public API: :class:`Run`, :func:`simulate`, :func:`record`, :class:`Recorder`,
:func:`load`, :func:`check`.
"""

from __future__ import annotations

from rotframes._version import __version__
from rotframes.api import check
from rotframes.errors import RecoveredWarning, RotframesError
from rotframes.recorders import record
from rotframes.recorders.stream import Recorder
from rotframes.replay.load import load
from rotframes.run import Run
from rotframes.scenarios import simulate

__all__ = ["Recorder", "RecoveredWarning", "RotframesError", "Run", "__version__", "check",
           "load", "record", "simulate"]
