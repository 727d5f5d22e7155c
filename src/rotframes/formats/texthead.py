"""The first lines of a text log, for the text formats' sniffs (``formats/tum.py`` ...).

Each text format's sniff looks at the first comment line and the first data line of the
file's head (its first bytes, which may end inside a character).
"""

from __future__ import annotations

import re
from pathlib import Path

from rotframes.formats.textlines import NUMBER

_NUMBER = re.compile(rf"^{NUMBER}$")


def is_number(text: str) -> bool:
    """Whether ``text`` is one decimal number as the text formats write it."""
    return _NUMBER.match(text) is not None


def head_lines(head: bytes) -> tuple[str | None, str | None] | None:
    """(first ``#`` comment line, first other non-empty line) of a text file's head.

    Parameters
    ----------
    head : bytes
        The file's first bytes.

    Returns
    -------
    tuple of (str or None, str or None), or None
        Both stripped; None for a head that is not UTF-8 text (or is empty, or holds a NUL).
    """
    if not head or b"\x00" in head:
        return None
    try:
        text = head.decode("utf-8")
    except UnicodeDecodeError:
        try:  # the head may end mid-character
            text = head[:-3].decode("utf-8")
        except UnicodeDecodeError:
            return None
    comment = None
    for line in text.splitlines():
        s = line.strip()
        if not s:
            continue
        if s.startswith("#"):
            comment = comment or s
            continue
        data = s.split("#", 1)[0].strip()  # a trailing comment is a comment (textlines)
        if data:
            return comment, data
    return comment, None


def numeric_words(path: Path, head: bytes) -> list[str] | None:
    """The words of a text file's first data line when every one is a number, else None.

    Parameters
    ----------
    path : Path
        The file (a folder has no data line).
    head : bytes
        Its first bytes.

    Returns
    -------
    list of str or None
    """
    lines = None if path.is_dir() else head_lines(head)
    if lines is None or lines[1] is None:
        return None
    words = lines[1].split()
    return words if all(is_number(w) for w in words) else None


def header(lines: tuple[str | None, str | None]) -> str:
    """The header of a text file: its first comment, else a first line that is no number."""
    comment, data = lines
    if data is not None and not comment and not is_number(data.split(",")[0].strip()):
        return data  # a header line without '#'
    return comment or ""


__all__ = ["head_lines", "header", "is_number"]
