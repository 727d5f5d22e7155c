"""Identity checks (class 3): the relations a log must satisfy (docs/physics.md, docs/checks.md).

Position (6.1), the G rule (2.1), the transfers through b, the commutators ((2.1), (2.6)),
the closed forms (6.6c), (7.2), (7.4), (7.6a), (7.6b), (7.12), the special-case claims
(4.4.2), (7.13) and the angular momenta (1.9.3), (1.9.6), (I.2), each written once as
``lhs − rhs`` over terms :class:`T` that carry a bound on the magnitudes that went into them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rotframes.kinematics import Array
from rotframes.replay.checks.classes import check_class
from rotframes.replay.checks.meta import read_meta
from rotframes.replay.checks.verdicts import EPS, K_ROUND, Item, failed, judge, skipped
from rotframes.replay.planes import Planes, cross3, norm3
from rotframes.rotations import R_from_euler_zxz

#: the class of checks: identities (docs/checks.md, section 3)
CLS = check_class("identities", 3)


# -- magnitude-carrying terms for the identities --------------------------------------------
class T:
    """A term of a relation: (3, n) component planes with a rounding-magnitude bound per sample.

    The residual of a relation is held to ``K_ROUND · ε`` times the bound (|ω||r| for ω×r).

    Attributes
    ----------
    v : (3, n) float64
        The term's components.
    m : (n,) float64
        The bound on the magnitudes that went into it.
    own : bool
        The arrays were made by the arithmetic that made this term and nothing else refers
        to them, so the next operation may reuse them in place.
    memo : dict or None
        The window's table of cross products (ω×v' appears in five relations; it is computed
        once), set on the terms of logged vectors.  A term that is neither owned nor memoised
        is a logged vector's or a memoised product, alive as long as the window's
        :class:`Terms`.
    """

    __slots__ = ("v", "m", "own", "memo")

    def __init__(self, v: Array, m: Array, own: bool = False,
                 memo: dict[tuple[int, int], T] | None = None) -> None:
        self.v, self.m, self.own, self.memo = v, m, own, memo

    def __add__(self, o: T) -> T:
        if self.own:
            self.v += o.v
            self.m += o.m
            return self
        return T(self.v + o.v, self.m + o.m, True)

    def __sub__(self, o: T) -> T:
        if self.own:
            self.v -= o.v
            self.m += o.m
            return self
        return T(self.v - o.v, self.m + o.m, True)

    def __rmul__(self, c: float) -> T:
        return T(c * self.v, abs(c) * self.m, True)

    def __neg__(self) -> T:
        return T(-self.v, self.m.copy(), True)


def X(a: T, b: T) -> T:
    """Compute ω × r with magnitude |ω||r| (memoised for terms that are not temporaries)."""
    memo = a.memo if a.memo is not None else b.memo
    key = (id(a), id(b))
    if memo is not None and not (a.own or b.own):
        hit = memo.get(key)
        if hit is None:
            # the result does not refer back to the memo (no reference cycle: a window's
            # arrays are freed when its Terms go, not at the next garbage collection); it
            # is not a temporary, and the memo keeps it (and so its id) alive
            hit = memo[key] = T(cross3(a.v, b.v), a.m * b.m)
        return hit
    return T(cross3(a.v, b.v), a.m * b.m, True)


class Identity(NamedTuple):
    """One relation a log must satisfy, as ``lhs − rhs`` over the window's :class:`Terms`."""

    #: what it says, e.g. ``"r = r' + b"``
    name: str
    #: the source's equation number, e.g. ``"(6.1)"``
    equation: str
    #: the quantity a failure is reported on
    lead: str
    #: the logged vectors that appear as plain terms (they share their rounding, see
    #: :func:`lift_groups`)
    plain: tuple[str, ...]
    #: the logged vectors that appear only inside cross products
    crossed: tuple[str, ...]
    #: ``lhs − rhs`` of :class:`Terms`
    relation: Callable[..., T]


def _g_rule(label: str, eq: str, dS: str, dSp: str, x: str) -> Identity:
    """Build the G rule (2.1) on the vector x: ∂S x − ∂S' x = ω × x."""
    return Identity(label, eq, dS, (dS, dSp), ("omega", x),
                    lambda q: getattr(q, dS) - getattr(q, dSp) - X(q.omega, getattr(q, x)))


