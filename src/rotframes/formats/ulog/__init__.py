"""PX4 ULog flight logs: :func:`read_ulog` (S = local NED, S' = FRD body)."""

from .read import read_ulog

__all__ = ["read_ulog"]
