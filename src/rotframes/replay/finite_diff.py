"""First derivatives of sampled histories, with a truncation-error estimate.

The derivative check compares d/dt of logged component histories with logged derivatives.
Its tolerance must come from the data: here the derivative is taken with a 7-point
(6th-order) stencil and with a 5-point (4th-order) one; their difference estimates the
truncation error of the lower order, which bounds that of the higher one wherever the
sampling resolves the motion.  Uniform grids use fixed central weights (the fast path);
non-uniform grids and the ends of a series use Fornberg-style weights solved per sample
(vectorised, a batch of 7×7 Vandermonde systems).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rotframes.kinematics import Array

# central weights for the first derivative on a uniform grid, offsets 1..3 applied to
# x[n+k] - x[n-k]
_C7 = np.array([3 / 4, -3 / 20, 1 / 60])  # 6th order
_C5 = np.array([2 / 3, -1 / 12, 0.0])  # 4th order
_E = _C7 - _C5  # D7 − D5 as one stencil
HALF = 3  # half-width of the widest stencil


@dataclass(frozen=True)
class Stencils:
    """Weights for the samples of a time grid ``t``.

    Interior samples of a uniform grid use ``h`` and the central weights; the other samples
    (``idx``) use the per-sample weights ``w7`` (N_idx, 7) over ``cols7`` and ``w5`` over
    ``cols5``.  ``abs_sum`` is Σ|w7| per sample (for the rounding bound); ``k7`` and ``kE``
    are the central taps of D7 and of D7 − D5 over offsets −3..3, divided by h.
    """

    t: Array
    n: int
    uniform: bool
    h: float
    idx: np.ndarray
    cols7: np.ndarray
    w7: Array
    cols5: np.ndarray
    w5: Array
    abs_sum: Array
    k7: Array
    kE: Array


def _solve_weights(t: Array, samples: np.ndarray, npts: int) -> tuple[np.ndarray, Array]:
    """Fornberg weights of the first derivative at ``samples`` over ``npts`` neighbours."""
    n = t.shape[0]
    start = np.clip(samples - npts // 2, 0, n - npts)
    cols = start[:, None] + np.arange(npts)[None, :]
    d = t[cols] - t[samples][:, None]
    h = (t[cols[:, -1]] - t[cols[:, 0]]) / (npts - 1)
    dn = d / h[:, None]
    V = dn[:, None, :] ** np.arange(npts)[None, :, None]  # V[m, j, k] = dn_k^j
    rhs = np.zeros((samples.shape[0], npts))
    rhs[:, 1] = 1.0
    w = np.linalg.solve(V, rhs[:, :, None])[:, :, 0] / h[:, None]
    return cols, w


def stencils(t: Array) -> Stencils:
    """Derivative weights for the grid ``t`` (N >= 7 samples)."""
    n = t.shape[0]
    if n < 7:
        raise ValueError("the derivative check needs at least 7 samples")
    dt = np.diff(t)
    h = float(dt.mean())
    uniform = bool(np.abs(dt - h).max() <= 1e-9 * h)
    if uniform:
        idx = np.r_[np.arange(HALF), np.arange(n - HALF, n)]
    else:
        idx = np.arange(n)
    cols7, w7 = _solve_weights(t, idx, 7)
    cols5, w5 = _solve_weights(t, idx, 5)
    abs_sum = np.full(n, 2 * np.abs(_C7).sum() / h)
    abs_sum[idx] = np.abs(w7).sum(axis=1)
    k7 = np.r_[-_C7[::-1], 0.0, _C7] / h
    kE = np.r_[-_E[::-1], 0.0, _E] / h
    return Stencils(t, n, uniform, h, idx, cols7, w7, cols5, w5, abs_sum, k7, kE)


def derivative(st: Stencils, x: Array) -> tuple[Array, Array]:
    """``(D7, D7 − D5)`` of ``x`` (..., N) along its last axis: the 6th-order derivative and
    its difference from the 4th-order one (the truncation-error estimate, signed)."""
    n = st.n
    d7 = np.empty(x.shape)
    e = np.empty(x.shape)
    if st.uniform:
        # np.convolve with the reversed taps over offsets −3..3 is a correlation; its
        # 'valid' part is the interior HALF..n−HALF (numpy's dot loop: ~1.5 ns per output)
        k7, kE = st.k7[::-1], st.kE[::-1]
        rows, d7r, er = x.reshape(-1, n), d7.reshape(-1, n), e.reshape(-1, n)
        for i in range(rows.shape[0]):
            d7r[i, HALF:n - HALF] = np.convolve(rows[i], k7, "valid")
            er[i, HALF:n - HALF] = np.convolve(rows[i], kE, "valid")
    idx = st.idx
    s7 = np.zeros(x.shape[:-1] + idx.shape)
    s5 = np.zeros_like(s7)
    for k in range(7):
        s7 += st.w7[:, k] * x[..., st.cols7[:, k]]
    for k in range(5):
        s5 += st.w5[:, k] * x[..., st.cols5[:, k]]
    d7[..., idx] = s7
    e[..., idx] = s7 - s5
    return d7, e


def residual_norms(st: Stencils, x: Array, want: Array, core: slice
                   ) -> tuple[Array, Array, Array]:
    """``(|D7 x − want| over core, |D7 x − D5 x| and |D7 x| over the window)`` for (3, N)
    planes: the derivative check's residual, its truncation estimate and the size of the
    derivative the history itself shows, one component at a time (the stencils run as
    ``np.convolve`` correlations; the ends use the per-sample weights)."""
    if not st.uniform:
        d7, e = derivative(st, x)
        r = d7[:, core] - want[:, core]
        return (np.sqrt(np.einsum("in,in->n", r, r)), np.sqrt(np.einsum("in,in->n", e, e)),
                np.sqrt(np.einsum("in,in->n", d7, d7)))
    idx = st.idx
    k7, kE = st.k7[::-1], st.kE[::-1]
    r2 = np.zeros(core.stop - core.start)
    e2 = np.zeros(st.n)
    d2 = np.zeros(st.n)
    for c in range(3):
        xc = x[c]
        s7 = (st.w7 * xc[st.cols7]).sum(axis=1)
        s5 = (st.w5 * xc[st.cols5]).sum(axis=1)
        d = np.convolve(xc, k7, "same")
        d[idx] = s7
        de = np.convolve(xc, kE, "same")
        de[idx] = s7 - s5
        dc = d[core] - want[c, core]
        dc *= dc
        r2 += dc
        d *= d
        d2 += d
        de *= de
        e2 += de
    return np.sqrt(r2, out=r2), np.sqrt(e2, out=e2), np.sqrt(d2, out=d2)


def rolling_max(x: Array, half: int) -> Array:
    """max of ``x`` (n,) over the samples i−half..i+half (clipped at the ends), by doubling:
    ~log2(2·half+1) passes instead of 2·half."""
    n = x.shape[0]
    width = 2 * half + 1
    if n == 0 or half == 0:
        return x.copy()
    pad = np.full(n + 2 * half, -np.inf)
    pad[half:half + n] = x
    # m holds the max over [i, i + span) of the padded series
    m, span = pad, 1
    while 2 * span <= width:
        m = np.maximum(m[:-span], m[span:])
        span *= 2
    if span < width:
        rest = width - span
        m = np.maximum(m[:m.shape[0] - rest], m[rest:])
    return m[:n]


def rolling_mean(x: Array, half: int) -> Array:
    """mean of ``x`` (n,) over the samples i−half..i+half (clipped at the ends)."""
    n = x.shape[0]
    c = np.r_[0.0, np.cumsum(x, dtype=np.float64)]
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return (c[hi] - c[lo]) / (hi - lo)
