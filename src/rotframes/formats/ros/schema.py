"""A ROS 2 message definition flattened field by field, to decide whether the fast path applies.

The numpy fast path (:mod:`.cdr_layout`) reads the byte offsets of the *standard* definition of
a type.  A file may carry its own ``ros2msg`` definition under the same name (fields in another
order, another type, an extra field): its messages are then read by the library decoder,
which follows the file's definition.  :func:`fast_path_allowed` says which.
"""

from __future__ import annotations

import contextlib
import functools
import io
from collections.abc import Callable, Mapping
from typing import Any

#: One flattened field: (dotted path, type) with type ``"float64"``, ``"string"``,
#: ``"float64[36]"``, ``"string<=10"``, ``"sequence"`` …
Field = tuple[str, str]
#: Types ROS 2 builds in (never in a schema's text).
_BUILTIN = ("builtin_interfaces/msg/Time", "builtin_interfaces/msg/Duration")
_MAX_DEPTH = 32


def _normal(name: str) -> str:
    parts = name.split("/")
    return f"{parts[0]}/msg/{parts[-1]}" if len(parts) >= 2 else name


def flatten(msgtype: str, fielddefs: Callable[[str], Any]) -> tuple[Field, ...] | None:
    """The fields of ``msgtype`` in serialisation order, nested messages expanded.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type``.
    fielddefs : callable
        ``fielddefs(name) -> (constants, fields)`` in rosbags' form, or None when unknown.

    Returns
    -------
    tuple of Field or None
        None when a nested type is unknown or the nesting is deeper than 32.
    """
    out: list[Field] = []

    def walk(name: str, prefix: str, depth: int) -> bool:
        if depth > _MAX_DEPTH:
            return False
        defs = fielddefs(_normal(name))
        if defs is None:
            return False
        for fname, (node, detail) in defs[1]:
            path = f"{prefix}{fname}"
            kind = getattr(node, "name", str(node))
            if kind == "BASE":
                typ, bound = detail
                out.append((path, f"{typ}<={bound}" if bound else str(typ)))
            elif kind == "NAME":
                if not walk(detail, path + ".", depth + 1):
                    return False
            elif kind == "ARRAY":
                (sub_node, sub), length = detail
                sub_name = sub[0] if getattr(sub_node, "name", "") == "BASE" else sub
                out.append((path, f"{sub_name}[{length}]"))
            else:  # a sequence: variable length, never a fixed layout
                out.append((path, "sequence"))
        return True

    return tuple(out) if walk(msgtype, "", 0) else None


@functools.lru_cache(maxsize=16)
def standard_fields(msgtype: str) -> tuple[Field, ...] | None:
    """The flattened standard (ROS 2 Humble, rosbags' typestore) definition of ``msgtype``.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type``.

    Returns
    -------
    tuple of Field or None
    """
    from rosbags.typesys import Stores, get_typestore

    defs = get_typestore(Stores.ROS2_HUMBLE).fielddefs
    return flatten(_normal(msgtype), defs.get)


@functools.lru_cache(maxsize=64)
def schema_fields(schema_name: str, schema_text: str) -> tuple[Field, ...] | None:
    """The flattened definition a file's ``ros2msg`` schema gives ``schema_name``.

    Parameters
    ----------
    schema_name : str
        The schema record's name (``pkg/msg/Type`` or ``pkg/Type``).
    schema_text : str
        Its concatenated ``.msg`` text (``===`` separated, ``MSG: pkg/Type`` lines).

    Returns
    -------
    tuple of Field or None
        None when the text does not parse or names a type it does not define (other than the
        built-in Time and Duration).
    """
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    try:
        with contextlib.redirect_stderr(io.StringIO()):
            types = get_types_from_msg(schema_text, _normal(schema_name))
    except Exception:  # noqa: BLE001 - a definition rosbags cannot parse: no fast path
        return None
    builtin = get_typestore(Stores.ROS2_HUMBLE).fielddefs
    defs: dict[str, Any] = {_normal(k): v for k, v in types.items()}

    def lookup(name: str) -> Any:
        if name in defs:
            return defs[name]
        return builtin.get(name) if name in _BUILTIN else None

    return flatten(_normal(schema_name), lookup)


def fast_path_allowed(msgtype: str, fields: tuple[Field, ...] | None) -> bool:
    """Whether messages of ``msgtype`` defined by ``fields`` may take the numpy fast path.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type``.
    fields : tuple of Field or None
        The file's own definition, flattened (:func:`schema_fields`); None when unknown.

    Returns
    -------
    bool
        True only when the file's definition equals the standard one field by field (names,
        order, types, array sizes).
    """
    std = standard_fields(msgtype)
    return fields is not None and std is not None and fields == std


def typestore_fields(msgtype: str, fielddefs: Mapping[str, Any]) -> tuple[Field, ...] | None:
    """The flattened definition of ``msgtype`` in a rosbags typestore (a bag's own types).

    Parameters
    ----------
    msgtype : str
        The bag connection's type.
    fielddefs : Mapping
        ``typestore.fielddefs`` of the reader that decodes the bag.

    Returns
    -------
    tuple of Field or None
    """
    return flatten(_normal(msgtype), fielddefs.get)
