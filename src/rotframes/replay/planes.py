"""Windows of a log laid out component-major for the checker.

A window is copied once into one float64 buffer of planes: row ``3k + i`` holds component
``i`` of vector ``k`` over the window's samples (why component-major: docs/performance.md).
``Planes.t`` is (n,), ``Planes.R`` (3, 3, n) with ``R[i, j]`` the series of ``R_ij``, and
``Planes.S[name]``, ``Planes.Sp[name]`` (3, n) the S and S' components.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay import finite_diff as fdm
from rotframes.run import Run

#: half-width of the neighbourhood over which a truncation estimate is maximised
ROLL = 4
#: half-width of the neighbourhood whose majority decides that a stretch is sampled too
#: coarsely to differentiate (longer than the footprint of a glitch on a few samples)
COARSE_HALF = 24
#: samples of context each side of a window's core: the stencil, ``ROLL`` and
#: ``COARSE_HALF``, so that every judged sample sees the neighbourhood one pass would
OVERLAP = fdm.HALF + ROLL + COARSE_HALF + 1

Piece = tuple[Run, int, int]  # samples a:b of a Run


# -- plane algebra ---------------------------------------------------------------------------
def cross3(a: Array, b: Array) -> Array:
    """Compute a × b for (3, n) planes.

    Parameters
    ----------
    a, b : (3, n) float64

    Returns
    -------
    (3, n) float64
    """
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.multiply(a[1], b[2], out=out[0])
    out[0] -= a[2] * b[1]
    np.multiply(a[2], b[0], out=out[1])
    out[1] -= a[0] * b[2]
    np.multiply(a[0], b[1], out=out[2])
    out[2] -= a[1] * b[0]
    return out


def norm3(v: Array) -> Array:
    """Compute |v| per sample of (3, n) planes (of (k, n) planes: the norm over the k rows).

    Parameters
    ----------
    v : (3, n) or (k, n) float64

    Returns
    -------
    (n,) float64
    """
    sq = np.square(v)
    s = sq[0]
    for i in range(1, v.shape[0]):
        s += sq[i]
    return np.sqrt(s, out=s)


def norms(rows: Array) -> Array:
    """Compute the norms of k vectors stacked as (3k, n) planes (x, y, z rows of each).

    Parameters
    ----------
    rows : (3k, n) float64

    Returns
    -------
    (k, n) float64
    """
    blk = rows.reshape(-1, 3, rows.shape[-1])
    out = np.square(blk[:, 0])
    tmp = np.square(blk[:, 1])
    out += tmp
    np.square(blk[:, 2], out=tmp)
    out += tmp
    return np.sqrt(out, out=out)


def rotate(R: Array, x: Array) -> Array:
    """Apply rotations per sample: ``R x``.

    Parameters
    ----------
    R : (3, 3, n) float64
    x : (3, n) float64

    Returns
    -------
    (3, n) float64
    """
    return np.einsum("ijn,jn->in", R, x)


# -- planes of one window --------------------------------------------------------------------
@dataclass
class Planes:
    """One window of a log, component-major, with ``core`` the samples to be judged.

    Attributes
    ----------
    t : (n,) float64
        Times, s.
    R : (3, 3, n) float64
        Attitudes, ``R[i, j]`` the series of ``R_ij``.
    S, Sp : dict of str to (3, n) float64
        S and S' components (``Sp`` holds the logged ones, and those computed by
        :meth:`rows_Sp`).
    logged_Sp : frozenset of str
        The vectors whose S' components the log holds.
    scalars : dict of str to (n,) float64
    meta : dict
        The log's metadata.
    core : slice
        The samples judged; the rest is context for the stencils.
    buffer : (rows, n) float64
        The planes buffer every array above is a view of.
    layout : Layout
    """

    t: Array
    R: Array
    S: dict[str, Array]
    Sp: dict[str, Array]
    logged_Sp: frozenset[str]
    scalars: dict[str, Array]
    meta: dict[str, Any]
    core: slice
    buffer: Array = field(repr=False)
    layout: Layout = field(repr=False)
    _mag: dict[str, Array] = field(default_factory=dict, repr=False)

    @property
    def n(self) -> int:
        return int(self.t.shape[0])

    def __contains__(self, name: object) -> bool:
        return name in self.S

    def mag(self, name: str) -> Array:
        """Return |x| over the whole window, (n,) float64.

        The rounding scale of a logged vector; every vector's is computed in one pass.
        """
        if not self._mag and self.S:  # every vector's at once: one pass over the S rows
            self._mag = dict(zip(self.layout.names,
                                 norms(self.buffer[9:9 + 3 * len(self.S)]), strict=True))
        return self._mag[name]

    @property
    def both(self) -> tuple[str, ...]:
        """The vectors logged in both bases, in the order of their rows in both blocks."""
        return self.layout.sp_names

    def both_blocks(self) -> tuple[Array, Array]:
        """Return the S and S' components of the k vectors logged in both bases.

        Returns
        -------
        S, Sp : (k, 3, n) float64
            Views of the buffer.
        """
        k, v, n = len(self.both), len(self.S), self.n
        return (self.buffer[9:9 + 3 * k].reshape(k, 3, n),
                self.buffer[9 + 3 * v:9 + 3 * (v + k)].reshape(k, 3, n))

    def rows_Sp(self, name: str) -> Array:
        """Return the S' components (3, n): as logged, else ``R (x)`` (computed once)."""
        if name not in self.Sp:
            self.Sp[name] = rotate(self.R, self.S[name])
        return self.Sp[name]

    def as_samples(self, name: str, frame: str = "S") -> Array:
        """Return an (n_core, 3) view of the core samples (for the expression evaluator)."""
        rows = self.S[name] if frame == "S" else self.rows_Sp(name)
        return rows[:, self.core].T

    def R_samples(self) -> Array:
        """Return an (n_core, 3, 3) view of the core rotations."""
        return self.buffer[0:9, self.core].T.reshape(-1, 3, 3)


