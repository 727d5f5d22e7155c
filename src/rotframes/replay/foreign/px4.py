"""The readings of a NED/FRD pose (PX4's conventions): the mix-ups with ROS's, and a(NED).

A pose of FRD in NED carries, besides the usual mistakes of every reading, the mix-ups of
PX4's conventions with ROS's (:func:`mixups`: ENU components for NED, FLU axes for FRD, a z
flip), judged like any reading (:mod:`.judge`); and ``vehicle_local_position`` ax, ay, az,
∂S∂S b in NED components, gets its own line (:func:`.measured.accel_ned_lines`).
"""

from __future__ import annotations

import numpy as np

from rotframes.kinematics import to_Sp

from .readings import Reading, mixed

#: NED components -> ENU components (x and y swapped, z flipped); its own inverse
NED_ENU = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
#: FRD axes -> FLU axes (y and z flipped); its own inverse
FRD_FLU = np.diag([1.0, -1.0, -1.0])
#: a z flip alone (an up axis for a down one)
Z_FLIP = np.diag([1.0, 1.0, -1.0])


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
        ENU for NED and a z flip (earth), or FLU for FRD and a z flip (body); cause ``basis``.
    """
    if earth:
        return [mixed(claimed, NED_ENU, f"{claimed.label} taken to ENU (x↔y, −z)",
                      "a NED/ENU mix-up: ENU components where PX4 writes NED"),
                mixed(claimed, Z_FLIP, f"{claimed.label} with z flipped",
                      "z up where NED has z down")]
    return [mixed(claimed, FRD_FLU, f"{claimed.label} taken to FLU (−y, −z)",
                  "an FRD/FLU mix-up: FLU (ROS) body axes where PX4 writes FRD"),
            mixed(claimed, Z_FLIP, f"{claimed.label} with z flipped",
                  "z up where FRD has z down")]


def accel_ned_readings() -> list[Reading]:
    """Readings of vehicle_local_position ax, ay, az: ∂S∂S b in NED components, and mistakes."""
    claimed = Reading("∂S∂S b in NED components (PX4 vehicle_local_position)", "b_SS", "S",
                      1.0, False, lambda f: f.b_SS, short="∂S∂S b in NED components",
                      integrand=lambda s: s.m, lever=(0.0, 0.0, 0.0))
    return [
        claimed,
        Reading("∂S∂S b in FRD components", "b_SS", "Sp", 1.0, False,
                lambda f: to_Sp(f.R, f.b_SS), "the other basis", cause="basis",
                short="∂S∂S b in FRD components", integrand=lambda s: s.to_S,
                lever=(0.0, 0.0, 0.0)),
        Reading("−∂S∂S b in NED components", "b_SS", "S", -1.0, False,
                lambda f: -f.b_SS, "the sign flipped", cause="sign", short="−∂S∂S b",
                integrand=lambda s: -s.m, lever=(0.0, 0.0, 0.0)),
        *mixups(claimed, True),
    ]


__all__ = ["FRD_FLU", "NED_ENU", "Z_FLIP", "accel_ned_readings", "mixups"]
