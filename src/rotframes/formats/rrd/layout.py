"""The .rrd (Rerun recording) layout, defined once for the writer and the reader.

Entity paths (:data:`LAYOUT`), the vector groups (:data:`GROUPS`), the terms of the split
(7.6a), property names and the per-block checksum; the layout is specified in
docs/formats.md (".rrd").  The vectors of one group share one wide entity: Rerun pays per
entity-row, not per float (docs/performance.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from rotframes.schemas.catalogue import (
    ACCELERATIONS,
    CATALOGUE,
    FORCES,
    NAMES,
    SPLIT_TERMS,
    VELOCITIES,
)

#: The recording's application id.
APPLICATION_ID = "rotframes"
#: Rows per ``send_columns`` call of the writer (measured best for rerun 0.41: ~20k).
BLOCK_ROWS = 20_000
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
    labels_S: str = "world/labels"
    labels_Sp: str = "world/Sp/labels"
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


#: (group sub-path, catalogue names in packing order); every catalogue name is in one group:
#: the velocities (1.8.4), the accelerations (1.8.5), (1.8.6), L, L' (1.9), forces (8.1.8).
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

def group_columns(present: set[str] | frozenset[str]) -> dict[str, list[str]]:
    """Map each group sub-path to the logged vectors it packs, in order (empty groups left out)."""
    out = {}
    for sub, names in GROUPS:
        logged = [n for n in names if n in present]
        if logged:
            out[sub] = logged
    return out


def block_checksum(values: NDArray[np.float64]) -> int:
    """Compute the ``sum64`` checksum of a float64 block: its 64-bit words summed modulo 2⁶⁴.

    Rerun's format has no checksum over chunk data, so every block of every float64 entity
    carries one; any change of one value changes it (why not a CRC: docs/performance.md).

    Parameters
    ----------
    values : (n, k) float64
        The block (any shape; made C-contiguous).

    Returns
    -------
    int
        The checksum, 0 <= sum64 < 2⁶⁴ (0 for an empty block).
    """
    words = np.ascontiguousarray(values, dtype=np.float64).reshape(-1).view(np.uint64)
    return int(np.add.reduce(words, dtype=np.uint64)) if words.size else 0


__all__ = ["APPLICATION_ID", "CHECKSUM", "GROUPS", "LAYOUT", "SPLIT_TERMS", "Layout",
           "block_checksum", "group_columns"]