@dataclass(frozen=True)
class Layout:
    """Which rows of a planes buffer hold what.

    R (rows 0-8), the S components of every vector (those logged in both bases first, so that
    both blocks line up), the logged S' components, then the scalars.
    """

    order: tuple[str, ...]  # the vectors in the Run's order
    names: tuple[str, ...]  # the vectors in the order of their S rows
    sp_names: tuple[str, ...]
    scalar_names: tuple[str, ...]

    @property
    def rows(self) -> int:
        return 9 + 3 * (len(self.names) + len(self.sp_names)) + len(self.scalar_names)


def layout_of(run: Run) -> Layout:
    sp_names = tuple(n for n in run.names() if n in run.vectors_Sp)
    names = sp_names + tuple(n for n in run.names() if n not in run.vectors_Sp)
    return Layout(tuple(run.names()), names, sp_names, tuple(run.scalars))


def fill_planes(pieces: list[Piece], lay: Layout, buf: Array, t: Array) -> None:
    """Copy the samples of ``pieces`` (consecutive in time) into a planes buffer.

    Parameters
    ----------
    pieces : list of (Run, int, int)
        Samples a:b of each Run, consecutive in time.  A chunk with a ``fill_planes(a, b,
        buf, t, o)`` method (the records of a rotframes .mcap,
        :class:`~rotframes.formats.mcap.reader.StateRecords`) copies its own samples into
        columns ``o:o + b - a``, in the rows ``lay`` gives a Run of its names.
    lay : Layout
    buf : (lay.rows, n) float64
        Filled in place.
    t : (n,) float64
        Filled in place with the times, s.
    """
    o = 0
    for run, a, b in pieces:
        k = b - a
        own = getattr(run, "fill_planes", None)
        if own is not None:  # a chunk of records that fills planes itself (no Run between)
            own(a, b, buf, t, o)
            o += k
            continue
        cols = slice(o, o + k)
        t[cols] = run.t[a:b]
        buf[0:9, cols] = run.R[a:b].reshape(k, 9).T
        r = 9
        for name in lay.names:
            buf[r:r + 3, cols] = run[name][a:b].T
            r += 3
        sp = run.vectors_Sp
        for name in lay.sp_names:
            buf[r:r + 3, cols] = sp[name][a:b].T
            r += 3
        for name in lay.scalar_names:
            buf[r, cols] = run.scalars[name][a:b]
            r += 1
        o += k


def planes_of(buf: Array, t: Array, lay: Layout, meta: dict[str, Any], core: slice) -> Planes:
    """Return the :class:`Planes` over a filled buffer (views, no copies)."""
    n = t.shape[0]
    S, Sp, scalars = {}, {}, {}
    row = {name: 9 + 3 * k for k, name in enumerate(lay.names)}
    for name in lay.order:  # in the Run's order
        S[name] = buf[row[name]:row[name] + 3]
    r = 9 + 3 * len(lay.names)
    for name in lay.sp_names:
        Sp[name] = buf[r:r + 3]
        r += 3
    for name in lay.scalar_names:
        scalars[name] = buf[r]
        r += 1
    return Planes(t, buf[0:9].reshape(3, 3, n), S, Sp, frozenset(lay.sp_names), scalars,
                  meta, core, buf, lay)


