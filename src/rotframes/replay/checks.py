"""Consistency checks of a log (DESIGN.md "Checks", SPEC.md "Identities a log must satisfy").

Classes, each check named, each with its tolerance:

1. structure: required quantities, finite values, t strictly increasing, R orthonormal with
   det +1, schema version known;
2. bases: ``(X)' = R (X)`` for every vector logged in both bases;
3. identities: position (6.1), the G rule (2.1) on every vector with both derivatives,
   the transfer through b, the commutators, the closed forms (6.9), (7.2), (7.4), (7.6a),
   (7.6b), (7.7), (7.12), and the special-case claims of the metadata (4.4);
4. derivatives, independent of every formula: d/dt of the logged S (S') components against
   the logged ∂S (∂S') derivative, ``Ṙ Rᵀ = −[ω']×``, dω/dt = ω̇;
5. dynamics, where S is inertial and the force is logged: F = m a, m a' = F + ΣF'_fict with
   the fictitious forces of (8.1.8), and the conserved quantities the metadata declares.

Tolerances come from the data.  An identity's residual is held to ``K_ROUND · ε · Σ|terms|``
where ε is the float64 unit round-off and the sum runs over the magnitudes of every term
(|ω||r| for ω×r), so cancellation cannot hide a fault and large terms cannot raise an alarm.
A derivative's residual is held to ``SAFETY`` times the local estimate of the
finite-difference truncation error (6th- vs 4th-order stencils, see
:mod:`rotframes.replay.finite_diff`) plus the rounding of the stencil and, for integrated
motions, the accuracy the integrator was asked for (meta["integration"]["rtol"]).

Checks stream over windows of samples (with an overlap for the stencils), so a log larger
than memory is checked with bounded memory.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Iterator
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from rotframes.kinematics import Array, cross, to_Sp
from rotframes.replay import finite_diff as fdm
from rotframes.replay.expr import evaluate
from rotframes.run import Run
from rotframes.schemas import CATALOGUE, FICTITIOUS, REQUIRED, SCHEMA_VERSION

EPS = float(np.finfo(np.float64).eps)
#: rounding operations a logged relation may accumulate (chains of ~10 flops, ×√… margin)
K_ROUND = 32.0
#: multiple of the truncation-error estimate a finite-difference residual may reach
SAFETY = 4.0
#: half-width of the neighbourhood over which the truncation estimate is maximised
ROLL = 4
OVERLAP = fdm.HALF + ROLL + 1
#: a frame turning more than this per sample step is not resolved by the sampling: the
#: derivative checks do not judge such samples (they say so) rather than guess
MAX_TURN_PER_STEP = 1.0
DEFAULT_WINDOW = 200_000


# -- results -------------------------------------------------------------------------------
@dataclass
class CheckResult:
    """One check's verdict: the worst sample (largest residual/tolerance ratio)."""

    name: str
    cls: str
    status: str = "pass"  # pass | fail | skip
    worst: float = 0.0
    tol: float = 0.0
    ratio: float = 0.0
    t: float | None = None
    quantity: str = ""
    detail: str = ""
    samples: int = 0
    failures: int = 0

    def line(self) -> str:
        if self.status == "skip":
            return f"SKIP  {self.cls:<11} {self.name}: {self.detail}"
        where = f" at t={self.t:.9g}" if self.t is not None else ""
        what = f" ({self.quantity})" if self.quantity else ""
        extra = f"; {self.failures} of {self.samples} samples" if self.failures else ""
        detail = f" — {self.detail}" if self.detail else ""
        return (f"{self.status.upper():<5} {self.cls:<11} {self.name}: worst {self.worst:.3g}"
                f" tol {self.tol:.3g}{where}{what}{extra}{detail}")