def _transfer(label: str, eq: str, total: str, particle: str, frame: str) -> Identity:
    """Build a transfer through b: total = particle (of r') + frame (of b), e.g. (6.4)."""
    return Identity(label, eq, total, (total, particle, frame), (),
                    lambda q: getattr(q, total) - getattr(q, particle) - getattr(q, frame))


_G_RULES: tuple[Identity, ...] = tuple(_g_rule(*row) for row in (
    ("G rule on r: v − v_S' = ω×r", "(2.1)", "v_S", "v_Sp", "r"),
    ("G rule on r': v'_S − v' = ω×r'", "(2.1)", "vp_S", "vp_Sp", "rp"),
    ("G rule on b: ḃ_S − ḃ_S' = ω×b", "(4.3.1)", "b_S", "b_Sp", "b"),
    ("G rule on v: a − a_S'S = ω×v", "(2.1)", "a_SS", "a_SpS", "v_S"),
    ("G rule on v_S': a_SS' − a_S' = ω×v_S'", "(2.1)", "a_SSp", "a_SpSp", "v_Sp"),
    ("G rule on v'_S: a'_S − a'_S'S = ω×v'_S", "(2.1)", "ap_SS", "ap_SpS", "vp_S"),
    ("G rule on v': a'_SS' − a' = ω×v'", "(2.1)", "ap_SSp", "ap_SpSp", "vp_Sp"),
    ("G rule on ḃ_S: b̈_S − b̈_S'S = ω×ḃ_S", "(2.1)", "b_SS", "b_SpS", "b_S"),
    ("G rule on ḃ_S': b̈_SS' − b̈_S' = ω×ḃ_S'", "(2.1)", "b_SSp", "b_SpSp", "b_Sp"),
))
_TRANSFERS: tuple[Identity, ...] = tuple(_transfer(*row) for row in (
    ("v = v'_S + ḃ_S", "(6.4)", "v_S", "vp_S", "b_S"),
    ("v_S' = v' + ḃ_S'", "(6.3a)", "v_Sp", "vp_Sp", "b_Sp"),
    ("a = a'_S + b̈_S", "(7.5)", "a_SS", "ap_SS", "b_SS"),
    ("a_S' = a' + b̈_S'", "(7.7)", "a_SpSp", "ap_SpSp", "b_SpSp"),
    ("a_SS' = a'_SS' + b̈_SS'", "∂S∂S' (6.1)", "a_SSp", "ap_SSp", "b_SSp"),
    ("a_S'S = a'_S'S + b̈_S'S", "∂S'∂S (6.1)", "a_SpS", "ap_SpS", "b_SpS"),
))
#: every identity, in report order (docs/checks.md)
IDENTITIES: tuple[Identity, ...] = (
    Identity("r = r' + b", "(6.1)", "r", ("r", "rp", "b"), (),
             lambda q: q.r - q.rp - q.b),
    *_G_RULES,
    *_TRANSFERS,
    Identity("commutator on r: a_S'S − a_SS' = ω̇×r", "(2.1),(2.6)", "a_SpS", ("a_SpS", "a_SSp"),
             ("omega_dot", "r"),
             lambda q: q.a_SpS - q.a_SSp - X(q.omega_dot, q.r)),
    Identity("commutator on r': a'_S'S − a'_SS' = ω̇×r'", "(2.1),(2.6)", "ap_SpS",
             ("ap_SpS", "ap_SSp"),
             ("omega_dot", "rp"),
             lambda q: q.ap_SpS - q.ap_SSp - X(q.omega_dot, q.rp)),
    Identity("v = v' + ω×r + ḃ_S'", "(6.6c)", "v_S", ("v_S", "vp_Sp", "b_Sp"), ("omega", "r"),
             lambda q: q.v_S - q.vp_Sp - X(q.omega, q.r) - q.b_Sp),
    Identity("a'_S'S = a' + ω̇×r' + ω×v'", "(7.2)", "ap_SpS", ("ap_SpS", "ap_SpSp"),
             ("omega_dot", "rp", "omega", "vp_Sp"),
             lambda q: q.ap_SpS - q.ap_SpSp - X(q.omega_dot, q.rp) - X(q.omega, q.vp_Sp)),
    Identity("a'_S = a' + ω̇×r' + 2ω×v' + ω×(ω×r')", "(7.4)", "ap_SS", ("ap_SS", "ap_SpSp"),
             ("omega_dot", "rp", "omega", "vp_Sp"),
             lambda q: (q.ap_SS - q.ap_SpSp - X(q.omega_dot, q.rp) - 2.0 * X(q.omega, q.vp_Sp)
                        - X(q.omega, X(q.omega, q.rp)))),
    Identity("a = a' + ω̇×r' + 2ω×v' + ω×(ω×r') + b̈_S", "(7.6a)", "a_SS",
             ("a_SS", "ap_SpSp", "b_SS"),
             ("omega_dot", "rp", "omega", "vp_Sp"),
             lambda q: (q.a_SS - q.ap_SpSp - X(q.omega_dot, q.rp) - 2.0 * X(q.omega, q.vp_Sp)
                        - X(q.omega, X(q.omega, q.rp)) - q.b_SS)),
    Identity("a = a' + ω̇×r + 2ω×v' + ω×(ω×r) + 2ω×ḃ_S' + b̈_S'", "(7.6b)", "a_SS",
             ("a_SS", "ap_SpSp", "b_SpSp"), ("omega_dot", "r", "omega", "vp_Sp", "b_Sp"),
             lambda q: (q.a_SS - q.ap_SpSp - X(q.omega_dot, q.r) - 2.0 * X(q.omega, q.vp_Sp)
                        - X(q.omega, X(q.omega, q.r)) - 2.0 * X(q.omega, q.b_Sp) - q.b_SpSp)),
    Identity("b̈_S = b̈_S' + ω̇×b + 2ω×ḃ_S' + ω×(ω×b)", "(7.12)", "b_SS", ("b_SS", "b_SpSp"),
             ("omega_dot", "b", "omega", "b_Sp"),
             lambda q: (q.b_SS - q.b_SpSp - X(q.omega_dot, q.b) - 2.0 * X(q.omega, q.b_Sp)
                        - X(q.omega, X(q.omega, q.b)))),
)


