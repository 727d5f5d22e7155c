"""The logged record: the quantity catalogue, the .proto files and the schema version."""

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
    VELOCITIES,
    Quantity,
    quantity,
)

#: Version of the logged layout (.rrd entity paths, .mcap messages, metadata keys).
SCHEMA_VERSION = 1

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
    "VELOCITIES",
    "Quantity",
    "quantity",
]
