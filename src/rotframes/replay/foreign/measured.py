"""The ``measured`` checks: each measured vector of a foreign log against its pose's.

Every measured vector is compared with the same quantity derived from the pose
(:mod:`.mapping`), with a tolerance from the data's own noise.  What each reading claims, the
tolerance and the diagnosis: docs/checks.md, "6. measured"; the method: :func:`check_vector`.
"""

from __future__ import annotations

from collections.abc import Callable
from copy import deepcopy
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar

from rotframes.kinematics import Array, cross, to_S, to_Sp
from rotframes.replay.checks import CheckResult, Report

from .mapping import FrameAt, Mapped, Mount

#: the RMS residual may reach this multiple of the estimated noise
K_NOISE = 3.0
#: another reading fitting this many times better than the claimed one is the diagnosis
BETTER = 2.0
#: an offset is significant beyond this many standard errors ...
OFFSET_SIGMAS = 4.0
#: ... and a tenth of the IMU's sample step
OFFSET_MIN_STEPS = 0.1
#: largest offset searched: this fraction of the span (at most MAX_OFFSET seconds)
OFFSET_SPAN = 0.25
MAX_OFFSET = 1.0
#: shifts of the coarse search and samples it uses
COARSE_SHIFTS = 201
COARSE_SAMPLES = 2000
#: samples on which the other readings and the derived noise are evaluated (at most)
SUBSAMPLE = 100_000
#: median of the square of a standard normal variate
_MED_CHI2_1 = 0.45493642311957283


#: the values of :attr:`MeasuredResult.status`
STATUSES = ("pass", "fail", "not measured")
#: the values of :attr:`MeasuredResult.cause` (None when the stream passes)
CAUSES = ("basis", "sign", "scale", "time offset", "lever arm", "gravity missing",
          "gravity sign", "imu rotation", "derivative frame", "not measured", "unknown")
#: the evidence series of a :class:`MeasuredResult`: arrays, left out of its JSON
EVIDENCE = ("t", "residual", "tolerance", "measured", "derived")


def _empty(*shape: int) -> Array:
    return np.zeros((0, *shape), dtype=np.float64)


@dataclass
class MeasuredResult(CheckResult):
    """A ``measured`` line: one measured vector of a foreign log held to its pose's.

    The verdict (``status``: ``pass``, ``fail`` or ``not measured``; ``cause``: None when it
    passes, else one of :data:`CAUSES`), the nuisance estimates as the data fit them, and the
    evidence series, one row per judged sample.  :class:`CheckResult`'s ``worst`` is the worst
    residual magnitude, ``tol`` the RMS tolerance and ``ratio`` RMS / tolerance; its ``t`` is
    the evidence series here (the worst residual's time is ``t_worst``).

    Attributes
    ----------
    cause : str or None
        The mistake the data name (:data:`CAUSES`), None when the stream passes.
    scale : float or None
        measured ≈ scale · derived (+ bias), least squares.
    time_offset : dict or None
        ``{"value": τ, "sigma": σ, "significant": bool}``, s: the stream's stamps minus the
        pose's.
    bias : list of float or None
        A gyro's bias, rad/s, its own axes.
    imu_rotation : list of float or None
        ``[x, y, z, w]``: the rotation ``/tf_static`` would carry from the pose's child frame
        to the IMU frame, as the data fit it.
    lever_arm : list of float or None
        ``[x, y, z]`` m: the IMU point in the pose's child frame, as the data fit it.
    frames : dict
        The frames' own names: ``parent`` (``odom``), ``child`` (``base_link``), ``sensor``
        (``imu_link``, or the twist's frame).
    t : (n,) float64
        The judged samples' times, s on the mapped Run's clock.
    residual : (n,) float64
        ``|measured − derived|`` per sample, in ``unit``.
    tolerance : (n,) float64
        The per-sample tolerance on ``residual``, in ``unit``.
    measured, derived : (n, 3) float64
        The measured vector and the claimed reading of it derived from the pose.
    detail_verbose : str
        The textbook reading (∂S b in S' components ...), for ``--verbose`` and the JSON.
    """

    source: str = ""
    basis: str = ""
    axes: str = ""
    unit: str = ""
    cause: str | None = None
    rms: float = 0.0
    rms_rel: float = 0.0
    worst_rel: float = 0.0
    t_worst: float | None = None
    signal_rms: float = 0.0
    noise_measured: float = 0.0
    noise_derived: float = 0.0
    not_judged: int = 0
    best: dict[str, Any] = field(default_factory=dict)
    readings: list[dict[str, Any]] = field(default_factory=list)
    time_offset: dict[str, Any] | None = None
    gravity: list[float] | None = None
    bias: list[float] | None = None
    scale: float | None = None
    imu_rotation: list[float] | None = None
    lever_arm: list[float] | None = None
    frames: dict[str, str] = field(default_factory=dict)
    detail_verbose: str = ""
    t: Array = field(default_factory=_empty, repr=False)  # type: ignore[assignment]
    residual: Array = field(default_factory=_empty, repr=False)
    tolerance: Array = field(default_factory=_empty, repr=False)
    measured: Array = field(default_factory=lambda: _empty(3), repr=False)
    derived: Array = field(default_factory=lambda: _empty(3), repr=False)

    def line(self) -> str:
        if self.status == "skip":
            return f"SKIP  {self.cls:<11} {self.name}: {self.detail}"
        return f"{self.status.upper():<5} {self.cls:<11} {self.detail}"

    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready fields: every field but the evidence series (:data:`EVIDENCE`)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in EVIDENCE}
        return deepcopy(out)


