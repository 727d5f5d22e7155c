"""An IMU's mount on S' as the data fit it: its axes (Wahba) and its lever arm (least squares).

From the increments (:mod:`.compare`): the gyro's integral over an attitude interval, in the
IMU's axes, is ``Cᵀ θ'_k`` (C takes IMU components to S' components; a rotation commutes with
the composition of the exponentials), and an accelerometer's window mean ``F̄_k ≈ Cᵀ Rot(q_c)ᵀ
(Δv_k/A_k − g) + b_a`` with the IMU point's positions ``b + Rot(q) r'`` in Δv: C is Wahba's
problem given r', and r' with b_a a linear least squares given C; alternate
(:func:`estimate_mount`).  Directions the motion does not excite are reported unobservable,
never estimated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.kinematics import Array

from . import error_model as em
from .compare import Design
from .estimates import correlation_length

#: rounds of (rotation, lever arm) alternation
ROUNDS = 12
#: an axis (of the rotation or the lever arm) is unobservable when its information is below
#: this fraction of the largest ...
UNOBSERVABLE = 1e-3
#: ... a rotation axis, unless its own information pins it within this (rad, 1σ from the
#: weighted residuals: a planar robot's yaw from its horizontal accelerations, beside gravity's
#: far larger information about the tilt)
RESOLVED_RAD = 0.05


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
    unobservable : (k, 3) float64
        The rotation axes (S' components) the motion does not determine: C keeps the given
        mount's rotation about them.
    lever_unobservable : list of int
        The lever arm's components the motion does not determine (kept as given).
    samples : int
        Intervals used.
    """

    C: Array
    rotation_sigma: float
    lever_arm: Array | None
    lever_sigma: Array | None
    unobservable: Array
    lever_unobservable: list[int]
    samples: int

    @property
    def quat_xyzw(self) -> list[float]:
        """C as the quaternion x, y, z, w /tf_static would carry (IMU -> S')."""
        return [float(x) for x in Rotation.from_matrix(self.C).as_quat()]


def angle_between(C1: Array, C2: Array) -> float:
    """The angle of the rotation C1ᵀ C2, rad."""
    return float(Rotation.from_matrix(C1.T @ C2).magnitude())


def _wahba(obs: list[Array], ref: list[Array], w: list[float]) -> tuple[Array, Array, Array]:
    """Wahba's solution Q (ref -> obs), its information (3, 3) and eigen-decomposition."""
    B = sum(wk * (o.T @ r) for o, r, wk in zip(obs, ref, w, strict=True))
    U, _, Vt = np.linalg.svd(np.asarray(B))
    d = np.sign(np.linalg.det(U) * np.linalg.det(Vt)) or 1.0
    Q = U @ np.diag([1.0, 1.0, d]) @ Vt
    info = np.zeros((3, 3))
    for r, wk in zip(ref, w, strict=True):
        u = r @ Q.T
        info += wk * (np.sum(u * u) * np.eye(3) - u.T @ u)
    ev, vec = np.linalg.eigh(info)
    return Q, ev, vec


def _weak(ev: Array) -> Array:
    """The rotation axes (eigenvalues of Wahba's information, 1/rad²) the data do not pin:
    below :data:`UNOBSERVABLE` of the largest and a standard error above
    :data:`RESOLVED_RAD`."""
    return (ev < UNOBSERVABLE * max(float(ev.max()), 1e-300)) & (
        ev < 1.0 / RESOLVED_RAD ** 2)


