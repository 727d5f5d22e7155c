"""The measured checks' fast kernels held to the straightforward computations they replace.

The increments at shifted ends (:class:`Ends`) against :meth:`Integral.at` /
:meth:`Integral.rotation` at each end (bit for bit), the hinted location against
``searchsorted``, a gyro's bias against :func:`fit_bias`'s general normal equations, the
autocorrelation time against the FFT's (kept below as it was written), the offset
search (decimated coarse grid, one integration per reading) against the same search with
every shift on every interval and each reading integrated anew at each evaluation, and the
grid's costs of every shift at once against each shift's own.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.signal import lfilter
from scipy.spatial.transform import Rotation

from rotframes.replay.foreign import offset_search
from rotframes.replay.foreign.compare import Design
from rotframes.replay.foreign.error_model import SPIKE_FRACTION, robust_rms, robust_rms_rows
from rotframes.replay.foreign.estimates import _cost_y, _costs_y, bias_matrix, fit_bias, offset
from rotframes.replay.foreign.increments import Integral, relative_rotvec
from rotframes.replay.foreign.kernels import (
    Ends,
    LazyRotation,
    Table,
    autocorrelation_time,
    bias_constant,
    locate,
)
from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import _design, context, streams

from .motions import MOTIONS, Sampling, foreign_log


def _stream(seed: int = 0, m: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """Irregular stamps (jitter, a gap) and a smooth series with noise."""
    rng = np.random.default_rng(seed)
    s = np.cumsum(rng.uniform(0.004, 0.006, m))
    s[m // 2:] += 0.3  # a gap
    y = np.c_[np.sin(3 * s), np.cos(2 * s), 0.5 * s] + 0.01 * rng.standard_normal((m, 3))
    return s, y


def _ends(s: np.ndarray, kind: str, chained: bool) -> tuple[np.ndarray, ...]:
    """Interval ends inside the stream's span, consecutive or with intervals left out."""
    t = np.arange(s[0] + 0.05, s[-1] - 0.05, 0.0137)
    if kind == "accel":
        k = np.arange(1, t.shape[0] - 1)
        out = (t[k - 1], t[k], t[k + 1])
        if not chained:
            out = tuple(e[::2] for e in out)  # windows two apart: ends not shared
        return out
    keep = np.ones(t.shape[0] - 1, bool)
    if not chained:
        keep[::7] = False
    return t[:-1][keep], t[1:][keep]


def _reference(integ: Integral, kind: str, ends: tuple[np.ndarray, ...], norm: np.ndarray,
               tau: float) -> np.ndarray:
    """Design.integrate as it was written: the integral evaluated at each shifted end."""
    e = [x + tau for x in ends]
    if kind == "angular":
        return integ.rotation(*e) / norm[:, None]
    if kind == "linear":
        return (integ.at(e[1]) - integ.at(e[0])) / norm[:, None]
    tm, tc, tp = e
    x = [integ.at(v, order=2) for v in (tm, tc, tp)]
    dv = (x[2] - x[1]) / (tp - tc)[:, None] - (x[1] - x[0]) / (tc - tm)[:, None]
    return dv / norm[:, None]


@pytest.mark.parametrize("kind", ["angular", "linear", "accel"])
@pytest.mark.parametrize("chained", [True, False])
def test_shifted_increments_bit_for_bit(kind: str, chained: bool) -> None:
    s, y = _stream()
    integ = Integral.of(s, y, second_order=kind == "angular")
    ends = _ends(s, kind, chained)
    norm = ends[-1] - ends[0] if kind != "accel" else 0.5 * (ends[2] - ends[0])
    pts = Ends(kind, ends, norm, float(np.median(np.diff(s))))
    assert isinstance(pts.pos[0], slice) == chained
    tab = Table.of(integ)
    # shifts in both directions, repeated (the hint), beyond a step, past the span's ends
    for tau in (0.0, 0.0123, 0.0123, -0.0371, 0.25, -0.4, 0.0):
        np.testing.assert_array_equal(pts.increments(tab, tau),
                                      _reference(integ, kind, ends, norm, tau))
    sel = np.arange(0, norm.shape[0], 5)
    sub = pts.subset(sel)
    np.testing.assert_array_equal(sub.increments(tab, 0.01),
                                  _reference(integ, kind, ends, norm, 0.01)[sel])
    # every shift at once: the same increments
    taus = np.array([0.0, 0.0123, -0.0371, 0.25, -0.4])
    many = pts.increments_many(tab, taus)
    for g, tau in enumerate(taus):
        np.testing.assert_array_equal(many[g], _reference(integ, kind, ends, norm, tau))


