"""The scenario registry, parameter validation, the time grid and Run assembly.

A scenario is a function ``f(t, **params) -> Run`` registered with its parameters, its source
section and a default duration.  Every simulator computes the frame motion and the particle's
natural motion exactly and hands them to :func:`build_run`, which solves the forward or the
inverse problem of :mod:`rotframes.kinematics`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from rotframes._version import __version__
from rotframes.display.declarations import Display
from rotframes.errors import ParameterError, ScenarioError, did_you_mean
from rotframes.kinematics import (
    Array,
    FrameMotion,
    ParticleMotion,
    catalogue,
)
from rotframes.run import Run
from rotframes.schemas import SCHEMA_VERSION

MAX_STEPS = 100_000_000
#: Longest duration a log can hold: both formats stamp samples in int64 nanoseconds.
MAX_T_END = (2**63 - 1) / 1e9


@dataclass(frozen=True)
class Param:
    """One scenario parameter.

    Attributes
    ----------
    name : str
        The name given as ``-p name=value``.
    default : Any
        The value when not given.
    unit, doc : str
        Its unit (SI) and meaning.
    kind : {"float", "int", "bool", "choice", "expr"}
        How a value is converted; ``expr`` is an expression string.
    choices : tuple of str
        The valid values of a ``choice``.
    positive, nonnegative : bool
        Require ``> 0`` / ``>= 0``.
    """

    name: str
    default: Any
    unit: str = ""
    doc: str = ""
    kind: str = "float"
    choices: tuple[str, ...] = ()
    positive: bool = False
    nonnegative: bool = False
    #: closed interval the value must lie in (a latitude, an obliquity), or None
    bounds: tuple[float, float] | None = None



@dataclass(frozen=True)
class Scenario:
    """A registered simulator: ``func(t, **params) -> Run`` with its parameters.

    ``section`` is the source's section, ``default_t_end(params)`` the natural duration, s;
    ``display`` what the viewers show of it; ``sliceable``: a closed form of t sample by
    sample, so a slice of the grid simulates to the same slice of the run, bit for bit
    (:func:`simulate_blocks` simulates it block by block).
    """

    name: str
    func: Callable[..., Run]
    params: tuple[Param, ...]
    section: str
    summary: str
    default_t_end: Callable[[dict[str, Any]], float]
    default_steps: int = 1001
    display: Display = Display()
    sliceable: bool = False

    def param(self, name: str) -> Param:
        """Return the parameter ``name``; ParameterError listing the valid ones otherwise."""
        for p in self.params:
            if p.name == name:
                return p
        valid = ", ".join(p.name for p in self.params)
        raise ParameterError(f"{self.name}: unknown parameter {name!r}; valid: {valid}"
                             + did_you_mean(name, (p.name for p in self.params)))


REGISTRY: dict[str, Scenario] = {}


def register(
    name: str,
    *,
    params: tuple[Param, ...],
    section: str,
    summary: str,
    t_end: Callable[[dict[str, Any]], float] | float,
    steps: int = 1001,
    display: Display | None = None,
    sliceable: bool = False,
) -> Callable[[Callable[..., Run]], Callable[..., Run]]:
    """Register ``func(t, **params) -> Run`` as scenario ``name`` (a decorator).

    ``display``: its story plots, top views and scalar units (written into every run's
    ``meta["view"]`` by :func:`make_meta`); ``sliceable``: see :class:`Scenario`.
    """

    def deco(func: Callable[..., Run]) -> Callable[..., Run]:
        t_end_fn = t_end if callable(t_end) else (lambda _p, _v=float(t_end): _v)
        shown = display or Display()
        REGISTRY[name] = Scenario(name, _named(name, shown, func), params, section, summary,
                                  t_end_fn, steps, shown, sliceable)
        return func

    return deco


def get(name: str) -> Scenario:
    """Return the registered scenario ``name``.

    Raises
    ------
    ScenarioError
        ``name`` is not registered (the message lists the known ones).
    """
    try:
        return REGISTRY[name]
    except KeyError:
        known = ", ".join(sorted(REGISTRY))
        raise ScenarioError(f"unknown scenario {name!r}; known: {known}"
                            + did_you_mean(name, REGISTRY)) from None


def all_scenarios() -> list[Scenario]:
    """Return every registered scenario, in registration order."""
    return list(REGISTRY.values())


def coerce_param(scenario: Scenario, p: Param, value: Any) -> Any:
    """Convert and validate one parameter value.

    Raises
    ------
    ParameterError
        The value is not of the parameter's kind, not finite, or out of its range.
    """
    where = f"{scenario.name}: parameter {p.name}"
    if p.kind == "choice":
        v = str(value)
        if v not in p.choices:
            raise ParameterError(f"{where} = {v!r}; choose one of {', '.join(p.choices)}"
                                 + did_you_mean(str(v), p.choices))
        return v
    if p.kind == "expr":
        if not isinstance(value, (str, tuple, list)):
            raise ParameterError(f"{where}: expected an expression string, got {value!r}")
        return value
    if p.kind == "bool":
        if isinstance(value, str):
            low = value.strip().lower()
            if low in ("1", "true", "yes", "on"):
                return True
            if low in ("0", "false", "no", "off"):
                return False
            raise ParameterError(f"{where} = {value!r} is not a boolean (true/false)")
        return bool(value)
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{where} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise ParameterError(f"{where} = {value!r} is not finite")
    if p.positive and v <= 0:
        raise ParameterError(f"{where} = {v!r} must be > 0")
    if p.nonnegative and v < 0:
        raise ParameterError(f"{where} = {v!r} must be >= 0")
    if p.bounds is not None and not p.bounds[0] <= v <= p.bounds[1]:
        raise ParameterError(f"{where} = {v!r} {p.unit}".rstrip()
                             + f" is outside [{p.bounds[0]:g}, {p.bounds[1]:g}]")
    if p.kind == "int":
        if v != int(v):
            raise ParameterError(f"{where} = {value!r} is not an integer")
        return int(v)
    return v


def parse_params(items: Sequence[str] | None) -> dict[str, str]:
    """Parse ``["omega=1", "b=0.5"]`` into ``{"omega": "1", "b": "0.5"}``.

    The values stay strings; :func:`resolve_params` converts them.

    Raises
    ------
    ParameterError
        An item without ``=`` or a key given twice.
    """
    out: dict[str, str] = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"-p {item!r}: expected key=value")
        if key in out:
            raise ParameterError(f"-p {key}: given twice")
        out[key] = value.strip()
    return out


def resolve_params(scenario: Scenario, given: Mapping[str, Any]) -> dict[str, Any]:
    """Return the scenario's defaults overlaid with ``given``, each validated."""
    out = {p.name: p.default for p in scenario.params}
    for key, value in given.items():
        p = scenario.param(key)
        out[key] = coerce_param(scenario, p, value)
    return out