@dataclass
class Report:
    """Every check of one log."""

    source: str
    n: int
    results: list[CheckResult] = field(default_factory=list)
    residuals: dict[str, tuple[Array, Array, Array]] = field(default_factory=dict, repr=False)

    @property
    def ok(self) -> bool:
        return all(r.status != "fail" for r in self.results)

    @property
    def failed(self) -> list[CheckResult]:
        return [r for r in self.results if r.status == "fail"]

    def to_dict(self) -> dict[str, Any]:
        return {"source": self.source, "samples": self.n, "ok": self.ok,
                "passed": sum(r.status == "pass" for r in self.results),
                "failed": len(self.failed),
                "skipped": sum(r.status == "skip" for r in self.results),
                "checks": [asdict(r) for r in self.results]}

    def table(self) -> str:
        head = (f"{self.source}: {self.n} samples, {len(self.results)} checks, "
                f"{len(self.failed)} failed -> {'PASS' if self.ok else 'FAIL'}")
        return "\n".join([head] + ["  " + r.line() for r in self.results])


class _Acc:
    """Accumulates one check over windows."""

    def __init__(self, name: str, cls: str, quantity: str = "", keep: bool = False) -> None:
        self.res = CheckResult(name, cls, quantity=quantity)
        self.keep = keep
        self.unjudged = 0
        self.series: list[tuple[Array, Array, Array]] = []

    def add(self, t: Array, residual: Array, tol: Array, quantity: str = "",
            judged: Array | None = None) -> None:
        residual = np.asarray(residual, dtype=np.float64)
        tol = np.broadcast_to(np.asarray(tol, dtype=np.float64), residual.shape)
        if judged is not None and not judged.all():
            self.unjudged += int((~judged).sum())
            t, residual, tol = t[judged], residual[judged], tol[judged]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(tol > 0, residual / tol, np.where(residual > 0, np.inf, 0.0))
        ratio = np.where(np.isfinite(residual), ratio, np.inf)
        bad = ~(ratio <= 1.0)
        self.res.samples += int(residual.size)
        self.res.failures += int(bad.sum())
        if residual.size:
            i = int(np.argmax(np.where(np.isnan(ratio), np.inf, ratio)))
            if ratio[i] > self.res.ratio or self.res.t is None:
                self.res.ratio = float(ratio[i])
                self.res.worst = float(residual[i])
                self.res.tol = float(tol[i])
                self.res.t = float(t[i])
                if quantity:
                    self.res.quantity = quantity
        if self.res.failures:
            self.res.status = "fail"
        if self.keep:
            self.series.append((np.array(t), residual.copy(), np.array(tol)))

    def skip(self, why: str) -> None:
        if self.res.samples == 0:
            self.res.status = "skip"
            self.res.detail = why

    def finish(self) -> CheckResult:
        if self.unjudged:
            why = (f"{self.unjudged} samples not judged: the frame turns more than "
                   f"{MAX_TURN_PER_STEP} rad per step there, too coarse to differentiate")
            if self.res.samples == 0:
                self.res.status = "skip"
            self.res.detail = why
        return self.res


# -- magnitude-carrying terms for the identities --------------------------------------------
class T:
    """A vector series with a rounding-magnitude bound per sample (N,)."""

    __slots__ = ("v", "m")

    def __init__(self, v: Array, m: Array) -> None:
        self.v, self.m = v, m

    def __add__(self, o: T) -> T:
        return T(self.v + o.v, self.m + o.m)

    def __sub__(self, o: T) -> T:
        return T(self.v - o.v, self.m + o.m)

    def __rmul__(self, c: float) -> T:
        return T(c * self.v, abs(c) * self.m)

    def __neg__(self) -> T:
        return T(-self.v, self.m)


def X(a: T, b: T) -> T:
    """ω × r with magnitude |ω||r|."""
    return T(cross(a.v, b.v), a.m * b.m)


def _norm(v: Array) -> Array:
    return np.sqrt(np.einsum("ni,ni->n", v, v))


