"""The measured streams of a robot log, carried in the metadata of the log ``import`` writes.

``rotframes import`` writes the mapped Run (b and R of the file, the rest derived) to .rrd or
.mcap; the measured checks need more: the pose and every measured stream at its own stamps.
They travel in ``meta["measured_streams"]`` exactly (int64 stamps and float64 values as
base64 of their little-endian bytes), so ``rotframes check`` of the imported file maps the
same log again and gives the measured verdicts of the original, bit for bit.

Carried: every field of :class:`~rotframes.formats.streams.ForeignLog` the mapping and the
measured checks read once the pose is chosen: the pose, the twists, the IMUs (frame ids and
fields), ``/tf_static``, the ``extras`` (PX4's attitude at its own stamps, its validity flags
and reset counters, its ax ay az, EuRoC's biases: each array in its own dtype), the gravity
and axes conventions, the twist convention and PX4 mix-ups, and what reading dropped or cut
short.  Not carried: the other pose sources and the dynamic ``/tf`` edges (the pose is chosen
already), ``default_pose`` (it names a source the carried log no longer holds).
"""

from __future__ import annotations

import base64
import binascii
from typing import Any

import numpy as np

from rotframes.errors import FileFormatError
from rotframes.formats.streams import (
    ForeignLog,
    ImuStream,
    PoseStream,
    StaticTransform,
    TwistStream,
)

#: the metadata key
KEY = "measured_streams"
#: what the arrays are
ENCODING = "base64 of little-endian int64 stamps (ns) and float64 values, row-major"
#: the dtypes an extra series may have (its values; its stamps are int64)
EXTRA_DTYPES = ("<f8", "<i8", "|b1")


def _enc(a: Any, dtype: str) -> dict[str, Any] | None:
    if a is None:
        return None
    arr = np.ascontiguousarray(np.asarray(a), dtype=dtype)
    return {"shape": list(arr.shape), "data": base64.b64encode(arr.tobytes()).decode("ascii")}


def _enc_extra(t_ns: Any, values: Any) -> dict[str, Any]:
    v = np.asarray(values)
    dt = {"f": "<f8", "i": "<i8", "u": "<i8", "b": "|b1"}.get(v.dtype.kind, "<f8")
    return {"t_ns": _enc(t_ns, "<i8"), "dtype": dt, "values": _enc(v, dt)}


def _dec_extra(d: dict[str, Any]) -> tuple[Any, Any]:
    dt = str(d["dtype"])
    if dt not in EXTRA_DTYPES:
        raise ValueError(f"an extra series of dtype {dt!r}")
    t_ns = _dec(d["t_ns"], "<i8", None)
    vals = _dec(d["values"], dt, -1)
    if vals.shape[0] != t_ns.shape[0]:
        raise ValueError("an extra series whose stamps and values differ in length")
    return t_ns, vals


def _dec(d: dict[str, Any] | None, dtype: str, width: int | None) -> Any:
    """Decode one array; ``width`` None: (N,), -1: (N,) or (N, k), else (N, width)."""
    if d is None:
        return None
    shape = tuple(int(x) for x in d["shape"])
    raw = base64.b64decode(d["data"], validate=True)
    item = np.dtype(dtype).itemsize
    ndim_ok = len(shape) in (1, 2) if width == -1 else len(shape) == (1 if width is None else 2)
    if width == -1:
        width = None
    if (not ndim_ok or any(s < 0 for s in shape)
            or (width is not None and shape[1] != width)
            or len(raw) != item * int(np.prod(shape))):
        raise ValueError(f"an array of shape {shape} does not match its {len(raw)} bytes")
    return np.frombuffer(raw, dtype=dtype).reshape(shape).copy()


def _window(w: Any) -> float | None:
    """A carried averaging window (s): None, or a finite positive float."""
    if w is None:
        return None
    w = float(w)
    if not (np.isfinite(w) and w > 0.0):
        raise ValueError(f"angular_window {w!r} is not a positive time")
    return w