@pytest.mark.parametrize("kind", ["angular", "linear", "accel"])
def test_lazy_table_and_single_integral_bit_for_bit(kind: str) -> None:
    """An integral read once (its table's coefficients taken at the segments read alone,
    ``Table.lazy``) and one without II (a rate's or a velocity's: ``double=False``) give the
    increments of the full table, bit for bit; ``table_of`` makes the full table at the
    second read."""
    from rotframes.replay.foreign.kernels import table_of

    s, y = _stream(3)
    y[10:12] = y[9]  # a flat stretch: a zero slope
    full = Integral.of(s, y, second_order=kind == "angular")
    part = Integral.of(s, y, second_order=kind == "angular", double=kind == "accel")
    np.testing.assert_array_equal(part.I, full.I)
    if kind == "angular":
        np.testing.assert_array_equal(part.J, full.J)
    if kind != "accel":
        assert part.II is None
    ends = _ends(s, kind, True)
    norm = ends[-1] - ends[0] if kind != "accel" else 0.5 * (ends[2] - ends[0])
    pts = Ends(kind, ends, norm, float(np.median(np.diff(s))))
    for tau in (0.0, 0.0123, -0.0371):
        want = pts.increments(Table.of(full), tau)
        np.testing.assert_array_equal(pts.increments(Table.lazy(part), tau), want)
        np.testing.assert_array_equal(want, _reference(full, kind, ends, norm, tau))
    assert table_of(part).slope is None and table_of(part).slope is not None


def test_widening_search_keeps_its_costs() -> None:
    """A grid that shares shifts with the last one (a widened range: twice the step) takes
    the costs of its new shifts alone, on each set, and picks the point the search without
    the memo picks; a flat cost (every point within the decimation's error) has every grid
    point costed on every interval."""
    full: list[float] = []

    class _D:
        K = 50_000

        def subset(self, sel: np.ndarray) -> _D:
            return self

    def cost(dd: object, sel: np.ndarray | None, taus: np.ndarray) -> np.ndarray:
        if sel is None:
            full.extend(taus.tolist())
        return 1.0 + 1e-9 * np.cos(7.0 * taus + 0.3)  # flat: far below FLOOR

    memo: dict = {}
    g1 = np.arange(-50, 51) * 0.01
    g2 = np.arange(-50, 51) * 0.02
    j1 = offset_search.coarse_argmin(_D(), g1, cost, memo)
    assert len(full) == g1.shape[0]
    j2 = offset_search.coarse_argmin(_D(), g2, cost, memo)
    shared = set(g1.tolist()) & set(g2.tolist())
    assert len(shared) == 51  # every other point of the wider grid: the same floats
    assert len(full) == g1.shape[0] + g2.shape[0] - len(shared)
    assert j1 == offset_search.coarse_argmin(_D(), g1, cost)
    assert j2 == offset_search.coarse_argmin(_D(), g2, cost)


def test_locate_from_any_hint_is_the_binary_search() -> None:
    rng = np.random.default_rng(1)
    s = np.cumsum(rng.uniform(0.001, 0.01, 5000))
    t = np.concatenate([rng.uniform(s[0] - 1.0, s[-1] + 1.0, 4000), s[:50], s[-3:]])
    want = np.clip(np.searchsorted(s, t, "right") - 1, 0, s.shape[0] - 2)
    np.testing.assert_array_equal(locate(s, t), want)
    for hint in (want, want + 1, want - 2, rng.integers(0, s.shape[0], t.shape[0]),
                 np.zeros(t.shape[0], np.int64)):
        np.testing.assert_array_equal(locate(s, t, hint.astype(np.int64)), want)


