"""Judging one measured stream by its increments: the fits, the error model, the decision.

:func:`fits` evaluates every reading over the stream's intervals (with its bias), :func:`noise`
is the error model's tolerance from those residuals, :func:`decide` the verdict from the
readings' fit statistics and the estimates (docs/checks.md, "6. measured", Decisions).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rotframes.kinematics import Array

from . import error_model as em
from .compare import ACCEL_RESOLUTION, ANGULAR_RESOLUTION, LINEAR_RESOLUTION, Design
from .estimates import BIAS_LIMIT, SIGMAS, Estimate, bias_matrix, correlation_length, fit_bias
from .kernels import finite_rows, median, row_sq
from .readings import Reading

#: a cause is named when its reading fits within tolerance (or fits this many times better
#: than the claimed reading) ...
CAUSE_VS_CLAIMED = 3.0
#: a decisive estimate's reading (or the preferred turned axes) takes a discrete reading's place
#: when it fits this many times better (the preferred one: no worse than this)
CAUSE_VS_RUNNER_UP = 2.0
#: readings the data cannot tell apart (:func:`ties`) are named in this order, the physically
#: simpler or more common first (docs/checks.md, Decisions): one term of the accelerometer's
#: f = a − g (gravity's sign, gravity left out) touches that stream alone and is the commonest
#: driver convention; a named axes convention (FRD/FLU, NED/ENU, a parent frame's axes) is a
#: proper rotation a writer picks by name; a whole-vector sign is a reflection (det −1) that no
#: right-handed frame or mount produces; the mount as the data fit it is an estimate that fits
#: whatever a discrete convention fits (a 180° turn about x is FLU), so it comes last
TIE_ORDER = ("gravity sign", "gravity missing", "basis", "derivative frame", "sign",
             "imu rotation", "lever arm")
#: an offset beyond the timing allowance by this many σ fails
OFFSET_SIGMAS = 3.0
#: the causes of the mount as the data fit it (:func:`.measured._mount_readings`)
MOUNT_CAUSES = ("lever arm", "imu rotation")
#: a reading is told apart from the claimed one on at least this many intervals, and this
#: fraction of them (a few intervals of noise beyond the tolerance are chance, not motion)
MIN_ACTIVE = 8
ACTIVE_FRACTION = 0.05
#: the resolution of the pose's increments the intervals are chosen for (rate units)
RESOLUTION = {"angular": ANGULAR_RESOLUTION, "linear": LINEAR_RESOLUTION,
              "accel": ACCEL_RESOLUTION}
#: a stream is judged when the pose's motion is at least this many times the noise of the
#: increments (:func:`excitation`): the tolerance's own multiple of σ (docs/checks.md)
MIN_MOTION = em.K_NOISE


@dataclass
class Cand:
    """A reading's fit over the intervals: its residual (K, 3), bias, q and spikes."""

    reading: Reading
    e: Array
    bias: Array
    q: float = 0.0
    spikes: int = 0
    rms: float = 0.0
    sep: float = float("inf")  # intervals where it is told apart from the claimed reading
    r: Array | None = None  # |e_k / tol_k| per interval
    lr: float = 0.0  # the likelihood ratio against the claimed reading, as χ²
    rms_all: float = 0.0  # the residual's RMS over every interval (excited or not)


@dataclass
class Noise:
    """The error model of a stream: σ (3,), the tolerance (K, 3) and its terms."""

    sigma: Array
    tol: Array
    lag: float
    jitter: float
    pose: Array
    spread: Array
    terms: dict[str, float] = field(default_factory=dict)


def _lag(d: Design) -> int:
    """Intervals apart that share no sample (the windows of an acceleration overlap)."""
    return 2 if d.kind == "accel" else 1


