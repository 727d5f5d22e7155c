"""MCAP: the rotframes layout, its reader and writer, and the record walks of any MCAP.

The package is the container: it knows no message encoding (ROS 2 CDR and Foxglove's
schemas plug in through :mod:`.decoding`, composed in :mod:`rotframes.formats.mcap_robot`).
It declares rotframes' own MCAP log (:data:`FORMATS`); the reader and writer (protobuf) are
imported when first used.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

from rotframes.formats.base import Format

if TYPE_CHECKING:
    from rotframes.formats.base import WriterFactory
    from rotframes.formats.loaded import Loaded
    from rotframes.run import Run


def sniff(path: Path, head: bytes) -> str | None:
    """``"rotframes"`` for an MCAP file with a ``/rotframes/state`` channel, else None."""
    from rotframes.formats.mcap.sniff import MCAP_MAGIC, mcap_kind

    return "rotframes" if head.startswith(MCAP_MAGIC) and mcap_kind(path) == "rotframes" \
        else None


class _Reader:
    """rotframes' MCAP reader (:class:`~rotframes.formats.base.NativeReader`)."""

    def read(self, path: Path) -> Loaded:
        from rotframes.formats.mcap.reader import read_mcap

        return read_mcap(path)

    def windows(self, path: Path, size: int, report: dict[str, Any] | None = None,
                planes: bool = False) -> Iterator[Run]:
        from rotframes.formats.mcap.reader import iter_mcap_windows

        return iter_mcap_windows(path, size, report=report, planes=planes)  # type: ignore[return-value]


def _writer() -> WriterFactory:
    from rotframes.formats.mcap.writer import open_writer

    return open_writer


#: the package's format (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("mcap", sniff, (".mcap",), ("rotframes",), native=_Reader, writer=_writer,
                  kinds=(("rotframes", "rotframes MCAP log"),)),)