def carry(log: ForeignLog, pose: PoseStream, chosen: str = "") -> dict[str, Any]:
    """What ``meta["measured_streams"]`` holds: the pose and every measured stream, exactly.

    Parameters
    ----------
    log : ForeignLog
        The log read.
    pose : PoseStream
        The pose mapped (its every sample, repeats included, as the file holds them).
    chosen : str, optional
        How the pose was chosen (:attr:`Mapped.chosen`).

    Returns
    -------
    dict
        JSON types only.
    """
    return {
        "encoding": ENCODING, "format": log.format, "path": str(log.path),
        "topics": [list(t) for t in log.topics], "chosen": chosen,
        "twist_convention": log.twist_convention, "frame_mixups": log.frame_mixups,
        "pose": {"source": pose.source, "parent": pose.parent, "child": pose.child,
                 "t_ns": _enc(pose.t_ns, "<i8"), "position": _enc(pose.position, "<f8"),
                 "quat_xyzw": _enc(pose.quat_xyzw, "<f8")},
        "twists": [{"source": tw.source, "parent": tw.parent, "child": tw.child,
                    "frame": tw.frame, "t_ns": _enc(tw.t_ns, "<i8"),
                    "linear": _enc(tw.linear, "<f8"), "angular": _enc(tw.angular, "<f8"),
                    "linear_field": tw.linear_field, "angular_field": tw.angular_field}
                   for tw in log.twists],
        "imus": [{"source": m.source, "frame": m.frame, "t_ns": _enc(m.t_ns, "<i8"),
                  "angular_velocity": _enc(m.angular_velocity, "<f8"),
                  "linear_acceleration": _enc(m.linear_acceleration, "<f8"),
                  "angular_field": m.angular_field, "linear_field": m.linear_field,
                  "angular_unknown": _enc(m.angular_unknown, "|b1"),
                  "linear_unknown": _enc(m.linear_unknown, "|b1"),
                  "not_provided": list(m.not_provided),
                  "angular_window": m.angular_window}
                 for m in log.imus],
        "tf_static": [{"source": s.source, "parent": s.parent, "child": s.child,
                       "translation": np.asarray(s.translation, dtype=np.float64).tolist(),
                       "quat_xyzw": np.asarray(s.quat_xyzw, dtype=np.float64).tolist()}
                      for s in log.tf_static],
        "extras": [[k, _enc_extra(t, v)] for k, (t, v) in log.extras.items()],
        "gravity": None if log.gravity is None else [float(x) for x in log.gravity],
        "coordinates": None if log.coordinates is None else dict(log.coordinates),
        "complete": log.complete, "why": log.why, "messages": log.messages,
        "dropped": list(log.dropped),
    }


def carried_log(meta: dict[str, Any], path: str) -> tuple[ForeignLog, str] | None:
    """The log carried by an imported file's metadata, or None when it carries none.

    Parameters
    ----------
    meta : dict
        The imported file's metadata.
    path : str
        The imported file, for messages.

    Returns
    -------
    (ForeignLog, str) or None
        The log (its pose the one mapped at import) and how that pose was chosen.

    Raises
    ------
    FileFormatError
        Carried streams that do not decode (a damaged or hand-edited file).
    """
    c = meta.get(KEY)
    if c is None:
        return None
    try:
        p = c["pose"]
        t_ns = _dec(p["t_ns"], "<i8", None)
        pose = PoseStream(str(p["source"]), str(p["parent"]), str(p["child"]), t_ns,
                          _dec(p["position"], "<f8", 3), _dec(p["quat_xyzw"], "<f8", 4))
        twists = tuple(TwistStream(
            str(d["source"]), str(d["parent"]), str(d["child"]), str(d["frame"]),
            _dec(d["t_ns"], "<i8", None), _dec(d["linear"], "<f8", 3),
            _dec(d["angular"], "<f8", 3), str(d["linear_field"]), str(d["angular_field"]))
            for d in c["twists"])
        imus = tuple(ImuStream(
            str(d["source"]), str(d["frame"]), _dec(d["t_ns"], "<i8", None),
            _dec(d["angular_velocity"], "<f8", 3), _dec(d["linear_acceleration"], "<f8", 3),
            str(d["angular_field"]), str(d["linear_field"]),
            _dec(d.get("angular_unknown"), "|b1", None), _dec(d.get("linear_unknown"), "|b1", None),
            tuple(str(x) for x in d.get("not_provided", [])),
            _window(d.get("angular_window"))) for d in c["imus"])
        statics = tuple(StaticTransform(
            str(d["source"]), str(d["parent"]), str(d["child"]),
            np.asarray(d["translation"], dtype=np.float64).reshape(3),
            np.asarray(d["quat_xyzw"], dtype=np.float64).reshape(4)) for d in c["tf_static"])
        for s in (pose, *twists, *imus):
            n = s.t_ns.shape[0]
            arrays = [getattr(s, k, None) for k in ("position", "quat_xyzw", "linear",
                                                    "angular", "angular_velocity",
                                                    "linear_acceleration",
                                                    "angular_unknown", "linear_unknown")]
            if any(a is not None and a.shape[0] != n for a in arrays):
                raise ValueError(f"{s.source}: arrays of different lengths")
        topics = tuple((str(a), str(b)) for a, b in c.get("topics", []))
        extras = {str(k): _dec_extra(d) for k, d in c.get("extras", [])}
        g = c.get("gravity")
        gravity = None if g is None else tuple(float(x) for x in np.asarray(
            g, dtype=np.float64).reshape(3))
        coords = c.get("coordinates")
        msgs = c.get("messages")
        log = ForeignLog(path, str(c["format"]), topics, poses=(pose,), twists=twists,
                         imus=imus, tf_static=statics, extras=extras,
                         gravity=gravity,  # type: ignore[arg-type]
                         coordinates=None if coords is None else {
                             str(k): str(v) for k, v in dict(coords).items()},
                         complete=bool(c.get("complete", True)), why=str(c.get("why", "")),
                         messages=None if msgs is None else int(msgs),
                         dropped=tuple(str(x) for x in c.get("dropped", [])),
                         twist_convention=str(c.get("twist_convention", "")),
                         frame_mixups=bool(c.get("frame_mixups", False)))
        return log, str(c.get("chosen", ""))
    except (KeyError, TypeError, ValueError, binascii.Error) as exc:
        raise FileFormatError(f"{path}: the measured streams its metadata carries are "
                              f"damaged ({exc})") from None


__all__ = ["ENCODING", "KEY", "carried_log", "carry"]