def fits(d: Design, readings: list[Reading], kind: str, sigma: Array | None = None,
         tau: float = 0.0, turn: bool = True) -> list[Cand]:
    """Every reading's residual over the intervals, its bias fitted (weights 1/σ²).

    Parameters
    ----------
    d : Design
        The stream's intervals.
    readings : list of Reading
        The claimed reading first.
    kind : str
        ``"gyro"``, ``"accel"`` or a twist's (no bias).
    sigma : (3,) float64, optional
        The noise (equal weights without).
    tau : float, optional
        The stamps' offset to take (s).
    turn : bool, optional
        The attitude at the shifted times too (:func:`.estimates.offset`).

    Returns
    -------
    list of Cand
    """
    w = np.ones(3) if sigma is None else 1.0 / np.maximum(sigma, 1e-300) ** 2
    M = bias_matrix(d, kind)
    limit = BIAS_LIMIT.get(kind, 0.0)
    out = []
    for r in readings:
        e = d.measured(r, tau, turn) - d.pose_at(r.lever)
        mm = M if limit > 0 else None
        if mm is None:  # no bias to fit (nor its spikes to set aside): the residual itself
            out.append(Cand(r, np.where(d.mask, e, 0.0) if d.mask is not None else e,
                            np.zeros(3)))
            continue
        b, fb = fit_bias(e, mm, w, limit)
        # the bias again without the spikes (a glitch of the pose must not move it)
        sp = em.spikes(np.sqrt(row_sq(e - fb, w)))
        if sp.any():
            b, _ = fit_bias(e[~sp], mm[~sp], w, limit)
            fb = mm @ b
        e = e - fb
        if d.mask is not None:
            e = np.where(d.mask, e, 0.0)
        out.append(Cand(r, e, b))
    return out


def noise(d: Design, cands: list[Cand], h_pose: float, jitter: float) -> Noise:
    """The tolerance of the stream's increments (:func:`.error_model.tolerance`).

    σ_c is the largest of: the smallest white spread over the readings
    (:func:`.error_model.spread`: the reading that fits has only noise left), the pose's own
    noise through the increment, and the robust RMS of the best reading's residual (what no
    reading explains — an estimator's slow disagreement between its velocity and its
    position, a filter's lag — is held against none of them).
    """
    lag = _lag(d)
    spreads = np.stack([em.spread(c.e, lag, d.mask) for c in cands])
    fin = np.isfinite(spreads).all(axis=0)
    best = int(np.argmin(np.sum(np.where(fin, spreads, 0.0) ** 2, axis=1)))
    spread = spreads[best]
    # an acceleration's mean residual is no noise, lag nor slow disagreement (a pose's second
    # differences average to Δv/T ≈ 0 over a log): it is held against the reading, not absorbed
    rms = np.stack([_rms_c(c.e, d.mask, centred=d.kind == "accel") for c in cands])
    floor = rms[int(np.argmin(np.sum(np.where(fin, rms, 0.0) ** 2, axis=1)))]
    sigma = np.maximum(np.maximum(spread, d.noise_pose), floor)
    # a component left out everywhere: any finite σ (its residual is masked)
    sigma = np.where(np.isfinite(sigma), sigma, float(np.max(sigma[fin])) if fin.any() else 1.0)
    # a component with no noise at all (a planar robot's z): a thousandth of the largest
    sigma = np.maximum(sigma, 1e-3 * max(float(np.max(sigma)), 1e-12))
    P = d.pose_at(None)
    rate = d.pose_rate()
    delta = d.timing()  # one step of the slower stream (a sample at its stamp: .point)
    tol = em.tolerance(sigma, rate, delta, jitter, np.linalg.norm(P, axis=1))
    return Noise(sigma, tol, delta, jitter, d.noise_pose, spread, {"floor": float(np.max(floor))})


def _rms_c(e: Array, mask: Array | None, centred: bool = False) -> Array:
    """The robust RMS of each component of a residual (inf for one never judged), about its
    median with ``centred``."""
    out = np.full(e.shape[1], np.inf)
    for c in range(e.shape[1]):
        ok = np.isfinite(e[:, c]) if mask is None else mask[:, c] & np.isfinite(e[:, c])
        n = int(ok.sum())
        if n > 4:
            x = e[:, c] if n == ok.shape[0] else e[ok, c]
            out[c] = em.robust_rms(x - median(x) if centred else x)[0]
    return out


