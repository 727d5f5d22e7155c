"""PX4-specific ``measured`` lines: a(NED) of vehicle_local_position and the frame mix-ups.

:func:`px4_lines` runs after :func:`rotframes.replay.foreign.measured.check_measured` on a
PX4 log, with the same judging (:func:`~rotframes.replay.foreign.measured.check_vector`): it
adds the line of ``vehicle_local_position`` ax, ay, az (∂S∂S b in NED components), and on
every failed line tries the mix-ups of PX4's conventions with ROS's, naming the one that fits.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from rotframes.kinematics import Array, to_Sp
from rotframes.replay.checks import CheckResult

from .mapping import FrameAt, Mapped
from .measured import (
    BETTER,
    MeasuredResult,
    Reading,
    accel_readings,
    angular_readings,
    check_vector,
    gyro_readings,
    linear_readings,
)

#: NED components -> ENU components (x and y swapped, z flipped); its own inverse
NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD axes -> FLU axes (y and z flipped); its own inverse
FRD_FLU = np.diag([1.0, -1.0, -1.0])
#: a z flip alone (an up axis for a down one)
Z_FLIP = np.diag([1.0, 1.0, -1.0])


def _mixed(r: Reading, P: Array, label: str, mistake: str) -> Reading:
    """``r`` with its prediction taken to other axes: P (v) for each sample."""
    base: Callable[[FrameAt], Array] = r.predict
    return Reading(label, r.quantity, r.basis, r.sign, r.lever_arm,
                   lambda f: base(f) @ P.T, mistake, r.gravity, cause="basis")


def mixups(claimed: Reading, earth: bool) -> list[Reading]:
    """The PX4/ROS mix-ups of a reading of earth-frame (NED) or body-frame (FRD) components.

    Parameters
    ----------
    claimed : Reading
        What PX4 says the stream is.
    earth : bool
        Its components are NED (S) components, else FRD (S') ones.

    Returns
    -------
    list of Reading
        The claimed reading first, then ENU for NED and a z flip (earth), or FLU for FRD and a
        z flip (body).
    """
    if earth:
        return [claimed,
                _mixed(claimed, NED_ENU, f"{claimed.label} taken to ENU (x↔y, −z)",
                       "a NED/ENU mix-up: ENU components where PX4 writes NED"),
                _mixed(claimed, Z_FLIP, f"{claimed.label} with z flipped",
                       "z up where NED has z down")]
    return [claimed,
            _mixed(claimed, FRD_FLU, f"{claimed.label} taken to FLU (−y, −z)",
                    "an FRD/FLU mix-up: FLU (ROS) body axes where PX4 writes FRD"),
            _mixed(claimed, Z_FLIP, f"{claimed.label} with z flipped",
                   "z up where FRD has z down")]


def accel_ned_readings() -> list[Reading]:
    """Readings of vehicle_local_position ax, ay, az: ∂S∂S b in NED components, and mistakes."""
    return [
        Reading("∂S∂S b in NED components (PX4 vehicle_local_position)", "b_SS", "S", 1.0,
                False, lambda f: f.b_SS),
        Reading("∂S∂S b in FRD components", "b_SS", "Sp", 1.0, False,
                lambda f: to_Sp(f.R, f.b_SS), "the other basis"),
        Reading("−∂S∂S b in NED components", "b_SS", "S", -1.0, False,
                lambda f: -f.b_SS, "the sign flipped"),
    ]


def _claimed(mp: Mapped, res: MeasuredResult) -> tuple[Array, Array, Reading, bool,
                                                       dict[str, object]] | None:
    """(t_ns, measured, claimed reading, earth, check_vector options) of a line's stream."""
    pose = mp.pose
    for tw in mp.twists:
        basis = "Sp" if tw.frame == pose.child else "S"
        if tw.linear is not None and res.source == tw.linear_field:
            return (tw.t_ns, tw.linear, linear_readings(basis, f"{tw.frame} axes")[0],
                    basis == "S", {"axes": tw.frame, "unit": "m/s"})
        if tw.angular is not None and res.source == tw.angular_field:
            return (tw.t_ns, tw.angular, angular_readings(basis, f"{tw.frame} axes")[0],
                    basis == "S", {"axes": tw.frame, "unit": "rad/s"})
    for m in mp.mounts:
        imu = m.imu
        if imu.angular_velocity is not None and res.source == imu.angular_field:
            return (imu.t_ns, imu.angular_velocity, gyro_readings(m)[0], False,
                    {"axes": m.frame, "unit": "rad/s", "fit_bias": True})
        if imu.linear_acceleration is not None and res.source == imu.linear_field:
            return (imu.t_ns, imu.linear_acceleration, accel_readings(m, mp.gravity)[0], False,
                    {"axes": m.frame, "unit": "m/s²", "gravity": mp.gravity})
    return None


def _rename(mp: Mapped, res: MeasuredResult) -> MeasuredResult:
    """A failed line, its diagnosis replaced by a mix-up that fits BETTER times better.

    The cause becomes ``basis`` with the diagnosis, whatever was named before, so that the
    JSON's cause and the line's words name the same mistake.
    """
    found = _claimed(mp, res)
    if found is None:
        return res
    t_ns, meas, claimed, earth, opts = found
    unit = str(opts.pop("unit"))
    axes = str(opts.pop("axes"))
    alt = check_vector(mp, res.name, res.source, t_ns, meas, mixups(claimed, earth), unit,
                       axes=axes, **opts)  # type: ignore[arg-type]
    best = alt.best.get("rms")
    named = res.best.get("rms", res.rms)
    # an FRD/FLU mix-up is a half turn about x: it fits as well as the turned mount named
    limit = res.rms if res.cause == "imu rotation" else min(res.rms, float(named))
    if (alt.status != "fail" or not alt.readings or alt.best.get("reading") == claimed.label
            or best is None or not best * BETTER < limit):
        return res
    res.cause = "basis"  # the mix-up's, as the line now says (not a turned mount's, a sign's)
    res.best = dict(alt.best)
    res.readings = res.readings + alt.readings[1:]
    res.detail = alt.detail
    return res


def px4_lines(mp: Mapped, results: list[CheckResult]) -> list[CheckResult]:
    """The measured lines of a PX4 log, with its own additions.

    Parameters
    ----------
    mp : Mapped
        A mapped ``px4-ulog`` log.
    results : list of CheckResult
        The lines of :func:`~rotframes.replay.foreign.measured.check_measured` (and before).

    Returns
    -------
    list of CheckResult
        The same lines, each failed one re-diagnosed against the NED/ENU and FRD/FLU mix-ups
        (a reading that fits :data:`BETTER` times better than the claimed one and than the
        mistake already named replaces the diagnosis), and a line for ``vehicle_local_position``
        ax, ay, az when the pose is in NED.  A gravity of the wrong sign, PX4's NED gravity
        taken for ROS's z-up one, is named by the accelerometer lines themselves.
    """
    out = [(_rename(mp, r) if isinstance(r, MeasuredResult) and r.status == "fail" else r)
           for r in results]
    for r in out:
        if (isinstance(r, MeasuredResult) and r.status == "fail"
                and r.best.get("gravity") == "a + g" and mp.gravity[2] > 0):
            r.detail += (" (a z-up gravity (0, 0, −9.81), ROS's, where PX4's NED has "
                         "(0, 0, +9.81))")
    if mp.pose.parent != "NED":
        return out
    for key, (t_ns, a) in mp.log.extras.items():
        if key.endswith("ax ay az"):
            res = check_vector(mp, f"{key} = ∂S∂S b", key, t_ns, a, accel_ned_readings(),
                               "m/s²", axes="NED")
            if res.status == "fail":
                res = _rename_accel(mp, res, t_ns, a)
            out.append(res)
    return out


def _rename_accel(mp: Mapped, res: MeasuredResult, t_ns: Array, a: Array) -> MeasuredResult:
    alt = check_vector(mp, res.name, res.source, t_ns, a, mixups(accel_ned_readings()[0], True),
                       "m/s²", axes="NED")
    best = alt.best.get("rms")
    if best is not None and alt.best.get("reading") != alt.readings[0]["reading"] and (
            best * BETTER < min(res.rms, float(res.best.get("rms", res.rms)))):
        res.best, res.detail = dict(alt.best), alt.detail
    return res
