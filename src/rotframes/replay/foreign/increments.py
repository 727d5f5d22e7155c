"""Increments over the pose's own intervals: what a measured stream integrates to, and the pose's.

A measured vector is never compared sample by sample, nor with a pose resampled onto its
stamps: it is integrated over each interval between two samples of the pose stream it is held
to, and the integral is compared with the pose's own change over that interval (the
derivation is in docs/checks.md, "6. measured"):

- an angular rate ω' (body axes) integrates to the rotation between two attitude samples,
  ``Log(R_k R_{k+1}ᵀ)`` (R's rows the body axes in S components, so ``R_k R_{k+1}ᵀ`` is the body
  rotation ``Q_kᵀ Q_{k+1}``, Q = Rᵀ body-to-S); the product of the exponentials is taken to
  second order (:func:`Integral.rotation`);
- a velocity ∂S b (S components) integrates to ``b_{k+1} − b_k`` over the position's intervals;
- an acceleration a (S components: the accelerometer's specific force turned to S plus g)
  integrates twice to the difference of two window means of the position,
  ``(b_{k+m} − b_k)/(t_{k+m} − t_k) − (b_k − b_{k−m})/(t_k − t_{k−m})`` (:func:`second_difference`):
  exactly, for the linearly interpolated samples, whatever the motion within the windows.

All of it is vectorised over the samples (cumulative sums, one ``searchsorted`` per set of
interval ends).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.kinematics import Array


@dataclass
class Integral:
    """Exact running integrals of a piecewise-linear series y(s) (the samples joined by lines).

    ``I(s) = ∫ y``, ``II(s) = ∫∫ y`` from the first stamp, and ``J(s) = ∫ I × y`` (the second
    order of the rotation a rate integrates to), at the stamps; :meth:`at` evaluates them at
    any time inside the stamps' span (exact for the samples joined by lines).
    """

    s: Array
    y: Array
    I: Array  # noqa: E741 - the integral's name
    II: Array | None
    J: Array | None

    @classmethod
    def of(cls, s: Array, y: Array, second_order: bool = False, double: bool = True
           ) -> Integral:
        """The running integrals of samples ``y`` (M, 3) at stamps ``s`` (M,) s, increasing.

        ``I_{j+1} = I_j + h_j (y_j + y_{j+1})/2`` and ``II_{j+1} = II_j + I_j h_j + h_j² (2 y_j +
        y_{j+1})/6`` (the exact integrals of the line through y_j, y_{j+1}); with
        ``second_order``, ``J_{j+1} = J_j + h_j I_j × (y_j + y_{j+1})/2 + h_j² y_j × y_{j+1}/6``
        (exact too).  Without ``double``, II is not taken (None: a rate's or a velocity's
        increments read I alone).
        """
        # the same operations in the same order as the formulas above, into few temporaries
        # (a 10⁶-sample IMU's arrays are 24 MB each)
        h = np.diff(s)[:, None]
        y0, y1 = y[:-1], y[1:]
        ysum = np.add(y0, y1)  # y_j + y_{j+1}
        inc = np.multiply(h * 0.5, ysum)
        I = _from_zero(y)  # noqa: E741
        np.cumsum(inc, axis=0, out=I[1:])
        hh = h * h
        II = None
        if double:
            tmp = np.multiply(2.0, y0, out=inc)
            tmp += y1
            tmp *= hh
            tmp /= 6.0
            step2 = np.multiply(I[:-1], h)
            step2 += tmp
            II = _from_zero(y)
            np.cumsum(step2, axis=0, out=II[1:])
        J = None
        if second_order:
            # ∫ I × y over a step, exactly for y linear in it (I quadratic):
            # h/2 I_j × (y_j + y_{j+1}) + h²/6 y_j × y_{j+1}
            step = cross(I[:-1], ysum)
            step *= 0.5 * h
            c2 = cross(y0, y1)
            c2 *= hh / 6.0
            step += c2
            J = _from_zero(y)
            np.cumsum(step, axis=0, out=J[1:])
        return cls(s, y, I, II, J)

    def _where(self, t: Array) -> tuple[Array, Array, Array]:
        i = np.clip(np.searchsorted(self.s, t, "right") - 1, 0, max(self.s.shape[0] - 2, 0))
        u = (t - self.s[i])[:, None]
        h = (self.s[i + 1] - self.s[i])[:, None]
        slope = (self.y[i + 1] - self.y[i]) / np.where(h > 0, h, 1.0)
        return i, u, slope

    def at(self, t: Array, order: int = 1) -> Array:
        """I (order 1) or II (order 2) at times ``t`` (K,): (K, 3)."""
        i, u, slope = self._where(t)
        y, I = self.y[i], self.I[i]  # noqa: E741
        if order == 1:
            return I + y * u + slope * (u * u / 2.0)
        assert self.II is not None
        return self.II[i] + I * u + y * (u * u / 2.0) + slope * (u ** 3 / 6.0)

    def value(self, t: Array) -> Array:
        """y(t), linearly interpolated: (K, 3)."""
        i, u, slope = self._where(t)
        return self.y[i] + slope * u

    def rotation(self, t0: Array, t1: Array) -> Array:
        """The rotation vector a body rate integrates to over [t0, t1] (K,), to second order.

        ``θ = ∫ω + ½ ∫_{t0}^{t1} (I(u) − I(t0)) × ω(u) du``: the Baker-Campbell-Hausdorff series
        of the product ``Π exp([ω_j h_j]×)`` to second order, ``log(e^A e^B) = A + B + ½[A, B]``.
        The third-order terms are below ``|θ|² |Δθ| / 12`` (Δθ the part of θ not along its
        mean axis): under 1e-4 of |θ| for |θ| < 0.03 rad, the largest increments judged.
        """
        i0, i1 = self.at(t0), self.at(t1)
        out = i1 - i0
        if self.J is not None:
            j0, j1 = self._j(t0), self._j(t1)
            out = out + 0.5 * (j1 - j0 - np.cross(i0, out))
        return out

    def _j(self, t: Array) -> Array:
        """J at times t, exact for the samples joined by lines (I(s_i + v) = I_i + y_i v +
        a v²/2, a the slope): J_i + u I_i × y_i + u²/2 I_i × a + u³/6 y_i × a.  A first-order
        form errs by |I| |a| u²/2, and I, the running integral from the first stamp, grows
        with the log (40 rad after 20 s at 2 rad/s): the cost of a shift would ripple with
        the samples' period."""
        i, u, slope = self._where(t)
        assert self.J is not None
        I, y = self.I[i], self.y[i]  # noqa: E741
        return (self.J[i] + np.cross(I, y) * u + np.cross(I, slope) * (u * u / 2.0)
                + np.cross(y, slope) * (u ** 3 / 6.0))


