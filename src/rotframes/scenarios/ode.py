"""The integrator every integrated scenario uses: DOP853 with dense output (scipy).

:func:`dop853` caps the right-hand-side evaluations (a wrong or stiff right-hand side would
otherwise run for hours at rtol 1e-12) with a one-line ScenarioError; :func:`integrate`
samples the dense output, whose states give the velocities and, through the right-hand side,
the accelerations.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp

from rotframes.errors import ScenarioError
from rotframes.kinematics import Array

#: Integrator settings every integrated scenario uses.
RTOL = 1e-12
#: Right-hand-side evaluations after which an integration is abandoned (12 per DOP853 step:
#: ~800,000 steps, minutes of Python; the scenarios' defaults need < 10^5).
MAX_NFEV = 10_000_000


class _TooLongError(Exception):
    pass


def dop853(rhs: Callable[[float, Any], Any], y0: Array, t_span: tuple[float, float], *,
           rtol: float, atol: float | Array, max_nfev: int = MAX_NFEV) -> Any:
    """Run ``solve_ivp(rhs, t_span, y0, method="DOP853", dense_output=True)``, evaluations capped.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y) -> y'``, ``y`` of shape (d,).
    y0 : (d,) float64
        Initial state.
    t_span : tuple of float
        (t0, t1), s.
    rtol, atol : float, or (d,) float64 for atol
        Tolerances.
    max_nfev : int
        Evaluations of ``rhs`` after which the integration is abandoned.

    Returns
    -------
    scipy.integrate OdeResult
        With dense output ``sol``.

    Raises
    ------
    ScenarioError
        The integration fails or exceeds ``max_nfev``.
    """
    count = 0

    def counted(time: float, y: Any) -> Any:
        nonlocal count
        count += 1
        if count > max_nfev:
            raise _TooLongError
        return rhs(time, y)

    try:
        sol = solve_ivp(counted, t_span, y0, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True)
    except _TooLongError:
        raise ScenarioError(
            f"integration abandoned after {max_nfev:,} evaluations of the equations of "
            f"motion (t_end = {t_span[1]:g}): the motion is too fast or stiff for rtol "
            f"{rtol:g}; shorten t_end or check the parameters") from None
    if not sol.success:
        raise ScenarioError(f"integration failed: {sol.message}")
    return sol


def integrate(rhs: Callable[[float, Array], Array], y0: Array, t: Array, *,
              atol: float | Array, rtol: float = RTOL) -> Array:
    """Integrate ``y' = rhs(t, y)`` with DOP853 and return the states at ``t``.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, y) -> y'``; must accept ``y`` of shape (d,) and (d, N) (written
        component-wise), so that the caller can evaluate it on the sampled states without
        a Python loop.
    y0 : (d,) float64
        Initial state.
    t : (N,) float64
        Sample times, s, increasing.
    atol : float or (d,) float64
        Absolute tolerance.
    rtol : float
        Relative tolerance.

    Returns
    -------
    (d, N) float64
        The states at ``t`` (the first exactly ``y0``).

    Raises
    ------
    ScenarioError
        As :func:`dop853`.
    """
    y0 = np.asarray(y0, dtype=np.float64)
    if t[-1] == t[0]:
        return np.repeat(y0[:, None], t.shape[0], axis=1)
    sol = dop853(rhs, y0, (float(t[0]), float(t[-1])), rtol=rtol, atol=atol)
    Y = sol.sol(t)
    Y[:, 0] = y0  # the dense output reproduces y0 to rounding; keep it exact
    return Y


def integration_meta(atol: float | Array, rtol: float = RTOL) -> dict[str, Any]:
    """Build ``meta["integration"]``: the method and its tolerances."""
    a = np.atleast_1d(np.asarray(atol, dtype=np.float64))
    return {"method": "DOP853", "rtol": rtol,
            "atol": float(a[0]) if a.size == 1 else [float(x) for x in a]}
