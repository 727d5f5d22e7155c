"""A loose rosbag2 ``.db3``: one sqlite3 storage file without its bag folder's metadata.yaml.

``ros2 bag`` and rosbags read such a file on its own: rosbags' unified rosbag2 reader opens a
storage file by its ``.db3`` suffix and takes the topics, their types, message definitions
and message counts from the file's own ``topics``, ``message_definitions`` and ``messages``
tables (the metadata a bag folder keeps in ``metadata.yaml``).  It is detected by its
content (the SQLite header and the two rosbag2 tables, never by its name) and read through
the same reader as a bag folder (:func:`~rotframes.formats.ros.rosbag.read_rosbag`).
"""

from __future__ import annotations

import sqlite3
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar
from urllib.parse import quote

#: the first bytes of every SQLite 3 database
SQLITE_MAGIC = b"SQLite format 3\x00"
#: the tables every rosbag2 sqlite3 storage file holds
ROSBAG2_TABLES = frozenset({"messages", "topics"})

T = TypeVar("T")


def is_loose(path: Path) -> bool:
    """Whether ``path`` is a storage file with no ``metadata.yaml`` beside it."""
    return path.is_file() and not (path.parent / "metadata.yaml").is_file()


def rosbag2_tables(path: Path) -> bool:
    """Whether the SQLite database ``path`` holds rosbag2's ``messages`` and ``topics`` tables.

    Opened read-only and immutable (nothing is written, no journal is created beside it);
    a file that is no readable database answers False.

    Parameters
    ----------
    path : Path
        A file that starts with :data:`SQLITE_MAGIC`.

    Returns
    -------
    bool
    """
    uri = f"file:{quote(str(path.resolve()))}?mode=ro&immutable=1"
    try:
        con = sqlite3.connect(uri, uri=True)
    except sqlite3.Error:
        return False
    try:
        rows = con.execute("SELECT name FROM sqlite_master WHERE type = 'table'").fetchall()
    except sqlite3.Error:
        return False
    finally:
        con.close()
    return ROSBAG2_TABLES <= {str(r[0]) for r in rows}


def sniff_db3(path: Path, head: bytes) -> bool:
    """Whether ``path`` is a loose rosbag2 sqlite3 storage file (by its content).

    Parameters
    ----------
    path : Path
        A file (not a folder).
    head : bytes
        Its first bytes.

    Returns
    -------
    bool
        True for the SQLite header and the rosbag2 tables, whatever the file's name.
    """
    return head.startswith(SQLITE_MAGIC) and is_loose(path) and rosbag2_tables(path)


def with_db3_name(path: Path, read: Callable[[Path], T]) -> T:
    """``read(p)`` with ``p`` a name ending in ``.db3`` for ``path``'s content.

    rosbags picks a storage file's plugin by its suffix: a loose file under another name is
    read through a symbolic link named ``log.db3`` in a temporary folder.

    Parameters
    ----------
    path : Path
        The loose storage file.
    read : callable
        The reader, given the ``.db3`` path.

    Returns
    -------
    T
        What ``read`` returns.
    """
    if path.suffix == ".db3":
        return read(path)
    with tempfile.TemporaryDirectory(prefix="rotframes-db3-") as tmp:
        link = Path(tmp) / "log.db3"
        link.symlink_to(path.resolve())
        return read(link)


__all__ = ["ROSBAG2_TABLES", "SQLITE_MAGIC", "is_loose", "rosbag2_tables", "sniff_db3",
           "with_db3_name"]
