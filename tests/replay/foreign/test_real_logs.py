"""The measured checks on real logs, against an independent truth (benchmarks/real_logs/).

The expected verdicts come from benchmarks/real_logs/truth.py (numpy/scipy and pyulog/rosbags
only: body rates from the attitude's increments against the gyro's interval means, velocity
increments against the integrated specific force, ...), never from rotframes.  Planted copies are
written by the format's own writer (benchmarks/real_logs/plant.py: pyulog's, rosbags', mcap's,
plain text).

- tests/data/px4/*.ulg (pyulog's sample logs, committed): always; the clean log has no false
  alarm, each planted mistake the truth can resolve fails naming it (the others: no false
  alarm, no wrong cause);
- the logs of tests/data/real/MANIFEST.toml: when the cache holds them
  (``python benchmarks/real_logs/get.py SRC``; ``$ROTFRAMES_REAL_LOGS``), else skipped.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
import json
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parents[3]
REAL = ROOT / "benchmarks" / "real_logs"
PX4 = sorted((ROOT / "tests" / "data" / "px4").glob("*.ulg"))
#: what the measured checks still get wrong on these logs, by truth.py: {stem: reason} (an xfail);
#: empty since the merge of 24 Dec 23:52 (the SITL's vz at rest is no longer failed)
KNOWN: dict[str, str] = {}


def _px4_params() -> list:
    return [pytest.param(p, id=p.stem, marks=pytest.mark.xfail(reason=KNOWN[p.stem])
                         if p.stem in KNOWN else ()) for p in PX4]


def _load(name: str):
    if str(REAL) not in sys.path:
        sys.path.insert(0, str(REAL))
    spec = importlib.util.spec_from_file_location(name, REAL / f"{name}.py")
    assert spec and spec.loader
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


truth = _load("truth")
get = _load("get")
plant_mod = _load("plant")
harness = _load("harness")


def _lines(path: Path, tmp: Path) -> list[dict]:
    """The measured lines of ``rotframes check path --json`` (in this process)."""
    from rotframes.cli import main

    out = tmp / "out.json"
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        main(["check", str(path), "--json", str(out), "--force"])
    return [c for c in json.loads(out.read_text())["checks"] if c.get("cls") == "measured"]


def _verdicts(path: Path, kind: str, plant, tmp: Path, clean_log=None):
    """(stream, expected, got, score, figure) of every truth stream of a (planted) copy."""
    clean_log = clean_log or truth.load(path)
    p = path if plant.cause == "clean" else plant_mod.write_planted(
        path, kind, plant, tmp / "copy", clean_log)
    log = clean_log if p == path else truth.load(p)
    lines = _lines(p, tmp)
    out = []
    for name in clean_log.streams:
        clean = truth.stream_figures(clean_log, name)
        base = truth.base_verdict(clean_log, name, clean,
                                  truth.offset(clean_log, name) if clean.axes.any() else None)
        got_f = truth.stream_figures(log, name)
        tau = (truth.offset(log, name) if plant.cause == "time offset"
               and truth.hits(clean_log, plant, name) else None)
        exp, fig = truth.expect(clean_log, plant, name, clean, got_f, tau, base)
        got = harness.outcome(harness.line_for(name, lines))
        out.append((name, exp, got, harness.score(exp, got), fig))
    return out


# --- the truth itself, against closed forms ---------------------------------------------------

def _flight_log(scale: float = 1.0, sign: float = 1.0) -> truth.Log:
    """The closed-form flight of tests/formats/ulog_writer.py (its attitude, position and
    velocity at 100 Hz; its body rates ω and specific force f in closed form at 400 Hz), with a
    gyro of ``scale`` × ``sign`` × ω and an exact accelerometer."""
    from tests.formats.ulog_writer import G, flight

    ta, ti = np.arange(0, 20, 0.01), np.arange(0, 20, 0.0025)
    fa, fi = flight(ta), flight(ti)
    R = Rotation.from_quat(np.c_[fa.q_wxyz[:, 1:], fa.q_wxyz[:, :1]])
    log = truth.Log("flight", "euroc", ta, fa.b, R, np.array([0.0, 0.0, G]), t_att=ta, R_att=R)
    log.streams["gyro"] = (ti, sign * scale * fi.omega_frd, "body")
    log.roles["gyro"] = "gyro"
    log.streams["v"] = (ta, fa.v, "world")
    log.roles["v"] = "velocity"
    log.streams["f"] = (ti, fi.f_frd, "body")
    log.roles["f"] = "accel"
    return log


def test_truth_increments_closed_form():
    """On the closed-form flight: a right gyro, velocity and accelerometer leave residuals far
    below their signals (k = 1); × 1.1 gives k = 1.1; −ω leaves 2 (ω − mean ω); gravity left
    out leaves g."""
    log = _flight_log()
    for name, tol in (("gyro", 1e-3), ("v", 1e-3), ("f", 2e-2)):
        f = truth.stream_figures(log, name)
        assert f.res < tol * max(f.sig, 1.0) and abs(f.k - 1) < 1e-3, (name, f)
    assert abs(truth.stream_figures(_flight_log(scale=1.1), "gyro").k - 1.1) < 1e-3
    w = _flight_log().streams["gyro"][1]
    want = 2 * np.sqrt(np.mean(np.var(w, axis=0)))
    assert truth.stream_figures(_flight_log(sign=-1.0), "gyro").res == pytest.approx(want, rel=0.05)
    ts, x = truth.transform(log, truth.Plant("gravity missing", 0, "accel"), *log.streams["f"][:2])
    log.streams["f"] = (ts, x, "body")
    assert truth.stream_figures(log, "f").res == pytest.approx(9.80665 / np.sqrt(3), rel=0.02)


def test_truth_offset_closed_form():
    """Gyro stamps late by 30 ms are estimated at +30 ms."""
    log = _flight_log()
    ts, x, fr = log.streams["gyro"]
    log.streams["gyro"] = (ts + 0.030, x, fr)
    tau, sig = truth.offset(log, "gyro")
    assert tau == pytest.approx(0.030, abs=1e-3) and sig < 1e-3


def test_truth_offset_profiles_the_scale():
    """A gyro reading 0.2 × ω with its stamps 30 ms late (a skid-steer's gyro against wheel
    odometry reads a fraction of its yaw rate): the offset's residual is m − k s with k
    fitted, zero at k = 0.2 (at k = 1 it is the scale's misfit, 0.8 s), and τ̂ = 30 ms."""
    log = _flight_log(scale=0.2)
    ts, x, fr = log.streams["gyro"]
    inc = truth.increments(log, "gyro")
    r, ok = truth._offset_residual(log, "gyro", inc, np.ones(3, bool))
    assert ok.all() and np.sqrt(np.mean(r ** 2)) < 1e-3 * np.sqrt(np.mean(inc.s ** 2))
    log.streams["gyro"] = (ts + 0.030, x, fr)
    tau, sig = truth.offset(log, "gyro")
    assert tau == pytest.approx(0.030, abs=1e-3) and sig < 1e-3


def _incs(s: np.ndarray, m: np.ndarray) -> truth.Increments:
    n = s.shape[0]
    return truth.Increments(s, m, np.full(n, 0.1), np.arange(n) * 0.1, np.ones((n, 3), bool))


def test_truth_scale_sigma_counts_correlated_intervals():
    """A residual correlated over ~19 intervals (AR(1), ρ = 0.9): σ_k is the spread of k̂ over
    realisations (numpy Monte Carlo) within 35 %, where rms(r)/√Σs² is √19 ≈ 4.4x too small."""
    rng = np.random.default_rng(5)
    n, rho = 2000, 0.9
    ks, sig = [], []
    for _ in range(60):
        s = rng.standard_normal((n, 3))
        w = rng.standard_normal((n, 3))
        r = np.zeros((n, 3))
        for i in range(1, n):  # AR(1): a slow disagreement, not white noise
            r[i] = rho * r[i - 1] + np.sqrt(1 - rho ** 2) * w[i]
        f = truth.figures(_incs(s, s + 0.3 * r), bias=False)
        ks.append(f.k)
        sig.append(f.k_sigma)
    spread = float(np.std(ks, ddof=1))
    assert 0.65 * spread < float(np.median(sig)) < 1.35 * spread, (spread, np.median(sig))


def test_truth_scale_needs_the_reverse_fit_too():
    """Noise on the pose side only (s = x + e, m = x): the forward fit is diluted to
    1/(1 + σ²) = 0.80, the reverse is 1: not a scale; m = 1.1 x brackets 1 (0.88, 1.1: grey,
    the data cannot tell); m = 1.5 x (1.2, 1.5): both beyond, a scale."""
    rng = np.random.default_rng(6)
    x = rng.standard_normal((3000, 3))
    s = x + 0.5 * rng.standard_normal(x.shape)
    f = truth.figures(_incs(s, x), bias=False)
    assert f.k == pytest.approx(0.8, abs=0.03) and f.k_rev == pytest.approx(1.0, abs=0.03)
    assert truth._scale_call(f) != "fail"
    assert truth._scale_call(truth.figures(_incs(s, 1.1 * x), bias=False)) == "grey"
    g = truth.figures(_incs(s, 1.5 * x), bias=False)
    assert truth._scale_call(g) == "fail", (g.k, g.k_rev)


# --- the committed PX4 logs: always ---------------------------------------------------------

@pytest.mark.parametrize("path", _px4_params())
def test_px4_clean_no_false_alarm(path, tmp_path):
    """The clean log: no line fails where the truth allows no failure."""
    rows = _verdicts(path, "px4", truth.Plant(), tmp_path)
    bad = [r for r in rows if r[3] != "right"]
    assert not bad, bad


DECISIVE_AT_REST = [truth.Plant("gravity missing", 0, "accel"),
                    truth.Plant("gravity sign", 0, "accel")]


@pytest.mark.parametrize("plant", DECISIVE_AT_REST, ids=[p.label for p in DECISIVE_AT_REST])
@pytest.mark.parametrize("path", _px4_params())
def test_px4_planted_named(path, plant, tmp_path):
    """A planted gravity mistake (decisive whatever the motion: 10-20 m/s² against 0.1) fails
    naming it; no other line fails falsely."""
    rows = _verdicts(path, "px4", plant, tmp_path)
    hit = [r for r in rows if r[0] == "sensor_combined accelerometer_m_s2"]
    assert hit and hit[0][1].startswith(f"fail {plant.cause}"), hit  # the truth resolves it
    bad = [r for r in rows if r[3] != "right"]
    assert not bad, bad


UNRESOLVED_AT_REST = [truth.Plant("sign", 0, "gyro"), truth.Plant("basis", 0, "gyro", "FRD/FLU"),
                      truth.Plant("scale", 1.1, "gyro"), truth.Plant("time offset", 0.1, "gyro")]


@pytest.mark.slow
@pytest.mark.parametrize("plant", UNRESOLVED_AT_REST, ids=[p.label for p in UNRESOLVED_AT_REST])
@pytest.mark.parametrize("path", _px4_params())
def test_px4_planted_unexcited(path, plant, tmp_path, request):
    """Gyro mistakes on logs at rest: the truth cannot resolve them (|ω| ~ 0.01 rad/s of
    noise); the right answer is not judged or pass, never a failure naming another cause."""
    if plant.cause == "time offset" and path.stem == "px4_sitl_tagged_trimmed":
        request.applymarker(pytest.mark.xfail(reason=(
            "open disagreement: the SITL's EKF position integrates its IMU at rest, and "
            "rotframes' accelerometer pins the planted +100 ms at +102 ± 1.1 ms (each half "
            "+103.9, +101.7; clean +3.9 ± 2.3), which the truth calls unexcited (its offset "
            "+101.4 ± 21.5 ms, clean +1.4 ± 21.5)"), strict=False))
    rows = _verdicts(path, "px4", plant, tmp_path)
    bad = [r for r in rows if r[3] != "right"]
    assert not bad, bad


# --- the manifest's logs: when cached -------------------------------------------------------

MANIFEST = get.manifest()
HOW = ("not in the cache: python benchmarks/real_logs/get.py SRC (SRC: git snapshots of the "
       "repositories in tests/data/real/MANIFEST.toml, or a directory holding the files), or "
       "set ROTFRAMES_REAL_LOGS")


def _cached(lg: dict) -> Path:
    p = get.cache_dir() / lg["name"] / lg["place"]
    if not p.exists():
        pytest.skip(f"{lg['name']} {HOW}")
    return p


#: the cached real logs' clean lines still against truth.py (an xfail): {name: reason}
KNOWN_REAL: dict[str, str] = {}  # ros1-jackal's accelerometer now fails its own +29.5 ms


@pytest.mark.parametrize("lg", [pytest.param(lg, marks=pytest.mark.xfail(
    reason=KNOWN_REAL[lg["name"]], strict=False)) if lg["name"] in KNOWN_REAL else lg
    for lg in MANIFEST], ids=[lg["name"] for lg in MANIFEST])
def test_real_clean(lg, tmp_path):
    """Each cached real log, clean: every line as the truth allows (no false alarm, the log's
    own inconsistencies named)."""
    path = _cached(lg)
    rows = _verdicts(path, lg["kind"], truth.Plant(), tmp_path)
    bad = [r for r in rows if r[3] != "right"]
    assert not bad, bad


#: the planted copies still against truth.py (an xfail): the clean logs' open lines repeat on
#: every copy of them, and {name: reason} for the rest
KNOWN_PLANTED = {**KNOWN_REAL, "px4-frr-flight": "open: the velocity x 1.1 passes (k 1.059 "
                 "± 0.007 forward, 1.064 ± 0.007 reverse in truth.py; rotframes' σ 0.010 from "
                 "the residual correlated over ~2 s)",
                 "px4-sitl-events": "open: vehicle_local_position x 1.1 passes (one 4 s climb: "
                 "k 1.066 ± 0.051, the residual correlated over the event; the line says "
                 "'(±26 % would pass)')"}


@pytest.mark.slow
@pytest.mark.parametrize("lg", [pytest.param(lg, marks=pytest.mark.xfail(
    reason=KNOWN_PLANTED[lg["name"]], strict=False)) if lg["name"] in KNOWN_PLANTED else lg
    for lg in MANIFEST], ids=[lg["name"] for lg in MANIFEST])
def test_real_planted(lg, tmp_path):
    """Each cached real log with each planted mistake: every line as the truth allows."""
    path = _cached(lg)
    clean_log = truth.load(path)
    bad = []
    for plant in truth.PLANTS[truth.plant_family(clean_log)][1:]:
        rows = _verdicts(path, lg["kind"], plant, tmp_path / plant.label.replace(" ", "_"),
                         clean_log)
        bad += [(plant.label, *r) for r in rows if r[3] != "right"]
    assert not bad, bad


# --- the tools: get.py and plant.py ---------------------------------------------------------

def test_get_verifies_and_trims(tmp_path):
    """A source is found by sha256 in a plain directory, a wrong one is refused, and the ULog
    trim keeps the window (read back by pyulog)."""
    from pyulog import ULog

    src = PX4[0]
    data = src.read_bytes()
    (tmp_path / "src").mkdir()
    (tmp_path / "src" / src.name).write_bytes(data)
    s = {"repo": "x/y", "commit": "0" * 40, "path": f"test/{src.name}",
         "sha256": get.sha256(data), "size": len(data)}
    assert get.find_source(tmp_path / "src", s) == data
    with pytest.raises(LookupError):
        get.find_source(tmp_path / "src", {**s, "sha256": "0" * 64})
    out = tmp_path / "cut.ulg"
    get.trim_ulog(data, out, 1.0, 3.0, ["vehicle_attitude", "sensor_combined"])
    u = ULog(str(out))
    names = {d.name for d in u.data_list}
    assert names == {"vehicle_attitude", "sensor_combined"}
    t = next(d for d in u.data_list if d.name == "sensor_combined").data["timestamp"]
    assert (t[0] - u.start_timestamp) >= 1e6 and (t[-1] - u.start_timestamp) < 3e6


def test_planted_ulog_by_pyulog(tmp_path):
    """The planted copy holds the transform: the gyro's sign flipped, its stamps unchanged."""
    from pyulog import ULog

    src = PX4[0]
    p = plant_mod.write_planted(src, "px4", truth.Plant("sign", 0, "gyro"), tmp_path)
    a = next(d for d in ULog(str(src)).data_list if d.name == "sensor_combined").data
    b = next(d for d in ULog(str(p)).data_list if d.name == "sensor_combined").data
    np.testing.assert_array_equal(a["timestamp"], b["timestamp"])
    np.testing.assert_array_equal(-a["gyro_rad[1]"], b["gyro_rad[1]"])
    np.testing.assert_array_equal(a["accelerometer_m_s2[2]"], b["accelerometer_m_s2[2]"])


def test_tum_ground_truth_as_euroc(tmp_path):
    """A TUM ground truth (t in s, q last) becomes EuRoC's pose columns: stamps exact ns from
    the decimal text (never a float), q scalar first; rotframes reads it as the pose, truth.py
    as a pose-only log with no velocity plant."""
    from rotframes.formats.euroc import read_euroc

    tum = (b"# timestamp(s) tx ty tz qx qy qz qw\n"
           b"1403715274.30214 0.878612 2.142470 0.947262 -0.828459 -0.058956 -0.553641 0.060514\n"
           b"1403715274.30714 0.878658 2.142398 0.947252 -0.828433 -0.059051 -0.553664 0.060571\n")
    csv = get.tum_to_euroc(tum).decode().splitlines()
    assert csv[1].split(",")[:5] == ["1403715274302140000", "0.878612", "2.142470", "0.947262",
                                     "0.060514"]
    with pytest.raises(ValueError):
        get.tum_to_euroc(b"1.5 0 0 0 0 0 0\n")
    with pytest.raises(ValueError):
        get._ns("1e9")
    imu = ("#timestamp [ns],w_RS_S_x,w_RS_S_y,w_RS_S_z,a_RS_S_x,a_RS_S_y,a_RS_S_z\n"
           + "".join(f"{1403715274300000000 + k * 5_000_000},0,0,0.1,0,0,9.81\n"
                     for k in range(4))).encode()
    get.trim_euroc({"imu": imu, "groundtruth": get.tum_to_euroc(tum)}, tmp_path / "mav0",
                   0.0, 1.0)
    log = read_euroc(tmp_path / "mav0", "euroc")
    (pose,) = log.poses
    np.testing.assert_array_equal(pose.t_ns, [1403715274302140000, 1403715274307140000])
    np.testing.assert_allclose(pose.quat_xyzw[0], [-0.828459, -0.058956, -0.553641, 0.060514])
    assert log.twists == ()
    t = truth.load(tmp_path / "mav0")
    assert set(t.streams) == {"w_RS_S", "a_RS_S"}
    assert all(p.role != "velocity" for p in truth.log_plants(t))


def test_euroc_header_renamed(tmp_path):
    """``header = "euroc"``: a source in EuRoC's column order under other names (OpenVINS'
    ``#time(ns),px,...``) gets EuRoC's own header; a wrong column count is refused."""
    gt = (b"#time(ns),px,py,pz,qw,qx,qy,qz,vx,vy,vz,bwx,bwy,bwz,bax,bay,baz\n"
          b"1000000000,1,2,3,1,0,0,0,0.1,0.2,0.3,0,0,0,0,0,0\n")
    get.trim_euroc({"groundtruth": gt}, tmp_path / "mav0", 0.0, 1.0, {"groundtruth": "euroc"})
    text = (tmp_path / "mav0" / "state_groundtruth_estimate0" / "data.csv").read_text()
    assert text.startswith("#timestamp [ns], p_RS_R_x [m]") and text.endswith(
        "1000000000,1,2,3,1,0,0,0,0.1,0.2,0.3,0,0,0,0,0,0\n")
    with pytest.raises(ValueError):
        get.trim_euroc({"groundtruth": b"#a,b\n1,2\n"}, tmp_path / "x", 0.0, 1.0,
                       {"groundtruth": "euroc"})