class Terms:
    """Attribute access to the :class:`T` of every logged vector over a window's core."""

    def __init__(self, p: Planes) -> None:
        self._p = p
        self._cache: dict[str, T] = {}
        self._memo: dict[tuple[int, int], T] = {}

    def __getattr__(self, name: str) -> T:
        if name.startswith("_"):
            raise AttributeError(name)
        if name not in self._cache:
            p = self._p
            self._cache[name] = T(p.S[name][:, p.core], p.mag(name)[p.core], False, self._memo)
        return self._cache[name]


def lift_groups(live: list[tuple[str, ...]]) -> list[tuple[list[int], set[str]]]:
    """Join the relations that share plain terms (union-find).

    A logged vector was computed by one of the relations it appears in, so it carries the
    rounding of that relation's terms; through common terms every relation of a group can
    inherit the largest magnitude of the group.

    Parameters
    ----------
    live : list of tuple of str
        The plain terms of each relation.

    Returns
    -------
    list of (list of int, set of str)
        Per group, the relations' indices and the names of their plain terms.
    """
    parent = list(range(len(live)))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    owner: dict[str, int] = {}
    for i, plain in enumerate(live):
        for name in plain:
            if name in owner:
                parent[root(i)] = root(owner[name])
            else:
                owner[name] = i
    groups: dict[int, tuple[list[int], set[str]]] = {}
    for i, plain in enumerate(live):
        idx, names = groups.setdefault(root(i), ([], set()))
        idx.append(i)
        names.update(plain)
    return list(groups.values())


@dataclass
class Residual:
    """One identity over a window's core.

    Attributes
    ----------
    name, equation, lead : str
        The relation, its equation label and the quantity it is reported under.
    residual : (n_core,) float64 or None
        |lhs − rhs|, in the unit of the relation's terms.
    scale : (n_core,) float64 or None
        The magnitude scale L of its terms, lifted over its group (:func:`lift_groups`).
    missing : tuple of str
        The unlogged terms (then the residual is None).
    """

    name: str
    equation: str
    lead: str
    residual: Array | None = None
    scale: Array | None = None
    missing: tuple[str, ...] = ()