def score(cands: list[Cand], nz: Noise, mask: Array | None = None) -> Array:
    """Each reading's q, spikes, RMS and separation from the claimed reading, in place.

    The intervals where a reading's residual differs from the claimed one's by more than the
    tolerance are where the two can be told apart (``active``); ``sep`` counts them.  The
    *excited* intervals are those where some reading can be told apart (at least
    :data:`MIN_ACTIVE` of them): q is the robust RMS of |e_k / tol_k| over them (over every
    interval when none is excited), so the motion judges a log mostly at rest where it moves.

    Returns
    -------
    (K,) bool
        The excited intervals.
    """
    e0 = cands[0].e
    K = e0.shape[0]
    excited = np.zeros(K, bool)
    need = max(MIN_ACTIVE, ACTIVE_FRACTION * K)
    for c in cands[1:]:
        act = em.ratio(c.e - e0, nz.tol, mask) > 1.0
        c.sep = float(act.sum())
        if c.sep >= need:
            excited |= act
        else:
            c.sep = min(c.sep, MIN_ACTIVE - 1.0)  # not told apart
    judged = excited if excited.any() else np.ones(K, bool)
    r0 = em.ratio(e0, nz.tol, mask)
    keep = judged & ~em.spikes(np.where(judged, r0, 0.0))
    z0 = np.where(mask, e0, 0.0) / nz.sigma if mask is not None else e0 / nz.sigma
    n_keep = int(keep.sum())
    z0k2 = z0[keep] ** 2
    n0 = correlation_length(z0[keep]) if n_keep > 8 else 1.0
    for c in cands:
        r = r0 if c is cands[0] else em.ratio(c.e, nz.tol, mask)
        c.r = r
        c.q, c.spikes = em.robust_rms(r[judged])
        ok = finite_rows(c.e) & judged
        c.rms = float(np.sqrt(np.mean(row_sq(c.e[ok])))) if ok.any() else 0.0
        fin = finite_rows(c.e)
        c.rms_all = float(np.sqrt(np.mean(row_sq(c.e[fin])))) if fin.any() else 0.0
        # the χ² drop from the claimed reading to this one in the noise σ (not the
        # tolerance, which allows the timing and scale effects), per independent value
        # (n_c the shorter correlation length of the two residuals: white where one fits)
        z = np.where(mask, c.e, 0.0) / nz.sigma if mask is not None else c.e / nz.sigma
        zk = z[keep]
        n_c = correlation_length(zk, cap=n0) if n_keep > 8 else 1.0
        c.lr = float(np.sum(z0k2 - zk ** 2) / n_c)
    cands[0].sep = 0.0
    return excited


@dataclass
class Decision:
    """The verdict: ``status``, the cause (None when it passes), the reading it rests on,
    the readings that tie with it, and why (for a stream not judged)."""

    status: str
    cause: str | None
    best: Cand
    runner: Cand | None
    tie: list[Cand] = field(default_factory=list)
    why: str = ""