def build_planes(pieces: list[Piece], core: slice) -> Planes:
    """Copy the samples of ``pieces`` (consecutive in time) into one planes buffer.

    Returns
    -------
    Planes
        Over a new (rows, n) float64 buffer, ``core`` the samples to judge.
    """
    run0 = pieces[0][0]
    lay = layout_of(run0)
    n = sum(b - a for _, a, b in pieces)
    buf = np.empty((lay.rows, n))
    t = np.empty(n)
    fill_planes(pieces, lay, buf, t)
    return planes_of(buf, t, lay, run0.meta, core)


# -- windows -----------------------------------------------------------------------------------
@dataclass
class Window:
    """Samples of consecutive pieces, not yet copied.

    ``core`` (relative to the joined samples) is judged, the rest is context for the stencils.
    """

    pieces: list[Piece]
    core: slice

    @property
    def n(self) -> int:
        """Samples in the window, context included."""
        return _count(self.pieces)

    def planes(self) -> Planes:
        return build_planes(self.pieces, self.core)


def _count(pieces: list[Piece]) -> int:
    return sum(b - a for _, a, b in pieces)


def _tail(pieces: list[Piece], k: int) -> list[Piece]:
    """Return the last ``k`` samples of ``pieces``."""
    out: list[Piece] = []
    for run, a, b in reversed(pieces):
        if k <= 0:
            break
        take = min(k, b - a)
        out.append((run, b - take, b))
        k -= take
    return out[::-1]


def _head(pieces: list[Piece], k: int) -> list[Piece]:
    """Return the first ``k`` samples of ``pieces``."""
    out: list[Piece] = []
    for run, a, b in pieces:
        if k <= 0:
            break
        take = min(k, b - a)
        out.append((run, a, a + take))
        k -= take
    return out


def _kept(piece: Piece) -> Piece:
    """The piece a window keeps as context for the next: only its samples, so the rest of
    the chunk's memory is let go (and reused) once the window is in its slot.

    A chunk that can (the records of an .mcap) keeps them with ``part``; a Run's samples are
    copied (``OVERLAP`` of them: a Run's slice would hold the whole chunk)."""
    run, a, b = piece
    part = getattr(run, "part", None)
    if part is not None:
        return part(a, b), 0, b - a
    kept = Run(run.t[a:b].copy(), run.R[a:b].copy(),
               {k: v[a:b].copy() for k, v in run.vectors.items()}, run.meta,
               vectors_Sp={k: v[a:b].copy() for k, v in run.vectors_Sp.items()},
               scalars={k: v[a:b].copy() for k, v in run.scalars.items()}, strict=False)
    return kept, 0, b - a


def _window(hist: list[Piece], core: list[Piece], ahead: list[Piece]) -> Window:
    lo = _count(hist)
    return Window(hist + core + ahead, slice(lo, lo + _count(core)))


def windows(chunks: Iterable[Run]) -> Iterator[Window]:
    """Yield windows over consecutive chunks, with ``OVERLAP`` samples of context either side.

    Each chunk is judged once; chunks shorter than ``OVERLAP`` are merged with the next.
    """
    hist: list[Piece] = []
    core: list[Piece] = []
    ahead: list[Piece] = []
    for chunk in chunks:
        if chunk.n == 0:
            continue
        piece = (chunk, 0, chunk.n)
        if _count(core) < OVERLAP:
            core.append(piece)
            continue
        ahead.append(piece)
        if _count(ahead) >= OVERLAP:
            yield _window(hist, core, _head(ahead, OVERLAP))
            hist = [_kept(p) for p in _tail(hist + core, OVERLAP)]
            core, ahead = ahead, []
    if core or ahead:
        yield _window(hist, core + ahead, [])


def run_windows(run: Run, size: int) -> Iterator[Window]:
    """Yield windows of ``size`` core samples over an in-memory Run (views, no copies)."""
    n = run.n
    size = max(int(size), OVERLAP)
    for i in range(0, n, size):
        j = min(i + size, n)
        if n - j < OVERLAP:  # a short remainder joins this window
            j = n
        lo, hi = max(0, i - OVERLAP), min(n, j + OVERLAP)
        yield Window([(run, lo, hi)], slice(i - lo, j - lo))
        if j == n:
            break
