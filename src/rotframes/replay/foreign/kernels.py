"""The measured checks' fast kernels: each stream integrated once, every shift read from it.

A measured stream's increments over the pose's intervals (:meth:`.compare.Design.integrate`)
are read from its running integrals (:class:`.increments.Integral`) at the intervals' ends;
the time-offset search (:func:`.estimates.offset`) reads them at ~100 shifts of the ends and
a dozen more in its Gauss-Newton steps. :class:`Table` holds an integral with each sample's
coefficients precomputed (the slope to the next sample, ``I × y`` of the second order), and
:class:`Ends` a design's interval ends as one sorted set of points (consecutive intervals
share an end): the increments at a shift τ are one location of the shifted points in the
stream's stamps (from the last shift's, :func:`locate`), a few gathers and one polynomial per
point, and a difference (docs/performance.md, "measured checks"). They are the same floating
point operations as :meth:`.increments.Integral.at` and :meth:`.increments.Integral.rotation`
on the same operands: the increments are bit for bit those of the straightforward evaluation
(tests/replay/foreign/test_kernels.py holds them to it).

:func:`autocorrelation_time` is :func:`.estimates.correlation_length` from the first lags'
products where the autocorrelation falls to zero within them (a white residual), the FFT
only when it does not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.fft import next_fast_len
from scipy.spatial.transform import Rotation
from threadpoolctl import threadpool_limits

from rotframes.kinematics import Array

from .increments import Integral, cross

#: location passes from a hint before falling back to a binary search
LOCATE_PASSES = 3
#: lags whose products are summed directly before an autocorrelation falls back to the FFT
#: (128 products cost less than one FFT of the zero-padded series, ~0.4 of it at 10⁶)
DIRECT_LAGS = 128


def locate(s: Array, t: Array, hint: Array | None = None) -> Array:
    """The segment of each time: ``clip(searchsorted(s, t, "right") − 1, 0, M − 2)``.

    From ``hint`` (a nearby answer, e.g. the last shift's) by one-step moves, a binary search
    only for the times still not placed after :data:`LOCATE_PASSES` passes: the same result.

    Parameters
    ----------
    s : (M,) float64
        Stamps, strictly increasing, M ≥ 2.
    t : (K,) float64
        Times.
    hint : (K,) int64, optional
        Indices near the answer.

    Returns
    -------
    (K,) int64
    """
    top = max(s.shape[0] - 2, 0)
    if hint is None or s.shape[0] < 3:
        return np.clip(np.searchsorted(s, t, "right") - 1, 0, top)
    g = np.clip(hint, 0, top)
    for _ in range(LOCATE_PASSES):
        down = (s[g] > t) & (g > 0)
        up = (s[g + 1] <= t) & (g < top)
        if not (down.any() or up.any()):
            return g
        g = g - down + up
    bad = ((s[g] > t) & (g > 0)) | ((s[g + 1] <= t) & (g < top))
    if bad.any():
        g[bad] = np.clip(np.searchsorted(s, t[bad], "right") - 1, 0, top)
    return g


@dataclass
class Table:
    """An :class:`.increments.Integral` with each sample's coefficients precomputed.

    ``slope`` (M − 1, 3) is ``a_j = (y_{j+1} − y_j)/h_j`` (h_j = 0: the difference itself, as
    :meth:`.increments.Integral._where`); for the second order, ``cross`` (M − 1, 9) holds
    ``I_j × y_j``, ``I_j × a_j`` and ``y_j × a_j`` (the terms of
    :meth:`.increments.Integral._j`).  A table made :meth:`lazy` holds none of them: each
    evaluation takes them at the segments it reads alone (the same operations on the same
    operands), for an integral read once (:func:`table_of`).
    """

    s: Array
    y: Array
    I: Array  # noqa: E741 - the integral's name
    II: Array | None
    J: Array | None
    slope: Array | None
    cross: Array | None

    @classmethod
    def of(cls, integ: Integral) -> Table:
        """The table of ``integ``."""
        h = np.diff(integ.s)[:, None]
        slope = (integ.y[1:] - integ.y[:-1]) / np.where(h > 0, h, 1.0)
        cr = None
        if integ.J is not None:
            i, y = integ.I[:-1], integ.y[:-1]
            cr = np.concatenate([cross(i, y), cross(i, slope), cross(y, slope)], axis=1)
        return cls(integ.s, integ.y, integ.I, integ.II, integ.J, slope, cr)

    @classmethod
    def lazy(cls, integ: Integral) -> Table:
        """The table of ``integ`` with its coefficients taken where they are read."""
        return cls(integ.s, integ.y, integ.I, integ.II, integ.J, None, None)

    def _slope(self, i: Array, y: Array) -> Array:
        """a at segments i (y: the samples there)."""
        if self.slope is not None:
            return np.take(self.slope, i, axis=0)
        h = (self.s[i + 1] - self.s[i])[:, None]
        return (np.take(self.y, i + 1, axis=0) - y) / np.where(h > 0, h, 1.0)

    def at(self, t: Array, i: Array, order: int = 1) -> Array:
        """I (order 1) or II (order 2) at times ``t`` (K,) of segments ``i``: (K, 3), the
        operations of :meth:`.increments.Integral.at`."""
        u = (t - self.s[i])[:, None]
        y, I = np.take(self.y, i, axis=0), np.take(self.I, i, axis=0)  # noqa: E741
        slope = self._slope(i, y)
        if order == 1:
            return I + y * u + slope * (u * u / 2.0)
        assert self.II is not None
        return np.take(self.II, i, axis=0) + I * u + y * (u * u / 2.0) + slope * (u ** 3 / 6.0)

    def second(self, t: Array, i: Array) -> Array:
        """J at times ``t`` of segments ``i``: the operations of
        :meth:`.increments.Integral._j`."""
        assert self.J is not None
        u = (t - self.s[i])[:, None]
        if self.cross is not None:
            c = np.take(self.cross, i, axis=0)
            c0, c1, c2 = c[:, 0:3], c[:, 3:6], c[:, 6:9]
        else:
            y, I = np.take(self.y, i, axis=0), np.take(self.I, i, axis=0)  # noqa: E741
            slope = self._slope(i, y)
            c0, c1, c2 = cross(I, y), cross(I, slope), cross(y, slope)
        return (np.take(self.J, i, axis=0) + c0 * u + c1 * (u * u / 2.0)
                + c2 * (u ** 3 / 6.0))


def finite_rows(*xs: Array) -> Array:
    """The rows whose every component is finite in every one of ``xs`` (each (K, c)).

    ``np.isfinite(x).all(axis=1)`` of each, and-ed: the same booleans, taken column by column
    (numpy reduces over a short last axis several times slower than it maps a column).

    Returns
    -------
    (K,) bool
    """
    ok: Array | None = None
    for x in xs:
        for c in range(x.shape[1]):
            f = np.isfinite(x[:, c])
            if ok is None:
                ok = f
            else:
                ok &= f
    if ok is None:
        return np.ones(xs[0].shape[0] if xs else 0, bool)
    return ok


def row_sq(e: Array, w: Array | None = None) -> Array:
    """``Σ_c w_c e_kc²`` (K,) of a residual (K, c) (``w`` (c,), ones without): one pass, no
    (K, c) temporaries (:func:`numpy.einsum`; the sum of each row's few terms in order)."""
    if w is None:
        return np.einsum("kc,kc->k", e, e)
    return np.einsum("kc,kc,c->k", e, e, w)


def median(x: Array) -> float:
    """:func:`numpy.median` of a 1-D array, by one partition (the two middle values of an
    even count: the upper one and the largest below it, ``(a + b) / 2`` as numpy's mean of
    the two); NaN when one is NaN, as numpy's."""
    n = x.shape[0]
    if x.ndim != 1 or n < 2:
        return float(np.median(x))
    k = n // 2
    p = np.partition(x, k)
    if np.isnan(p[-1]):  # (NaNs sort last)
        return float("nan")
    hi = p[k]
    if n % 2:
        return float(hi)
    lo = p[:k].max()
    return float(np.mean(np.array([lo, hi])))


def table_of(integ: Integral) -> Table:
    """``integ``'s :class:`Table`: :meth:`Table.lazy` the first time it is read (most
    readings' integrals are read once, at their stamps), made once at the second (the
    claimed reading's, read at every shift of its offset's search)."""
    tab = integ.__dict__.get("_table")
    if tab is None:
        integ.__dict__["_table"] = False
        return Table.lazy(integ)
    if tab is False:
        tab = Table.of(integ)
        integ.__dict__["_table"] = tab
    return tab


class LazyRotation:
    """A scipy ``Rotation`` made on first use (the attitude at shifted stamps, which a
    reading that does not turn its samples never needs)."""

    def __init__(self, make: Callable[[], Rotation]) -> None:
        self._make: Callable[[], Rotation] | None = make
        self._rot: Rotation | None = None

    @property
    def made(self) -> bool:
        """Whether the rotation has been made (read)."""
        return self._rot is not None

    @property
    def rotation(self) -> Rotation:
        """The rotation itself."""
        if self._rot is None:
            assert self._make is not None
            self._rot, self._make = self._make(), None
        return self._rot

    def __getattr__(self, name: str) -> Any:
        if name.startswith("_"):
            raise AttributeError(name)
        return getattr(self.rotation, name)

    def __len__(self) -> int:
        return len(self.rotation)

    def __getitem__(self, key: Any) -> Rotation:
        return self.rotation[key]

    def __mul__(self, other: Any) -> Rotation:
        return self.rotation * (other.rotation if isinstance(other, LazyRotation) else other)


def one_blas_thread() -> threadpool_limits:
    """A context in which BLAS runs on one thread: the checks' products are of (K, 3) by
    (3, 3), too small to share, and a BLAS that spreads each over threads on a loaded machine
    spends more waiting for them than computing (``(10⁶, 3) @ (3, 3)``: 80 ms against 6 ms at
    a load of 12 on 2 cores, docs/performance.md)."""
    return threadpool_limits(limits=1, user_api="blas")


class Ends:
    """A design's interval ends as one sorted set of points; its increments at any shift.

    Parameters
    ----------
    kind : str
        The design's kind (``"angular"``, ``"linear"``, ``"accel"``).
    ends : tuple of (K,) float64
        The intervals' ends (t0, t1), or the windows' (t−, t_c, t+).
    norm : (K,) float64
        Each interval's length, or kernel area.
    h : float
        The stream's median step (s): a shift's move in samples, for the next location's hint.
    """

    def __init__(self, kind: str, ends: tuple[Array, ...], norm: Array, h: float) -> None:
        self.kind, self.ends, self.norm, self.h = kind, ends, norm, max(h, 1e-12)
        k = norm.shape[0]
        n = len(ends)
        chained = k > 0 and all(np.array_equal(ends[j][1:], ends[j + 1][:-1])
                                for j in range(n - 1))
        if chained:  # consecutive intervals: each end is the next one's start
            self.points = np.concatenate([ends[0], *[e[-1:] for e in ends[1:]]])
            self.pos: list[Array | slice] = [slice(j, j + k) for j in range(n)]
        else:
            self.points, inv = np.unique(np.concatenate(ends), return_inverse=True)
            self.pos = [inv[j * k:(j + 1) * k] for j in range(n)]
        self._hint: dict[int, tuple[float, Array]] = {}

    @property
    def K(self) -> int:  # noqa: N802 - the intervals' count
        return int(self.norm.shape[0])

    def subset(self, sel: Array) -> Ends:
        """The intervals ``sel`` alone."""
        return Ends(self.kind, tuple(e[sel] for e in self.ends), self.norm[sel], self.h)

    def _locate(self, s: Array, t: Array, tau: float) -> Array:
        key = id(s)
        last = self._hint.get(key)
        hint = None
        if last is not None and last[1].shape[0] == t.shape[0]:
            hint = last[1] + int(round((tau - last[0]) / self.h))
        i = locate(s, t, hint)
        self._hint = {key: (tau, i)}
        return i

    def _pick(self, v: Array, j: int) -> Array:
        p = self.pos[j]
        return v[p] if isinstance(p, slice) else np.take(v, p, axis=0)

    def increments(self, tab: Table, tau: float = 0.0) -> Array:
        """The increments (K, 3), rate units, with the stamps taken ``tau`` late: those of
        :meth:`.compare.Design.integrate` bit for bit."""
        t = self.points + tau
        i = self._locate(tab.s, t, tau)
        if self.kind == "angular":
            iv, jv = tab.at(t, i), tab.second(t, i)
            i0, i1 = self._pick(iv, 0), self._pick(iv, 1)
            out = i1 - i0
            out = out + 0.5 * (self._pick(jv, 1) - self._pick(jv, 0) - cross(i0, out))
            return out / self.norm[:, None]
        if self.kind == "linear":
            iv = tab.at(t, i)
            return (self._pick(iv, 1) - self._pick(iv, 0)) / self.norm[:, None]
        x = tab.at(t, i, order=2)
        tm, tc, tp = (e + tau for e in self.ends)
        x0, x1, x2 = self._pick(x, 0), self._pick(x, 1), self._pick(x, 2)
        dv = (x2 - x1) / (tp - tc)[:, None] - (x1 - x0) / (tc - tm)[:, None]
        return dv / self.norm[:, None]


    def increments_many(self, tab: Table, taus: Array) -> Array:
        """:meth:`increments` at each shift of ``taus`` (G,): (G, K, 3), the same elementwise
        operations on the shifts' points stacked (one location, one evaluation)."""
        taus = np.asarray(taus, dtype=np.float64)
        g, n = taus.shape[0], self.points.shape[0]
        t = (self.points[None, :] + taus[:, None]).reshape(-1)
        top = max(tab.s.shape[0] - 2, 0)
        i = np.clip(np.searchsorted(tab.s, t, "right") - 1, 0, top)

        def pick(v: Array, j: int) -> Array:
            vv = v.reshape(g, n, 3)
            p = self.pos[j]
            return (vv[:, p] if isinstance(p, slice) else np.take(vv, p, axis=1)).reshape(-1, 3)

        k = self.K
        norm = np.tile(self.norm, g)[:, None]
        if self.kind == "angular":
            iv, jv = tab.at(t, i), tab.second(t, i)
            i0, i1 = pick(iv, 0), pick(iv, 1)
            out = i1 - i0
            out = out + 0.5 * (pick(jv, 1) - pick(jv, 0) - cross(i0, out))
            return (out / norm).reshape(g, k, 3)
        if self.kind == "linear":
            iv = tab.at(t, i)
            return ((pick(iv, 1) - pick(iv, 0)) / norm).reshape(g, k, 3)
        x = tab.at(t, i, order=2)
        tm, tc, tp = ((e[None, :] + taus[:, None]).reshape(-1) for e in self.ends)
        x0, x1, x2 = pick(x, 0), pick(x, 1), pick(x, 2)
        dv = (x2 - x1) / (tp - tc)[:, None] - (x1 - x0) / (tc - tm)[:, None]
        return (dv / norm).reshape(g, k, 3)


def bias_constant(e: Array, C: Array, w: Array, limit: float) -> tuple[Array, Array]:
    """:func:`.estimates.fit_bias` with one M = C for every interval (a gyro's: C b in body
    axes), without the (K, 3, 3) copies: ``N = n Cᵀ W C``, ``rhs = Cᵀ W Σ_k e_k`` over the n
    finite intervals (the same normal equations, summed in another order).

    Returns
    -------
    b : (3,) float64
    fitted : (K, 3) float64
        C b on every row (a read-only broadcast).
    """
    ok = finite_rows(e)
    n = int(ok.sum())
    Cw = C * w[:, None]
    N = n * (C.T @ Cw)
    rhs = Cw.T @ (e[ok].sum(axis=0) if n < e.shape[0] else e.sum(axis=0))
    b = solve_within(N, rhs, limit)
    return b, np.broadcast_to(C @ b, e.shape)


def solve_within(N: Array, rhs: Array, limit: float) -> Array:
    """The bias b (3,) of the normal equations N b = rhs, zero if N is singular, its norm
    clipped to ``limit`` (a bias no larger than the stream's own can be)."""
    try:
        b = np.linalg.solve(N, rhs)
    except np.linalg.LinAlgError:
        return np.zeros(3)
    nb = float(np.linalg.norm(b))
    return b * (limit / nb) if nb > limit else b


def autocorrelation_time(res: Array, cap: float | None = None) -> float:
    """:func:`.estimates.correlation_length`: samples per independent value of a residual,
    ``1 + 2 Σ ρ_k`` up to ρ's first zero, the largest over the components (at most ``cap``).

    The lags' products ``Σ x_i x_{i+k}`` summed directly up to :data:`DIRECT_LAGS` (a white
    residual's ρ falls to zero at the first lags), stopping once the partial sum (of positive
    terms: it only grows) reaches ``cap``; the FFT of the zero-padded series for a component
    whose ρ stays positive beyond them (the same autocorrelation to round-off).

    Parameters
    ----------
    res : (M, c) float64
        A residual, at consecutive intervals.
    cap : float, optional
        The largest value wanted: ``min(length, cap)`` is returned.

    Returns
    -------
    float
        At least 1 (or ``cap``, if less).
    """
    m = res.shape[0]
    if m < 8:
        return 1.0 if cap is None else min(1.0, cap)
    top = np.inf if cap is None else cap
    if top <= 1.0:
        return top
    x = res - res.mean(axis=0)
    cols = np.ascontiguousarray(x.T)
    a0 = np.einsum("ij,ij->i", cols, cols)  # einsum's own loops: no BLAS call per lag
    out = 1.0
    slow = []
    for c in range(x.shape[1]):
        if a0[c] <= 0:
            continue
        xc = cols[c]
        total = 0.0
        for k in range(1, min(DIRECT_LAGS, m - 1) + 1):
            rho = float(np.einsum("i,i->", xc[:-k], xc[k:])) / a0[c]
            if rho <= 0:
                out = max(out, 1.0 + 2.0 * total)
                break
            total += rho
            if 1.0 + 2.0 * total >= top:
                return top
        else:
            slow.append(c)
    if slow:
        out = max(out, _fft_time(x[:, slow]))
    return min(out, top)


def _fft_time(x: Array) -> float:
    """The FFT's autocorrelation time of centred columns x (M, c)."""
    m = x.shape[0]
    nfft = next_fast_len(2 * m - 1, real=True)  # ≥ 2m − 1: the linear autocorrelation
    spec = np.fft.rfft(x, nfft, axis=0)
    acf = np.fft.irfft(spec * np.conj(spec), nfft, axis=0)[:m]
    out = 1.0
    for c in range(x.shape[1]):
        if acf[0, c] <= 0:
            continue
        rho = acf[:, c] / acf[0, c]
        neg = np.flatnonzero(rho[1:] <= 0)
        stop = int(neg[0]) + 1 if neg.size else m
        out = max(out, 1.0 + 2.0 * float(np.sum(rho[1:stop])))
    return out


__all__ = ["Ends", "LazyRotation", "Table", "autocorrelation_time", "bias_constant",
           "finite_rows", "locate", "median", "one_blas_thread", "row_sq", "solve_within",
           "table_of"]