def excitation(d: Design, kind: str, e: Array | None = None, best: Array | None = None
               ) -> tuple[float, float, float]:
    """How far the pose's motion stands above the noise its increments and the stream's carry.

    ``signal``: the robust RMS (:func:`.error_model.robust_rms`) of the pose's increments P_k
    (a gyro's about their median: its bias is fitted, so a constant rate tells nothing).
    ``noise``, per component, the larger of

    - the noise model: √(σ_P² + σ_m² h_m / T), σ_P the pose's own noise through the
      increment (:attr:`.compare.Design.noise_pose`) and σ_m the stream's white noise per
      sample (its second differences: var Δ²m = 6 σ_m² for white noise), averaged over an
      interval of T (median) by h_m/T samples;
    - the increments' own white spread, √(spread(P)² + spread(Y)²) (:func:`.error_model.spread`:
      a pose's noise that is not white at its own rate, an estimator's, shows there), but no
      more than what the best reading leaves (``best``, its residual: a stream that follows its
      pose is excited whatever the increments' spread);

    both summed over the judged components.

    Parameters
    ----------
    d : Design
    kind : str
    e : (K, 3) float64, optional
        The claimed reading's residual (Y = e + P).
    best : (K, 3) float64, optional
        The best reading's residual.

    Returns
    -------
    ratio, signal, noise : float
        ``signal / noise`` (inf without noise), and the two.
    """
    P = d.pose_at(None)
    mask = d.mask if d.mask is not None else np.ones(P.shape, bool)
    Pc = P - np.median(P, axis=0) if kind == "gyro" else P
    m = d.m
    d2 = m[2:] - 2.0 * m[1:-1] + m[:-2] if m.shape[0] > 2 else np.zeros((1, 3))
    sm = np.median(np.abs(d2 - np.median(d2, axis=0)), axis=0) / em.MAD_NORMAL / np.sqrt(6.0)
    T = float(np.median(d.norm)) if d.K else 1.0
    # the stream's components are its own axes; the increments' are S' or S: the noise of
    # one axis is shared alike (the IMU's or the twist's axes turned by C), so its mean is used
    avg = float(np.sqrt(np.mean(sm * sm) * d.h_stream / max(T, 1e-12)))
    lag = _lag(d)
    cap = _rms_c(best, d.mask) if best is not None else None
    if e is not None:
        sp = np.hypot(em.spread(P, lag, d.mask), em.spread(e + P, lag, d.mask))
        if cap is not None:
            sp = np.minimum(sp, cap)
    else:
        sp = np.zeros(3)
    if d.point:
        # a stream slower than its pose, each sample at its own stamp (.point): its own noise
        # is white at its rate and independent of the pose's increments (a decimated series'
        # vibration aliased); the estimates' σ and the readings' χ² count it.  What the motion
        # must stand above is the pose's own noise through its increment, which a pose
        # estimated from this sensor may share with it (docs/checks.md)
        avg, sp, cap = 0.0, np.zeros(3), None
    sig2 = noise2 = 0.0
    for c in range(3):
        ok = mask[:, c] & np.isfinite(Pc[:, c])
        if ok.sum() < MIN_ACTIVE or not np.any(Pc[ok, c]):
            continue  # a component never judged, or held at zero (a planar robot's)
        sig2 += em.robust_rms(Pc[ok, c])[0] ** 2
        model = float(d.noise_pose[c]) ** 2 + avg * avg
        n2 = max(model, float(sp[c]) ** 2 if np.isfinite(sp[c]) else 0.0)
        if cap is not None and np.isfinite(cap[c]):
            n2 = min(n2, float(cap[c]) ** 2)  # E|e|² = noise² + misfit²: no more than it
        noise2 += n2
    sig, noise = float(np.sqrt(sig2)), float(np.sqrt(noise2))
    # no less than the resolution the intervals were chosen for (the pose's noise through an
    # increment below it, :mod:`.compare`): an estimator's drift that is not white noise at
    # the pose's rate (a baro's z at rest) escapes the noise estimates, not that resolution
    noise = max(noise, RESOLUTION.get(d.kind, 0.0))
    return (sig / noise if noise > 0 else float("inf")), sig, noise


