"""rotframes: record and replay experiments in rotating frames of reference.

The public API: :class:`Run`, :func:`simulate`, :func:`record`, :class:`Recorder`,
:func:`load`, :func:`check`.
"""

from __future__ import annotations

__version__ = "0.1.0"

from rotframes.api import check  # noqa: E402
from rotframes.errors import RotframesError  # noqa: E402
from rotframes.recorders import record  # noqa: E402
from rotframes.recorders.stream import Recorder  # noqa: E402
from rotframes.replay.load import load  # noqa: E402
from rotframes.run import Run  # noqa: E402
from rotframes.scenarios.base import simulate  # noqa: E402

__all__ = ["Recorder", "RotframesError", "Run", "__version__", "check", "load", "record",
           "simulate"]
