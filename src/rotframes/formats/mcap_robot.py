"""ROS 2 and Foxglove MCAP: the MCAP container with the encodings plugged in.

The container (:mod:`rotframes.formats.mcap`) knows no encoding; this module, above it and
above the packages of the encodings, is where they meet: :data:`DECODINGS` is what
:func:`~rotframes.formats.mcap.decoding.read_channels` is handed, each channel going to the
first encoding that takes it (a file may mix ROS 2 and Foxglove channels).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from rotframes.formats.base import Format

if TYPE_CHECKING:
    from rotframes.formats.base import Detected
    from rotframes.formats.selection import Selection
    from rotframes.formats.streams import ForeignLog


def sniff(path: Path, head: bytes) -> str | None:
    """The kind of an MCAP file that is no rotframes log: ``"ros2-mcap"``,
    ``"foxglove-mcap"`` or ``"mcap"`` (:func:`~rotframes.formats.mcap.sniff.mcap_kind`)."""
    from rotframes.formats.mcap.sniff import MCAP_MAGIC, mcap_kind

    if not head.startswith(MCAP_MAGIC):
        return None
    kind = mcap_kind(path)
    return None if kind == "rotframes" else kind


def read(found: Detected, selection: Selection) -> ForeignLog:
    """Every ROS 2 and Foxglove channel of the file
    (:class:`~rotframes.formats.base.ForeignReader`)."""
    from rotframes.formats.foxglove.reader import FOXGLOVE
    from rotframes.formats.mcap.decoding import read_channels
    from rotframes.formats.ros.ros2 import ROS2_CDR

    return read_channels(found.path, found.kind, (ROS2_CDR, FOXGLOVE))


#: the format's declaration (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (Format("robot-mcap", sniff, foreign=lambda: read, reads="ROS 2 / Foxglove MCAP",
                  kinds=(("ros2-mcap", "ROS 2 MCAP"), ("foxglove-mcap", "Foxglove MCAP"))),)