def test_constant_bias_against_the_general_fit() -> None:
    """A gyro's bias (one M for every interval) against fit_bias on the (K, 3, 3) copy."""
    rng = np.random.default_rng(2)
    k = 500
    C = Rotation.from_rotvec([0.3, -0.2, 1.1]).as_matrix()
    M = np.broadcast_to(C, (k, 3, 3))
    full = np.array(M)  # its own memory: fit_bias's general einsum
    w = np.array([1.0, 4.0, 0.25])
    e = rng.standard_normal((k, 3)) + 0.05
    e[7] = np.nan  # an interval not finite: left out of both
    for limit in (1.0, 0.01):
        b, fb = bias_constant(e, C, w, limit)
        b0, fb0 = fit_bias(e, full, w, limit)
        assert b == pytest.approx(b0, rel=1e-12, abs=1e-13)
        assert np.asarray(fb) == pytest.approx(fb0, rel=1e-12, abs=1e-13)
        assert fit_bias(e, M, w, limit)[0] == pytest.approx(b0, rel=1e-12, abs=1e-13)


def _fft_correlation_length(res: np.ndarray) -> float:
    """The correlation length as it was written: the autocorrelation from the FFT."""
    m = res.shape[0]
    if m < 8:
        return 1.0
    x = res - res.mean(axis=0)
    nfft = 1 << int(np.ceil(np.log2(2 * m)))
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


def test_autocorrelation_time_against_the_fft() -> None:
    rng = np.random.default_rng(4)
    white = rng.standard_normal((20_000, 3))
    cases = [white, lfilter([1.0], [1.0, -0.5], white, axis=0),
             lfilter([1.0], [1.0, -0.95], white, axis=0), np.c_[white[:, :2], np.ones(20_000)],
             np.zeros((100, 3)), white[:7], white[:12], np.cumsum(white[:300], axis=0)]
    for x in cases:
        want = _fft_correlation_length(x)
        assert autocorrelation_time(x) == pytest.approx(want, rel=1e-9)
        for cap in (1.0, 1.7, 4.0, 50.0):  # min(length, cap), stopping early
            assert autocorrelation_time(x, cap) == pytest.approx(min(want, cap), rel=1e-9)


def test_lazy_rotation_is_made_on_use_only() -> None:
    made = []
    rot = Rotation.from_rotvec([[0.0, 0.0, 0.5], [0.1, 0.0, 0.0]])
    lazy = LazyRotation(lambda: made.append(1) or rot)
    assert not made
    v = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    np.testing.assert_array_equal(lazy.apply(v, inverse=True), rot.apply(v, inverse=True))
    assert len(lazy) == 2 and made == [1]


# -- the offset search against the search without the kernels ---------------------------------
def _reference_measured(self: Design, r, tau: float = 0.0, exact: bool = True):  # noqa: ANN001, ANN202
    """Design.measured as it was written: the reading integrated anew at every call."""
    s = self.samples_at(tau) if exact else self.samples
    return self.integrate_reference(r.integrand(s), tau)


def _offset_cases(imu_offset: float = 0.02):  # noqa: ANN202
    mp = map_log(foreign_log(MOTIONS["flying-camera"](), Sampling(duration=8.0,
                                                                   imu_offset=imu_offset)))
    ctx = context(mp)
    tw, imus = streams(mp, ctx.names)
    for s, turn in [(s, False) for s in tw] + [(s, True) for p in imus for s in p if s]:
        d = _design(ctx, s)
        assert isinstance(d, Design)
        r = s.readings[0]
        M = bias_matrix(d, s.kind) if s.kind in ("gyro", "accel") else None
        limit = {"gyro": 0.1, "accel": 1.0}.get(s.kind, 0.0)
        sigma = np.full(3, 0.01 if s.kind != "accel" else 0.1)
        yield s, d, (d, r, d.pose_at(r.lever), M, sigma, limit), turn


@pytest.mark.parametrize("decimate", [False, True])
@pytest.mark.parametrize("free", [False, True])
def test_offset_search_against_the_reference(decimate: bool, free: bool,
                                             monkeypatch: pytest.MonkeyPatch) -> None:
    """Every stream of a flying camera whose IMU is 20 ms late (the twist, the gyro turned
    with the shifted attitude, the accelerometer), with the scale fixed and profiled: the
    same estimates as the search with every shift on every interval and each reading
    integrated anew (Design.integrate_reference), the coarse grid on every interval and
    decimated (two sets of 150 intervals)."""
    cases = list(_offset_cases())
    got = []
    with monkeypatch.context() as mpatch:
        if decimate:
            mpatch.setattr(offset_search, "COARSE_INTERVALS", 150)
        for _, d, args, turn in cases:
            got.append(offset(*args, turn=turn, free_scale=free and d.kind != "accel"))
    monkeypatch.setattr(offset_search, "COARSE_INTERVALS", 10 ** 9)
    monkeypatch.setattr(Design, "measured", _reference_measured)
    monkeypatch.setattr(Design, "integrate", Design.integrate_reference)
    for (s, d, args, turn), g in zip(cases, got, strict=True):
        want = offset(*args, turn=turn, free_scale=free and d.kind != "accel")
        assert g.why == want.why and g.significant == want.significant, s.name
        assert g.value == pytest.approx(want.value, rel=1e-9, abs=1e-12), s.name
        assert g.sigma == pytest.approx(want.sigma, rel=1e-6), s.name
        if s.kind in ("gyro", "accel"):
            assert g.value == pytest.approx(0.02, abs=2e-3)


