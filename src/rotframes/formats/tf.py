"""Compose a transform chain of a :class:`ForeignLog` (``/tf`` + ``/tf_static``).

:func:`pose_between` walks the tree of frames from ``parent`` to ``child`` and composes the
edges at the stamps of the fastest dynamic one (no extrapolation); :func:`static_between`
composes fixed edges only.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from rotframes.errors import FileFormatError, did_you_mean
from rotframes.formats.streams import ForeignLog, PoseStream, StaticTransform


@dataclass(frozen=True)
class _Edge:
    parent: str
    child: str
    dynamic: PoseStream | None
    static: StaticTransform | None

    @property
    def source(self) -> str:
        return (self.dynamic or self.static).source  # type: ignore[union-attr]


def _edges(log: ForeignLog) -> list[_Edge]:
    """Dynamic edges, then the static ones whose frame pair no dynamic edge already has."""
    out = [_Edge(e.parent, e.child, e, None) for e in log.tf]
    seen = {frozenset((e.parent, e.child)) for e in log.tf}
    for s in log.tf_static:
        if frozenset((s.parent, s.child)) not in seen:
            seen.add(frozenset((s.parent, s.child)))
            out.append(_Edge(s.parent, s.child, None, s))
    return out


def known_frames(log: ForeignLog) -> list[str]:
    """Every frame id that a transform edge of ``log`` names.

    Parameters
    ----------
    log : ForeignLog
        The log.

    Returns
    -------
    list of str
        Sorted.
    """
    return sorted({f for e in _edges(log) for f in (e.parent, e.child)})


def _chain(log: ForeignLog, parent: str, child: str) -> list[tuple[_Edge, bool]]:
    """Edges from ``parent`` to ``child``: [(edge, walked parent → child)]."""
    edges = _edges(log)
    adj: dict[str, list[tuple[str, int, bool]]] = {}
    for k, e in enumerate(edges):
        adj.setdefault(e.parent, []).append((e.child, k, True))
        adj.setdefault(e.child, []).append((e.parent, k, False))
    if parent == child:
        raise FileFormatError(f"{log.path}: pose of {parent!r} in itself asked for")
    prev: dict[str, tuple[str, int, bool]] = {}
    todo = deque([parent])
    seen = {parent}
    while todo:
        f = todo.popleft()
        if f == child:
            break
        for g, k, fwd in adj.get(f, ()):
            if g not in seen:
                seen.add(g)
                prev[g] = (f, k, fwd)
                todo.append(g)
    if child not in seen:
        frames = ", ".join(known_frames(log)) or "none"
        missing = [f for f in (parent, child) if f not in adj]
        why = (f"{' and '.join(repr(f) for f in missing)} not in any transform" if missing
               else "no chain of transforms joins them")
        raise FileFormatError(f"{log.path}: no transform from {parent!r} to {child!r} ({why}; "
                              f"frames known: {frames})"
                              + "".join(did_you_mean(f, known_frames(log)) for f in missing))
    path: list[tuple[_Edge, bool]] = []
    f = child
    while f != parent:
        g, k, fwd = prev[f]
        path.append((edges[k], fwd))
        f = g
    return path[::-1]


def _rate(e: PoseStream) -> float:
    if len(e.t_ns) < 2:
        return 0.0
    span = int(e.t_ns.max()) - int(e.t_ns.min())
    return (len(e.t_ns) - 1) / span if span > 0 else np.inf


def _at(path: str, e: PoseStream, t_ns: np.ndarray, t0: int) -> tuple[np.ndarray, Rotation]:
    """Edge ``e`` interpolated at ``t_ns`` (inside its span)."""
    d = np.diff(e.t_ns)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0)) + 1
        raise FileFormatError(f"{path}: {e.source}: stamps do not increase at sample {k}; "
                              f"cannot interpolate it")
    if len(e.t_ns) == 1:
        n = len(t_ns)
        return (np.repeat(e.position, n, axis=0),
                Rotation.from_quat(np.repeat(e.quat_xyzw, n, axis=0)))
    te = (e.t_ns - t0).astype(np.float64)
    tq = (t_ns - t0).astype(np.float64)
    p = np.stack([np.interp(tq, te, e.position[:, k]) for k in range(3)], axis=1)
    return p, Slerp(te, Rotation.from_quat(e.quat_xyzw))(tq)


def _describe(chain: list[tuple[_Edge, bool]]) -> str:
    return " * ".join(e.source if fwd else f"inv({e.source})" for e, fwd in chain)


def static_between(log: ForeignLog, parent: str, child: str) -> StaticTransform:
    """The fixed transform of ``child`` in ``parent`` composed from static edges only.

    Parameters
    ----------
    log : ForeignLog
        The log with its transform edges.
    parent, child : str
        Frame ids.

    Returns
    -------
    StaticTransform
        ``translation`` (3,) float64 in parent components, m; ``quat_xyzw`` (4,) float64,
        child -> parent.

    Raises
    ------
    FileFormatError
        No chain, or a dynamic (``/tf``) edge on it.
    """
    chain = _chain(log, parent, child)
    p, r = np.zeros(3), Rotation.identity()
    for e, fwd in chain:
        if e.static is None:
            raise FileFormatError(f"{log.path}: {parent!r} to {child!r} goes through the "
                                  f"dynamic transform {e.source}; not a fixed transform")
        pe, re = e.static.translation, Rotation.from_quat(e.static.quat_xyzw)
        if not fwd:
            re = re.inv()
            pe = -re.apply(pe)
        p, r = p + r.apply(pe), r * re
    return StaticTransform(_describe(chain), parent, child, p, r.as_quat())


def pose_between(log: ForeignLog, parent: str, child: str) -> PoseStream:
    """Poses of ``child`` in ``parent`` composed along the transform tree.

    Parameters
    ----------
    log : ForeignLog
        The log with its transform edges.
    parent, child : str
        Frame ids.

    Returns
    -------
    PoseStream
        At the stamps of the fastest dynamic edge that every dynamic edge covers: ``t_ns``
        (M,) int64, ``position`` (M, 3) float64, ``quat_xyzw`` (M, 4) float64.  A chain of
        one dynamic edge walked forwards is returned with that edge's own arrays (copies).

    Raises
    ------
    FileFormatError
        One line: no such chain (naming the frames the log knows), only static edges on it
        (see :func:`static_between`), dynamic edges that never overlap in time, or an
        interpolated edge whose stamps do not increase.

    Notes
    -----
    The transforms form a tree of frames; :func:`pose_between` walks it from ``parent`` to
    ``child`` in either direction along each edge (an edge walked from child to parent is
    inverted), and composes

        T_parent_child = T_1 ∘ T_2 ∘ … ,   p = p_1 + R_1 p_2,   R = R_1 R_2,

    with ``R`` the child → parent rotation of each quaternion (``v_parent = R v_child``).  The
    dynamic edges are evaluated at the stamps of the fastest one (most samples per second),
    restricted to the span every dynamic edge covers: no extrapolation.  The fastest edge's own
    samples are used as they are; the others are interpolated, rotation by
    :class:`scipy.spatial.transform.Slerp`, translation linearly.  Times are float64 seconds
    relative to the first stamp of the base edge, from the exact int64 stamps.
    """
    chain = _chain(log, parent, child)
    dyn = [e.dynamic for e, _f in chain if e.dynamic is not None]
    if not dyn:
        raise FileFormatError(f"{log.path}: {parent!r} to {child!r} is made of /tf_static "
                              f"transforms only ({_describe(chain)}): a fixed transform")
    if any(len(d.t_ns) == 0 for d in dyn):
        raise FileFormatError(f"{log.path}: an edge from {parent!r} to {child!r} has no samples")
    base = max(dyn, key=_rate)
    lo = max(int(d.t_ns.min()) for d in dyn)
    hi = min(int(d.t_ns.max()) for d in dyn)
    keep = (base.t_ns >= lo) & (base.t_ns <= hi)
    if not np.any(keep):
        spans = ", ".join(f"{d.source} [{int(d.t_ns.min())}, {int(d.t_ns.max())}] ns"
                          for d in dyn)
        raise FileFormatError(f"{log.path}: the transforms from {parent!r} to {child!r} never "
                              f"overlap in time ({spans})")
    t_ns = base.t_ns[keep]
    source = f"{parent}->{child}: {_describe(chain)}"
    if len(chain) == 1 and chain[0][1]:
        return PoseStream(source, parent, child, t_ns.copy(), base.position[keep].copy(),
                          base.quat_xyzw[keep].copy())
    t0 = int(t_ns[0])
    n = len(t_ns)
    p = np.zeros((n, 3))
    r = Rotation.from_quat(np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))
    for e, fwd in chain:
        if e.static is not None:
            pe = np.tile(e.static.translation, (n, 1))
            re = Rotation.from_quat(np.tile(e.static.quat_xyzw, (n, 1)))
        elif e.dynamic is base:
            pe, re = base.position[keep], Rotation.from_quat(base.quat_xyzw[keep])
        else:
            pe, re = _at(log.path, e.dynamic, t_ns, t0)  # type: ignore[arg-type]
        if not fwd:
            re = re.inv()
            pe = -re.apply(pe)
        p, r = p + r.apply(pe), r * re
    return PoseStream(source, parent, child, t_ns.copy(), p, r.as_quat())