def decide(cands: list[Cand], extra: list[Cand], scale: Estimate | None,
           off: Estimate | None, lag: float, prefer: str = "",
           motion: tuple[float, float, float] | None = None,
           device_late: bool = False) -> Decision:
    """The verdict of a stream from its readings' fits and its estimates.

    1. Excitation: with ``motion`` (:func:`excitation`) below :data:`MIN_MOTION` the pose
       does not move beyond the noise of the increments, and the stream is ``not judged``
       whatever its fits and estimates say (what is told apart is noise: a pose estimated
       from this very sensor reproduces its noise and its bias's wander) — unless a discrete
       reading (not the estimates' nor the mount's) decides by its own χ²: it fits where the
       claimed one does not, its χ² drop per independent value exceeds SIGMAS², its residual
       over every interval is :data:`CAUSE_VS_CLAIMED` times below the claimed one's, and it
       is decisively better than the estimates' readings (docs/checks.md, Near rest).  The
       alternatives
       the motion tells from the claimed reading are those whose residual differs from its
       by more than the tolerance on at least :data:`MIN_ACTIVE` intervals (``sep``,
       :func:`score`); with none, no decisive estimate and the claimed reading fitting, the
       stream is ``not judged``.
    2. The claimed reading fails when q > 1, when its scale is pinned (> :data:`SIGMAS` σ)
       beyond 1 ± :data:`.error_model.REL_TOL` (and positive: a negative gain is a sign or
       an axes convention, judged by those readings' own χ²), or its offset is pinned and
       beyond the timing allowance (:meth:`.compare.Design.timing`: one step of the slower
       stream, a filter's output may lag by up to a step) by more than
       :data:`OFFSET_SIGMAS` σ.  The estimates' σ are sandwich errors from
       their own residuals (:mod:`.estimates`): the likelihood-ratio test of the nominal
       value, (k̂ − 1)²/σ_k² > SIGMAS², counted in independent increments.  An offset's
       reading (the claimed one at τ̂) must also fit decisively better than the claimed one
       (its χ² drop per independent value > SIGMAS², :func:`score`): a shift that only
       rearranges noise or a slow estimator's disagreement is no offset.
    3. A failing stream's cause: the best distinguishable discrete reading (the usual
       mistakes, the mount as the data fit it) when the claimed one fails and it fits (q ≤ 1),
       or it fits :data:`CAUSE_VS_CLAIMED` times better than the claimed; two the data
       cannot tell apart (χ² per independent value within SIGMAS², :func:`ties`) tie, the
       simpler named first (:data:`TIE_ORDER`), unless one is ``prefer`` (an IMU's turned
       axes when no mount was given).  A decisive estimate's reading takes its place only
       when it fits :data:`CAUSE_VS_RUNNER_UP` times better (a sign flip is also a scale of −1: the
       discrete reading names it).  With no discrete reading, the decisive estimate is the
       cause (the more decisive of the two, in σ); else ``unknown``.  The mount as the data
       fit it (its readings exist only where the estimate is pinned and beyond the mount's
       allowance), told apart and decisively better (χ² drop > SIGMAS²), fails the claimed
       mount even where the claimed reading fits.

    ``device_late``: the offset ``off`` is the device's, and its gyro's line failed on it (an
    accelerometer on the gyro's clock): it fails this stream too unless this stream's own
    data contradict it (its shifted reading fits decisively worse, χ² drop < −SIGMAS²).
    """
    claimed = cands[0]
    if motion is not None and motion[0] < MIN_MOTION:
        # too little motion to pin a scale or an offset; a discrete reading is another
        # hypothesis, decided by its own χ² against the claimed one's (docs/checks.md, Near rest)
        # and decisively better than the estimates' readings too (an offset that fits better
        # is the likelier mistake, which this motion cannot judge: a 20 ms lag at rest leaves
        # the claimed reading q 1.1 and a sign flip fitting 4x better)
        est_r = [c for c in cands[1:] + extra if c.reading.cause in ("scale", "time offset")]
        # ... and the log as a whole: its residual over every interval CAUSE_VS_CLAIMED times
        # the claimed one's (the excited intervals of a log at rest may be a few moments)
        rest = [c for c in cands[1:] + extra
                if c.reading.cause not in ("scale", "time offset", *MOUNT_CAUSES)
                and c.lr > SIGMAS ** 2 and _fits(claimed, c)
                and claimed.rms_all >= CAUSE_VS_CLAIMED * c.rms_all
                and all(e.q > c.q and c.lr - e.lr > SIGMAS ** 2 for e in est_r)]
        if rest:
            return _discrete(claimed, rest, min(rest, key=lambda c: c.q), prefer)
        return Decision("not judged", None, claimed, None,
                        why=f"the motion ({motion[1]:.2g} rms) is within {MIN_MOTION:g}x the "
                        f"increments' own noise ({motion[2]:.2g})")
    est_causes = ("scale", "time offset")
    alts = [c for c in cands[1:] + extra if c.sep >= MIN_ACTIVE
            and c.reading.cause not in est_causes]
    # an estimate pinned (> SIGMAS σ) and beyond the allowance fails the stream
    # (a scale is a gain: a negative one is no scale but a sign or an axes convention, which
    # the discrete readings test by their own χ²; it pins nothing as a scale)
    k_bad = bool(scale is not None and scale.significant and scale.value > 0.0
                 and abs(scale.value - 1.0) > em.REL_TOL)
    lr = {c.reading.cause: c.lr for c in extra}
    late = bool(off is not None and off.significant
                and abs(off.value) - OFFSET_SIGMAS * off.sigma > lag
                and (lr.get("time offset", 0.0) > SIGMAS ** 2 or (
                    device_late and lr.get("time offset", -np.inf) > -SIGMAS ** 2)))
    # the mount as the data fit it, told apart and decisively better: the claimed mount fails
    # (pinned and beyond the mount's allowance by construction; decisive by its χ² drop, as
    # a scale or an offset is: the tolerance's floor may hide its intervals' separation)
    mount_bad = [c for c in extra if c.reading.cause in MOUNT_CAUSES and c.lr > SIGMAS ** 2]
    alts += [c for c in mount_bad if all(c is not a for a in alts)]
    if not alts and not k_bad and not late:  # no excitation: nothing is pinned by the motion
        if claimed.q <= 1.0:
            pin = (f"; scale {scale.value:.3g} ± {scale.sigma:.2g}, "
                   + ("negative: a sign its readings do not tell apart"
                      if scale.significant and scale.value <= 0.0 else "not pinned")
                   if scale is not None and np.isfinite(scale.sigma) else "")
            return Decision("not judged", None, claimed, None,
                            why=f"its readings fit alike within the residual's spread{pin}")
        return Decision("fail", "unknown", claimed, None)
    if claimed.q <= 1.0 and not k_bad and not late and not mount_bad:
        return Decision("pass", None, claimed, None)
    # the decisive estimates, the more decisive first (their χ² in σ)
    ests: list[tuple[float, str]] = []
    if k_bad and scale is not None:
        ests.append((abs(scale.value - 1.0) / scale.sigma, "scale"))
    if late and off is not None:
        ests.append((abs(off.value) / off.sigma, "time offset"))
    ests.sort(reverse=True)
    est_c = [next((c for c in extra if c.reading.cause == name), None) for _, name in ests]
    fit = [c for c in alts if (c.q <= 1.0 and claimed.q > 1.0)
           or claimed.q >= CAUSE_VS_CLAIMED * c.q or any(
               c is m and all(e is None or m.q * CAUSE_VS_RUNNER_UP < e.q for e in est_c)
               for m in mount_bad)]
    if fit:
        best = min(fit, key=lambda c: c.q)
        better_est = [c for c in est_c if c is not None and c.q * CAUSE_VS_RUNNER_UP < best.q]
        if not better_est:
            return _discrete(claimed, alts, best, prefer)
    if ests:
        name = ests[0][1]
        rd = est_c[0] if est_c[0] is not None and est_c[0].q < claimed.q else claimed
        others = [c for c in alts if c.q <= 1.0]
        return Decision("fail", name, rd, min(others, key=lambda c: c.q) if others else None)
    best = min(alts, key=lambda c: c.q)
    others = [c for c in alts if c.reading.cause != best.reading.cause]
    runner = min(others, key=lambda c: c.q) if others else None
    # no mount given and the data's axes pinned away from the ones assumed: whatever else is
    # wrong, the axes are (one mount explains what it can of both streams), named first
    turn = [c for c in alts if prefer and c.reading.cause == prefer and c.q < claimed.q]
    if turn:
        return Decision("fail", prefer, min(turn, key=lambda c: c.q), runner)
    return Decision("fail", "unknown", best, runner)