def estimate_mount(gyro: Design | None, accel: Design | None, gravity: Array, C0: Array,
                   prior: Array) -> MountEstimate | None:
    """The IMU's axes and lever arm from its increments against the pose's.

    Parameters
    ----------
    gyro, accel : Design or None
        The gyro's and the accelerometer's designs (their samples in the IMU's axes).
    gravity : (3,) float64
        g in S.
    C0 : (3, 3) float64
        The mount given (or identity): the unobservable rotation axes keep it.
    prior : (3,) float64
        The lever arm given: its unobservable components keep it.

    Returns
    -------
    MountEstimate or None
        None with neither stream.

    Notes
    -----
    Wahba by SVD on the centred gyro increments (a bias drops out) and the accelerometer's
    window means (not centred: gravity is the accelerometer's reference), each set weighted by
    1/σ² of its residual; the information ``Σ w (|u|² I − u uᵀ)`` (u the rotated references)
    has a small eigenvalue about an axis the references never leave (a planar robot at constant
    speed: its vertical), whose rotation is taken from C0.  Lever arm and accelerometer bias:
    ``Y_k − P_k(0) = D_k r' + M_k b_a`` (D_k the increments of Rot(q) r', linear in r'), least
    squares, minimum-norm from the prior along the directions the motion does not excite.
    """
    if gyro is None and accel is None:
        return None
    r = np.asarray(prior, dtype=np.float64).copy()
    Q = np.asarray(C0, dtype=np.float64).copy()
    yg = pg = fa = None
    if gyro is not None:
        yg = gyro.integrate(gyro.m)  # IMU axes
        pg = gyro.pose_at(None)
        ok = np.isfinite(yg).all(axis=1) & np.isfinite(pg).all(axis=1)
        yg, pg = yg[ok] - yg[ok].mean(axis=0), pg[ok] - pg[ok].mean(axis=0)
    if accel is not None:
        fa = accel.integrate(accel.m)  # the window means of f, IMU axes
    ev = np.ones(3)
    vec = np.eye(3)
    lev_sig = None
    lev_null: list[int] = []
    obs: list[Array] = []
    ref: list[Array] = []
    wts: list[float] = []
    for rnd in range(2):
        obs, ref, wts = [], [], []
        if yg is not None and pg is not None:
            obs.append(pg)
            ref.append(yg)
        if accel is not None and fa is not None and accel.rot_c is not None:
            pa = accel.pose_at(tuple(float(x) for x in r))  # type: ignore[arg-type]
            body = accel.rot_c.apply(pa - gravity, inverse=True)
            ok = np.isfinite(body).all(axis=1) & np.isfinite(fa).all(axis=1)
            obs.append(body[ok])
            ref.append(fa[ok])
        for o, rf in zip(obs, ref, strict=True):
            res = o - rf @ Q.T
            wts.append(1.0 / max(float(np.mean(res * res)), 1e-18))
        Qn, ev, vec = _wahba(obs, ref, wts)
        # the weights again from the residuals at the data's axes (a turned mount's residual
        # at the given axes would deflate the very information that pins it)
        wts = [1.0 / max(float(np.mean((o - rf @ Qn.T) ** 2)), 1e-18)
               for o, rf in zip(obs, ref, strict=True)]
        Qn, ev, vec = _wahba(obs, ref, wts)
        # keep the given rotation about the axes the motion does not determine
        delta = Rotation.from_matrix(Qn @ Q.T).as_rotvec()
        weak = _weak(ev)
        delta = vec @ np.where(weak, 0.0, vec.T @ delta)
        Q = Rotation.from_rotvec(delta).as_matrix() @ Q
        if accel is not None and fa is not None and rnd == 0:
            Q, r = _joint(accel, fa, yg, pg, Q, r, gravity)
    if accel is not None and fa is not None:
        r, lev_sig, lev_null, s2 = _lever(accel, Q, gravity, prior)
        # the axes given with their own lever arm: a rotation about the gyro's axis trades
        # with the lever arm's direction, and the alternation may stop in the other valley;
        # the fit of the two (accelerometer and gyro, each relative to the better) decides
        r0, sig0, null0, s20 = _lever(accel, np.asarray(C0, dtype=np.float64), gravity, prior)
        g2 = g20 = 1.0
        if yg is not None and pg is not None:
            g2 = float(np.mean((pg - yg @ Q.T) ** 2))
            g20 = float(np.mean((pg - yg @ np.asarray(C0).T) ** 2))
        lo_a, lo_g = max(min(s2, s20), 1e-300), max(min(g2, g20), 1e-300)
        if s20 / lo_a + g20 / lo_g < s2 / lo_a + g2 / lo_g:
            Q, r, lev_sig, lev_null = np.asarray(C0, dtype=np.float64).copy(), r0, sig0, null0
    n = sum(o.shape[0] for o in obs)
    chi = 1.0
    n_c = 1.0
    for o, rf, wk in zip(obs, ref, wts, strict=True):
        res = (o - rf @ Q.T) * np.sqrt(wk)
        chi = max(chi, em.robust_rms(np.sqrt(np.sum(res * res, axis=1) / 3.0))[0])
        n_c = max(n_c, correlation_length(res))
    strong = ~_weak(ev)
    var = float(np.sum(1.0 / ev[strong])) if strong.any() else float("inf")
    sig = float(np.sqrt(var * n_c)) * chi
    return MountEstimate(Q, sig, None if accel is None else r, lev_sig,
                         vec[:, ~strong].T.copy(), lev_null, n)


