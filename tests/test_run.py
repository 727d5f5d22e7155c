"""Run: validation naming the quantity and the first bad sample, access, slicing, equality."""

from __future__ import annotations

import numpy as np
import pytest

import rotframes
from rotframes import Run
from rotframes.errors import RunValidationError


@pytest.fixture(scope="module")
def run():
    return rotframes.simulate("turntable-spiral", steps=201)


def _rebuild(run, **changes):
    parts = dict(t=run.t, R=run.R, vectors=dict(run.vectors), meta=run.meta)
    parts.update(changes)
    return Run(parts["t"], parts["R"], parts["vectors"], parts["meta"])


def test_access_in_both_bases(run):
    assert run["v_S"].shape == (201, 3) and run["v_S"].dtype == np.float64
    np.testing.assert_array_equal(run.in_Sp("v_S"), np.einsum("nij,nj->ni", run.R, run["v_S"]))
    assert run.meta["scenario"] == "turntable-spiral"
    assert list(run.names())[:3] == ["omega", "omega_dot", "b"]
    with pytest.raises(KeyError, match="unknown quantity 'vv'"):
        run["vv"]
    with pytest.raises(KeyError, match="'F' is not logged"):
        run["F"]


def test_arrays_are_read_only(run):
    with pytest.raises(ValueError):
        run["r"][0, 0] = 1.0
    with pytest.raises(ValueError):
        run.t[0] = 1.0


def test_slicing_by_index_and_time(run):
    part = run[10:20]
    assert part.n == 10 and part.t[0] == run.t[10]
    window = run.between(1.0, 2.0)
    assert window.t[0] >= 1.0 and window.t[-1] <= 2.0 and window.n > 0
    assert run.index_at(1.0) == int(np.argmin(np.abs(run.t - 1.0)))


def test_equality_is_bit_exact(run):
    same = _rebuild(run)
    assert same == run
    v = dict(run.vectors)
    v["a_SS"] = v["a_SS"].copy()
    v["a_SS"][5, 1] = np.nextafter(v["a_SS"][5, 1], 1.0)
    assert _rebuild(run, vectors=v) != run
    assert _rebuild(run, meta={**run.meta, "mass": 2.0}) != run


@pytest.mark.parametrize("change, needle", [
    (lambda r: {"t": np.r_[r.t[:3], r.t[2], r.t[4:]]}, "t: not strictly increasing at sample 3"),
    (lambda r: {"t": np.where(np.arange(r.n) == 7, np.nan, r.t)},
     "t: non-finite value at sample 7"),
    (lambda r: {"t": r.t.astype(np.float32)}, "t: dtype float32 would lose precision"),
    (lambda r: {"R": np.concatenate([r.R[:4], 1.01 * r.R[4:]])}, "R: not orthonormal at sample 4"),
    (lambda r: {"R": r.R * np.array([1, 1, -1.0])[None, :, None]}, "R: det = -1 at sample 0"),
    (lambda r: {"vectors": {**r.vectors, "r": r["r"][:, :2]}}, "r: shape (201, 2), expected"),
    (lambda r: {"vectors": {**r.vectors, "zz": r["r"]}}, "unknown quantity 'zz'"),
    (lambda r: {"vectors": {**r.vectors,
                            "v_S": np.where(np.arange(r.n)[:, None] == 9, np.inf, r["v_S"])}},
     "v_S: non-finite value at sample 9"),
])
def test_validation_names_quantity_and_sample(run, change, needle):
    with pytest.raises(RunValidationError, match=needle.replace("(", r"\(").replace(")", r"\)")):
        _rebuild(run, **change(run))


def test_user_built_run_from_arrays():
    """A user logs their own simulation: any subset of catalogue vectors, meta optional."""
    t = np.linspace(0, 1, 5)
    R = np.broadcast_to(np.eye(3), (5, 3, 3))
    r = np.c_[t, t**2, 0 * t]
    user = Run(t, R, {"r": r}, {"scenario": "mine", "params": {"k": (1, 2)}})
    assert user.meta["params"]["k"] == [1, 2]  # JSON-normalised so a reloaded run is equal
    assert "r" in user and "v_S" not in user
    with pytest.raises(RunValidationError, match="meta is not JSON"):
        Run(t, R, {"r": r}, {"x": np.nan})
