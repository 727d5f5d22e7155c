"""First derivatives of sampled histories, with a truncation-error estimate from the data.

Each derivative is taken with a 7-point (6th-order) and a 5-point (4th-order) stencil; their
difference estimates the truncation error of the lower order, which bounds that of the
higher one wherever the sampling resolves the motion.  Uniform grids use fixed central
weights, non-uniform grids and the ends of a series per-sample Fornberg weights.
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
    """Derivative weights for the samples of a time grid ``t``.

    Interior samples of a uniform grid use ``h`` and the central weights; the other samples
    (``idx``) use per-sample weights.

    Attributes
    ----------
    t : (N,) float64
        The grid, s.
    n : int
        N.
    uniform : bool
        Whether the grid is uniform (to 1e-9 h).
    h : float
        Mean step, s.
    idx : (N_idx,) int
        The samples with per-sample weights.
    cols7, cols5 : (N_idx, 7), (N_idx, 5) int
        Their neighbours.
    w7, w5 : (N_idx, 7), (N_idx, 5) float64
        Their weights, 1/s.
    abs_sum : (N,) float64
        Σ|w7| per sample, 1/s (for the rounding bound).
    k7, kE : (7,) float64
        The central taps of D7 and of D7 − D5 over offsets −3..3, divided by h.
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
    """Solve the Fornberg weights of the first derivative at ``samples`` over ``npts`` neighbours.

    Returns
    -------
    cols : (len(samples), npts) int
        The neighbours.
    w : (len(samples), npts) float64
        The weights, 1/s (a batch of Vandermonde systems).
    """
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
    """Compute the derivative weights for the grid ``t``.

    Parameters
    ----------
    t : (N,) float64
        Times, s, increasing, N >= 7.

    Returns
    -------
    Stencils

    Raises
    ------
    ValueError
        Fewer than 7 samples.
    """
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
    """Differentiate ``x`` along its last axis: D7 and the signed truncation estimate D7 − D5.

    Parameters
    ----------
    st : Stencils
        For the grid of ``x``.
    x : (..., N) float64
        The histories.

    Returns
    -------
    d7, e : (..., N) float64
        The 6th-order derivative and its difference from the 4th-order one, in units of x
        per second.
    """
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
    """Compute the derivative check's residual, truncation estimate and derivative size.

    One component at a time (the stencils run as ``np.convolve`` correlations; the ends use
    the per-sample weights).

    Parameters
    ----------
    st : Stencils
    x : (3, N) float64
        The history's planes.
    want : (3, N) float64
        The logged derivative, in units of x per second.
    core : slice
        The samples judged.

    Returns
    -------
    residual : (n_core,) float64
        |D7 x − want| over the core.
    trunc : (N,) float64
        |D7 x − D5 x| over the window.
    size : (N,) float64
        |D7 x| over the window.
    """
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
    """Compute the max of ``x`` over the samples i−half..i+half (clipped at the ends).

    By doubling: ~log2(2·half+1) passes instead of 2·half.

    Parameters
    ----------
    x : (n,) float64
    half : int

    Returns
    -------
    (n,) float64
    """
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
    """Compute the mean of ``x`` over the samples i−half..i+half (clipped at the ends).

    Parameters
    ----------
    x : (n,) float64
    half : int

    Returns
    -------
    (n,) float64
    """
    n = x.shape[0]
    c = np.r_[0.0, np.cumsum(x, dtype=np.float64)]
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    return (c[hi] - c[lo]) / (hi - lo)