@dataclass(frozen=True)
class Reading:
    """One way to read a measured vector: what it would be, and the mistake it names."""

    label: str
    quantity: str
    basis: str
    sign: float
    lever_arm: bool
    predict: Callable[[FrameAt], Array]
    mistake: str = ""
    gravity: str = "a − g"


def white_noise(x: Array) -> float:
    """RMS white noise of a vector series from its second differences.

    For white noise var Δ²x = 6σ² per component; the median of the squares makes it robust.

    Parameters
    ----------
    x : (M, 3) float64
        The series, at consecutive stamps.

    Returns
    -------
    float
        σ, in the units of ``x``.
    """
    if x.shape[0] < 5:
        return 0.0
    d2 = x[2:] - 2.0 * x[1:-1] + x[:-2]
    var = np.median(d2 * d2, axis=0) / _MED_CHI2_1 / 6.0
    return float(np.sqrt(var.sum()))


def _rms(x: Array) -> float:
    return float(np.sqrt(np.mean(np.sum(x * x, axis=1)))) if x.size else 0.0


def _fmt(x: float, unit: str) -> str:
    return f"{x:.2g} {unit}"


def _pct(x: float) -> str:
    return f"{100 * x:.2g} %"


# -- readings ----------------------------------------------------------------------------
def _in(basis: str, f: FrameAt, v_S: Array) -> Array:
    return to_Sp(f.R, v_S) if basis == "Sp" else v_S


def _other(basis: str) -> str:
    return "S" if basis == "Sp" else "Sp"


def _bname(basis: str) -> str:
    return "S'" if basis == "Sp" else "S"


def linear_readings(basis: str, conv: str) -> list[Reading]:
    o = _other(basis)
    return [
        Reading(f"∂S b in {_bname(basis)} components ({conv})", "b_S", basis, 1.0, False,
                lambda f: _in(basis, f, f.b_S)),
        Reading(f"∂S b in {_bname(o)} components", "b_S", o, 1.0, False,
                lambda f: _in(o, f, f.b_S), "the other basis"
                + (": a twist written in the parent frame" if o == "S" else "")),
        Reading(f"∂S' b in {_bname(basis)} components", "b_Sp", basis, 1.0, False,
                lambda f: _in(basis, f, f.b_Sp), "∂S' b = ḃ_S − ω×b taken for ∂S b"),
        Reading(f"∂S' b in {_bname(o)} components", "b_Sp", o, 1.0, False,
                lambda f: _in(o, f, f.b_Sp), "∂S' b for ∂S b, in the other basis"),
        Reading(f"−∂S b in {_bname(basis)} components", "b_S", basis, -1.0, False,
                lambda f: -_in(basis, f, f.b_S), "the sign flipped"),
    ]