#: (name, equation, leading quantity, plain terms, names inside cross products, lhs − rhs)
Identity = tuple[str, str, str, tuple[str, ...], tuple[str, ...], Callable[..., T]]
IDENTITIES: tuple[Identity, ...] = (
    ("r = r' + b", "(6.1)", "r", ("r", "rp", "b"), (),
     lambda q: q.r - q.rp - q.b),
    ("G rule on r: v − v_S' = ω×r", "(2.1)", "v_S", ("v_S", "v_Sp"), ("omega", "r"),
     lambda q: q.v_S - q.v_Sp - X(q.omega, q.r)),
    ("G rule on r': v'_S − v' = ω×r'", "(2.1)", "vp_S", ("vp_S", "vp_Sp"), ("omega", "rp"),
     lambda q: q.vp_S - q.vp_Sp - X(q.omega, q.rp)),
    ("G rule on b: ḃ_S − ḃ_S' = ω×b", "(4.3.1)", "b_S", ("b_S", "b_Sp"), ("omega", "b"),
     lambda q: q.b_S - q.b_Sp - X(q.omega, q.b)),
    ("G rule on v: a − a_S'S = ω×v", "(2.1)", "a_SS", ("a_SS", "a_SpS"), ("omega", "v_S"),
     lambda q: q.a_SS - q.a_SpS - X(q.omega, q.v_S)),
    ("G rule on v_S': a_SS' − a_S' = ω×v_S'", "(2.1)", "a_SSp", ("a_SSp", "a_SpSp"),
     ("omega", "v_Sp"),
     lambda q: q.a_SSp - q.a_SpSp - X(q.omega, q.v_Sp)),
    ("G rule on v'_S: a'_S − a'_S'S = ω×v'_S", "(2.1)", "ap_SS", ("ap_SS", "ap_SpS"),
     ("omega", "vp_S"),
     lambda q: q.ap_SS - q.ap_SpS - X(q.omega, q.vp_S)),
    ("G rule on v': a'_SS' − a' = ω×v'", "(2.1)", "ap_SSp", ("ap_SSp", "ap_SpSp"),
     ("omega", "vp_Sp"),
     lambda q: q.ap_SSp - q.ap_SpSp - X(q.omega, q.vp_Sp)),
    ("G rule on ḃ_S: b̈_S − b̈_S'S = ω×ḃ_S", "(2.1)", "b_SS", ("b_SS", "b_SpS"), ("omega", "b_S"),
     lambda q: q.b_SS - q.b_SpS - X(q.omega, q.b_S)),
    ("G rule on ḃ_S': b̈_SS' − b̈_S' = ω×ḃ_S'", "(2.1)", "b_SSp", ("b_SSp", "b_SpSp"),
     ("omega", "b_Sp"),
     lambda q: q.b_SSp - q.b_SpSp - X(q.omega, q.b_Sp)),
    ("v = v'_S + ḃ_S", "(6.6a)", "v_S", ("v_S", "vp_S", "b_S"), (),
     lambda q: q.v_S - q.vp_S - q.b_S),
    ("v_S' = v' + ḃ_S'", "(6.3a)", "v_Sp", ("v_Sp", "vp_Sp", "b_Sp"), (),
     lambda q: q.v_Sp - q.vp_Sp - q.b_Sp),
    ("a = a'_S + b̈_S", "(7.6a)", "a_SS", ("a_SS", "ap_SS", "b_SS"), (),
     lambda q: q.a_SS - q.ap_SS - q.b_SS),
    ("a_S' = a' + b̈_S'", "(7.7)", "a_SpSp", ("a_SpSp", "ap_SpSp", "b_SpSp"), (),
     lambda q: q.a_SpSp - q.ap_SpSp - q.b_SpSp),
    ("a_SS' = a'_SS' + b̈_SS'", "(SPEC)", "a_SSp", ("a_SSp", "ap_SSp", "b_SSp"), (),
     lambda q: q.a_SSp - q.ap_SSp - q.b_SSp),
    ("a_S'S = a'_S'S + b̈_S'S", "(SPEC)", "a_SpS", ("a_SpS", "ap_SpS", "b_SpS"), (),
     lambda q: q.a_SpS - q.ap_SpS - q.b_SpS),
    ("commutator on r: a_S'S − a_SS' = ω̇×r", "(1.11.1)", "a_SpS", ("a_SpS", "a_SSp"),
     ("omega_dot", "r"),
     lambda q: q.a_SpS - q.a_SSp - X(q.omega_dot, q.r)),
    ("commutator on r': a'_S'S − a'_SS' = ω̇×r'", "(1.11.1)", "ap_SpS", ("ap_SpS", "ap_SSp"),
     ("omega_dot", "rp"),
     lambda q: q.ap_SpS - q.ap_SSp - X(q.omega_dot, q.rp)),
    ("v = v' + ω×r + ḃ_S'", "(6.6c)", "v_S", ("v_S", "vp_Sp", "b_Sp"), ("omega", "r"),
     lambda q: q.v_S - q.vp_Sp - X(q.omega, q.r) - q.b_Sp),
    ("a'_S'S = a' + ω̇×r' + ω×v'", "(7.2)", "ap_SpS", ("ap_SpS", "ap_SpSp"),
     ("omega_dot", "rp", "omega", "vp_Sp"),
     lambda q: q.ap_SpS - q.ap_SpSp - X(q.omega_dot, q.rp) - X(q.omega, q.vp_Sp)),
    ("a'_S = a' + ω̇×r' + 2ω×v' + ω×(ω×r')", "(7.4)", "ap_SS", ("ap_SS", "ap_SpSp"),
     ("omega_dot", "rp", "omega", "vp_Sp"),
     lambda q: (q.ap_SS - q.ap_SpSp - X(q.omega_dot, q.rp) - 2.0 * X(q.omega, q.vp_Sp)
                - X(q.omega, X(q.omega, q.rp)))),
    ("a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S", "(7.6a)", "a_SS", ("a_SS", "ap_SpSp", "b_SS"),
     ("omega_dot", "rp", "omega", "vp_Sp"),
     lambda q: (q.a_SS - q.ap_SpSp - X(q.omega_dot, q.rp) - 2.0 * X(q.omega, q.vp_Sp)
                - X(q.omega, X(q.omega, q.rp)) - q.b_SS)),
    ("a = a' + ω̇×r + 2ω×v' + ω×(ω×r) + 2ω×ḃ_S' + b̈_S'", "(7.6b)", "a_SS",
     ("a_SS", "ap_SpSp", "b_SpSp"), ("omega_dot", "r", "omega", "vp_Sp", "b_Sp"),
     lambda q: (q.a_SS - q.ap_SpSp - X(q.omega_dot, q.r) - 2.0 * X(q.omega, q.vp_Sp)
                - X(q.omega, X(q.omega, q.r)) - 2.0 * X(q.omega, q.b_Sp) - q.b_SpSp)),
    ("b̈_S = b̈_S' + ω̇×b + 2ω×ḃ_S' + ω×(ω×b)", "(7.12)", "b_SS", ("b_SS", "b_SpSp"),
     ("omega_dot", "b", "omega", "b_Sp"),
     lambda q: (q.b_SS - q.b_SpSp - X(q.omega_dot, q.b) - 2.0 * X(q.omega, q.b_Sp)
                - X(q.omega, X(q.omega, q.b)))),
)

