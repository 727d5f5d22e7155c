"""The simulators, one module per family; importing this package registers them all."""

from rotframes.scenarios import turntable  # noqa: F401
from rotframes.scenarios.base import REGISTRY, Param, Scenario, all_scenarios, get, simulate

__all__ = ["REGISTRY", "Param", "Scenario", "all_scenarios", "get", "simulate"]
