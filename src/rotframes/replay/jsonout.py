"""The JSON documents of ``check``, ``inspect`` and ``info``: their schema and where they go.

Every document carries a ``schema`` key, ``"rotframes.<document>/<version>"``; the version
is raised when a key is removed or changes meaning (a key added keeps it).  ``--json -``
writes the document to standard output, and then nothing else goes there: the text report
goes to standard error, so that ``rotframes check x.mcap --json - | jq`` reads JSON only.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Callable
from typing import Any, TextIO

#: the schema of one log's check report (``check --json``): a dict per log
CHECK_SCHEMA = "rotframes.check/1"
#: the schema of a fleet's report (``check --workers/--scheduler --json``)
FLEET_SCHEMA = "rotframes.fleet/1"
#: the schema of ``inspect --json``
INSPECT_SCHEMA = "rotframes.inspect/1"
#: the schema of ``info --json``
INFO_SCHEMA = "rotframes.info/1"
#: the ``--json`` value that means standard output
STDOUT = "-"


def with_schema(schema: str, doc: dict[str, Any]) -> dict[str, Any]:
    """``doc`` with ``schema`` as its first key.

    Parameters
    ----------
    schema : str
        One of the ``*_SCHEMA`` constants.
    doc : dict
        The document.

    Returns
    -------
    dict
        A new dict: ``{"schema": schema, **doc}``.
    """
    return {"schema": schema, **{k: v for k, v in doc.items() if k != "schema"}}


def dumps(doc: Any) -> str:
    """The JSON text of a document (indented, UTF-8 kept, non-finite numbers as ``null``).

    Parameters
    ----------
    doc : Any
        A JSON-ready document.

    Returns
    -------
    str
    """
    return json.dumps(_finite(doc), indent=2, ensure_ascii=False)


def _finite(x: Any) -> Any:
    """NaN and ±inf as None (strict JSON parsers, ``jq``, refuse ``NaN``)."""
    if isinstance(x, float):
        return x if x == x and abs(x) != float("inf") else None
    if isinstance(x, dict):
        return {k: _finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_finite(v) for v in x]
    return x


def to_stdout(dest: str | None) -> bool:
    """Whether a ``--json`` value asks for standard output (``-``)."""
    return dest == STDOUT


def text_stream(dest: str | None) -> TextIO:
    """Where the text report goes: standard error when the JSON takes standard output."""
    return sys.stderr if to_stdout(dest) else sys.stdout


def emit(dest: str, doc: Any, write_file: Callable[[str, str], None]) -> None:
    """Write a document to standard output (``dest`` ``-``) or through ``write_file``.

    Parameters
    ----------
    dest : str
        The ``--json`` value.
    doc : Any
        The document.
    write_file : callable
        ``write_file(dest, text)`` for a file (the commands' ``.part``-and-rename writer).
    """
    text = dumps(doc)
    if to_stdout(dest):
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
    else:
        write_file(dest, text)


__all__ = ["CHECK_SCHEMA", "FLEET_SCHEMA", "INFO_SCHEMA", "INSPECT_SCHEMA", "STDOUT", "dumps",
           "emit", "text_stream", "to_stdout", "with_schema"]