class _Terms:
    """Attribute access to the T's of a window (S components)."""

    def __init__(self, run: Run, core: slice) -> None:
        self._run, self._core = run, core
        self._cache: dict[str, T] = {}

    def __getattr__(self, name: str) -> T:
        if name.startswith("_"):
            raise AttributeError(name)
        if name not in self._cache:
            v = self._run[name][self._core]
            self._cache[name] = T(v, _norm(v))
        return self._cache[name]


# -- windows -------------------------------------------------------------------------------
@dataclass
class Window:
    """A run slice with the samples ``core`` to be judged (the rest is stencil overlap)."""

    run: Run
    core: slice
    first: bool
    last: bool


def _concat(parts: list[Run]) -> Run:
    if len(parts) == 1:
        return parts[0]
    names = list(parts[0].names())
    sp = [n for n in names if n in parts[0].vectors_Sp]
    return Run(
        np.concatenate([p.t for p in parts]), np.concatenate([p.R for p in parts]),
        {n: np.concatenate([p[n] for p in parts]) for n in names}, parts[0].meta,
        vectors_Sp={n: np.concatenate([p.vectors_Sp[n] for p in parts]) for n in sp},
        scalars={k: np.concatenate([p.scalars[k] for p in parts]) for k in parts[0].scalars},
        strict=False)