def angular_readings(basis: str, conv: str) -> list[Reading]:
    o = _other(basis)
    return [
        Reading(f"ω in {_bname(basis)} components ({conv})", "omega", basis, 1.0, False,
                lambda f: _in(basis, f, f.omega)),
        Reading(f"ω in {_bname(o)} components", "omega", o, 1.0, False,
                lambda f: _in(o, f, f.omega), "the other basis"),
        Reading(f"−ω in {_bname(basis)} components", "omega", basis, -1.0, False,
                lambda f: -_in(basis, f, f.omega), "the sign flipped"),
    ]


def _imu_axes(m: Mount, f: FrameAt, v_S: Array, basis: str = "Sp") -> Array:
    """IMU components of a vector.

    IMU components Cᵀ (v)' of a vector given in S components (``basis`` "S": Cᵀ (v), the S
    components taken for S' ones).
    """
    v = to_Sp(f.R, v_S) if basis == "Sp" else v_S
    return v @ m.C  # rows: Cᵀ v


def gyro_readings(m: Mount) -> list[Reading]:
    return [
        Reading(f"ω in IMU ({m.frame}) axes (REP 145)", "omega", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, f.omega)),
        Reading("ω in S components", "omega", "S", 1.0, True,
                lambda f: _imu_axes(m, f, f.omega, "S"), "S components for IMU axes"),
        Reading(f"−ω in IMU ({m.frame}) axes", "omega", "Sp", -1.0, True,
                lambda f: -_imu_axes(m, f, f.omega), "the gyro's sign flipped"),
    ]


def _a_imu(m: Mount, f: FrameAt, lever: bool = True) -> Array:
    """a at the IMU point, S components (7.6a) with v' = a' = 0."""
    if not lever:
        return f.b_SS
    rp = to_S(f.R, np.broadcast_to(m.lever_arm, f.b.shape))
    return f.b_SS + cross(f.omega_dot, rp) + cross(f.omega, cross(f.omega, rp))


def accel_readings(m: Mount, g: Array) -> list[Reading]:
    ax = f"IMU ({m.frame}) axes"
    return [
        Reading(f"a − g at the IMU point in {ax} (REP 145)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) - g)),
        Reading("a − g at O' (lever arm left out)", "a_SS", "Sp", 1.0, False,
                lambda f: _imu_axes(m, f, _a_imu(m, f, False) - g),
                "the lever-arm terms ω̇×r' + ω×(ω×r') left out"),
        Reading("a (gravity left out)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f)), "gravity left out", "a"),
        Reading("a + g (gravity with the wrong sign)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) + g), "gravity with the wrong sign",
                "a + g"),
        Reading(f"−(a − g) in {ax}", "a_SS", "Sp", -1.0, True,
                lambda f: -_imu_axes(m, f, _a_imu(m, f) - g), "the sign flipped"),
        Reading("a − g in S components", "a_SS", "S", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) - g, "S"),
                "S components for IMU axes"),
    ]


# -- time offset -------------------------------------------------------------------------
@dataclass
class Offset:
    """A stream's estimated time offset.

    ``tau`` ± ``sigma`` (s), whether it is ``significant``, and the grid ``step`` (s) it was
    searched on.
    """
    tau: float
    sigma: float
    significant: bool
    step: float


def _lsq(meas: Array, pred: Array) -> tuple[float, Array, Array]:
    """meas ≈ k pred + c (k scalar, c (3,)): k, c and the residual."""
    pm, mm = pred - pred.mean(axis=0), meas - meas.mean(axis=0)
    den = float(np.sum(pm * pm))
    k = float(np.sum(pm * mm)) / den if den > 0 else 1.0
    c = meas.mean(axis=0) - k * pred.mean(axis=0)
    return k, c, meas - k * pred - c


