"""Rerun recordings (.rrd): the layout, the reader and the writer.

The package declares its format (:data:`FORMATS`); the reader and writer (rerun, slow to
import) are imported when first used.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rotframes.formats.base import Format

if TYPE_CHECKING:
    from rotframes.formats.base import WriterFactory
    from rotframes.formats.loaded import Loaded
    from rotframes.run import Run

RRD_MAGIC = b"RRF2"


def sniff(path: Path, head: bytes) -> str | None:
    """``"rrd"`` for a file starting with a Rerun recording's header."""
    return "rrd" if head.startswith(RRD_MAGIC) and len(head) >= 8 else None


class _Reader:
    """The .rrd reader (:class:`~rotframes.formats.base.NativeReader`)."""

    def read(self, path: Path) -> Loaded:
        from rotframes.formats.rrd.reader import read_rrd_report

        return read_rrd_report(path)

    def windows(self, path: Path, size: int, report: dict[str, Any] | None = None,
                planes: bool = False) -> Iterator[Run]:
        from rotframes.formats.rrd.reader import iter_rrd_windows

        return iter_rrd_windows(path, size, report=report)


def _writer() -> WriterFactory:
    from rotframes.formats.rrd.writer import open_writer

    return open_writer


def _block() -> int:
    # the writer's own figure once it is imported (it may be changed there); before, the
    # layout's, so that recording another format does not import rerun (~0.8 CPU s)
    writer = sys.modules.get("rotframes.formats.rrd.writer")
    if writer is not None:
        return int(writer.BLOCK_ROWS)
    from rotframes.formats.rrd.layout import BLOCK_ROWS

    return BLOCK_ROWS


#: the package's format (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("rrd", sniff, (".rrd",), ("rrd",), native=_Reader, writer=_writer,
                  block=_block, viewers=True,
                  kinds=(("rrd", "rotframes Rerun recording (.rrd)"),)),)
