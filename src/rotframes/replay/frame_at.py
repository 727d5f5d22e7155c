"""The frame motion at a sensor's samples, and a reading of what the sensor measures.

One :class:`FrameAt` and one :class:`Reading` serve both the exact sensor checks of a
simulator's log (:mod:`rotframes.replay.checks.sensors`) and the measured checks of a robot
log (:mod:`rotframes.replay.foreign.readings` extends the reading with its integrand).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from rotframes.kinematics import Array, cross


@dataclass
class FrameAt:
    """The frame motion at M times, S components; ``ok`` (M,) where it is defined.

    ``b``, ``b_S`` (ḃ_S), ``b_SS`` (b̈_S), ``omega`` (ω), ``omega_dot`` (ω̇) are (M, 3);
    ``R`` (M, 3, 3) takes S components to S' ((a)' = R (a)).
    """

    ok: Array
    b: Array
    b_S: Array
    b_SS: Array
    R: Array
    omega: Array
    omega_dot: Array

    @property
    def b_Sp(self) -> Array:
        """∂S' b = ḃ_S − ω×b (4.3.1), S components, (M, 3)."""
        return self.b_S - cross(self.omega, self.b)


@dataclass(frozen=True)
class Reading:
    """One way to read a measured vector: its label, the catalogue quantity, the basis it is
    given in (``"S"`` or ``"Sp"``), a sign, whether a lever arm applies, ``predict`` the
    vector (M, 3) from a :class:`FrameAt`, the mistake it names (``""`` for the claimed
    reading) and the specific force's convention."""

    label: str
    quantity: str
    basis: str
    sign: float
    lever_arm: bool
    predict: Callable[[FrameAt], Array]
    mistake: str = ""
    gravity: str = "a − g"
