"""Time stamps of both formats: exact integer nanoseconds of the float64 seconds ``t``."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: nanoseconds per second
NS_PER_S = 1_000_000_000


def ns_from_seconds(t: NDArray[np.float64]) -> NDArray[np.int64]:
    """Convert seconds to exact integer nanoseconds: ``round(t·1e9)`` (half to even).

    The .rrd ``t`` timeline and the MCAP ``log_time``/``publish_time`` both hold this; the
    exact float64 ``t`` is logged beside it (docs/formats.md).

    Parameters
    ----------
    t : (N,) float64
        Times, s (any shape).

    Returns
    -------
    (N,) int64
        Times, ns, of the shape of ``t``.
    """
    return np.round(np.asarray(t, dtype=np.float64) * 1e9).astype(np.int64)


__all__ = ["NS_PER_S", "ns_from_seconds"]
