"""The logged record, defined once for writers and readers.

The quantity catalogue and the schema version (:mod:`.catalogue`), the MCAP layout
(:mod:`.mcap`), the .rrd layout (:mod:`.rrd`) and the time stamps (:mod:`.time`).
"""

from rotframes.schemas.catalogue import (
    ACCELERATIONS,
    CATALOGUE,
    FICTITIOUS,
    FORCES,
    FRAME_NAMES,
    KINEMATIC,
    NAMES,
    QUANTITIES,
    REQUIRED,
    SCHEMA_VERSION,
    SPLIT_TERMS,
    VELOCITIES,
    Quantity,
    quantity,
)

__all__ = [
    "ACCELERATIONS",
    "CATALOGUE",
    "FICTITIOUS",
    "FORCES",
    "FRAME_NAMES",
    "KINEMATIC",
    "NAMES",
    "QUANTITIES",
    "REQUIRED",
    "SCHEMA_VERSION",
    "SPLIT_TERMS",
    "VELOCITIES",
    "Quantity",
    "quantity",
]