def _from_zero(y: Array) -> Array:
    """An array like y, its first row 0 (the rest is written by a running sum): no pass
    filling the rest with zeros first."""
    out = np.empty_like(y)
    out[:1] = 0.0
    return out


def continuous(q: Array) -> Array:
    """Unit quaternions (N, 4), scalar last, signs chosen so that consecutive ones are close."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    flip = np.sum(q[1:] * q[:-1], axis=1) < 0
    sign = np.concatenate([[1.0], np.where(np.cumsum(flip) % 2 == 1, -1.0, 1.0)])
    return q * sign[:, None]


def attitude_at(t_att: Array, q: Array, t: Array) -> Rotation:
    """The attitude (child -> parent) at times ``t``: normalised linear interpolation.

    Between two samples rotating by θ, nlerp differs from slerp by at most θ²/32 in angle
    (θ = 0.1 rad: 3e-4 rad); ``t`` is clipped to the samples' span.

    Parameters
    ----------
    t_att : (N,) float64
        The attitude's times, s, increasing.
    q : (N, 4) float64
        Its quaternions, continuous (:func:`continuous`), scalar last.
    t : (M,) float64
        Times, s.

    Returns
    -------
    Rotation
        M rotations.
    """
    if t_att.shape[0] == 1:
        return Rotation.from_quat(np.repeat(q, t.shape[0], axis=0))
    i = np.clip(np.searchsorted(t_att, t, "right") - 1, 0, t_att.shape[0] - 2)
    w = np.clip((t - t_att[i]) / (t_att[i + 1] - t_att[i]), 0.0, 1.0)[:, None]
    return Rotation.from_quat((1.0 - w) * q[i] + w * q[i + 1])


def rotation_increments(q: Array) -> Array:
    """``Log(R_k R_{k+1}ᵀ)`` between consecutive attitudes, body axes: (N − 1, 3) rad.

    q (N, 4) child -> parent (``v_S = Rot(q) v'``), so R = Rot(q)ᵀ and the body rotation from
    sample k to k+1 is ``Rot(q_k)ᵀ Rot(q_{k+1})``.
    """
    return relative_rotvec(q[:-1], q[1:])


def relative_rotvec(q0: Array, q1: Array) -> Array:
    """``(Rot(q0)⁻¹ Rot(q1)).as_rotvec()`` of rows, in numpy: scipy's ``Rotation`` product
    and logarithm cost ~0.9 µs a row (scipy 1.17), this ~0.05 µs (docs/performance.md).

    The quaternions (scalar last) normalised, ``q = q̄0 ⊗ q1`` (Hamilton), its sign chosen
    with w ≥ 0, θ = 2 atan2(|v|, w) and the vector ``θ / sin(θ/2) v``, below θ = 10⁻³ by the
    series ``2 + θ²/12 + 7θ⁴/2880`` (scipy's own form); the same to round-off
    (tests/replay/foreign/test_kernels.py).

    Parameters
    ----------
    q0, q1 : (N, 4) float64
        Quaternions x, y, z, w (child -> parent).

    Returns
    -------
    (N, 3) float64
        Rotation vectors, rad (the rotation from q0's frame to q1's, in q0's axes).
    """
    a = q0 / np.linalg.norm(q0, axis=1, keepdims=True)
    b = q1 / np.linalg.norm(q1, axis=1, keepdims=True)
    av, aw = -a[:, :3], a[:, 3:]  # the conjugate of q0
    bv, bw = b[:, :3], b[:, 3:]
    v = aw * bv + bw * av + cross(av, bv)
    w = aw[:, 0] * bw[:, 0] - np.einsum("ij,ij->i", av, bv)
    sign = np.where(w < 0, -1.0, 1.0)
    v, w = v * sign[:, None], w * sign
    n = np.sqrt(np.einsum("ij,ij->i", v, v))
    theta = 2.0 * np.arctan2(n, w)
    small = theta <= 1e-3
    with np.errstate(divide="ignore", invalid="ignore"):
        big = theta / np.sin(theta / 2.0)
    t2 = theta * theta
    scale = np.where(small, 2.0 + t2 / 12.0 + 7.0 * t2 * t2 / 2880.0, big)
    return v * scale[:, None]


def cross(a: Array, b: Array) -> Array:
    """``np.cross`` of rows (K, 3), the same operations without its dispatch."""
    out = np.empty_like(a)
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    out[:, 0] = a1 * b2 - a2 * b1
    out[:, 1] = a2 * b0 - a0 * b2
    out[:, 2] = a0 * b1 - a1 * b0
    return out


def second_difference(t: Array, x: Array, m: int) -> tuple[Array, Array, Array]:
    """Differences of consecutive window means of a position, baseline m samples.

    ``Δv_k = (x_{k+m} − x_k)/(t_{k+m} − t_k) − (x_k − x_{k−m})/(t_k − t_{k−m})`` at the centres
    k = m, 2m, ... (windows [k−m, k] and [k, k+m]); for x = ∫∫a this is ``∫ a(s) K_k(s) ds``, K
    the trapezoid of the two windows, of area ``(t_{k+m} − t_{k−m})/2``.

    Parameters
    ----------
    t : (N,) float64
        Times, s.
    x : (N, 3) float64
        Positions (or a double integral evaluated at ``t``).
    m : int
        The baseline, in samples.

    Returns
    -------
    dv : (K, 3) float64
        The velocity changes, m/s.
    area : (K,) float64
        The kernel's area, s: dv / area is an acceleration.
    centres : (K,) int64
        k.
    """
    k = np.arange(m, t.shape[0] - m, m)
    tp, tc, tm = t[k + m], t[k], t[k - m]
    dv = (x[k + m] - x[k]) / (tp - tc)[:, None] - (x[k] - x[k - m]) / (tc - tm)[:, None]
    return dv, 0.5 * (tp - tm), k


def coverage(s: Array, t0: Array, t1: Array, gap: float) -> Array:
    """Intervals [t0, t1] (K,) inside the stamps' span with no step of ``s`` longer than ``gap``.

    Parameters
    ----------
    s : (M,) float64
        A measured stream's times, increasing.
    t0, t1 : (K,) float64
        The intervals.
    gap : float
        The longest step bridged, s.

    Returns
    -------
    (K,) bool
    """
    if s.shape[0] < 2:
        return np.zeros(t0.shape[0], bool)
    big = np.concatenate([[0], np.cumsum(np.diff(s) > gap)])
    i0 = np.clip(np.searchsorted(s, t0, "right") - 1, 0, s.shape[0] - 1)
    i1 = np.clip(np.searchsorted(s, t1, "left"), 0, s.shape[0] - 1)
    return (t0 >= s[0]) & (t1 <= s[-1]) & (big[i1] == big[i0])


def segment_ids(n: int, bounds: list[tuple[int, int]]) -> Array:
    """Each of n samples' segment (−1 outside every one)."""
    out = np.full(n, -1, np.int64)
    for k, (a, b) in enumerate(bounds):
        out[a:b] = k
    return out


__all__ = ["Integral", "attitude_at", "continuous", "coverage", "cross", "relative_rotvec",
           "rotation_increments", "second_difference", "segment_ids"]
