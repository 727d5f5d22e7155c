"""What to type when a measured line fails: the option that fixes the check, or the value.

A failed ``measured`` line names a cause (docs/checks.md, section 6); where the cause is a
mount, a lever arm or a gravity the options of ``check`` can supply, its fix is that option
with the value the data fit (``--imu-rotation 0,0,90``, ``--lever-arm 0.3,0.05,0.02``,
``--gravity 0,0,9.80665``); where it is in the stream's stamps or values (a time offset, a
scale), the fix is the value to correct them by.  Derived from the result's own fields
(``cause``, ``imu_rotation``, ``lever_arm``, ``gravity``, ``time_offset``, ``scale``,
``source``), nothing recomputed.
"""

from __future__ import annotations

import itertools
import re
import warnings
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

#: a fitted mount within this angle of a right-angle mount (one of the 24 rotations that take
#: axes to axes) is given as that mount: IMUs are mounted square, and the fit's noise
#: should not turn ``0,0,90`` into ``0.3,-0.1,89.8``
SQUARE_DEG = 3.0
#: a fitted lever arm is given to the millimetre
LEVER_DECIMALS = 3


def _square_rotations() -> Rotation:
    mats = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            for i, (j, s) in enumerate(zip(perm, signs, strict=True)):
                m[i, j] = s
            if np.linalg.det(m) > 0:
                mats.append(m)
    return Rotation.from_matrix(np.array(mats))


_SQUARE = _square_rotations()


def _num(x: float, decimals: int) -> str:
    """``x`` rounded, without trailing zeros or a negative zero (``0.3``, ``-90``, ``0``)."""
    text = f"{round(float(x), decimals):.{decimals}f}"
    if "." in text:
        text = text.rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


def rotation_flag(quat_xyzw: Any) -> str:
    """The ``--imu-rotation`` value of a fitted mount: roll, pitch, yaw in degrees.

    Parameters
    ----------
    quat_xyzw : (4,) float
        The rotation /tf_static would carry from the pose's child frame to the IMU frame
        (IMU components to child components), scalar last.

    Returns
    -------
    str
        ``ROLL,PITCH,YAW`` about the fixed x, y, z axes (tf2's ``setRPY``, as the option reads
        it): whole degrees for a mount within :data:`SQUARE_DEG` of a right-angle one, else
        to 0.1°.
    """
    r = Rotation.from_quat(np.asarray(quat_xyzw, dtype=np.float64))
    angles = (_SQUARE * r.inv()).magnitude()
    k = int(np.argmin(angles))
    square = bool(np.degrees(angles[k]) <= SQUARE_DEG)
    with warnings.catch_warnings():  # at pitch ±90° scipy sets yaw 0: the same rotation
        warnings.simplefilter("ignore", UserWarning)
        rpy = (_SQUARE[k] if square else r).as_euler("xyz", degrees=True)
    return ",".join(_num(a, 0 if square else 1) for a in (np.round(rpy) if square else rpy))


def _vector(v: Any, decimals: int) -> str:
    return ",".join(_num(x, decimals) for x in v)


def _topic(source: str) -> str:
    return source.split(" ", 1)[0]


def fix_of(result: Any) -> dict[str, Any] | None:
    """The fix of a failed measured line, from its fields.

    Parameters
    ----------
    result : MeasuredResult
        A measured line (``status``, ``cause``, and the estimate the cause rests on).

    Returns
    -------
    dict or None
        ``{"cause", "flag", "value", "text"}``: ``flag`` the ``check`` option that supplies
        what the data fit (None when no option can: the stream itself is to be corrected),
        ``value`` its text (or the correction's number, SI units), ``text`` what the line
        ends with.  None for a line that passes, names no cause, or names one with nothing
        to type (``basis``, ``sign``, ``derivative frame``: the line says which convention).
    """
    if getattr(result, "status", "") != "fail":
        return None
    cause = getattr(result, "cause", None)
    topic = _topic(getattr(result, "source", "") or "")
    if cause == "imu rotation" and getattr(result, "imu_rotation", None) is not None:
        value = rotation_flag(result.imu_rotation)
        return {"cause": cause, "flag": "--imu-rotation", "value": value,
                "text": _typed("--imu-rotation", value)}
    if cause == "lever arm" and getattr(result, "lever_arm", None) is not None:
        value = _vector(result.lever_arm, LEVER_DECIMALS)
        return {"cause": cause, "flag": "--lever-arm", "value": value,
                "text": _typed("--lever-arm", value)}
    if cause in ("gravity sign", "gravity missing") and getattr(result, "gravity", None):
        g = np.asarray(result.gravity, dtype=np.float64)
        value = _vector(-g if cause == "gravity sign" else 0.0 * g, 5)
        return {"cause": cause, "flag": "--gravity", "value": value,
                "text": _typed("--gravity", value)}
    if cause == "time offset" and getattr(result, "time_offset", None):
        tau = float(result.time_offset["value"])
        return {"cause": cause, "flag": None, "value": -tau,
                "text": f"shift {topic}'s stamps by {-tau * 1e3:+.3g} ms"}
    if cause == "scale" and getattr(result, "scale", None):
        k = float(result.scale)
        return {"cause": cause, "flag": None, "value": 1.0 / k,
                "text": f"multiply {topic}'s values by {1.0 / k:.4g}"}
    return None