def windows(chunks: Iterable[Run]) -> Iterator[Window]:
    """Windows with ``OVERLAP`` samples of context on each side, from consecutive chunks."""
    prev_tail: Run | None = None
    pending: Run | None = None
    first = True
    for chunk in chunks:
        if chunk.n == 0:
            continue
        if pending is None:
            pending = chunk
            continue
        if pending.n < OVERLAP:  # too short to stand alone: merge
            pending = _concat([pending, chunk])
            continue
        head = chunk[:OVERLAP]
        parts = ([prev_tail] if prev_tail is not None else []) + [pending, head]
        lo = prev_tail.n if prev_tail is not None else 0
        yield Window(_concat(parts), slice(lo, lo + pending.n), first, False)
        first = False
        prev_tail = pending[pending.n - OVERLAP:] if pending.n >= OVERLAP else pending
        pending = chunk
    if pending is not None:
        parts = ([prev_tail] if prev_tail is not None else []) + [pending]
        lo = prev_tail.n if prev_tail is not None else 0
        yield Window(_concat(parts), slice(lo, lo + pending.n), first, True)


def run_chunks(run: Run, size: int) -> Iterator[Run]:
    """A Run cut into consecutive chunks of ``size`` samples."""
    for i in range(0, run.n, size):
        yield run[i:i + size]


