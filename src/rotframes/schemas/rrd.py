"""The .rrd (Rerun recording) layout, for the writer and the reader: entity paths, the
vector groups, property names and the per-block checksum (docs/formats.md, ".rrd").
Schema version :data:`~rotframes.schemas.SCHEMA_VERSION`; time stamps in
:mod:`rotframes.schemas.time`.

Entity paths (:data:`LAYOUT`):

* ``world`` — frame S: ``ViewCoordinates.RIGHT_HAND_Z_UP`` and its axes (static).
* ``world/Sp`` — frame S': ``Transform3D(translation=b, mat3x3=Rᵀ)``, parent-from-child,
  ``(p) = Rᵀ (p)' + b`` by (1.1.2) and (6.1), and its axes.
* ``world/vectors/<group>`` — the **S components** of the vectors of one catalogue group,
  float64 ``Scalars``, three per vector in the group's order (x, y, z of the first, then
  the second, ...).  Groups (:data:`GROUPS`): ``frame`` (ω, ω̇, b and its derivatives),
  ``positions`` (r, r'), ``velocities/natural``, ``velocities/cross`` (1.8.4),
  ``accelerations/natural``, ``accelerations/cross`` (1.8.5-6), ``dynamics`` (L, L' (1.9),
  the forces (8.1.8)).  Series names are the catalogue labels (``v'_S x (S)``).
* ``world/Sp/vectors/<group>`` — the same vectors' **S' components** ``(a)' = R (a)``.
* ``world/Sp/R`` — the nine entries of R, row-major (R11, R12, ..., R33), float64.
* ``meta/t`` — the exact float64 t (the ``t`` timeline holds ``round(t·1e9)`` ns).
* ``meta/checksums`` — one row per block, sent after the block's data, at its first
  sample: ``block_end`` (uint64) and ``sum64`` (uint64 list, :func:`block_checksum` of the
  block of each entity named by the property's ``checksum_entities``), so that a reader
  detects a corrupted value and knows which blocks of a cut file arrived whole.
* ``scalars`` — the run's extra scalar series, one component each.
* ``split`` — the acceleration split (7.6a) in S components, 18 components:
  ``a``, ``a'``, ``ω̇×r'`` (Euler), ``2ω×v'`` (Coriolis), ``ω×(ω×r')`` (centripetal),
  ``b̈_S`` (frame), so that ``a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S``.
* display only, float32: ``world/arrows/<name>`` and ``world/Sp/arrows/<name>``
  (``Arrows3D``, one entity per vector, in S and in S' components), ``world/particle``,
  ``world/Sp/particle`` (``Points3D``) and ``world/path``, ``world/Sp/path`` (the whole
  path as a static ``LineStrips3D``, sent at the end).
* recording properties: ``rotframes`` (``schema_version``, ``rows`` — the rows written so
  far: sent first with 0 and again after each block —, ``expected_rows`` (0 if unknown),
  ``columns`` — JSON of which vectors each group entity packs —, ``meta_json``, the
  complete ``run.meta``, ``checksum`` = ``"sum64"`` and ``checksum_entities``, JSON),
  ``scenario`` (its name and parameters), and, written last, ``rotframes_complete``
  (``rows``): a file without it is an unfinished recording.

Why groups and not one entity per vector: rerun pays per entity-row, not per float
(docs/performance.md), so the vectors of one catalogue group share one wide entity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rotframes.schemas.catalogue import ACCELERATIONS, CATALOGUE, FORCES, NAMES, VELOCITIES

#: The recording's application id.
APPLICATION_ID = "rotframes"
#: Name of the per-block checksum (:func:`block_checksum`) in the ``rotframes`` property.
CHECKSUM = "sum64"


@dataclass(frozen=True)
class Layout:
    """Entity paths and property names of the rotframes .rrd layout (schema version 1)."""

    world: str = "world"
    frame_Sp: str = "world/Sp"
    vectors_S: str = "world/vectors"
    vectors_Sp: str = "world/Sp/vectors"
    R: str = "world/Sp/R"
    t: str = "meta/t"
    checksums: str = "meta/checksums"
    scalars: str = "scalars"
    split: str = "split"
    arrows_S: str = "world/arrows"
    arrows_Sp: str = "world/Sp/arrows"
    particle_S: str = "world/particle"
    particle_Sp: str = "world/Sp/particle"
    path_S: str = "world/path"
    path_Sp: str = "world/Sp/path"
    prop_rotframes: str = "rotframes"
    prop_scenario: str = "scenario"
    prop_complete: str = "rotframes_complete"
    timeline_t: str = "t"
    timeline_step: str = "step"


LAYOUT = Layout()


def _of_nature(names: tuple[str, ...], nature: str) -> tuple[str, ...]:
    return tuple(n for n in names if CATALOGUE[n].nature == nature)


#: (group sub-path, catalogue names in packing order); every catalogue name is in one group.
GROUPS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("frame", ("omega", "omega_dot", "b", "b_S", "b_Sp", "b_SS", "b_SSp", "b_SpS", "b_SpSp")),
    ("positions", ("r", "rp")),
    ("velocities/natural", _of_nature(VELOCITIES, "natural")),
    ("velocities/cross", _of_nature(VELOCITIES, "cross")),
    ("accelerations/natural", _of_nature(ACCELERATIONS, "natural")),
    ("accelerations/cross", _of_nature(ACCELERATIONS, "cross")),
    ("dynamics", ("L", "Lp", *FORCES)),
)
assert sorted(n for _, names in GROUPS for n in names) == sorted(NAMES)

#: (name, label) of the terms of (7.6a), in the order of the equation.
SPLIT_TERMS: tuple[tuple[str, str], ...] = (
    ("a", "a"),
    ("ap", "a'"),
    ("euler", "ω̇×r'"),
    ("coriolis", "2ω×v'"),
    ("centripetal", "ω×(ω×r')"),
    ("frame", "b̈_S"),
)


def group_columns(present: set[str] | frozenset[str]) -> dict[str, list[str]]:
    """Group sub-path -> the logged vectors it packs, in order (empty groups left out)."""
    out = {}
    for sub, names in GROUPS:
        logged = [n for n in names if n in present]
        if logged:
            out[sub] = logged
    return out


def block_checksum(values: NDArray[np.float64]) -> int:
    """The ``sum64`` checksum of a C-contiguous float64 block: the sum of its 64-bit words
    modulo 2⁶⁴.  Rerun's file format has no checksum over chunk data, so every block of
    every float64 entity carries one; any change of one value changes it (why not a CRC:
    docs/performance.md)."""
    words = np.ascontiguousarray(values, dtype=np.float64).reshape(-1).view(np.uint64)
    return int(np.add.reduce(words, dtype=np.uint64)) if words.size else 0


__all__ = ["APPLICATION_ID", "CHECKSUM", "GROUPS", "LAYOUT", "SPLIT_TERMS", "Layout",
           "block_checksum", "group_columns"]
