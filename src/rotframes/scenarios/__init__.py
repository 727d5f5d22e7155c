"""The simulators, one module per family; importing this package registers them all."""

from rotframes.scenarios import (  # noqa: F401  (each module registers its scenarios)
    custom,
    earth,
    euler,
    pendulum,
    rigid,
    satellite,
    turntable,
)
from rotframes.scenarios.base import (
    REGISTRY,
    Param,
    Scenario,
    all_scenarios,
    coerce_param,
    get,
    parse_params,
    resolve_params,
    simulate,
    simulate_blocks,
    time_grid,
)

__all__ = ["REGISTRY", "Param", "Scenario", "all_scenarios", "coerce_param", "get",
           "parse_params", "resolve_params", "simulate", "simulate_blocks", "time_grid"]