# -- the checker ---------------------------------------------------------------------------
class Checker:
    """Runs every check over a stream of windows of one log."""

    def __init__(self, source: str, keep_residuals: bool = False) -> None:
        self.source = source
        self.keep = keep_residuals
        self.acc: dict[str, _Acc] = {}
        self.n = 0
        self.meta: dict[str, Any] | None = None
        self.names: set[str] = set()
        self.q0: dict[str, tuple[Any, Any]] = {}
        self.t_prev: float | None = None
        self._lift: dict[str, Array] = {}

    def _a(self, key: str, cls: str, quantity: str = "") -> _Acc:
        if key not in self.acc:
            self.acc[key] = _Acc(key, cls, quantity, self.keep)
        return self.acc[key]

    # -- per window
    def feed(self, w: Window) -> None:
        run, core = w.run, w.core
        if self.meta is None:
            self.meta = run.meta
            self.names = set(run.names())
            self._structure_once(run)
        t = run.t[core]
        self.n += t.shape[0]
        self._structure(run, core, t)
        self._bases(run, core, t)
        self._identities(run, core, t)
        self._special(run, core, t)
        self._derivatives(w, t)
        self._dynamics(run, core, t)

    # -- 1. structure
    def _structure_once(self, run: Run) -> None:
        missing = [n for n in REQUIRED if n not in run]
        a = self._a("required quantities", "structure")
        if missing:
            a.res.status, a.res.detail = "fail", "missing: " + ", ".join(missing)
            a.res.failures = len(missing)
        a.res.samples = len(REQUIRED)
        sv = run.meta.get("schema_version")
        a = self._a("schema version", "structure")
        if sv is None:
            a.res.status, a.res.detail = "skip", "no schema_version in the metadata"
        elif sv != SCHEMA_VERSION:
            a.res.status, a.res.detail = "fail", f"schema_version {sv!r}, known: {SCHEMA_VERSION}"
            a.res.failures = 1

    def _structure(self, run: Run, core: slice, t: Array) -> None:
        a = self._a("finite values", "structure")
        bad = ~np.isfinite(t)
        first_bad = ""
        arrays = [("t", run.t), ("R", run.R), *((n, run[n]) for n in run.names()),
                  *((n + " (S')", v) for n, v in run.vectors_Sp.items()),
                  *run.scalars.items()]
        for name, arr in arrays:
            b = ~np.isfinite(arr[core].reshape(t.shape[0], -1)).all(axis=1)
            if b.any() and not first_bad:
                first_bad = name
            bad |= b
        a.add(np.where(np.isfinite(t), t, 0.0), bad.astype(float), 0.5, first_bad)
        a = self._a("t strictly increasing", "structure", "t")
        tt = run.t[core]
        prev = np.r_[self.t_prev if self.t_prev is not None else -np.inf, tt[:-1]]
        step = tt - prev
        a.add(tt, np.where(step > 0, 0.0, 1.0), 0.5)
        self.t_prev = float(tt[-1])
        R = run.R[core]
        orth = np.abs(np.einsum("nij,nkj->nik", R, R) - np.eye(3)).reshape(-1, 9).max(axis=1)
        det = np.linalg.det(R)
        self._a("R orthonormal", "structure", "R").add(t, orth, 64 * EPS)
        self._a("det R = +1", "structure", "R").add(t, np.abs(det - 1.0), 64 * EPS)

    # -- 2. bases
    def _bases(self, run: Run, core: slice, t: Array) -> None:
        logged = run.vectors_Sp
        a = self._a("(X)' = R (X) for every vector in both bases", "bases")
        if not logged:
            a.skip("the log holds S components only")
            return
        R = run.R[core]
        for name, sp in logged.items():
            x = run[name][core]
            res = _norm(sp[core] - to_Sp(R, x))
            a.add(t, res, K_ROUND * EPS * _norm(np.abs(x)) * 3, name)

    # -- 3. identities
    def _identities(self, run: Run, core: slice, t: Array) -> None:
        """Each relation's residual against ``K_ROUND ε L``, where L is the magnitude sum of
        its terms, lifted to that of any relation sharing a plain term: a logged vector was
        computed by one of these relations, and carries the rounding of *its* terms (a
        small a_S'S = a − ω×v keeps the rounding of the large a and ω×v)."""
        q = _Terms(run, core)
        live = []
        for name, eq, lead, plain, crossed, rel in IDENTITIES:
            a = self._a(f"{eq} {name}", "identities", lead)
            missing = [n for n in plain + crossed if n not in run]
            if missing:
                a.skip("not logged: " + ", ".join(missing))
                continue
            r = rel(q)
            live.append((a, lead, plain, _norm(r.v), r.m))
        lift: dict[str, Array] = {}
        for _ in range(3):
            for _a, _lead, plain, _res, mag in live:
                top = mag
                for n in plain:
                    if n in lift:
                        top = np.maximum(top, lift[n])
                for n in plain:
                    lift[n] = np.maximum(lift[n], top) if n in lift else top
        for a, lead, plain, res, mag in live:
            top = mag
            for n in plain:
                top = np.maximum(top, lift[n])
            a.add(t, res, K_ROUND * EPS * top, lead)
        self._lift = lift

    def _special(self, run: Run, core: slice, t: Array) -> None:
        sc = str(run.meta.get("special_case") or "")
        a = self._a("Special Case #1: ḃ_S' = b̈_S' = b̈_SS' = 0 (4.4.2), (7.13)", "identities")
        if "SC1" not in sc:
            a.skip(f"the metadata claims special case {sc or 'none'}")
            return
        q = _Terms(run, core)
        needed = ("b", "b_S", "b_Sp", "b_SS", "b_SpSp", "b_SSp", "omega", "omega_dot")
        if any(n not in run for n in needed):
            a.skip("b or its derivatives not logged")
            return
        w, wd, b, bS, bSS = q.omega, q.omega_dot, q.b, q.b_S, q.b_SS
        for name, scale in (("b_Sp", bS.m + w.m * b.m),
                            ("b_SpSp", bSS.m + wd.m * b.m + 2 * w.m * bS.m + w.m * w.m * b.m),
                            ("b_SSp", bSS.m + wd.m * b.m + 3 * w.m * bS.m
                             + 2 * w.m * w.m * b.m)):
            a.add(t, getattr(q, name).m, K_ROUND * EPS * scale, name)

    # -- 4. derivatives
    def _derivatives(self, w: Window, t: Array) -> None:
        run, core = w.run, w.core
        if run.n < 7:
            self._a("d/dt of logged histories", "derivatives").skip("fewer than 7 samples")
            return
        st = fdm.stencils(run.t)
        rtol = _integration_rtol(run.meta)
        judged = None
        if "omega" in run:
            h = np.diff(run.t)
            h_local = np.maximum(np.r_[h[:1], h], np.r_[h, h[-1:]])
            turn = fdm.rolling_max(h_local * _norm(run["omega"]), fdm.HALF)[core]
            judged = turn <= MAX_TURN_PER_STEP
        for q in CATALOGUE.values():
            if q.name not in run:
                continue
            for frame, target in (("S", q.d_S), ("Sp", q.d_Sp)):
                if target is None:
                    continue
                fr = "S" if frame == "S" else "S'"
                a = self._a(f"d/dt_{fr} {CATALOGUE[q.name].label} = "
                            f"{CATALOGUE[target].label}", "derivatives", target)
                if target not in run:
                    a.skip(f"{target} not logged")
                    continue
                hist = run[q.name] if frame == "S" else run.in_Sp(q.name)
                want = run[target] if frame == "S" else run.in_Sp(target)
                self._fd_compare(a, st, t, core, hist, want, rtol, target, judged,
                                 self._lifted(run, core, q.name),
                                 self._lifted(run, core, target))
        # attitude: Ṙ Rᵀ = −[ω']×
        a = self._a("Ṙ Rᵀ = −[ω']× (ω from the attitude)", "derivatives", "omega")
        if "omega" not in run:
            a.skip("omega not logged")
        else:
            Rd, eR = fdm.derivative(st, run.R)
            W = -np.einsum("nij,nkj->nik", Rd[core], run.R[core])
            w_fd = 0.5 * np.stack([W[:, 2, 1] - W[:, 1, 2], W[:, 0, 2] - W[:, 2, 0],
                                   W[:, 1, 0] - W[:, 0, 1]], axis=1)
            res = _norm(w_fd - run.in_Sp("omega")[core])
            trunc = fdm.rolling_max(np.sqrt((eR ** 2).sum(axis=(1, 2))), ROLL)[core]
            wn = fdm.rolling_max(1.0 + np.abs(st.t) * _norm(run["omega"]), fdm.HALF)[core]
            rnd = st.abs_sum[core] * (EPS + rtol) * 3 * K_ROUND * wn
            a.add(t, res, SAFETY * trunc + rnd, "omega", judged)

    def _lifted(self, run: Run, core: slice, name: str) -> Array:
        """The rounding magnitude of a logged vector over the whole window: its own size, or
        that of the terms of the relation that computed it (from the identities)."""
        own = _norm(run[name])
        lift = self._lift.get(name)
        if lift is None:
            return own
        out = own.copy()
        out[core] = np.maximum(own[core], lift)
        return out

    @staticmethod
    def _fd_compare(a: _Acc, st: fdm.Stencils, t: Array, core: slice, hist: Array,
                    want: Array, rtol: float, target: str, judged: Array | None,
                    hist_mag: Array, want_mag: Array) -> None:
        d7, e = fdm.derivative(st, hist)
        res = _norm(d7[core] - want[core])
        # rounding: of each sample (|x|), of its time argument t (|t||x'|, e.g. a phase
        # ω t rounded to ε|ω t|), amplified by Σ|w| of the stencil; and of the logged x'
        xmag = fdm.rolling_max(hist_mag + np.abs(st.t) * want_mag, fdm.HALF)
        trunc = fdm.rolling_max(_norm(e), ROLL)[core]
        rnd = K_ROUND * (EPS + rtol) * (st.abs_sum[core] * xmag[core] + want_mag[core])
        a.add(t, res, SAFETY * trunc + rnd, target, judged)

    # -- 5. dynamics
    def _dynamics(self, run: Run, core: slice, t: Array) -> None:
        meta = run.meta
        m = meta.get("mass")
        inertial = bool(meta.get("inertial"))
        rtol = _integration_rtol(meta)
        k = K_ROUND * (EPS + rtol)
        a1 = self._a("F = m a (S inertial)", "dynamics", "F")
        a2 = self._a("m a' = F + F_frame + F_centrifugal + F_coriolis + F_euler (8.1.8)",
                     "dynamics", "ap_SpSp")
        a3 = self._a("fictitious forces (8.1.8) from the frame motion", "dynamics")
        if not inertial or "F" not in run or m is None:
            why = ("the metadata does not say S is inertial" if not inertial
                   else "no real force F logged" if "F" not in run else "no mass")
            for a in (a1, a2, a3):
                a.skip(why)
        else:
            m = float(m)
            q = _Terms(run, core)
            # a's rounding is that of the terms it is made of (7.6a), not of its own size
            a_mag = (q.ap_SpSp + X(q.omega_dot, q.rp) + 2.0 * X(q.omega, q.vp_Sp)
                     + X(q.omega, X(q.omega, q.rp)) + q.b_SS).m
            r = q.F - m * q.a_SS
            a1.add(t, _norm(r.v), k * (r.m + m * a_mag), "F")
            if all(n in run for n in FICTITIOUS):
                tot = q.F + q.F_frame + q.F_centrifugal + q.F_coriolis + q.F_euler
                r = m * q.ap_SpSp - tot
                a2.add(t, _norm(r.v), k * r.m, "ap_SpSp")
                for name, rel in (
                        ("F_frame", q.F_frame + m * q.b_SS),
                        ("F_centrifugal", q.F_centrifugal + m * X(q.omega, X(q.omega, q.rp))),
                        ("F_coriolis", q.F_coriolis + 2.0 * m * X(q.omega, q.vp_Sp)),
                        ("F_euler", q.F_euler + m * X(q.omega_dot, q.rp))):
                    a3.add(t, _norm(rel.v), K_ROUND * EPS * rel.m, name)
            else:
                a2.skip("fictitious forces not logged")
                a3.skip("fictitious forces not logged")
        conserved = meta.get("conserved") or {}
        if not conserved:
            self._a("conserved quantities", "dynamics").skip("none declared in the metadata")
            return
        names = _expr_names(run, core)
        n_int = _integration_steps(meta, self.n)
        for qname, expr in conserved.items():
            a = self._a(f"conserved {qname} = {expr}", "dynamics", qname)
            val, mag = evaluate(str(expr), names)
            val = np.broadcast_to(np.asarray(val, dtype=float), t.shape)
            mag = np.broadcast_to(np.asarray(mag, dtype=float), t.shape)
            if qname not in self.q0:
                self.q0[qname] = (float(val[0]), float(mag[0]))
            v0, m0 = self.q0[qname]
            tol = K_ROUND * (EPS + rtol * n_int) * (mag + m0)
            a.add(t, np.abs(val - v0), tol, qname)

    def report(self) -> Report:
        res = Report(self.source, self.n, [a.finish() for a in self.acc.values()])
        if self.keep:
            for key, a in self.acc.items():
                if a.series:
                    cols = zip(*a.series, strict=True)
                    res.residuals[key] = tuple(np.concatenate(c) for c in cols)
        return res


