"""ROS: ROS 1 and ROS 2 bags, ROS 2 MCAP channels, the CDR layouts of their messages.

The package declares its formats (:data:`FORMATS`: rosbag2 folders, ROS 1 bags) and, in
:mod:`.ros2`, the ROS 2 encoding it plugs into the MCAP container
(:data:`~.ros2.ROS2_CDR`, a :class:`~rotframes.formats.mcap.decoding.Decoding`).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from rotframes.formats.base import Format
from rotframes.formats.paths import not_special

if TYPE_CHECKING:
    from rotframes.formats.base import ForeignReader

SQLITE_MAGIC = b"SQLite format 3\x00"
ROSBAG1_MAGIC = b"#ROSBAG V2.0"


def _storage_files(folder: Path) -> None:
    """Refuse a rosbag2 folder holding a named pipe or device (its reader would block)."""
    for f in folder.iterdir():
        not_special(f)


def sniff_rosbag2(path: Path, head: bytes) -> str | None:
    """``"rosbag2"`` for a folder with ``metadata.yaml``, a sqlite3 file inside one, or a
    loose ``.db3`` with rosbag2's tables."""
    if path.is_dir():
        if not (path / "metadata.yaml").is_file():
            return None
        _storage_files(path)
        return "rosbag2"
    if head.startswith(SQLITE_MAGIC) and (path.parent / "metadata.yaml").is_file():
        _storage_files(path.parent)
        return "rosbag2"
    from rotframes.formats.ros.db3 import sniff_db3  # a loose .db3: by its tables

    return "rosbag2" if sniff_db3(path, head) else None


def sniff_ros1(path: Path, head: bytes) -> str | None:
    """``"ros1-bag"`` for a file starting ``#ROSBAG V2.0``."""
    return "ros1-bag" if head.startswith(ROSBAG1_MAGIC) else None


def _bags() -> ForeignReader:
    from rotframes.formats.ros.rosbag import read

    return read


#: the package's formats (gathered by :mod:`rotframes.formats.registry`)
FORMATS = (
    Format("rosbag2", sniff_rosbag2, foreign=_bags, reads="rosbag2 folder",
           kinds=(("rosbag2", "rosbag2"),)),
    Format("ros1-bag", sniff_ros1, foreign=_bags, reads="ROS 1 .bag",
           kinds=(("ros1-bag", "ROS 1 bag"),)),
)
