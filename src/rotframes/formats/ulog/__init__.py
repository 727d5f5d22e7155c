"""PX4 ULog: the topics a flight log holds (:mod:`.topics`), read into streams (:mod:`.read`).

The package declares its format (:data:`FORMATS`); the reader (pyulog, scipy) is imported
when first used.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from rotframes.formats.base import Format

from .topics import ULOG_MAGIC

if TYPE_CHECKING:
    from rotframes.formats.base import ForeignReader


def sniff(path: Path, head: bytes) -> str | None:
    """``"px4-ulog"`` for a file starting with the ULog magic."""
    return "px4-ulog" if head.startswith(ULOG_MAGIC) else None


def _reader() -> ForeignReader:
    from rotframes.formats.ulog.read import read

    return read


def __getattr__(name: str) -> object:
    """``read_ulog``, imported when first asked for (pyulog and scipy are slow to import)."""
    if name == "read_ulog":
        from rotframes.formats.ulog.read import read_ulog

        return read_ulog
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: the package's format (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("px4-ulog", sniff, foreign=_reader, reads="PX4 ULog",
                  kinds=(("px4-ulog", "PX4 ULog"),)),)
