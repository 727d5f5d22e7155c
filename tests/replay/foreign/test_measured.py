"""The measured checks: clean logs pass, each usual mistake is caught and named."""

from __future__ import annotations

import json

import pytest

from rotframes.replay.foreign.mapping import map_log
from rotframes.replay.foreign.measured import MeasuredResult, measured_report

from .motions import MOTIONS, Sampling, foreign_log


def _report(name: str, s: Sampling):  # noqa: ANN202
    return measured_report(map_log(foreign_log(MOTIONS[name](), s)))


def _line(rep, field: str) -> MeasuredResult:  # noqa: ANN001
    return next(r for r in rep.results if isinstance(r, MeasuredResult)
                and r.source.endswith(field))


@pytest.mark.parametrize("name", sorted(MOTIONS))
@pytest.mark.parametrize("noise", [0.1, 1.0])
def test_clean_logs_pass(name: str, noise: float) -> None:
    """Noise up to ~1 % of the signal, gyro bias, 100 Hz pose and 400 Hz IMU: consistent."""
    s = Sampling(pos_noise=1e-3 * noise, att_noise=1e-3 * noise, twist_noise=0.01 * noise,
                 gyro_noise=0.005 * noise, accel_noise=0.05 * noise, seed=int(noise * 10))
    rep = _report(name, s)
    assert rep.ok, rep.table()
    gyro = _line(rep, "angular_velocity")
    assert gyro.bias == pytest.approx([0.01, -0.02, 0.005], abs=2e-3)
    assert gyro.scale == pytest.approx(1.0, abs=1e-2)
    assert gyro.best["quantity"] == "omega" and gyro.best["sign"] == 1.0


@pytest.mark.parametrize("name,mistake,field,best,named", [
    ("diff-drive", "twist_parent", "twist.linear", ("b_S", "S", 1.0),
     "the other basis: a twist written in the parent frame"),
    ("flying-camera", "twist_parent", "twist.linear", ("b_S", "S", 1.0), "the other basis"),
    ("diff-drive", "b_Sp", "twist.linear", ("b_Sp", "Sp", 1.0),
     "∂S' b = ḃ_S − ω×b taken for ∂S b"),
    ("flying-camera", "twist_angular_sign", "twist.angular", ("omega", "Sp", -1.0),
     "the sign flipped"),
    ("turntable-cart", "no_lever", "linear_acceleration", ("a_SS", "Sp", 1.0),
     "lever-arm terms ω̇×r' + ω×(ω×r') left out"),
    ("flying-camera", "gravity_out", "linear_acceleration", ("a_SS", "Sp", 1.0),
     "gravity left out"),
    ("diff-drive", "gravity_sign", "linear_acceleration", ("a_SS", "Sp", 1.0),
     "gravity with the wrong sign"),
    ("flying-camera", "gyro_sign", "angular_velocity", ("omega", "Sp", -1.0),
     "the gyro's sign flipped"),
])
def test_mistakes_are_caught_and_named(name: str, mistake: str, field: str,
                                       best: tuple[str, str, float], named: str) -> None:
    rep = _report(name, Sampling(mistakes=frozenset({mistake})))
    assert not rep.ok
    line = _line(rep, field)
    assert line.status == "fail", line.detail
    assert (line.best["quantity"], line.best["basis"], line.best["sign"]) == best
    if mistake == "no_lever":
        assert line.best["lever_arm"] is False
    assert named in line.detail and "x worse" in line.detail
    others = [r for r in rep.results if r is not line]
    assert all(r.status == "pass" for r in others), rep.table()


@pytest.mark.parametrize("offset", [0.020, -0.0123])
def test_imu_time_offset(offset: float) -> None:
    rep = _report("flying-camera", Sampling(imu_offset=offset))
    line = next(r for r in rep.results if r.name.endswith("time offset"))
    assert line.status == "fail"
    assert line.time_offset["value"] == pytest.approx(offset, abs=1e-3)
    assert "significant" in line.detail and f"{offset * 1e3:+.3g} ms" in line.detail


def test_json_fields() -> None:
    rep = _report("turntable-cart", Sampling())
    d = json.loads(json.dumps(rep.to_dict()))
    checks = {c["source"]: c for c in d["checks"] if c.get("source")}
    acc = checks["/imu linear_acceleration"]
    assert acc["cls"] == "measured" and acc["quantity"] == "a_SS" and acc["basis"] == "Sp"
    assert acc["gravity"] == [0.0, 0.0, -9.80665]
    assert set(acc["best"]) >= {"quantity", "basis", "sign", "lever_arm"}
    assert acc["best"]["lever_arm"] is True and acc["status"] == "pass"
    assert isinstance(acc["time_offset"]["value"], float)
    lin = checks["/odom twist.twist.linear"]
    assert lin["quantity"] == "b_S" and lin["basis"] == "Sp" and lin["time_offset"] is None
    assert lin["rms_rel"] < 0.02 and lin["worst"] >= lin["rms"]
