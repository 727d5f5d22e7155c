"""The readings of a measured vector: what it claims to be, and the usual mistakes.

Each :class:`Reading` says it two ways: ``predict`` the vector from the pose's frame motion
(a sample at a time, for the series ``load`` shows beside the measured ones), and
``integrand`` the quantity the measured samples integrate to under that reading (the body
rate ω', the velocity ∂S b or the acceleration a of the IMU point, S components), which the
measured checks integrate over the pose's own intervals (:mod:`.increments`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy.spatial.transform import Rotation

from rotframes.kinematics import Array, cross, to_S, to_Sp
from rotframes.replay import frame_at
from rotframes.replay.frame_at import FrameAt

from .mapping import Mount


@dataclass
class Samples:
    """A measured stream at its own stamps, and what the readings need of the pose there.

    ``m`` (M, 3) the measured vector, ``rot`` the attitude (child -> parent, ``v_S =
    rot.apply(v')``) at its stamps, ``C`` (3, 3) the mount (IMU -> S' components), ``g`` (3,)
    gravity in S; ``omega_b`` a callable giving (ω_S, b) at the stamps (for ∂S' b readings).
    """

    m: Array
    rot: Rotation
    C: Array
    g: Array
    omega_b: Callable[[], tuple[Array, Array]] | None = None

    @cached_property
    def body(self) -> Array:
        """C m: the IMU's vector in S' axes."""
        return self.m @ self.C.T

    @cached_property
    def to_S(self) -> Array:
        """m taken as S' components, in S components."""
        return self.rot.apply(self.m)

    @cached_property
    def body_S(self) -> Array:
        """C m in S components."""
        return self.rot.apply(self.body)

    @cached_property
    def from_S(self) -> Array:
        """m taken as S components, in S' components."""
        return self.rot.apply(self.m, inverse=True)


@dataclass(frozen=True)
class Reading(frame_at.Reading):
    """One way to read a measured vector: what it would be, and the mistake it names.

    ``label`` is the textbook reading (∂S b in S' components ...), ``short`` the same in the
    frames' own names, ``cause`` the mistake (``""`` for the claimed reading); ``integrand``
    maps the measured :class:`Samples` to the quantity integrated (ω' for an angular reading,
    ∂S b or a in S components for a linear one), and ``lever`` the IMU point the pose's
    increments are taken at (None: the mount's; ``(0, 0, 0)``: the body origin).
    """

    cause: str = ""
    short: str = ""
    integrand: Callable[[Samples], Array] | None = None
    lever: tuple[float, float, float] | None = field(default=None)


@dataclass
class Names:
    """The frames' own names: S (``parent``), S' (``child``), the sensor's frame."""

    parent: str = "S"
    child: str = "S'"
    sensor: str = ""

    def of(self, basis: str) -> str:
        return self.child if basis == "Sp" else self.parent


def _in(basis: str, f: FrameAt, v_S: Array) -> Array:
    return to_Sp(f.R, v_S) if basis == "Sp" else v_S


def _other(basis: str) -> str:
    return "S" if basis == "Sp" else "Sp"


def _bname(basis: str) -> str:
    return "S'" if basis == "Sp" else "S"


def _vel_S(basis: str) -> Callable[[Samples], Array]:
    return (lambda s: s.to_S) if basis == "Sp" else (lambda s: s.m)


def _b_Sp_as_b_S(basis: str) -> Callable[[Samples], Array]:
    """m is ∂S' b = ḃ_S − ω×b in ``basis``: ḃ_S = m + ω×b (S components)."""
    def f(s: Samples) -> Array:
        assert s.omega_b is not None
        w, b = s.omega_b()
        return _vel_S(basis)(s) + cross(w, b)
    return f


def linear_readings(basis: str, conv: str, nm: Names | None = None) -> list[Reading]:
    """The readings of a linear velocity (twist.linear, EuRoC v_RS_R) given in ``basis``."""
    nm = nm or Names()
    o = _other(basis)
    c = f" ({conv})" if conv else ""
    v = f"velocity of {nm.child} in {nm.parent}"
    return [
        Reading(f"∂S b in {_bname(basis)} components{c}", "b_S", basis, 1.0, False,
                lambda f: _in(basis, f, f.b_S), short=f"{v}, {nm.of(basis)} axes{c}",
                integrand=_vel_S(basis)),
        Reading(f"∂S b in {_bname(o)} components", "b_S", o, 1.0, False,
                lambda f: _in(o, f, f.b_S), "the other basis"
                + (": a twist written in the parent frame" if o == "S" else ""),
                cause="basis", short=f"{v}, {nm.of(o)} axes", integrand=_vel_S(o)),
        Reading(f"∂S' b in {_bname(basis)} components", "b_Sp", basis, 1.0, False,
                lambda f: _in(basis, f, f.b_Sp), "∂S' b = ḃ_S − ω×b taken for ∂S b",
                cause="derivative frame", short=f"∂S'b (differentiated in {nm.child})",
                integrand=_b_Sp_as_b_S(basis)),
        Reading(f"∂S' b in {_bname(o)} components", "b_Sp", o, 1.0, False,
                lambda f: _in(o, f, f.b_Sp), "∂S' b for ∂S b, in the other basis",
                cause="derivative frame",
                short=f"∂S'b (differentiated in {nm.child}), {nm.of(o)} axes",
                integrand=_b_Sp_as_b_S(o)),
        Reading(f"−∂S b in {_bname(basis)} components", "b_S", basis, -1.0, False,
                lambda f: -_in(basis, f, f.b_S), "the sign flipped", cause="sign",
                short=f"−({v})", integrand=lambda s: -_vel_S(basis)(s)),
    ]


def _rate(basis: str) -> Callable[[Samples], Array]:
    return (lambda s: s.m) if basis == "Sp" else (lambda s: s.from_S)


def angular_readings(basis: str, conv: str, nm: Names | None = None) -> list[Reading]:
    """The readings of an angular velocity (twist.angular) given in ``basis``."""
    nm = nm or Names()
    o = _other(basis)
    c = f" ({conv})" if conv else ""
    w = f"ω of {nm.child} in {nm.parent}"
    return [
        Reading(f"ω in {_bname(basis)} components{c}", "omega", basis, 1.0, False,
                lambda f: _in(basis, f, f.omega), short=f"{w}, {nm.of(basis)} axes{c}",
                integrand=_rate(basis)),
        Reading(f"ω in {_bname(o)} components", "omega", o, 1.0, False,
                lambda f: _in(o, f, f.omega), "the other basis", cause="basis",
                short=f"{w}, {nm.of(o)} axes", integrand=_rate(o)),
        Reading(f"−ω in {_bname(basis)} components", "omega", basis, -1.0, False,
                lambda f: -_in(basis, f, f.omega), "the sign flipped", cause="sign",
                short=f"−({w})", integrand=lambda s: -_rate(basis)(s)),
    ]


def _imu_axes(m: Mount, f: FrameAt, v_S: Array, basis: str = "Sp") -> Array:
    """IMU components Cᵀ (v)' of a vector given in S components (``basis`` "S": Cᵀ (v), the S
    components taken for S' ones)."""
    v = to_Sp(f.R, v_S) if basis == "Sp" else v_S
    return v @ m.C  # rows: Cᵀ v


def gyro_readings(m: Mount, nm: Names | None = None) -> list[Reading]:
    """The readings of an IMU's angular_velocity (REP 145) on mount ``m``."""
    nm = nm or Names(sensor=m.frame)
    return [
        Reading(f"ω in IMU ({m.frame}) axes (REP 145)", "omega", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, f.omega), short=f"ω, {m.frame} axes (REP 145)",
                integrand=lambda s: s.body),
        Reading("ω in S components", "omega", "S", 1.0, True,
                lambda f: _imu_axes(m, f, f.omega, "S"), "S components for IMU axes",
                cause="basis", short=f"ω in {nm.parent} axes",
                integrand=lambda s: s.rot.apply(s.body, inverse=True)),
        Reading(f"−ω in IMU ({m.frame}) axes", "omega", "Sp", -1.0, True,
                lambda f: -_imu_axes(m, f, f.omega), "the gyro's sign flipped", cause="sign",
                short=f"−ω, {m.frame} axes", integrand=lambda s: -s.body),
    ]


def _a_imu(m: Mount, f: FrameAt, lever: bool = True) -> Array:
    """a at the IMU point, S components (7.6a) with v' = a' = 0."""
    if not lever:
        return f.b_SS
    rp = to_S(f.R, np.broadcast_to(m.lever_arm, f.b.shape))
    return f.b_SS + cross(f.omega_dot, rp) + cross(f.omega, cross(f.omega, rp))


def accel_readings(m: Mount, g: Array, nm: Names | None = None) -> list[Reading]:
    """The readings of an IMU's linear_acceleration (REP 145) on mount ``m``, gravity g in S."""
    nm = nm or Names(sensor=m.frame)
    ax = f"IMU ({m.frame}) axes"
    g = np.asarray(g, dtype=np.float64)
    return [
        Reading(f"a − g at the IMU point in {ax} (REP 145)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) - g),
                short=f"a − g at {m.frame}, its axes (REP 145)",
                integrand=lambda s: s.body_S + s.g),
        Reading("a − g at O' (lever arm left out)", "a_SS", "Sp", 1.0, False,
                lambda f: _imu_axes(m, f, _a_imu(m, f, False) - g),
                "the lever-arm terms ω̇×r' + ω×(ω×r') left out", cause="lever arm",
                short=f"a − g at {nm.child}'s origin (lever arm left out)",
                integrand=lambda s: s.body_S + s.g, lever=(0.0, 0.0, 0.0)),
        Reading("a (gravity left out)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f)), "gravity left out", "a",
                cause="gravity missing", short="a (gravity left out)",
                integrand=lambda s: s.body_S),
        Reading("a + g (gravity with the wrong sign)", "a_SS", "Sp", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) + g), "gravity with the wrong sign",
                "a + g", cause="gravity sign", short="a + g (gravity's sign reversed)",
                integrand=lambda s: s.body_S - s.g),
        Reading(f"−(a − g) in {ax}", "a_SS", "Sp", -1.0, True,
                lambda f: -_imu_axes(m, f, _a_imu(m, f) - g), "the sign flipped",
                cause="sign", short="−(a − g)", integrand=lambda s: -s.body_S + s.g),
        Reading("a − g in S components", "a_SS", "S", 1.0, True,
                lambda f: _imu_axes(m, f, _a_imu(m, f) - g, "S"),
                "S components for IMU axes", cause="basis", short=f"a − g in {nm.parent} axes",
                integrand=lambda s: s.body + s.g),
    ]