def time_grid(
    t_end: float, steps: int | None = None, dt: float | None = None
) -> Array:
    """Build the sample times from 0 to ``t_end``: ``steps`` evenly spaced, or every ``dt``.

    Parameters
    ----------
    t_end : float
        Duration, s, finite and > 0.
    steps : int, optional
        Number of samples, 2 <= steps <= ``MAX_STEPS``.
    dt : float, optional
        Sample spacing, s (instead of ``steps``).

    Returns
    -------
    (N,) float64
        Times, s, starting at 0.

    Raises
    ------
    ParameterError
        Both or neither of ``steps`` and ``dt``, or a value out of range.
    """
    if not (isinstance(t_end, (int, float)) and math.isfinite(t_end)) or t_end <= 0:
        raise ParameterError(f"t_end = {t_end!r} must be a finite number > 0")
    if t_end > MAX_T_END:
        raise ParameterError(f"t_end = {t_end!r} s is more than the {MAX_T_END:.3g} s that "
                             "int64 nanosecond time stamps hold")
    if steps is not None and dt is not None:
        raise ParameterError("give steps or dt, not both")
    if dt is not None:
        if not math.isfinite(dt) or dt <= 0:
            raise ParameterError(f"dt = {dt!r} must be a finite number > 0")
        ratio = t_end / dt * (1 + 1e-12)  # inf for a subnormal dt: never converted
        if not ratio < MAX_STEPS:
            raise ParameterError(f"dt = {dt!r} gives {ratio + 1:.3g} steps, more than "
                                 f"{MAX_STEPS}")
        n = int(math.floor(ratio)) + 1
        if n < 2:
            raise ParameterError(f"dt = {dt!r} is longer than t_end = {t_end!r}")
        if n > MAX_STEPS:
            raise ParameterError(f"dt = {dt!r} gives {n} steps, more than {MAX_STEPS}")
        return np.arange(n, dtype=np.float64) * float(dt)
    if steps is None:
        raise ParameterError("give steps or dt")
    if isinstance(steps, bool) or int(steps) != steps:
        raise ParameterError(f"steps = {steps!r} must be an integer")
    if steps < 2:
        raise ParameterError(f"steps = {steps!r} must be >= 2")
    if steps > MAX_STEPS:
        raise ParameterError(f"steps = {steps!r} is more than {MAX_STEPS}")
    return np.linspace(0.0, float(t_end), int(steps))


def simulate(
    name: str,
    t_end: float | None = None,
    steps: int | None = None,
    dt: float | None = None,
    **params: Any,
) -> Run:
    """Simulate scenario ``name`` and return its Run.

    Parameters
    ----------
    name : str
        A registered scenario.
    t_end : float, optional
        Duration, s; defaults to the scenario's natural one (e.g. r'0/V for Problem 1).
    steps : int, optional
        Number of samples; the scenario's default when neither ``steps`` nor ``dt`` is given.
    dt : float, optional
        Sample spacing, s.
    **params
        Scenario parameters (strings or values).

    Returns
    -------
    Run

    Raises
    ------
    ScenarioError, ParameterError
        An unknown scenario, or a bad parameter, duration or step count.
    """
    scenario = get(name)
    values = resolve_params(scenario, params)
    if t_end is None:
        t_end = float(scenario.default_t_end(values))
    if steps is None and dt is None:
        steps = scenario.default_steps
    t = time_grid(t_end, steps, dt)
    # an overflow gives inf/nan, which the Run's validation names (quantity and sample)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return scenario.func(t, **values)