def residuals(p: Planes) -> tuple[list[Residual], dict[str, Array]]:
    """Compute every identity the window's logged quantities allow.

    Parameters
    ----------
    p : Planes
        One window.

    Returns
    -------
    results : list of Residual
        Every identity of the table, in order.
    lift : dict of str to (n_core,) float64
        The lifted magnitude of each plain term: the rounding scale the derivative check
        gives a logged vector.
    """
    q = Terms(p)
    out: list[Residual] = []
    live: list[tuple[int, tuple[str, ...], Array]] = []
    for ident in IDENTITIES:
        missing = tuple(n for n in ident.plain + ident.crossed if n not in p)
        if missing:
            out.append(Residual(ident.name, ident.equation, ident.lead, missing=missing))
            continue
        r = ident.relation(q)
        out.append(Residual(ident.name, ident.equation, ident.lead, norm3(r.v)))
        live.append((len(out) - 1, ident.plain, r.m))
    lift: dict[str, Array] = {}
    for idx, names in lift_groups([plain for _, plain, _ in live]):
        mags = [live[i][2] for i in idx]
        top = mags[0] if len(mags) == 1 else np.maximum.reduce(mags)
        for i in idx:
            out[live[i][0]].scale = top
        for n in names:
            lift[n] = top
    return out, lift


# -- the checks ---------------------------------------------------------------------------
def check(p: Planes, t: Array, keep: bool) -> tuple[list[Item], dict[str, Array]]:
    """Check each relation's residual against ``K_ROUND ε L``.

    L is the magnitude sum of its terms, lifted to the largest of the relations sharing a plain
    term with it: a logged vector was computed by one of these relations and carries the
    rounding of *its* terms (a small a_S'S = a − ω×v keeps the rounding of the large a and ω×v).

    Parameters
    ----------
    p : Planes
        One window of a log.
    t : (n_core,) float64
        Times of the window's core (the samples judged), s.
    keep : bool
        Keep each check's per-sample series (t, residual, tolerance) for the residual plot.

    Returns
    -------
    items : list of Item
        One verdict per identity.
    lift : dict of str to (n_core,) float64
        As :func:`residuals`.
    """
    out: list[Item] = []
    results, lift = residuals(p)
    for r in results:
        key = f"{r.equation} {r.name}"
        if r.missing:
            out.append(skipped(key, CLS, "not logged: " + ", ".join(r.missing), r.lead))
        else:
            out.append(judge(key, CLS, t, r.residual, (K_ROUND * EPS) * r.scale,
                             r.lead, keep=keep))
    return out, lift