#: characters a measured line's detail may take with its fix (a report line is at most 160:
#: ``"  FAIL  measured    "`` and the detail)
DETAIL_WITH_FIX = 140


def _pieces(text: str, sep: str) -> list[str]:
    """``text`` split at ``sep`` outside parentheses."""
    out, depth, start, i = [], 0, 0, 0
    while i < len(text):
        c = text[i]
        depth += (c == "(") - (c == ")")
        if depth == 0 and text.startswith(sep, i):
            out.append(text[start:i])
            start = i = i + len(sep)
            continue
        i += 1
    return [*out, text[start:]]


def ended_with(detail: str, fix_text: str, width: int = DETAIL_WITH_FIX) -> str:
    """``detail; fix: TEXT`` within ``width`` characters: the detail's last clauses (its
    figures, the fitted value the fix carries) left out as needed, its first kept.  A fix that
    names the stream's topic again ("shift /a/long/topic's stamps by ...") says "its" instead
    when that keeps more of the detail (the line already starts with the topic)."""
    full = _ended_with(detail, fix_text, width)
    short = re.sub(r"^(shift|multiply) \S+'s ", r"\1 its ", fix_text)
    if short != fix_text:
        brief = _ended_with(detail, short, width)
        if len(brief) - len(short) > len(full) - len(fix_text):
            return brief
    return full


def _ended_with(detail: str, fix_text: str, width: int) -> str:
    tail = f"; fix: {fix_text}"
    while len(detail) + len(tail) > width and detail.endswith(")"):
        detail = _without_last_group(detail)  # an aside in parentheses goes before a clause
    for sep in ("; ", ", ", ": "):
        parts = _pieces(detail, sep)
        while len(parts) > 1 and len(sep.join(parts)) + len(tail) > width:
            parts.pop()
        detail = sep.join(parts)
    return detail + tail


def _without_last_group(text: str) -> str:
    """``text`` less its last balanced ``( … )`` group (and the space before it)."""
    depth = 0
    for i in range(len(text) - 1, -1, -1):
        depth += {")": 1, "(": -1}.get(text[i], 0)
        if depth == 0:
            return text[:i].rstrip()
    return text


def _typed(flag: str, value: str) -> str:
    """``flag value`` as a shell takes it: ``flag=value`` when the value starts with a minus
    (argparse would read ``-0.3,0,0`` as an option of its own)."""
    return f"{flag}={value}" if value.startswith("-") else f"{flag} {value}"


def with_fixes(results: list[Any]) -> list[Any]:
    """Each failed measured line with its ``fix``, the line's text ending with it.

    Parameters
    ----------
    results : list of MeasuredResult
        The measured lines (changed in place: ``fix`` set, ``detail`` extended).

    Returns
    -------
    list
        ``results``.
    """
    for r in results:
        fix = fix_of(r)
        r.fix = fix
        if fix is not None and not r.detail.endswith(fix["text"]):
            r.detail = ended_with(r.detail, fix["text"])
    return results


__all__ = ["DETAIL_WITH_FIX", "LEVER_DECIMALS", "SQUARE_DEG", "ended_with", "fix_of",
           "rotation_flag", "with_fixes"]