def _integration_rtol(meta: dict[str, Any]) -> float:
    integ = meta.get("integration") or {}
    try:
        return float(integ.get("rtol", 0.0))
    except (TypeError, ValueError):
        return 0.0


def _integration_steps(meta: dict[str, Any], fallback: int) -> float:
    """Integrator steps over which local errors of a conserved quantity may add up."""
    integ = meta.get("integration") or {}
    try:
        return max(1.0, float(integ["steps"]))
    except (KeyError, TypeError, ValueError):
        return max(1.0, math.sqrt(max(fallback, 1)) * 10)


def _expr_names(run: Run, core: slice) -> dict[str, Any]:
    names: dict[str, Any] = {"pi": math.pi, "R": run.R[core]}
    meta = run.meta
    for k, v in (meta.get("params") or {}).items():
        if isinstance(v, (int, float)) and not isinstance(v, bool):
            names[k] = float(v)
    if meta.get("mass") is not None:
        names["m"] = float(meta["mass"])
    for n in run.names():
        names[n] = run[n][core]
        names["Sp_" + n] = run.in_Sp(n)[core]
    for k, v in run.scalars.items():
        names[k] = v[core]
    return names


def check_chunks(chunks: Iterable[Run], source: str, keep_residuals: bool = False) -> Report:
    """Check a log given as consecutive chunks of samples."""
    checker = Checker(source, keep_residuals)
    for w in windows(chunks):
        checker.feed(w)
    return checker.report()


def check_run(run: Run, source: str = "<run>", *, window: int | None = None,
              keep_residuals: bool = False) -> Report:
    """Check an in-memory Run (in windows of ``window`` samples)."""
    return check_chunks(run_chunks(run, window or DEFAULT_WINDOW), source, keep_residuals)