def _joint(d: Design, fa: Array, yg: Array | None, pg: Array | None, Q: Array, r: Array,
           gravity: Array, iters: int = 10) -> tuple[Array, Array]:
    """Gauss-Newton on the axes, the lever arm and the accelerometer's bias together.

    The alternation of Wahba and the lever arm converges slowly where a rotation about the
    gyro's axis trades with the lever arm's direction (a turntable); the window means make
    it cheap: ``e_a = Rot(q_c)ᵀ(P_k(0) + D_k r' − g) − C (F̄_k + b)``, ``e_g = θ'_k − C Y_k``
    (centred), the small rotation δ entering as ``[C v]× δ``; minimum-norm steps.
    """
    assert d.rot_c is not None
    p0 = d.pose_at((0.0, 0.0, 0.0))
    D = np.stack([d.pose_at(tuple(float(x) for x in e)) - p0 for e in np.eye(3)], axis=2)
    Rc = d.rot_c.as_matrix()
    B = np.einsum("kji,kjl->kil", Rc, D)  # Rot(q_c)ᵀ D_k
    A0 = d.rot_c.apply(p0 - gravity, inverse=True)
    ok = np.isfinite(A0).all(axis=1) & np.isfinite(fa).all(axis=1) & np.isfinite(B).all(
        axis=(1, 2))
    B, A0, F = B[ok], A0[ok], fa[ok]
    b = np.zeros(3)
    k = F.shape[0]
    for _ in range(iters):
        u = (F + b) @ Q.T
        e_a = A0 + B @ r - u
        Ja = np.concatenate([_skew(u), B, np.broadcast_to(-Q, (k, 3, 3))], axis=2)  # (k, 3, 9)
        wa = 1.0 / max(float(np.mean(e_a * e_a)), 1e-18)
        J2 = Ja.reshape(-1, 9)
        N = wa * (J2.T @ J2)
        g = wa * (J2.T @ e_a.reshape(-1))
        if yg is not None and pg is not None:
            ug = yg @ Q.T
            e_g = pg - ug
            wg = 1.0 / max(float(np.mean(e_g * e_g)), 1e-18)
            G2 = _skew(ug).reshape(-1, 3)  # the gyro's rows enter the rotation's block alone
            N[:3, :3] += wg * (G2.T @ G2)
            g[:3] += wg * (G2.T @ e_g.reshape(-1))
        ev, V = np.linalg.eigh(N)
        good = ev > UNOBSERVABLE * max(float(ev.max()), 1e-300)
        step = -((V * np.where(good, 1.0 / np.where(good, ev, 1.0), 0.0)) @ V.T) @ g
        Q = Rotation.from_rotvec(step[:3]).as_matrix() @ Q
        r = r + step[3:6]
        b = b + step[6:9]
        if np.max(np.abs(step)) < 1e-10:
            break
    return Q, r


def _skew(v: Array) -> Array:
    """[v]× for rows v (M, 3): (M, 3, 3)."""
    return skew(v)


def _lever(d: Design, Q: Array, gravity: Array, prior: Array
           ) -> tuple[Array, Array, list[int], float]:
    """The lever arm (and bias) given the axes Q: linear least squares on the increments;
    its σ, the components kept as given, and the residual's mean square."""
    from .readings import Samples

    s = d.samples
    y = d.integrate(Samples(s.m, s.rot, Q, s.g).body_S + gravity)
    p0 = d.pose_at((0.0, 0.0, 0.0))
    D = np.stack([d.pose_at(tuple(float(x) for x in e)) - p0 for e in np.eye(3)], axis=2)
    assert d.rot_c is not None
    M = d.rot_c.as_matrix() @ Q
    A = np.concatenate([D, M], axis=2)  # (K, 3, 6)
    e = y - p0
    ok = np.isfinite(e).all(axis=1) & np.isfinite(A).all(axis=(1, 2))
    A2, e2 = A[ok].reshape(-1, 6), e[ok].reshape(-1)
    N = A2.T @ A2
    x0 = np.concatenate([prior, np.zeros(3)])
    ev, V = np.linalg.eigh(N)
    good = ev > UNOBSERVABLE * max(float(ev.max()), 1e-300)
    inv = np.where(good, 1.0 / np.where(good, ev, 1.0), 0.0)
    Ninv = (V * inv) @ V.T
    x = x0 + Ninv @ (A2.T @ e2 - N @ x0)
    res = e2 - A2 @ x
    s2 = float(np.mean(res * res)) * correlation_length(e[ok] - (A[ok] @ x))
    null = (np.abs(V[:3, ~good]) > 1e-3).any(axis=1)
    sig = np.where(null, np.inf, np.sqrt(np.clip(np.diag(Ninv)[:3] * s2, 0, None)))
    r = np.where(null, prior, x[:3])
    return r, sig, [int(i) for i in np.flatnonzero(null)], float(np.mean(res * res))
