"""Run: the in-memory time series that every part of rotframes reads and writes.

At N instants ``t`` (float64 s, strictly increasing) a Run holds the attitude ``R`` (N, 3, 3),
``e'_n = R_nm e_m`` (1.1.2), catalogue vectors as (N, 3) float64 S components (and, for a
loaded log, the S' components the file holds), and scenario extras as (N,) scalar series.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator, Mapping
from typing import Any

import numpy as np

from rotframes.errors import RunValidationError
from rotframes.kinematics import Array, to_Sp
from rotframes.schemas import CATALOGUE, NAMES

#: Largest ``|R Rᵀ − I|`` entry the validator accepts (a user's integrator may drift a bit;
#: the bases/structure checks hold logs to the float64 rounding of their own data).
R_ORTHONORMAL_TOL = 1e-9

_SCALAR_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")


def _first_bad(mask: np.ndarray) -> int:
    """Return the index of the first sample where a boolean ``(N, ...)`` mask is true."""
    flat = mask.reshape(mask.shape[0], -1).any(axis=1)
    return int(np.flatnonzero(flat)[0])


def _as_float64(name: str, value: Any, shape: tuple[int, ...]) -> Array:
    arr = np.asarray(value)
    if arr.dtype != np.float64:
        if not np.issubdtype(arr.dtype, np.number) or np.issubdtype(arr.dtype, np.complexfloating):
            raise RunValidationError(f"{name}: dtype {arr.dtype} is not real float64")
        if np.issubdtype(arr.dtype, np.floating) and arr.dtype.itemsize < 8:
            raise RunValidationError(
                f"{name}: dtype {arr.dtype} would lose precision; rotframes stores float64"
            )
        arr = arr.astype(np.float64)
    if arr.shape != shape:
        raise RunValidationError(f"{name}: shape {arr.shape}, expected {shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        i = _first_bad(bad)
        raise RunValidationError(f"{name}: non-finite value at sample {i}")
    return arr


def _normalise_meta(meta: Mapping[str, Any] | None) -> dict[str, Any]:
    """Convert meta to plain JSON types, so that a Run read back from a file compares equal."""
    if meta is None:
        return {}
    try:
        text = json.dumps(dict(meta), allow_nan=False, sort_keys=True)
    except (TypeError, ValueError) as exc:
        raise RunValidationError(f"meta is not JSON-serialisable without NaN: {exc}") from None
    return json.loads(text)


class Run:
    """A validated time series of frame and particle quantities.

    Parameters
    ----------
    t : (N,) float64
        Times, s; finite, strictly increasing, N >= 1.
    R : (N, 3, 3) float64
        Attitudes, S components -> S' components; rows are the e'_n in S components (1.1.2).
    vectors : mapping of str to (N, 3) float64
        Catalogue name -> S components (SI units of the catalogue).
    meta : mapping, optional
        Scenario, params, mass, special_case, inertial, versions (JSON types).
    vectors_Sp : mapping of str to (N, 3) float64, optional
        Catalogue name -> S' components, as logged.
    scalars : mapping of str to (N,) float64, optional
        Extra name (an identifier, not a catalogue name) -> series.
    strict : bool, default True
        When False, only shapes and dtypes are enforced, so that a damaged log can be
        loaded and then *checked* (the structure check reports what strict mode rejects).

    Raises
    ------
    RunValidationError
        On a wrong shape or dtype, an unknown name, a non-finite value, non-JSON meta, or
        (strict) t not strictly increasing or R not a rotation within ``R_ORTHONORMAL_TOL``.
    """

    __slots__ = ("_t", "_R", "_vectors", "_vectors_Sp", "_scalars", "_meta", "_Sp_cache")

    def __init__(
        self,
        t: Any,
        R: Any,
        vectors: Mapping[str, Any],
        meta: Mapping[str, Any] | None = None,
        *,
        vectors_Sp: Mapping[str, Any] | None = None,
        scalars: Mapping[str, Any] | None = None,
        strict: bool = True,
    ) -> None:
        t_arr = np.asarray(t)
        if t_arr.ndim != 1 or t_arr.shape[0] < 1:
            raise RunValidationError(f"t: shape {t_arr.shape}, expected (N,) with N >= 1")
        n = t_arr.shape[0]
        check = _as_float64 if strict else _shape_only
        self._t = check("t", t_arr, (n,))
        self._R = check("R", R, (n, 3, 3))
        self._vectors = {}
        for name, value in vectors.items():
            if name not in CATALOGUE:
                raise RunValidationError(f"unknown quantity {name!r}; known: {', '.join(NAMES)}")
            self._vectors[name] = check(name, value, (n, 3))
        self._vectors_Sp = {}
        for name, value in (vectors_Sp or {}).items():
            if name not in self._vectors:
                raise RunValidationError(f"{name}: S' components given without S components")
            self._vectors_Sp[name] = check(f"{name} (S' components)", value, (n, 3))
        self._scalars = {}
        for name, value in (scalars or {}).items():
            if not name or not set(name) <= _SCALAR_NAME_CHARS or name in CATALOGUE:
                raise RunValidationError(f"scalar name {name!r} must be an identifier "
                                         "that is not a catalogue vector")
            self._scalars[name] = check(name, value, (n,))
        self._meta = _normalise_meta(meta)
        self._Sp_cache: dict[str, Array] = {}
        if strict:
            self._validate_time_and_attitude()
        for arr in (self._t, self._R, *self._vectors.values(), *self._vectors_Sp.values(),
                    *self._scalars.values()):
            arr.flags.writeable = False

    # -- validation ---------------------------------------------------------------------
    def _validate_time_and_attitude(self) -> None:
        dt = np.diff(self._t)
        if (dt <= 0).any():
            i = int(np.flatnonzero(dt <= 0)[0]) + 1
            raise RunValidationError(
                f"t: not strictly increasing at sample {i} (t={self._t[i]!r} after "
                f"{self._t[i - 1]!r})"
            )
        err = np.abs(np.einsum("nij,nkj->nik", self._R, self._R) - np.eye(3))
        bad = err > R_ORTHONORMAL_TOL
        if bad.any():
            i = _first_bad(bad)
            raise RunValidationError(
                f"R: not orthonormal at sample {i} (|R Rᵀ − I| = {err[i].max():.3g})"
            )
        det = np.linalg.det(self._R)
        if (det <= 0).any():
            i = int(np.flatnonzero(det <= 0)[0])
            raise RunValidationError(f"R: det = {det[i]:.6g} at sample {i}, expected +1")

    # -- access -------------------------------------------------------------------------
    @property
    def t(self) -> Array:
        """Times, (N,) float64, s."""
        return self._t

    @property
    def R(self) -> Array:
        """Attitudes, (N, 3, 3) float64, ``(a)' = R (a)`` (1.1.2)."""
        return self._R

    @property
    def vectors(self) -> Mapping[str, Array]:
        """Catalogue name -> (N, 3) float64 S components (read-only arrays)."""
        return dict(self._vectors)

    @property
    def vectors_Sp(self) -> Mapping[str, Array]:
        """Catalogue name -> (N, 3) float64 S' components as logged (empty if simulated)."""
        return dict(self._vectors_Sp)

    @property
    def scalars(self) -> Mapping[str, Array]:
        """Extra name -> (N,) float64 series."""
        return dict(self._scalars)

    @property
    def meta(self) -> dict[str, Any]:
        """Scenario, params, mass, special case, inertial flag, versions (a copy)."""
        return json.loads(json.dumps(self._meta))

    @property
    def n(self) -> int:
        """Number of samples."""
        return int(self._t.shape[0])

    def __len__(self) -> int:
        return self.n

    def __contains__(self, name: object) -> bool:
        return name in self._vectors

    def names(self) -> Iterator[str]:
        """Yield the logged vector names, in catalogue order."""
        return (name for name in NAMES if name in self._vectors)

    def __getitem__(self, key: str | slice) -> Any:
        """Return ``run["v_S"]``, (N, 3) S components, or ``run[i:j]``, a Run of those samples.

        Raises
        ------
        KeyError
            The name is not logged in this run, or not a catalogue name.
        """
        if isinstance(key, slice):
            return self._take(key)
        try:
            return self._vectors[key]
        except KeyError:
            if key in CATALOGUE:
                raise KeyError(f"{key!r} is not logged in this run") from None
            raise KeyError(f"unknown quantity {key!r}; known: {', '.join(NAMES)}") from None

    def in_Sp(self, name: str) -> Array:
        """Return the S' components of ``name``: as logged if the run holds them, else ``R (a)``.

        Parameters
        ----------
        name : str
            A logged catalogue name.

        Returns
        -------
        (N, 3) float64
            The S' components (read-only).
        """
        if name in self._vectors_Sp:
            return self._vectors_Sp[name]
        if name not in self._Sp_cache:
            arr = to_Sp(self._R, self[name])
            arr.flags.writeable = False
            self._Sp_cache[name] = arr
        return self._Sp_cache[name]

    def index_at(self, time: float) -> int:
        """Return the index of the sample nearest ``time`` (s)."""
        i = int(np.searchsorted(self._t, time))
        if i <= 0:
            return 0
        if i >= self.n:
            return self.n - 1
        return i if self._t[i] - time < time - self._t[i - 1] else i - 1

    # -- slicing and comparison ---------------------------------------------------------
    def _take(self, sl: slice) -> Run:
        return Run(
            self._t[sl], self._R[sl], {k: v[sl] for k, v in self._vectors.items()},
            self._meta, vectors_Sp={k: v[sl] for k, v in self._vectors_Sp.items()},
            scalars={k: v[sl] for k, v in self._scalars.items()}, strict=False,
        )

    def between(self, t_start: float = -math.inf, t_stop: float = math.inf) -> Run:
        """Return a Run of the samples with ``t_start <= t <= t_stop`` (s)."""
        i0 = int(np.searchsorted(self._t, t_start, side="left"))
        i1 = int(np.searchsorted(self._t, t_stop, side="right"))
        return self._take(slice(i0, i1))

    def __eq__(self, other: object) -> bool:
        """Compare t, R, every vector in both bases, scalars and meta, bit for bit."""
        if not isinstance(other, Run):
            return NotImplemented
        if self.n != other.n or set(self._vectors) != set(other._vectors):
            return False
        if set(self._scalars) != set(other._scalars) or self._meta != other._meta:
            return False
        if not (np.array_equal(self._t, other._t) and np.array_equal(self._R, other._R)):
            return False
        for name in self._vectors:
            if not np.array_equal(self._vectors[name], other._vectors[name]):
                return False
            if not np.array_equal(self.in_Sp(name), other.in_Sp(name)):
                return False
        return all(np.array_equal(v, other._scalars[k]) for k, v in self._scalars.items())

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        scen = self._meta.get("scenario", "?")
        span = f"{self._t[0]:.6g}..{self._t[-1]:.6g} s" if self.n else "empty"
        return f"Run({scen!r}, {self.n} samples, {span}, {len(self._vectors)} vectors)"


def _shape_only(name: str, value: Any, shape: tuple[int, ...]) -> Array:
    """Validate float64 and the shape, nothing else (the non-strict mode)."""
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != shape:
        raise RunValidationError(f"{name}: shape {arr.shape}, expected {shape}")
    return arr