def _discrete(claimed: Cand, alts: list[Cand], best: Cand, prefer: str) -> Decision:
    """The cause of a failing stream among its discrete readings (``best`` the one that fits
    best): the preferred one if it fits alike, and the readings of other causes the data
    cannot tell from it (:func:`ties`), the physically simpler first (:data:`TIE_ORDER`)."""
    pref = [c for c in alts if prefer and c.reading.cause == prefer and c.q <= 1.0
            and c.q <= CAUSE_VS_RUNNER_UP * best.q]
    if pref:
        best = pref[0]
    others = [c for c in alts if c.reading.cause != best.reading.cause]
    runner = min(others, key=lambda c: c.q) if others else None
    # the preferred turned axes (no mount given) explain the gyro's line too, which the
    # accelerometer's other readings do not: no tie at the IMU's level
    tied = [] if pref else ties(best, [c for c in others if _fits(claimed, c)])
    if tied:  # the simpler explanation of the same data first
        group = sorted([best, *tied], key=_precedence)
        best, tied = group[0], [c for c in group[1:]
                                if c.reading.cause != group[0].reading.cause]
    return Decision("fail", best.reading.cause or "unknown", best, runner,
                    tie=_one_per_cause(tied))


def _fits(claimed: Cand, c: Cand) -> bool:
    """A reading that would be named as the cause: it fits where the claimed one does not,
    or :data:`CAUSE_VS_CLAIMED` times better."""
    return (c.q <= 1.0 and claimed.q > 1.0) or claimed.q >= CAUSE_VS_CLAIMED * c.q


