"""Ties: readings the data cannot tell apart are both named, the physically simpler first.

EuRoC text logs (plain text, written here with numpy: no rotframes writer):

- at rest, gravity reversed: a + g = −(a − g) exactly when a = 0 (f = −g), so the reversed
  gravity and the whole vector's sign are the same data; the line fails ``gravity sign`` (the
  convention of one term of f = a − g, before a reflection of the whole vector) and lists
  ``sign`` in its tie, and the text names both;
- the same mistake on a flight: the motion's a ≠ 0 tells the two apart by far more than the
  decision threshold (a χ² difference of 4|a|² per interval in the noise σ), so no ``sign``
  tie is listed.

And decide() by hand: two readings whose χ² per independent value (``lr``) differ by less
than 25 tie whatever their q; by more, the better one is named alone.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.formats.read import read_foreign
from rotframes.replay.foreign.judge import Cand, decide
from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import MeasuredResult, measured_report
from rotframes.replay.foreign.readings import Reading
from tests.formats.writers import write_euroc_groundtruth, write_euroc_imu

from .realistic import Plant, euroc_log

G0 = 9.80665
T0 = 1_650_000_000_000_000_000


def _accel_line(mav0: Path) -> MeasuredResult:
    rep = measured_report(map_log(read_foreign(mav0)))
    return next(r for r in rep.results if isinstance(r, MeasuredResult)
                and "a_RS_S" in r.source)


def _rest_log(root: Path, seed: int = 0) -> Path:
    """20 s at rest, tilted (roll 3°, pitch −2°, yaw 40°), ground truth 200 Hz with 1 mm and
    2 mrad noise, an IMU in the body frame at 200 Hz reading a + g (gravity reversed)."""
    rng = np.random.default_rng(seed)
    tg = T0 + np.arange(4000) * 5_000_000
    n = tg.shape[0]
    R = Rotation.from_euler("xyz", [3.0, -2.0, 40.0], degrees=True)
    pos = np.array([1.0, 2.0, 0.5]) + 1e-3 * rng.standard_normal((n, 3))
    M = Rotation.from_quat(np.tile(R.as_quat(), (n, 1))) * Rotation.from_rotvec(
        2e-3 * rng.standard_normal((n, 3)))
    vel = 0.01 * rng.standard_normal((n, 3))
    ti = tg + 1_000_000
    g = np.array([0.0, 0.0, -G0])
    acc = R.inv().apply(np.tile(+g, (n, 1)))  # a + g with a = 0: the reversed gravity
    acc += 0.03 * rng.standard_normal((n, 3))
    gyro = 0.003 * rng.standard_normal((n, 3))
    mav0 = root / "mav0"
    (mav0 / "state_groundtruth_estimate0").mkdir(parents=True)
    (mav0 / "imu0").mkdir(parents=True)
    zeros = np.zeros((n, 3))
    write_euroc_groundtruth(mav0 / "state_groundtruth_estimate0" / "data.csv", tg, pos,
                            M.as_quat(), vel, zeros, zeros)
    write_euroc_imu(mav0 / "imu0" / "data.csv", ti, gyro, acc)
    return mav0


def test_at_rest_reversed_gravity_ties_with_the_sign(tmp_path: Path) -> None:
    """At rest a + g and −(a − g) are the same data: ``gravity sign`` named, ``sign`` tied."""
    ln = _accel_line(_rest_log(tmp_path))
    assert ln.status == "fail" and ln.cause == "gravity sign", ln.detail_verbose
    assert "sign" in ln.best["tie"], ln.best
    assert "they fit alike" in ln.detail and "sign is flipped" in ln.detail, ln.detail
    fits = {r["cause"]: r["lr"] for r in ln.readings if r["cause"] in ("gravity sign", "sign")}
    assert abs(fits["gravity sign"] - fits["sign"]) < 25.0, fits


def test_in_flight_reversed_gravity_is_told_from_the_sign(tmp_path: Path) -> None:
    """On a flight (|a| ~ 1 m/s² against 0.03 m/s² of noise) the two readings are far apart:
    ``gravity sign`` alone."""
    ln = _accel_line(euroc_log(tmp_path, Plant("gravity sign"), duration=20.0, seed=1))
    assert ln.status == "fail" and ln.cause == "gravity sign", ln.detail_verbose
    assert "sign" not in ln.best["tie"], ln.best


def _cand(cause: str, q: float, lr: float) -> Cand:
    r = Reading(cause or "claimed", "a_SS", "Sp", 1.0, True, lambda f: f, cause=cause)
    return Cand(r, np.zeros((10, 3)), np.zeros(3), q=q, sep=100.0, lr=lr)


def test_decide_ties_by_the_chi2_difference() -> None:
    """q 0.30 and 0.31 with χ² drops 1000 and 990: a tie (the simpler, gravity's sign, first);
    with drops 1000 and 900 (a difference of 100 > 25 per independent value), the sign alone
    even though its q is the lower."""
    claimed = _cand("", 20.0, 0.0)
    tie = decide([claimed, _cand("sign", 0.30, 1000.0), _cand("gravity sign", 0.31, 990.0)],
                 [], None, None, 0.01)
    assert tie.cause == "gravity sign" and [t.reading.cause for t in tie.tie] == ["sign"]
    apart = decide([claimed, _cand("sign", 0.30, 1000.0), _cand("gravity sign", 0.31, 900.0)],
                   [], None, None, 0.01)
    assert apart.cause == "sign" and not apart.tie
