"""An IMU's mount on S' as the data fit it: its axes (Wahba) and its lever arm (least squares).

The gyro reads ``ω_imu = Cᵀ (ω)' + b_g`` and the accelerometer ``f = Cᵀ ((a − g)' ) + b_a`` with
``a = b̈_S + ω̇×r' + ω×(ω×r')`` (7.6a) (the IMU fixed in S': v' = a' = 0), ``C`` taking IMU
components to S' components.  Given the pose's ω, ω̇, b̈_S and R, both are linear in the
unknowns once ``C`` is known, and ``C`` is Wahba's problem once ``r'`` is known: alternate
(:func:`estimate_mount`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.kinematics import Array, cross, to_Sp

from .mapping import FrameAt

#: rounds of (rotation, lever arm) alternation at most (until the step is below 1e-9 rad
#: and 1e-7 m), the start of the joint Gauss-Newton refinement
ROUNDS = 6


def skew(v: Array) -> Array:
    """[v]× for rows v (M, 3): (M, 3, 3)."""
    z = np.zeros(v.shape[0])
    x, y, w = v[:, 0], v[:, 1], v[:, 2]
    return np.stack([np.stack([z, -w, y], 1), np.stack([w, z, -x], 1),
                     np.stack([-y, x, z], 1)], 1)


def wahba(obs: list[Array], ref: list[Array], weights: list[float]) -> tuple[Array, Array]:
    """The rotation Q minimising Σ_k w_k Σ_i |obs_ki − Q ref_ki|² (Wahba's problem, by SVD).

    Parameters
    ----------
    obs, ref : list of (M_k, 3) float64
        Observed vectors (IMU axes) and their references (S' axes), several sets.
    weights : list of float
        1/σ_k² of each set.

    Returns
    -------
    Q : (3, 3) float64
        Proper rotation, ref -> obs components.
    cov : (3, 3) float64
        Covariance of the small rotation vector θ (Q_true = exp([θ]×) Q), rad², from the
        information ``Σ w (|u|² I − u uᵀ)``, u = Q ref (the inverse where defined: an axis the
        references never leave has infinite variance).
    """
    B = sum(w * (o.T @ r) for o, r, w in zip(obs, ref, weights, strict=True))
    U, _, Vt = np.linalg.svd(np.asarray(B))
    d = np.sign(np.linalg.det(U) * np.linalg.det(Vt)) or 1.0
    Q = U @ np.diag([1.0, 1.0, d]) @ Vt
    info = np.zeros((3, 3))
    for r, w in zip(ref, weights, strict=True):
        u = r @ Q.T
        info += w * (np.sum(u * u) * np.eye(3) - u.T @ u)
    ev, vec = np.linalg.eigh(info)
    inv = np.where(ev > 1e-12 * max(float(ev.max()), 1e-300), 1.0 / np.maximum(ev, 1e-300),
                   np.inf)
    with np.errstate(invalid="ignore"):
        cov = (vec * inv) @ vec.T
    cov = np.where(np.isfinite(cov), cov, np.inf)
    return Q, cov


def lever_terms(f: FrameAt) -> Array:
    """A_i with A_i r' = (ω̇×r' + ω×(ω×r'))' for r' in S' components: (M, 3, 3)."""
    w = to_Sp(f.R, f.omega)
    wd = to_Sp(f.R, f.omega_dot)
    W = skew(w)
    return skew(wd) + W @ W


@dataclass
class MountEstimate:
    """An IMU's mount as the data fit it.

    Attributes
    ----------
    C : (3, 3) float64
        IMU components -> S' components.
    rotation_sigma : float
        Standard error of the rotation's angle, rad (inf where the motion does not determine it).
    lever_arm : (3,) float64 or None
        r', S' components, m (None without an accelerometer).
    lever_sigma : (3,) float64 or None
        Its standard errors, m.
    gyro_bias, accel_bias : (3,) float64 or None
        In IMU axes.
    samples : int
    """

    C: Array
    rotation_sigma: float
    lever_arm: Array | None
    lever_sigma: Array | None
    gyro_bias: Array | None
    accel_bias: Array | None
    samples: int

    @property
    def quat_xyzw(self) -> list[float]:
        """C as the quaternion x, y, z, w /tf_static would carry (IMU -> S')."""
        return [float(x) for x in Rotation.from_matrix(self.C).as_quat()]


def angle_between(C1: Array, C2: Array) -> float:
    """The angle of the rotation C1ᵀ C2, rad."""
    return float(Rotation.from_matrix(C1.T @ C2).magnitude())


def estimate_mount(f: FrameAt, gyro: Array | None, accel: Array | None, gravity: Array,
                   n_corr: float = 1.0, rounds: int = ROUNDS, prior: Array | None = None,
                   ) -> MountEstimate | None:
    """The IMU's axes and lever arm from its gyro and accelerometer against the pose.

    Parameters
    ----------
    f : FrameAt
        The pose's frame motion at the IMU samples (``ok`` where judged).
    gyro, accel : (M, 3) float64 or None
        ω and f = a − g in IMU axes.
    gravity : (3,) float64
        g in S, m/s².
    n_corr : float, optional
        Samples per independent error (the derived quantities are correlated over the
        smoothing bandwidth): the standard errors are scaled by its square root.
    rounds : int, optional
        Alternations of rotation and lever arm.
    prior : (3,) float64, optional
        The lever arm given (default 0): the components the motion does not determine keep
        it.

    Returns
    -------
    MountEstimate or None
        None with fewer than 16 judged samples or neither stream.

    Notes
    -----
    Rotation: the gyro (centred, so its bias drops out) against (ω)' and the accelerometer
    against (a − g)' at the current lever arm, weighted by 1/σ² of each one's residual, solve
    Wahba's problem (SVD); its covariance is the inverse of ``Σ w (|u|² I − u uᵀ)``.  Lever
    arm: ``C f − (b̈_S − g)' = A r' + C b_a`` (A from :func:`lever_terms`), least squares for r'
    and the bias, covariance σ² (MᵀM)⁻¹.
    """
    ok = f.ok.copy()
    for x in (gyro, accel):
        if x is not None:
            ok &= np.isfinite(x).all(axis=1)
    if ok.sum() < 16 or (gyro is None and accel is None):
        return None
    R = f.R[ok]
    w_p = to_Sp(R, f.omega[ok])
    g_m = None if gyro is None else gyro[ok]
    a_m = None if accel is None else accel[ok]
    A = lever_terms(FrameAt(ok[ok], f.b[ok], f.b_S[ok], f.b_SS[ok], R, f.omega[ok],
                            f.omega_dot[ok])) if a_m is not None else None
    aO = None if a_m is None else to_Sp(R, f.b_SS[ok] - gravity)
    n_corr0 = n_corr
    prior = np.zeros(3) if prior is None else np.asarray(prior, dtype=np.float64)
    r = prior.copy()
    Q = np.eye(3)
    cov = np.full((3, 3), np.inf)
    lev_sig = None
    b_a = None
    for _ in range(max(1, rounds)):
        Q_prev, r_prev = Q, r.copy()
        obs, ref, wts = [], [], []
        if g_m is not None:
            go, wo = g_m - g_m.mean(axis=0), w_p - w_p.mean(axis=0)
            obs.append(go)
            ref.append(wo)
        if a_m is not None:
            ref_a = aO + (A @ r if A is not None else 0.0)
            # the accelerometer's bias is not taken off here: free, it would trade against a
            # tilt (g θ) wherever gravity is constant in S' axes (a planar robot); a bias b
            # tilts the estimate by at most |b|/g
            obs.append(a_m)
            ref.append(ref_a)
        # weights from each set's residual at the current rotation (equal in the first round)
        for o, rf in zip(obs, ref, strict=True):
            res = o - rf @ Q.T
            s2 = float(np.mean(np.sum(res * res, axis=1))) / 3.0
            wts.append(1.0 / max(s2, 1e-18))
        if _ == 0:
            wts = [1.0 / max(float(np.mean(np.sum(o * o, axis=1))), 1e-18) for o in obs]
        Q, cov = wahba(obs, ref, wts)
        if a_m is not None and A is not None:
            # C f − (b̈ − g)' = A r' + c  (c = C b_a, in S' axes)
            y = a_m @ Q - aO  # rows: C f  (Q = Cᵀ)
            m = y.shape[0]
            M = np.concatenate([A, np.broadcast_to(np.eye(3), (m, 3, 3))], axis=2)  # (m,3,6)
            M2 = M.reshape(-1, 6)
            MtM = M2.T @ M2
            Mty = M2.T @ y.reshape(-1)
            # minimum-norm step from the prior: the directions the motion does not excite
            # (r'_z of a planar robot) keep the given lever arm, with infinite variance
            x0 = np.concatenate([prior, np.zeros(3)])
            ev, V = np.linalg.eigh(MtM)
            good = ev > 1e-9 * max(float(ev.max()), 1e-300)
            inv = np.where(good, 1.0 / np.where(good, ev, 1.0), 0.0)
            pinv = (V * inv) @ V.T
            sol = x0 + pinv @ (Mty - MtM @ x0)
            res = y - (M2 @ sol).reshape(y.shape)
            s2 = float(np.mean(res * res)) * n_corr
            var = np.diag(pinv)[:3] * s2
            null = (np.abs(V[:3, ~good]) > 1e-6).any(axis=1)
            lev_sig = np.where(null, np.inf, np.sqrt(np.clip(var, 0, None)))
            r = sol[:3]
            b_a = Q @ sol[3:]
        if _ > 0 and angle_between(Q_prev.T, Q.T) < 1e-9 and np.max(np.abs(r - r_prev)) < 1e-7:
            break
    b_g = None if g_m is None else (g_m - w_p @ Q.T).mean(axis=0)
    if a_m is not None and A is not None:
        if b_a is None:
            b_a = np.zeros(3)
        Q, r, b_a, b_g, cov, lev_cov = _refine(Q, r, b_a, b_g, a_m, aO, A, g_m, w_p)
        null = ~np.isfinite(np.diag(lev_cov))
        lev_var = np.where(null, 0.0, np.diag(lev_cov))
    # the residuals are not white (the derived quantities are smooth): scale the standard
    # errors by the residuals' correlation length
    from .estimates import correlation_length

    for o, rf in zip(obs, ref, strict=True):
        n_corr = max(n_corr, correlation_length(o - rf @ Q.T))
    if a_m is not None and A is not None:
        lev_sig = np.where(null, np.inf, np.sqrt(np.clip(lev_var, 0, None) * n_corr))
    elif lev_sig is not None:
        lev_sig = lev_sig * np.sqrt(max(1.0, n_corr / max(n_corr0, 1.0)))
    C = Q.T
    ang_sigma = float(np.sqrt(np.trace(cov) * n_corr)) if np.isfinite(cov).all() else np.inf
    return MountEstimate(C, ang_sigma, None if a_m is None else r, lev_sig, b_g, b_a,
                         int(ok.sum()))


def _refine(Q: Array, r: Array, b_a: Array, b_g: Array | None, a_m: Array, aO: Array,
            A: Array, g_m: Array | None, w_p: Array, iters: int = 12,
            ) -> tuple[Array, Array, Array, Array | None, Array, Array]:
    """Gauss-Newton on the rotation, lever arm and biases together (the alternation couples
    a rotation about the gyro's axis with the lever arm's direction and converges slowly).

    Residuals ``f − Q(aO + A r') − b_a`` and ``ω_imu − Q ω' − b_g``, each weighted by 1/σ² of
    its own; the small rotation δθ enters as ``[u]× δθ`` (u the rotated reference).  Steps are
    minimum-norm, so a direction the motion does not excite keeps its value; the covariance is
    the pseudo-inverse of the normal matrix (inf on those directions).
    """
    m = a_m.shape[0]
    eye = np.broadcast_to(np.eye(3), (m, 3, 3))
    zero = np.zeros((m, 3, 3))
    cov_all = np.full((12, 12), np.inf)
    for _ in range(iters):
        u = (aO + A @ r) @ Q.T
        e_a = a_m - u - b_a
        Ja = np.concatenate([skew(u), -(Q @ A), -eye, zero], axis=2)
        wa = 1.0 / max(float(np.mean(e_a * e_a)), 1e-18)
        J2 = Ja.reshape(-1, 12)  # BLAS, not einsum
        N = wa * (J2.T @ J2)
        g = wa * (J2.T @ e_a.reshape(-1))
        if g_m is not None and b_g is not None:
            ug = w_p @ Q.T
            e_g = g_m - ug - b_g
            Jg = np.concatenate([skew(ug), zero, zero, -eye], axis=2)
            wg = 1.0 / max(float(np.mean(e_g * e_g)), 1e-18)
            G2 = Jg.reshape(-1, 12)
            N += wg * (G2.T @ G2)
            g += wg * (G2.T @ e_g.reshape(-1))
        ev, V = np.linalg.eigh(N)
        good = ev > 1e-10 * max(float(ev.max()), 1e-300)
        inv = np.where(good, 1.0 / np.where(good, ev, 1.0), 0.0)
        pinv = (V * inv) @ V.T
        step = -pinv @ g
        Q = Rotation.from_rotvec(step[:3]).as_matrix() @ Q
        r = r + step[3:6]
        b_a = b_a + step[6:9]
        if b_g is not None:
            b_g = b_g + step[9:12]
        null = (np.abs(V[:, ~good]) > 1e-6).any(axis=1)
        cov_all = np.where(np.outer(null, null) | null[:, None] | null[None, :], np.inf, pinv)
        if np.max(np.abs(step)) < 1e-10:
            break
    return Q, r, b_a, b_g, cov_all[:3, :3], cov_all[3:6, 3:6]


def omega_imu(f: FrameAt, C: Array) -> Array:
    """Cᵀ (ω)': ω in IMU axes (M, 3)."""
    return to_Sp(f.R, f.omega) @ C


def specific_force(f: FrameAt, C: Array, r: Array, gravity: Array) -> Array:
    """Cᵀ (b̈_S + ω̇×r + ω×(ω×r) − g)' in IMU axes (M, 3), r (3,) in S' components (7.6a)."""
    from rotframes.kinematics import to_S

    rp = to_S(f.R, np.broadcast_to(r, f.b.shape))
    a = f.b_SS + cross(f.omega_dot, rp) + cross(f.omega, cross(f.omega, rp))
    return to_Sp(f.R, a - gravity) @ C