def _precedence(c: Cand) -> int:
    cause = c.reading.cause or ""
    return TIE_ORDER.index(cause) if cause in TIE_ORDER else len(TIE_ORDER)


def _one_per_cause(cands: list[Cand]) -> list[Cand]:
    out: list[Cand] = []
    for c in sorted(cands, key=_precedence):
        if all(c.reading.cause != o.reading.cause for o in out):
            out.append(c)
    return out


def ties(best: Cand, others: list[Cand]) -> list[Cand]:
    """The readings the data cannot tell from ``best``: their χ² (in the noise σ, per
    independent value: ``lr`` is each one's drop from the claimed reading, :func:`score`)
    within :data:`SIGMAS`² of its, the decision threshold of every other test (docs/checks.md,
    Decisions).  At rest an accelerometer's −f and a + g are the same data (f = −g), in level
    flight so is FLU for FRD (f = (0, 0, −g) in FRD): no statistic separates them.

    The mount as the data fit it (:data:`MOUNT_CAUSES`) is an estimate with free parameters:
    against a fixed convention its χ² is lower by the small misalignment it also absorbs (an
    IMU 0.07° off its FLU axes), not by another explanation; it ties with one that fits
    within :data:`CAUSE_VS_RUNNER_UP` of its q."""
    out = []
    for c in others:
        if c is best:
            continue
        if c.reading.cause in MOUNT_CAUSES or best.reading.cause in MOUNT_CAUSES:
            if max(c.q, best.q) <= CAUSE_VS_RUNNER_UP * min(c.q, best.q):
                out.append(c)
        elif np.isfinite(c.lr) and np.isfinite(best.lr) and abs(best.lr - c.lr) < SIGMAS ** 2:
            out.append(c)
    return out


__all__ = ["MIN_MOTION", "MOUNT_CAUSES", "Cand", "Decision", "Noise", "SIGMAS", "decide",
           "excitation", "fits", "noise", "score", "ties", "TIE_ORDER"]