def simulate_blocks(
    name: str,
    t_end: float | None = None,
    steps: int | None = None,
    dt: float | None = None,
    *,
    block: int = 20_000,
    **params: Any,
) -> tuple[int, Iterator[Run]]:
    """The run of :func:`simulate`, as consecutive Runs of at most ``block`` samples, and
    its length.  Scenarios registered ``sliceable`` are simulated block by
    block, so that a long recording starts at once and never is in memory whole; the
    integrated ones are simulated whole, then cut."""
    scenario = get(name)
    values = resolve_params(scenario, params)
    if t_end is None:
        t_end = float(scenario.default_t_end(values))
    if steps is None and dt is None:
        steps = scenario.default_steps
    t = time_grid(t_end, steps, dt)
    if block < 1:
        raise ParameterError(f"block = {block!r} must be >= 1")

    def blocks() -> Iterator[Run]:
        if scenario.sliceable:
            for i in range(0, t.size, block):
                yield scenario.func(t[i:i + block], **values)
            return
        run = scenario.func(t, **values)
        for i in range(0, run.n, block):
            yield run[i:i + block]

    return int(t.size), blocks()


def make_meta(
    params: Mapping[str, Any],
    *,
    mass: float,
    special_case: str | None,
    inertial: bool,
    problem: str = "forward",
    scenario: str | None = None,
    **extra: Any,
) -> dict[str, Any]:
    """Build the Run metadata every simulator writes (docs/formats.md, "Run metadata").

    A registered simulator names no scenario here: its registration gives every Run it makes
    ``meta["scenario"]`` (the name it is registered under, written once) and the ``view`` of
    its :class:`Display` (:func:`register`); ``scenario`` names the Run of anything else.
    ``view=`` gives display hints of the run's own.
    """
    meta = {
        **({"scenario": scenario} if scenario is not None else {}),
        "params": dict(params),
        "mass": float(mass),
        "special_case": special_case,
        "inertial": bool(inertial),
        "problem": problem,
        "rotframes_version": __version__,
        "schema_version": SCHEMA_VERSION,
    }
    meta.update(extra)
    return meta


def _named(name: str, display: Display, func: Callable[..., Run]) -> Callable[..., Run]:
    """``func`` whose Runs carry the scenario's name and display (given once, at
    registration)."""

    def simulate_named(t: Array, **params: Any) -> Run:
        run = func(t, **params)
        meta = run.meta
        meta["scenario"] = name
        meta["view"] = {**(meta.get("view") or {}), **display.to_meta()}
        return Run(run.t, run.R, run.vectors, meta, vectors_Sp=run.vectors_Sp,
                   scalars=run.scalars, strict=False)

    simulate_named.__wrapped__ = func  # type: ignore[attr-defined]
    simulate_named.__doc__ = func.__doc__
    return simulate_named


def build_run(
    t: Array,
    frame: FrameMotion,
    motion: ParticleMotion,
    meta: dict[str, Any],
    *,
    problem: str = "forward",
    L: Array | None = None,
    force: Array | None = None,
    extra_vectors: Mapping[str, Array] | None = None,
    scalars: Mapping[str, Array] | None = None,
) -> Run:
    """Assemble a Run from the frame motion and the particle's natural motion.

    Parameters
    ----------
    t : (N,) float64
        Times, s.
    frame : FrameMotion
        The motion of S' relative to S.
    motion : ParticleMotion
        ``problem="forward"``: r', v', a' (natural in S'); ``"inverse"``: r, v, a (natural
        in S); S components.
    meta : dict
        From :func:`make_meta`; ``meta["mass"]`` (kg) is used.
    problem : {"forward", "inverse"}
        Which problem of :mod:`rotframes.kinematics` to solve.
    L : (N, 3) float64, optional
        Angular momentum, kg m²/s, S components; default ``r × m v`` (1.9.3).  L' is
        always ``r' × m v'`` (1.9.6).
    force : (N, 3) float64, optional
        The real force F, N, S components; if given, the fictitious forces (8.1.8) are
        logged too.
    extra_vectors : mapping of str to (N, 3) float64, optional
        More catalogue vectors, S components.
    scalars : mapping of str to (N,) float64, optional
        Extra scalar series.

    Returns
    -------
    Run
    """
    if L is None:
        meta.setdefault("angular_momentum", "r x m v")
    vec = catalogue(frame, motion, problem=problem, mass=float(meta["mass"]), L=L, force=force)
    vec.update(extra_vectors or {})
    return Run(t, frame.R, vec, meta, scalars=scalars)


def stack3(x: Any, y: Any, z: Any, n: int) -> Array:
    """Stack three components (arrays of shape (N,) or scalars) into an ``(N, 3)`` float64 array."""
    out = np.empty((n, 3), dtype=np.float64)
    out[:, 0] = x
    out[:, 1] = y
    out[:, 2] = z
    return out
