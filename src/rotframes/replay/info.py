"""``rotframes info FILE``: what a log holds, before it is checked.

For a robot log: its format, every topic with its message count and rate, the streams the
readers decode (poses, twists, IMUs, transforms) with their frames, counts, rates and time
span, the transform tree, and what ``check`` would map (the pose and why, the measured
streams it would judge, each IMU's mount, the streams it would leave out and why).  For a
rotframes log: its samples, time span, rate, scenario and parameters, the quantities it
holds, and the MCAP channels.  Nothing is differentiated and no check runs: the log is read
(the streams decoded) and described.  Bad input gets the same one-line errors as ``check``:
the same detection and readers run first.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from rotframes.errors import RotframesError
from rotframes.formats.base import Detected
from rotframes.formats.registry import kind_name
from rotframes.formats.selection import Selection
from rotframes.formats.streams import ForeignLog, PoseStream


def span(t_ns: Any) -> dict[str, Any]:
    """Count, first and last stamp, duration and median rate of a stream's stamps.

    Parameters
    ----------
    t_ns : (N,) int64
        Stamps, ns (any order).

    Returns
    -------
    dict
        ``count``; for N ≥ 1 ``start_ns``, ``end_ns`` (exact integers) and ``duration_s``;
        for N ≥ 2 ``rate_hz``, 1 / the median step between consecutive sorted stamps
        (None when the stamps all repeat).
    """
    t = np.sort(np.asarray(t_ns, dtype=np.int64))
    out: dict[str, Any] = {"count": int(t.size)}
    if t.size:
        out.update(start_ns=int(t[0]), end_ns=int(t[-1]),
                   duration_s=(int(t[-1]) - int(t[0])) * 1e-9)
    if t.size >= 2:
        step = float(np.median(np.diff(t)))
        out["rate_hz"] = 1e9 / step if step > 0 else None
    return out


def _topic(source: str) -> str:
    return source.split(" ", 1)[0]


def _streams(log: ForeignLog) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = []
    for p in log.poses:
        out.append({"role": "pose", "source": p.source, "parent": p.parent, "child": p.child,
                    **span(p.t_ns)})
    for tw in log.twists:
        parts = [x for x, a in (("linear", tw.linear), ("angular", tw.angular)) if a is not None]
        out.append({"role": "twist", "source": tw.source, "parent": tw.parent,
                    "child": tw.child, "frame": tw.frame, "fields": parts, **span(tw.t_ns)})
    for imu in log.imus:
        parts = [x for x, a in (("angular_velocity", imu.angular_velocity),
                                ("linear_acceleration", imu.linear_acceleration))
                 if a is not None]
        out.append({"role": "imu", "source": imu.source, "frame": imu.frame, "fields": parts,
                    **span(imu.t_ns)})
    for e in log.tf:
        out.append({"role": "transform", "source": e.source, "parent": e.parent,
                    "child": e.child, **span(e.t_ns)})
    for s in log.tf_static:
        out.append({"role": "static transform", "source": s.source, "parent": s.parent,
                    "child": s.child, "translation": [float(x) for x in s.translation],
                    "quat_xyzw": [float(x) for x in s.quat_xyzw]})
    return out


def _topics(log: ForeignLog, streams: list[dict[str, Any]], counts: dict[str, int]
            ) -> list[dict[str, Any]]:
    """Every topic of the file: its type, messages (the index's, else the streams') and rate."""
    by_topic: dict[str, dict[str, Any]] = {}
    for s in streams:
        if "count" in s:
            t = _topic(s["source"])
            if s["count"] >= by_topic.get(t, {}).get("count", -1):
                by_topic[t] = s
    out = []
    for topic, typ in log.topics:
        s = by_topic.get(topic, {})
        n = counts.get(topic, s.get("count"))
        row = {"topic": topic, "type": typ, "messages": n, "rate_hz": s.get("rate_hz")}
        if n is None:  # no stream of its own: a part of others (a PX4 pose's attitude)
            used = [x["role"] for x in streams if topic in x["source"].split()]
            if used:
                row["part_of"] = list(dict.fromkeys(used))
        out.append(row)
    return out


def tree(edges: list[tuple[str, str, str]]) -> dict[str, Any]:
    """The transform tree of (parent, child, how) edges as nested dicts from each root.

    Parameters
    ----------
    edges : list of (str, str, str)
        Parent frame, child frame, and the edge's source (``"/tf"``, ``"static"`` ...).

    Returns
    -------
    dict
        ``{root: {"via": "", "children": {child: {"via": how, "children": {...}}}}}``; a
        frame reached twice keeps its first parent (a cycle is cut where it closes).
    """
    children: dict[str, list[tuple[str, str]]] = {}
    has_parent: set[str] = set()
    for parent, child, how in edges:
        if child in has_parent or child == parent:
            continue
        children.setdefault(parent, []).append((child, how))
        has_parent.add(child)
    frames = list(dict.fromkeys([f for p, c, _h in edges for f in (p, c)]))
    roots = [f for f in frames if f not in has_parent] or frames[:1]
    seen: set[str] = set()

    def node(frame: str, how: str) -> dict[str, Any]:
        seen.add(frame)
        kids = {c: node(c, h) for c, h in children.get(frame, []) if c not in seen}
        return {"via": how, "children": kids}

    return {r: node(r, "") for r in roots if r not in seen}


def _edges(log: ForeignLog) -> list[tuple[str, str, str]]:
    edges = [(p.parent, p.child, p.source) for p in log.poses]
    edges += [(e.parent, e.child, e.source) for e in log.tf]
    edges += [(s.parent, s.child, f"static {s.source}") for s in log.tf_static]
    return edges


def _selection(log: ForeignLog, s: Selection) -> dict[str, Any]:
    """What ``check`` would map and judge, and why (no smoothing, no check)."""
    from rotframes.replay.foreign import mapping

    chosen: PoseStream
    try:
        chosen, why = mapping.choose_pose(log, s.pose)
        mounts, unjudged = mapping._mounts(log, chosen, s)
        unjudged = mapping._unjudged_twists(log, chosen) + unjudged
        twists = mapping._twists(log, chosen)
    except RotframesError as exc:
        if s.pose is not None or s.imu is not None:
            raise  # a name given that the log does not hold: check's error
        return {"pose": None, "error": str(exc)}  # e.g. several poses: what check would say
    if not why:
        why = ("given (--pose)" if s.pose is not None
               else "the log's default pose source" if log.default_pose is not None
               else "the only pose source")
    measured = []
    for tw in twists:
        measured += [f for f, a in ((tw.linear_field, tw.linear),
                                    (tw.angular_field, tw.angular)) if a is not None]
    imus = []
    for m in mounts:
        measured += [f for f, a in ((m.imu.angular_field, m.imu.angular_velocity),
                                    (m.imu.linear_field, m.imu.linear_acceleration))
                     if a is not None]
        imus.append({"source": m.imu.source, "frame": m.frame, "mount": m.source,
                     "lever_arm": [float(x) for x in m.lever_arm]})
    return {"pose": chosen.source, "S": chosen.parent, "S'": chosen.child, "why": why,
            "measured": measured, "imus": imus,
            "not_judged": [{"source": src, "why": w} for src, w in unjudged],
            "nothing_to_check": not measured}


def _loose(found: Any) -> str:
    from rotframes.formats.ros.db3 import is_loose

    if found.kind == "rosbag2" and is_loose(found.path):
        return " storage file (.db3 without a metadata.yaml, read from its own tables)"
    return ""


def _foreign(found: Detected, sel: Selection) -> dict[str, Any]:
    from rotframes.formats.read import read_foreign
    from rotframes.formats.topic_counts import topic_counts

    path = str(found.path)
    log = read_foreign(found, sel)
    streams = _streams(log)
    stamped = [s for s in streams if s.get("count")]
    doc: dict[str, Any] = {"path": path, "format": found.format.name if found.format else None,
                           "kind": log.format,
                           "kind_name": kind_name(log.format) + _loose(found),
                           "complete": log.complete}
    if stamped:
        t0 = min(s["start_ns"] for s in stamped)
        t1 = max(s["end_ns"] for s in stamped)
        doc.update(start_ns=t0, end_ns=t1, duration_s=(t1 - t0) * 1e-9)
    if not log.complete:
        doc["why"] = log.why
    doc["topics"] = _topics(log, streams, topic_counts(found))
    doc["streams"] = streams
    doc["frames"] = list(dict.fromkeys(f for p, c, _h in _edges(log) for f in (p, c)))
    doc["tree"] = tree(_edges(log))
    if log.gravity is not None:
        doc["gravity"] = list(log.gravity)
    doc["check"] = _selection(log, sel)
    return doc


def _native(found: Detected) -> dict[str, Any]:
    from rotframes.formats.topic_counts import topic_counts
    from rotframes.replay.load import load_file

    path = str(found.path)
    loaded = load_file(found)  # its errors are check's
    run = loaded.run
    meta = run.meta
    t = np.asarray(run.t, dtype=np.float64)
    doc: dict[str, Any] = {"path": path, "format": found.format.name if found.format else None,
                           "kind": found.kind,
                           "kind_name": kind_name(found.kind),
                           "complete": loaded.complete, "samples": int(run.n)}
    if not loaded.complete:
        doc["why"] = loaded.message
    if run.n:
        doc.update(t_start=float(t[0]), t_end=float(t[-1]), duration_s=float(t[-1] - t[0]))
    if run.n >= 2:
        step = float(np.median(np.diff(t)))
        doc["rate_hz"] = 1.0 / step if step > 0 else None
    doc["scenario"] = meta.get("scenario")
    doc["params"] = dict(meta.get("params") or {})
    for key in ("special_case", "inertial", "problem", "schema_version", "rotframes_version"):
        if key in meta:
            doc[key] = meta[key]
    doc["quantities"] = list(run.names())
    doc["scalars"] = list(getattr(run, "scalars", {}) or {})
    doc["frames"] = ["S", "S'"]
    doc["tree"] = {"S": {"via": "", "children": {"S'": {"via": "R, b of the log",
                                                         "children": {}}}}}
    counts = topic_counts(found)
    if counts:
        doc["topics"] = [{"topic": k, "messages": v} for k, v in counts.items()]
    if meta.get("scenario") == "foreign":  # written by `rotframes import`: its source's streams
        doc["provenance"] = dict(meta.get("provenance") or {})
    doc["check"] = {"classes": "structure, bases, identities, derivatives, dynamics"
                    + (", measured (the streams it carries)"
                       if meta.get("scenario") == "foreign" else "")}
    return doc


def info(path: str | os.PathLike[str] | Detected, selection: Selection | None = None,
         **options: Any) -> dict[str, Any]:
    """What a log holds: the ``rotframes info`` report (JSON-ready, schema added by the CLI).

    Parameters
    ----------
    path : str, os.PathLike or Detected
        Any log ``check`` reads.
    selection : Selection, optional
        What ``check`` would be given (a robot log).
    **options
        The same as keywords (:meth:`Selection.of`): ``pose``, ``imu``, ``gravity``,
        ``lever_arm``, ``imu_frame``, ``imu_rotation``, ``rate``.

    Returns
    -------
    dict
        ``path``, ``format``, ``kind``; a robot log's ``topics``, ``streams``, ``frames``,
        ``tree`` and ``check`` (the pose, why, the measured streams); a rotframes log's
        ``samples``, span, ``scenario``, ``params`` and ``quantities``.

    Raises
    ------
    RotframesError
        What ``check`` says of the same file (missing, foreign to every reader, damaged).
    """
    from rotframes.replay.load import is_foreign, open_log

    sel = Selection.of(selection, **options)  # a malformed option is bad input, as for check
    found = open_log(path)  # a named pipe or a device: refused before anything opens it
    if is_foreign(found):
        return _foreign(found, sel)
    return _native(found)


def _rate(hz: Any) -> str:
    return f"{hz:.4g} Hz" if isinstance(hz, float) else ""


def _tree_lines(nodes: dict[str, Any], depth: int = 0) -> list[str]:
    out = []
    for frame, node in nodes.items():
        via = f"  ({node['via']})" if node["via"] else ""
        out.append("    " + "   " * (depth - 1) + "└─ " + frame + via if depth
                   else "    " + frame + via)
        out.extend(_tree_lines(node["children"], depth + 1))
    return out


def format_info(doc: dict[str, Any]) -> str:
    """The text of ``rotframes info``: a few lines per section of :func:`info`'s report.

    Parameters
    ----------
    doc : dict
        :func:`info`'s report.

    Returns
    -------
    str
    """
    lines = [f"{doc['path']}: {doc['kind_name']}"
             + ("" if doc.get("complete", True) else f" (incomplete: {doc.get('why', '')})")]
    if "samples" in doc:  # a rotframes log
        lines.append(f"  samples: {doc['samples']}, t = {doc.get('t_start', 0):.6g} .. "
                     f"{doc.get('t_end', 0):.6g} s ({doc.get('duration_s', 0):.6g} s"
                     + (f", {_rate(doc.get('rate_hz'))}" if doc.get("rate_hz") else "") + ")")
        lines.append(f"  scenario: {doc.get('scenario')}"
                     + (f", special case {doc['special_case']}" if doc.get("special_case")
                        else "") + (f", S inertial: {doc['inertial']}" if "inertial" in doc
                                    else ""))
        if doc.get("params"):
            lines.append("  params: " + ", ".join(f"{k}={v}"
                                                  for k, v in sorted(doc["params"].items())))
        lines.append(f"  quantities ({len(doc['quantities'])}): {', '.join(doc['quantities'])}")
        if doc.get("scalars"):
            lines.append(f"  scalars ({len(doc['scalars'])}): {', '.join(doc['scalars'])}")
        for t in doc.get("topics", []):
            lines.append(f"  channel {t['topic']}: {t['messages']} messages")
        lines.append("  frames: S -> S' (R and b of every sample)")
        lines.append(f"  check: {doc['check']['classes']}")
        return "\n".join(lines)
    if "duration_s" in doc:
        lines.append(f"  time span: {doc['duration_s']:.6g} s (stamps {doc['start_ns']} .. "
                     f"{doc['end_ns']} ns)")
    lines.append(f"  topics ({len(doc['topics'])}):")
    w = max((len(t["topic"]) for t in doc["topics"]), default=0)
    wt = max((len(t["type"]) for t in doc["topics"]), default=0)
    for t in doc["topics"]:
        n = "?" if t["messages"] is None else str(t["messages"])
        part = f"(part of the {', '.join(t['part_of'])})" if t.get("part_of") else ""
        lines.append(f"    {t['topic']:<{w}}  {t['type']:<{wt}}  {n:>7} msgs  "
                     f"{_rate(t['rate_hz'])}{part}".rstrip())
    lines.append("  streams:")
    for s in doc["streams"]:
        frames = (f"{s['parent']} -> {s['child']}" if "parent" in s else f"in {s['frame']}")
        if s["role"] == "twist":
            frames += f", axes of {s['frame']}"
        what = (f"{s['count']} samples {_rate(s.get('rate_hz'))}".rstrip() if "count" in s
                else "fixed")
        lines.append(f"    {s['role']:<16} {s['source']}: {frames}; {what}")
    if doc["tree"]:
        lines.append("  transform tree:")
        lines.extend(_tree_lines(doc["tree"]))
    c = doc["check"]
    if c.get("pose") is None:
        lines.append(f"  check would stop: {c.get('error')}")
        return "\n".join(lines)
    child = c["S'"]
    lines.append(f"  check would map: {c['pose']} (S = {c['S']}, S' = {child}): {c['why']}")
    if c["measured"]:
        lines.append(f"  measured streams judged: {', '.join(c['measured'])}")
    else:
        lines.append("  measured streams judged: none (check: nothing to check, exit 3)")
    for m in c["imus"]:
        lines.append(f"  mount of {m['source']} ({m['frame']}): {m['mount']}")
    for u in c["not_judged"]:
        lines.append(f"  not judged: {u['source']}: {u['why']}")
    return "\n".join(lines)


__all__ = ["format_info", "info", "span", "tree"]