def special_case(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Check the claims of Special Case #1: ḃ_S' = 0, b̈_S' = 0, b̈_SS' = 0 (4.4.2), (7.13).

    Only when ``meta['special_case']`` contains ``SC1``.

    Parameters
    ----------
    p : Planes
        One window of a log.
    t : (n_core,) float64
        Times of the window's core (the samples judged), s.
    keep : bool
        Keep each check's per-sample series (t, residual, tolerance) for the residual plot.

    Returns
    -------
    list of Item
        One verdict of the window per check (:class:`Part` or :class:`Conserved`).
    """
    sc = read_meta(p.meta).special_case
    key = "Special Case #1: ḃ_S' = b̈_S' = b̈_SS' = 0 (4.4.2), (7.13)"
    if "SC1" not in sc:
        return [skipped(key, CLS, f"the metadata claims special case {sc or 'none'}")]
    needed = ("b", "b_S", "b_Sp", "b_SS", "b_SpSp", "b_SSp", "omega", "omega_dot")
    if any(n not in p for n in needed):
        return [skipped(key, CLS, "b or its derivatives not logged")]
    q = Terms(p)
    w, wd, b, bS, bSS = q.omega, q.omega_dot, q.b, q.b_S, q.b_SS
    out: list[Item] = []
    for name, scale in (("b_Sp", bS.m + w.m * b.m),
                        ("b_SpSp", bSS.m + wd.m * b.m + 2 * w.m * bS.m + w.m * w.m * b.m),
                        ("b_SSp", bSS.m + wd.m * b.m + 3 * w.m * bS.m + 2 * w.m * w.m * b.m)):
        out.append(judge(key, CLS, t, getattr(q, name).m, K_ROUND * EPS * scale, name,
                         keep=keep))
    return out


def momentum(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Check the angular momenta (1.9): L' = r' × m v' about O' (1.9.6) and L.

    L = r × m v about O (1.9.3), or for a rigid body whose body frame is S',
    (L)'_i = I'_i (ω)'_i in its principal axes (I.2), as ``meta["angular_momentum"]`` says
    ("r x m v", the default, or "I omega" with ``meta["inertia"]`` the three principal moments).

    Parameters
    ----------
    p : Planes
        One window of a log.
    t : (n_core,) float64
        Times of the window's core (the samples judged), s.
    keep : bool
        Keep each check's per-sample series (t, residual, tolerance) for the residual plot.

    Returns
    -------
    list of Item
        One verdict of the window per check (:class:`Part` or :class:`Conserved`).
    """
    kp, kL = "(1.9.6) L' = r' × m v'", "(1.9.3) L = r × m v"
    cm = read_meta(p.meta)
    kind = cm.angular_momentum
    if kind == "I omega":
        kL = "(I.2) (L)'_i = I'_i (ω)'_i, principal axes of S'"
    m = cm.mass
    if m is None:
        return [skipped(kp, CLS, "no mass in the metadata", "Lp"),
                skipped(kL, CLS, "no mass in the metadata", "L")]
    q = Terms(p)

    def r_x_mv(key: str, L: str, r: str, v: str, labels: str) -> Item:
        if not all(n in p for n in (L, r, v)):
            return skipped(key, CLS, f"{labels} not logged", L)
        rel = getattr(q, L) - m * X(getattr(q, r), getattr(q, v))
        return judge(key, CLS, t, norm3(rel.v), K_ROUND * EPS * rel.m, L, keep=keep)

    out: list[Item] = [r_x_mv(kp, "Lp", "rp", "vp_Sp", "L', r' or v'")]
    if kind == "r x m v":
        return [*out, r_x_mv(kL, "L", "r", "v_S", "L, r or v")]
    if kind != "I omega":
        return [*out, skipped(kL, CLS, f"the metadata says L is {kind!r}", "L")]
    inertia = cm.inertia
    if inertia is None or "L" not in p or "omega" not in p:
        why = "no principal moments (meta inertia)" if inertia is None else "L or ω not logged"
        return [*out, skipped(kL, CLS, why, "L")]
    core = p.core
    w = p.rows_Sp("omega")[:, core]
    res = norm3(p.rows_Sp("L")[:, core] - inertia[:, None] * w)
    scale = p.mag("L")[core] + float(np.abs(inertia).max()) * p.mag("omega")[core]
    out.append(judge(kL, CLS, t, res, 3 * K_ROUND * EPS * scale, "L", keep=keep))
    return out


def euler_angles(p: Planes, t: Array, keep: bool) -> list[Item]:
    """Logged z-x-z Euler angles against the logged attitude: ``R = Rz(−ψ) Rx(−θ) Rz(−φ)``
    (H.3.9), where ``meta["euler_zxz"]`` names the three scalar series (φ, θ, ψ).

    The residual is the largest entry of the difference (n_core,); the tolerance the
    rounding of a product of three rotations of angles up to |φ| + |θ| + |ψ|.
    """
    key = "R = Rz(−ψ) Rx(−θ) Rz(−φ) of the logged Euler angles (H.3.9)"
    names = read_meta(p.meta).euler_zxz
    if names is None:
        return [skipped(key, CLS, "the metadata names no Euler angles", "R")]
    missing = [n for n in names if n not in p.scalars]
    if missing:
        return [failed(key, CLS, f"the metadata names Euler angles {missing} the log "
                       "does not hold", "R")]
    phi, theta, psi = (p.scalars[n][p.core] for n in names)
    res = np.abs(R_from_euler_zxz(phi, theta, psi) - p.R_samples()).max(axis=(1, 2))
    tol = K_ROUND * EPS * (4.0 + np.abs(phi) + np.abs(theta) + np.abs(psi))
    return [judge(key, CLS, t, res, tol, "R", keep=keep)]