def turned(r: Reading, C: Array, label: str, short: str, cause: str = "imu rotation",
           mistake: str = "the IMU's axes turned") -> Reading:
    """``r`` with the IMU's axes ``C`` (IMU -> S') in place of the mount's."""
    base = r.integrand
    assert base is not None

    def f(s: Samples) -> Array:
        return base(Samples(s.m, s.rot, C, s.g, s.omega_b))

    return Reading(label, r.quantity, r.basis, r.sign, r.lever_arm, r.predict, mistake,
                   r.gravity, cause=cause, short=short, integrand=f, lever=r.lever)


def mixed(r: Reading, P: Array, label: str, mistake: str) -> Reading:
    """``r`` of a vector written in other axes: the measured m is P (the claimed vector)."""
    base_i, base_p = r.integrand, r.predict
    assert base_i is not None

    def f(s: Samples) -> Array:
        return base_i(Samples(s.m @ P.T, s.rot, s.C, s.g, s.omega_b))

    return Reading(label, r.quantity, r.basis, r.sign, r.lever_arm,
                   lambda fa: base_p(fa) @ P.T, mistake, r.gravity, cause="basis",
                   short=label, integrand=f, lever=r.lever)


def with_lever(r: Reading, arm: Array, label: str, short: str) -> Reading:
    """``r`` with the pose's increments taken at the IMU point ``arm`` (S' components, m)."""
    return Reading(label, r.quantity, r.basis, r.sign, r.lever_arm, r.predict, "the lever arm",
                   r.gravity, cause="lever arm", short=short, integrand=r.integrand,
                   lever=(float(arm[0]), float(arm[1]), float(arm[2])))


__all__ = ["Names", "Reading", "Samples", "accel_readings", "angular_readings",
           "gyro_readings", "linear_readings", "mixed", "turned", "with_lever"]