@pytest.mark.parametrize("free", [False, True])
def test_batched_costs_are_the_shift_by_shift_costs(free: bool,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    """The coarse grid's costs, every shift at once (in batches), against the cost of each
    shift alone (its own increments, fits and robust mean square), on every stream of the
    flying camera: the bias-free twist, the gyro's constant bias, the accelerometer's turned
    one, the scale fixed and profiled."""
    monkeypatch.setattr("rotframes.replay.foreign.estimates.BATCH_POINTS", 5_000)
    grid = np.linspace(-0.3, 0.3, 41)
    for s, d, (_, r, P, M, sigma, limit), _ in _offset_cases():
        fr = free and d.kind != "accel"
        w = 1.0 / sigma ** 2
        integ = d.reading_integral(r)
        want = np.array([_cost_y(d, integ, P, M, w, limit, float(t), fr) for t in grid])
        got = _costs_y(d, integ, P, M, w, limit, grid, fr)
        np.testing.assert_allclose(got, want, rtol=1e-12, err_msg=s.name)


def test_robust_rms_of_rows() -> None:
    """Each row's robust RMS as robust_rms's: no spikes, a few, more than the cap (the
    largest set aside), odd and even lengths, rows too short for spikes."""
    rng = np.random.default_rng(3)
    for n in (7, 19, 20, 501, 2000):
        x = np.abs(rng.standard_normal((6, n)))
        x[1, :3] *= 40.0
        x[2, : max(int(3 * SPIKE_FRACTION * n), 8)] *= 50.0  # beyond the cap
        x[3, :] = 0.0
        got = robust_rms_rows(x)
        for j in range(x.shape[0]):
            assert got[j] == pytest.approx(robust_rms(x[j])[0], rel=1e-13, abs=0.0), (n, j)


def test_measured_is_the_reference() -> None:
    """Each reading's increments at shifts, the attitude shifted or not, kept at τ = 0."""
    mp = map_log(foreign_log(MOTIONS["diff-drive"](), Sampling(duration=4.0)))
    ctx = context(mp)
    tw, imus = streams(mp, ctx.names)
    for s in [*tw, *(x for pair in imus for x in pair if x)]:
        d = _design(ctx, s)
        assert isinstance(d, Design)
        for r in s.readings:
            for tau, exact in ((0.0, True), (0.013, True), (0.013, False), (-0.02, True)):
                got = d.measured(r, tau, exact)
                np.testing.assert_array_equal(got, _reference_measured(d, r, tau, exact))
                assert not got.flags.writeable
            assert d.measured(r) is d.measured(r)


def test_relative_rotvec_against_scipy() -> None:
    """Log(R0ᵀ R1) in numpy against scipy's product and logarithm: random pairs, pairs a
    micro-radian apart (the series), half turns, unnormalised and sign-flipped quaternions."""
    r0 = Rotation.random(2000, random_state=5)
    steps = [Rotation.random(2000, random_state=6),
             Rotation.from_rotvec(1e-6 * np.random.default_rng(7).standard_normal((2000, 3))),
             Rotation.from_rotvec(np.c_[np.full(2000, np.pi - 1e-9), np.zeros((2000, 2))])]
    for step in steps:
        r1 = r0 * step
        want = (r0.inv() * r1).as_rotvec()
        got = relative_rotvec(3.0 * r0.as_quat(), -r1.as_quat())
        big = np.linalg.norm(want, axis=1) < np.pi - 1e-6  # a half turn's axis sign is either
        assert got[big] == pytest.approx(want[big], rel=1e-9, abs=1e-14)
        assert np.linalg.norm(got, axis=1) == pytest.approx(np.linalg.norm(want, axis=1),
                                                            rel=1e-9, abs=1e-14)
