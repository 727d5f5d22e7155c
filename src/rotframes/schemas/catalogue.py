"""The quantity catalogue: every logged vector, its definition, kind and label.

Names are fixed by the file formats (docs/formats.md): ``p`` marks a prime (r' is ``rp``),
``Sp`` the frame S', and ``a_XY = ∂X ∂Y r``, outer derivative first (1.8.5), (1.8.6).  The
CLI, the recorders, the readers and the checks all take names and labels from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

#: Version of the logged layout (.rrd entity paths, .mcap messages, metadata keys).
SCHEMA_VERSION = 1

Kind = Literal["frame", "position", "velocity", "acceleration", "momentum", "force"]
Nature = Literal["natural", "cross", "frame", "force"]
FrameName = Literal["S", "Sp"]


@dataclass(frozen=True)
class Quantity:
    """One catalogue entry.

    Attributes
    ----------
    name, label, long_label : str
        Code name (``a_SpS``), short label (``a_S'S``) and label spelling both subscripts.
    kind : {"frame", "position", "velocity", "acceleration", "momentum", "force"}
        The family, which fixes the unit (m, m/s, m/s², kg m²/s, N; ω in rad/s).
    nature : {"natural", "cross", "frame", "force"}
        Whether vector and derivative belong to the same frame (1.8.4), (1.8.5).
    definition : str
        The definition, with the source's equation number.
    frames : tuple of {"S", "Sp"}
        The frames of the derivatives taken, outer first.
    d_S, d_Sp : str or None
        The catalogue quantities that are this one's ∂S / ∂S' derivative, which the
        derivative checks use.
    equation : str
        The source's equation number of the definition or closed form, or "".
    """

    name: str
    label: str
    long_label: str
    kind: Kind
    nature: Nature
    definition: str
    frames: tuple[FrameName, ...] = ()
    d_S: str | None = None
    d_Sp: str | None = None
    equation: str = ""


_Q = Quantity

QUANTITIES: tuple[Quantity, ...] = (
    # frame quantities
    _Q("omega", "ω", "ω", "frame", "frame", "angular velocity of S' relative to S (1.7.1)",
       d_S="omega_dot", d_Sp="omega_dot", equation="(1.7.1)"),
    _Q("omega_dot", "ω̇", "ω̇", "frame", "frame", "∂S ω = ∂S' ω (2.6)", ("S",),
       equation="(2.6)"),
    _Q("b", "b", "b", "frame", "frame", "vector from O to O' (6.1)", d_S="b_S", d_Sp="b_Sp",
       equation="(6.1)"),
    _Q("b_S", "ḃ_S", "ḃ_S", "frame", "frame", "∂S b", ("S",), d_S="b_SS", d_Sp="b_SpS"),
    _Q("b_Sp", "ḃ_S'", "ḃ_S'", "frame", "frame", "∂S' b = ḃ_S − ω×b (4.3.1)", ("Sp",),
       d_S="b_SSp", d_Sp="b_SpSp", equation="(4.3.1)"),
    _Q("b_SS", "b̈_S", "b̈_SS", "frame", "frame", "∂S∂S b", ("S", "S")),
    _Q("b_SSp", "b̈_SS'", "b̈_SS'", "frame", "frame", "∂S∂S' b", ("S", "Sp")),
    _Q("b_SpS", "b̈_S'S", "b̈_S'S", "frame", "frame", "∂S'∂S b", ("Sp", "S")),
    _Q("b_SpSp", "b̈_S'", "b̈_S'S'", "frame", "frame", "∂S'∂S' b (7.11)", ("Sp", "Sp"),
       equation="(7.11)"),
    # positions
    _Q("r", "r", "r", "position", "natural", "vector from O to the particle (6.1)",
       d_S="v_S", d_Sp="v_Sp", equation="(6.1)"),
    _Q("rp", "r'", "r'", "position", "natural", "vector from O' to the particle, r − b (6.1)",
       d_S="vp_S", d_Sp="vp_Sp", equation="(6.1)"),
    # the four velocities (1.8.4)
    _Q("v_S", "v", "v_S", "velocity", "natural", "∂S r", ("S",), "a_SS", "a_SpS", "(6.6a)"),
    _Q("v_Sp", "v_S'", "v_S'", "velocity", "cross", "∂S' r", ("Sp",), "a_SSp", "a_SpSp",
       "(6.3a)"),
    _Q("vp_S", "v'_S", "v'_S", "velocity", "cross", "∂S r'", ("S",), "ap_SS", "ap_SpS",
       "(6.8a)"),
    _Q("vp_Sp", "v'", "v'_S'", "velocity", "natural", "∂S' r'", ("Sp",), "ap_SSp", "ap_SpSp"),
    # the eight accelerations (1.8.5), (1.8.6)
    _Q("a_SS", "a", "a_SS", "acceleration", "natural", "∂S∂S r", ("S", "S"),
       equation="(7.6a)"),
    _Q("a_SSp", "a_SS'", "a_SS'", "acceleration", "cross", "∂S∂S' r", ("S", "Sp")),
    _Q("a_SpS", "a_S'S", "a_S'S", "acceleration", "cross", "∂S'∂S r", ("Sp", "S")),
    _Q("a_SpSp", "a_S'", "a_S'S'", "acceleration", "cross", "∂S'∂S' r", ("Sp", "Sp"),
       equation="(7.7)"),
    _Q("ap_SS", "a'_S", "a'_SS", "acceleration", "cross", "∂S∂S r'", ("S", "S"),
       equation="(7.4)"),
    _Q("ap_SSp", "a'_SS'", "a'_SS'", "acceleration", "cross", "∂S∂S' r'", ("S", "Sp")),
    _Q("ap_SpS", "a'_S'S", "a'_S'S", "acceleration", "cross", "∂S'∂S r'", ("Sp", "S"),
       equation="(7.2)"),
    _Q("ap_SpSp", "a'", "a'_S'S'", "acceleration", "natural", "∂S'∂S' r'", ("Sp", "Sp")),
    # angular momentum (1.9)
    _Q("L", "L", "L", "momentum", "natural",
       "angular momentum about O, natural in S: r × m v, or I ω for a rigid body (1.9.3)",
       equation="(1.9.3)"),
    _Q("Lp", "L'", "L'", "momentum", "natural", "r' × m v' about O', natural in S' (1.9.6)",
       equation="(1.9.6)"),
    # forces (8.1.8), when known
    _Q("F", "F", "F", "force", "force", "real force on the particle, F = m a with S inertial"),
    _Q("F_frame", "F_frame", "−m b̈_S", "force", "force", "−m b̈_S (8.1.8)",
       equation="(8.1.8)"),
    _Q("F_centrifugal", "F_cf", "−m ω×(ω×r')", "force", "force", "−m ω×(ω×r') (8.1.8)",
       equation="(8.1.8)"),
    _Q("F_coriolis", "F_cor", "−2m ω×v'", "force", "force", "−2m ω×v' (8.1.8)",
       equation="(8.1.8)"),
    _Q("F_euler", "F_Euler", "−m ω̇×r'", "force", "force", "−m ω̇×r' (8.1.8)",
       equation="(8.1.8)"),
)

CATALOGUE: dict[str, Quantity] = {q.name: q for q in QUANTITIES}
NAMES: tuple[str, ...] = tuple(q.name for q in QUANTITIES)

FRAME_NAMES = tuple(q.name for q in QUANTITIES if q.kind == "frame")
VELOCITIES = ("v_S", "v_Sp", "vp_S", "vp_Sp")
ACCELERATIONS = ("a_SS", "a_SSp", "a_SpS", "a_SpSp", "ap_SS", "ap_SSp", "ap_SpS", "ap_SpSp")
KINEMATIC = FRAME_NAMES + ("r", "rp") + VELOCITIES + ACCELERATIONS
FORCES = ("F", "F_frame", "F_centrifugal", "F_coriolis", "F_euler")
FICTITIOUS = FORCES[1:]
#: (name, label) of the terms of (7.6a), in the order of the equation (the keys of
#: :func:`rotframes.kinematics.acceleration_split`, with a and a')
SPLIT_TERMS: tuple[tuple[str, str], ...] = (
    ("a", "a"),
    ("ap", "a'"),
    ("euler", "ω̇×r'"),
    ("coriolis", "2ω×v'"),
    ("centripetal", "ω×(ω×r')"),
    ("frame", "b̈_S"),
)

#: The quantities every kinematic log must carry (the structure check).
REQUIRED: tuple[str, ...] = KINEMATIC + ("L", "Lp")


def quantity(name: str) -> Quantity:
    """Return the catalogue entry for ``name``.

    Raises
    ------
    KeyError
        ``name`` is not in the catalogue (the message lists the valid names).
    """
    try:
        return CATALOGUE[name]
    except KeyError:
        raise KeyError(f"unknown quantity {name!r}; known: {', '.join(NAMES)}") from None