def estimate_offset(mp: Mapped, t: Array, meas: Array, predict: Callable[[FrameAt], Array],
                    ) -> Offset | None:
    """The time offset τ of a stream stamped apart from the pose.

    Its stamps are ``true time + τ``, so it is compared with the derived quantity at ``t − τ``:
    a grid of shifts, then a bounded scalar minimisation of the least-squares residual,
    sub-sample, with its uncertainty.

    Parameters
    ----------
    mp : Mapped
        The mapped log (the pose's fits).
    t : (M,) float64
        The stream's times, s on the mapped Run's clock.
    meas : (M, 3) float64
        Its measured vector (the gyro).
    predict : callable
        The derived quantity from a :class:`FrameAt`, (M, 3).

    Returns
    -------
    Offset or None
        None when fewer than 16 samples lie inside the judged spans of the pose.
    """
    step = float(np.median(np.diff(t))) if t.shape[0] > 2 else 0.0
    if step <= 0 or t.shape[0] < 16:
        return None
    span = float(t[-1] - t[0])
    lim = min(MAX_OFFSET, OFFSET_SPAN * span)
    # the samples judged for every shift searched
    pad = lim + 2 * step
    inner = np.zeros(t.shape[0], bool)
    for seg in mp.segments:
        lo, hi = seg.judged_span
        inner |= (t >= lo + pad) & (t <= hi - pad)
    if inner.sum() < 16:
        return None
    ti, mi = t[inner], meas[inner]

    def cost(tau: float, sub: slice = slice(None)) -> float:
        fa = mp.frame_at(ti[sub] - tau)
        return float(np.sum(_lsq(mi[sub], predict(fa))[2] ** 2))

    # coarse: the least-squares residual on a grid of shifts, over a subsample
    sub = slice(None, None, max(1, int(ti.shape[0] // COARSE_SAMPLES)))
    n_grid = int(min(COARSE_SHIFTS, 2 * lim / step + 1)) | 1
    grid = np.linspace(-lim, lim, n_grid)
    costs = [cost(float(g), sub) for g in grid]
    tau0 = float(grid[int(np.argmin(costs))])
    spacing = float(grid[1] - grid[0]) if n_grid > 1 else step
    # fine: a bounded scalar minimisation within a grid spacing, every sample
    res = minimize_scalar(cost, bounds=(tau0 - spacing, tau0 + spacing), method="bounded",
                          options={"xatol": step * 1e-3})
    tau = float(res.x)
    fa = mp.frame_at(ti - tau)
    p = predict(fa)
    k, _, resid = _lsq(mi, p)
    # d/dt of the prediction, for the standard error: numerical over ±step/2
    dp = (predict(mp.frame_at(ti - tau + step / 2)) - predict(mp.frame_at(ti - tau - step / 2))
          ) / step
    s2 = float(np.sum(k * k * dp * dp))
    sig_c = float(np.sqrt(np.mean(resid * resid)))
    bw = max(s.margin for s in mp.segments) / 6.0
    n_corr = max(1.0, 2.0 * bw / step)  # the derived part of the residual is correlated
    sigma = sig_c * np.sqrt(n_corr) / np.sqrt(s2) if s2 > 0 else float("inf")
    sig = abs(tau) > OFFSET_SIGMAS * sigma and abs(tau) > OFFSET_MIN_STEPS * step
    return Offset(tau, float(sigma), bool(sig), step)


# -- one measured vector -----------------------------------------------------------------
def check_vector(mp: Mapped, name: str, source: str, t_ns: Array, meas: Array,
                 readings: list[Reading], unit: str, *, axes: str, fit_bias: bool = False,
                 offset: Offset | None = None, gravity: Array | None = None,
                 quantity_note: str = "") -> MeasuredResult:
    """Judge one measured vector against its claimed reading and name the one that fits best.

    Parameters
    ----------
    mp : Mapped
        The mapped log.
    name, source : str
        The vector and its stream, for the line.
    t_ns : (M,) int64
        Its stamps, ns.
    meas : (M, 3) float64
        The measured vector.
    readings : list of Reading
        ``readings[0]`` the claimed reading, the others the usual mistakes.
    unit : str
        Its unit, for the line.
    axes : str
        The axes it is expressed in, for the line.
    fit_bias : bool, optional
        Fit and remove a bias and scale (a gyro) before judging.
    offset : Offset, optional
        The stream's time offset, applied to the derived quantity.
    gravity : (3,) float64, optional
        g in S, m/s², for the accelerometer's readings.
    quantity_note : str, optional
        A note on the quantity, for the diagnosis.

    Returns
    -------
    MeasuredResult
        RMS residual against :data:`K_NOISE` · sqrt(σ_m² + σ_d²), the diagnosis and figures.

    Notes
    -----
    Each measured vector is compared at its own stamps with its *claimed* reading:

    - an odometry ``twist.linear`` = ∂S b in S' components (REP 105; a TwistStamped in its header
      frame, EuRoC ``v_RS_R`` in S components), ``twist.angular`` = ω in the same axes;
    - an IMU's ``angular_velocity`` = ω in IMU axes, ``linear_acceleration`` = the specific force
      ``f = a − g`` at the IMU point in IMU axes (REP 145), with
      ``a = b̈_S + ω̇×r' + ω×(ω×r')`` (7.6a) (the IMU fixed in S': v' = a' = 0).

    Tolerance: ``K_NOISE · sqrt(σ_m² + σ_d²)`` on the RMS of the residual, where ``σ_m`` is the
    measured series' own white noise (from its second differences, robustly: median of the
    squares) and ``σ_d`` the derived quantity's noise, the change of the derived quantity when the
    pose is perturbed by noise of the level the pose's smoothing fit leaves (one parametric
    bootstrap draw, fitted with the same λ).  No float64 rounding enters.

    Diagnosis: the usual mistakes are tried as other readings (the other basis, ∂S' b for ∂S b,
    the sign, the lever-arm terms left out, gravity left out or with the wrong sign) and the
    one that fits best is named, with how much better or worse it fits.  For an IMU (a
    stream stamped apart from the pose) the time offset is estimated (the least-squares gyro
    residual over a grid of shifts, then a bounded scalar minimisation of the least-squares
    residual, sub-sample) with its uncertainty; a significant offset fails.  The gyro's bias
    and scale are fitted (least squares) and reported; the bias is removed before judging.
    """
    claimed = readings[0]
    res = MeasuredResult(name, "measured", quantity=claimed.quantity, source=source,
                         basis=claimed.basis, axes=axes, unit=unit,
                         gravity=None if gravity is None else gravity.tolist())
    t = mp.seconds(t_ns)
    order = np.argsort(t, kind="stable")
    t, meas = t[order], np.asarray(meas, dtype=np.float64)[order]
    at_knots = t.shape[0] == mp.n and np.array_equal(t, mp.t)
    f = mp.at_knots() if at_knots else mp.frame_at(t)  # a twist of the pose's own messages
    ok = f.ok & np.isfinite(meas).all(axis=1)
    res.not_judged = int((~ok).sum())
    if ok.sum() < 8:
        res.status, res.detail = "skip", (f"{source}: {int(ok.sum())} samples within the "
                                          "pose's segments: nothing to judge")
        return res
    tj, mj = t[ok], meas[ok]
    res.samples = int(ok.sum())
    # the claimed reading on every sample; the other readings and the derived noise on at
    # most SUBSAMPLE of them (a figure of merit needs no more)
    stride = max(1, t.shape[0] // SUBSAMPLE)
    if at_knots:
        f_s, fb_s = mp.at_knots(False, stride), mp.at_knots(True, stride)
    else:
        f_s, fb_s = mp.frame_at(t[::stride]), mp.frame_at(t[::stride], boot=True)
    ok_s = ok[::stride]
    m_s = meas[::stride][ok_s]
    p0 = claimed.predict(f)[ok]
    b0 = (mj - p0).mean(axis=0) if fit_bias else np.zeros(3)
    rms0 = _rms(mj - p0 - b0)
    rows = [(claimed, p0, b0, rms0)]
    p0_s = claimed.predict(f_s)[ok_s]
    rms0_s = _rms(m_s - p0_s - b0)
    for r in readings[1:]:
        p = r.predict(f_s)[ok_s]
        bias = (m_s - p).mean(axis=0) if fit_bias else np.zeros(3)
        # scaled to the full set's claimed figure, so that the ratios are the subsample's
        scale = rms0 / rms0_s if rms0_s > 0 else 1.0
        rows.append((r, p, bias, _rms(m_s - p - bias) * scale))
    resid = mj - p0 - b0
    signal = _rms(p0)
    sigma_m = white_noise(mj)
    sigma_d = _rms(claimed.predict(fb_s)[ok_s] - p0_s)
    tol = K_NOISE * float(np.hypot(sigma_m, sigma_d))
    mag = np.linalg.norm(resid, axis=1)
    iw = int(np.argmax(mag))
    res.rms, res.worst, res.t_worst = rms0, float(mag[iw]), float(tj[iw])
    res.t, res.residual, res.tolerance = tj, mag, np.full(mag.shape, tol)
    res.measured, res.derived = mj, p0 + b0
    res.signal_rms = signal
    res.rms_rel = rms0 / signal if signal > 0 else float("inf")
    res.worst_rel = res.worst / signal if signal > 0 else float("inf")
    res.noise_measured, res.noise_derived, res.tol = sigma_m, sigma_d, tol
    res.ratio = rms0 / tol if tol > 0 else (0.0 if rms0 == 0 else float("inf"))
    res.readings = [{"reading": r.label, "quantity": r.quantity, "basis": r.basis,
                     "sign": r.sign, "lever_arm": r.lever_arm, "rms": rms}
                    for r, _, _, rms in rows]
    best_i = int(np.argmin([row[3] for row in rows]))
    rb = rows[best_i][0]
    res.best = {"reading": rb.label, "quantity": rb.quantity, "basis": rb.basis,
                "sign": rb.sign, "lever_arm": rb.lever_arm, "rms": rows[best_i][3]}
    if gravity is not None:
        res.best["gravity"] = rb.gravity
    if fit_bias:
        k, c, _ = _lsq(mj, p0)
        res.bias = b0.tolist()
        res.scale = k
    if offset is not None:
        res.time_offset = {"value": offset.tau, "sigma": offset.sigma,
                           "significant": offset.significant}
    wrong = best_i != 0 and rows[best_i][3] * BETTER < rms0
    res.failures = int(wrong or res.ratio > 1.0)
    res.status = "fail" if res.failures else "pass"
    res.cause = None if res.status == "pass" else "unknown"
    res.detail = _diagnosis(res, rows, best_i, unit, quantity_note, fit_bias)
    return res


def _diagnosis(res: MeasuredResult, rows: list[tuple[Reading, Array, Array, float]],
               best_i: int, unit: str, note: str, fit_bias: bool) -> str:
    r0, _, _, rms0 = rows[0]
    sig = res.signal_rms
    fig = (f"rms {_fmt(rms0, unit)} ({_pct(rms0 / sig)}), worst {_fmt(res.worst, unit)} "
           f"({_pct(res.worst_rel)}) at t={res.t_worst:.6g} s, tol {_fmt(res.tol, unit)}")
    extra = ""
    if fit_bias and res.bias is not None:
        extra = (f"; bias ({', '.join(f'{b:.2g}' for b in res.bias)}) {unit}, "
                 f"scale {res.scale:.4g}")
    if res.not_judged:
        extra += f"; {res.not_judged} samples outside the pose's segments not judged"
    if best_i == 0:
        others = sorted(rows[1:], key=lambda r: r[3])
        if not others:
            return f"{res.source} = {r0.label}{note}: {fig}{extra}"
        alt, _, _, rms_a = others[0]
        how = (f"{rms_a / rms0:.3g}x worse" if rms0 > 0 else "worse")
        if rms0 > 0 and rms_a / rms0 < 1.05:
            how = "as well (the motion does not tell them apart)"
        verdict = "" if res.status == "pass" else " — above the noise tolerance"
        return (f"{res.source} = {r0.label}{note}: {fig}; read as {alt.label} it fits {how}"
                f"{verdict}{extra}")
    rb, _, _, rms_b = rows[best_i]
    if res.status == "pass" and rms0 < 1.05 * rms_b:
        return (f"{res.source} = {r0.label}{note}: {fig}; read as {rb.label} it fits as well "
                f"(the motion does not tell them apart){extra}")
    if res.status == "pass":
        return (f"{res.source} = {r0.label}{note}: {fig}; {rb.label} fits "
                f"{rms0 / rms_b:.3g}x better, within the noise{extra}")
    why = f" — {rb.mistake}" if rb.mistake and rb.mistake not in rb.label else ""
    return (f"{res.source} fits {rb.label}{why}: rms {_fmt(rms_b, unit)} "
            f"({_pct(rms_b / sig)}); as {r0.label}{note}: {fig}, {rms0 / rms_b:.3g}x worse"
            f"{extra}")


# -- every measured vector of a mapped log -----------------------------------------------
def check_measured(mp: Mapped) -> list[MeasuredResult | CheckResult]:
    """The ``measured`` lines of a mapped log.

    Parameters
    ----------
    mp : Mapped
        The mapped log.

    Returns
    -------
    list of MeasuredResult or CheckResult
        Its twists and IMUs, the IMU time offsets, and the stamp issues of the pose.
    """
    out: list[MeasuredResult | CheckResult] = []
    pose = mp.pose
    if mp.issues:
        out.append(CheckResult("pose stamps", "mapping", "pass", detail="; ".join(mp.issues)))
    for tw in mp.twists:
        basis = "Sp" if tw.frame == pose.child else "S"
        conv = ("REP 105" if mp.log.format in ("ros2-mcap", "rosbag2", "ros1-bag")
                and basis == "Sp" else f"{tw.frame} axes")
        if tw.linear is not None:
            out.append(check_vector(mp, f"{tw.linear_field} = ∂S b", tw.linear_field, tw.t_ns,
                                    tw.linear, linear_readings(basis, conv), "m/s",
                                    axes=tw.frame))
        if tw.angular is not None:
            out.append(check_vector(mp, f"{tw.angular_field} = ω", tw.angular_field, tw.t_ns,
                                    tw.angular, angular_readings(basis, conv), "rad/s",
                                    axes=tw.frame))
    for m in mp.mounts:
        imu = m.imu
        t = mp.seconds(imu.t_ns)
        order = np.argsort(t, kind="stable")
        offset = None
        if imu.angular_velocity is not None:
            gyro = gyro_readings(m)[0]
            offset = estimate_offset(mp, t[order], np.asarray(imu.angular_velocity)[order],
                                     gyro.predict)
        elif imu.linear_acceleration is not None:
            acc = accel_readings(m, mp.gravity)[0]
            offset = estimate_offset(mp, t[order],
                                     np.asarray(imu.linear_acceleration)[order], acc.predict)
        if imu.angular_velocity is not None:
            out.append(check_vector(mp, f"{imu.angular_field} = ω", imu.angular_field,
                                    imu.t_ns, imu.angular_velocity, gyro_readings(m), "rad/s",
                                    axes=m.frame, fit_bias=True, offset=offset))
        if imu.linear_acceleration is not None:
            note = f", r' = ({', '.join(f'{x:.3g}' for x in m.lever_arm)}) m"
            out.append(check_vector(mp, f"{imu.linear_field} = a − g", imu.linear_field,
                                    imu.t_ns, imu.linear_acceleration,
                                    accel_readings(m, mp.gravity), "m/s²", axes=m.frame,
                                    offset=offset, gravity=mp.gravity, quantity_note=note))
        if offset is not None:
            out.append(_offset_line(imu.source, offset))
    return out


def _offset_line(source: str, off: Offset) -> MeasuredResult:
    ms = 1e3
    res = MeasuredResult(f"{source} time offset", "measured", quantity="t", source=source,
                         unit="s", time_offset={"value": off.tau, "sigma": off.sigma,
                                              "significant": off.significant},
                         samples=1, worst=abs(off.tau),
                         tol=max(OFFSET_SIGMAS * off.sigma, OFFSET_MIN_STEPS * off.step))
    res.ratio = res.worst / res.tol if res.tol > 0 else 0.0
    res.failures = int(off.significant)
    res.status = "fail" if off.significant else "pass"
    how = ("significant: the stream is offset in time from the pose" if off.significant
           else "not significant")
    res.detail = (f"{source} stamps − pose stamps = {off.tau * ms:+.3g} ms ± "
                  f"{off.sigma * ms:.2g} ms (sample step {off.step * ms:.3g} ms): {how}")
    return res


def measured_report(mp: Mapped, source: str | None = None) -> Report:
    """A :class:`Report` of the ``measured`` lines alone.

    Parameters
    ----------
    mp : Mapped
        The mapped log.
    source : str, optional
        The report's source, default the log's path.

    Returns
    -------
    Report
    """
    return Report(source or str(mp.log.path), mp.n, list(check_measured(mp)))
