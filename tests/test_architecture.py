"""The import graph of src/rotframes: one-way layers and no cycles.

Every import statement is read from the source (deferred ones inside functions and
``TYPE_CHECKING`` blocks included) and resolved to the rotframes module it names.  Layers,
lowest first; a module may import from a lower layer and from its own package (``unit``),
never sideways or up:

    errors, _version, exitcodes, progress, exprlimits | kinematics | rotations | schemas | run |
    display | formats | scenarios, recorders, replay | sources | api | distributed | commands |
    cli | rotframes

``formats`` (each file format's layout, reader and writer) returns and takes Runs, so it lies
above ``run`` and imports no scenarios, recorders, replay or checks; its writers import the
display layer (``display``, what the viewers show of a Run), which imports no format.
``recorders`` and ``replay`` are one layer, so they never import each other; inside a unit the
graph must be acyclic, between modules and between sub-packages alike (``formats/mcap`` and
``formats/ros`` import one another in one direction only).  Nothing is handed down as an
untyped value the import graph cannot see (a module as ``views: Any``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import rotframes

SRC = Path(rotframes.__file__).parent
PACKAGE = "rotframes"

#: unit (the first name below ``rotframes``) -> layer
LAYERS: dict[str, int] = {
    "errors": 0, "_version": 0, "exitcodes": 0, "progress": 0, "exprlimits": 0,
    "kinematics": 1,
    "rotations": 2,
    "schemas": 3,
    "run": 4,
    # what the viewers show of a Run (scales, plots, story, colours): the writers import it
    "display": 4.5,
    "formats": 5,
    "scenarios": 6, "recorders": 6, "replay": 6,
    # simulators (MuJoCo) streamed through the recorder, their sensors held with replay's
    # measured readings: above both, beside nothing
    "sources": 6.5,
    "api": 7,
    "distributed": 8,
    "commands": 9,
    "cli": 10,
    "": 11,  # rotframes/__init__.py, the public facade: nothing inside imports it
}


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(SRC.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join([PACKAGE, *parts])] = path
    return out


MODULES = _modules()


def _is_package(name: str) -> bool:
    return MODULES[name].name == "__init__.py"


def _resolve(name: str) -> str | None:
    """The longest rotframes module that ``name`` (dotted) lies in."""
    while name:
        if name in MODULES:
            return name
        name = name.rpartition(".")[0]
    return None


def _imports(module: str) -> list[tuple[str, int]]:
    """(imported rotframes module, line) for every import statement of ``module``."""
    tree = ast.parse(MODULES[module].read_text("utf-8"))
    base = module if _is_package(module) else module.rpartition(".")[0]
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                src = ".".join(anchor + ([node.module] if node.module else []))
            else:
                src = node.module or ""
            # ``from pkg import sub`` imports the submodule pkg.sub
            targets = [f"{src}.{a.name}" if f"{src}.{a.name}" in MODULES else src
                       for a in node.names]
        else:
            continue
        for target in targets:
            if target == PACKAGE or target.startswith(PACKAGE + "."):
                resolved = _resolve(target)
                if resolved is not None and resolved != module:
                    out.append((resolved, node.lineno))
    return sorted(set(out), key=lambda e: (e[1], e[0]))


GRAPH = {m: _imports(m) for m in MODULES}


def _unit(module: str) -> str:
    return module.split(".")[1] if "." in module else ""


def _edge(a: str, b: str, line: int) -> str:
    return f"{a} -> {b}  ({MODULES[a].relative_to(SRC.parent)}:{line})"


def test_every_module_has_a_layer() -> None:
    unknown = sorted({_unit(m) for m in MODULES} - set(LAYERS))
    assert not unknown, f"modules outside the layer table: {unknown}"


def test_no_import_goes_sideways_or_up() -> None:
    bad = []
    for a, edges in GRAPH.items():
        for b, line in edges:
            ua, ub = _unit(a), _unit(b)
            if ua == ub and ua:
                continue  # inside one package: the cycle test below keeps it in order
            if not LAYERS[ub] < LAYERS[ua]:
                bad.append(_edge(a, b, line) + f"  [{ua or PACKAGE} (layer {LAYERS[ua]}) "
                           f"may not import {ub or PACKAGE} (layer {LAYERS[ub]})]")
    assert not bad, "forbidden imports:\n  " + "\n  ".join(bad)


def test_no_import_cycle() -> None:
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[tuple[str, int]] = []
    cycles: list[str] = []

    def visit(m: str) -> None:
        state[m] = 1
        for b, line in GRAPH[m]:
            if state.get(b) == 1:
                i = next(k for k, (s, _) in enumerate(stack) if s == b) if any(
                    s == b for s, _ in stack) else len(stack)
                path = [*stack[i:], (m, line)]
                cycles.append(" -> ".join(s for s, _ in path) + f" -> {b}  "
                              f"(closing edge: {_edge(m, b, line)})")
            elif state.get(b) is None:
                stack.append((m, line))
                visit(b)
                stack.pop()
        state[m] = 2

    for m in GRAPH:
        if m not in state:
            visit(m)
    assert not cycles, "import cycles:\n  " + "\n  ".join(cycles)


def _node(module: str) -> str:
    """The sub-package a module lies in (``rotframes.formats.mcap`` for its every module),
    else the module itself (``rotframes.formats.registry``, ``rotframes.api``)."""
    parts = module.split(".")
    if len(parts) > 3:
        return ".".join(parts[:3])
    return module


#: package cycles being broken elsewhere (each named with its reason), skipped until then
#: (none: the measured class and the foreign mapping import one way since their split)
PENDING_CYCLES: set[frozenset[str]] = set()


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one node (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_cycle_between_sub_packages() -> None:
    """Collapse every sub-package to one node: the graph between them (and the modules
    beside them) is acyclic too, e.g. the MCAP container never imports an encoding."""
    graph: dict[str, set[str]] = {}
    where: dict[tuple[str, str], str] = {}
    for a, edges in GRAPH.items():
        for b, line in edges:
            na, nb = _node(a), _node(b)
            if na != nb:
                graph.setdefault(na, set()).add(nb)
                where.setdefault((na, nb), _edge(a, b, line))
    bad = []
    for comp in _cycles(graph):
        if frozenset(comp) in PENDING_CYCLES:
            continue
        edges = [where[(x, y)] for x in comp for y in comp if (x, y) in where]
        bad.append(" <-> ".join(comp) + ":\n      " + "\n      ".join(edges))
    assert not bad, "cycles between sub-packages:\n  " + "\n  ".join(bad)


def test_the_sub_package_check_sees_a_cycle() -> None:
    """The check above is not blind (a guard for it): a planted cycle is found."""
    assert _cycles({"a.x": {"a.y"}, "a.y": {"a.z"}, "a.z": {"a.x"}, "b": {"a.x"}}) == [
        ["a.x", "a.y", "a.z"]]
    assert _node("rotframes.formats.mcap.records") == "rotframes.formats.mcap"
    assert _node("rotframes.formats.registry") == "rotframes.formats.registry"


#: values being typed elsewhere (file, name), skipped until then (none now: the display
#: layer, once handed to the writers as ``views: Any``, is imported by them)
PENDING_UNTYPED: set[tuple[str, str]] = set()


def _annotations(tree: ast.AST) -> list[tuple[str, ast.expr, int, bool]]:
    """(name, annotation, line, is a dataclass field) of every parameter, return and field."""
    out: list[tuple[str, ast.expr, int, bool]] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            args = node.args
            for arg in (*args.posonlyargs, *args.args, *args.kwonlyargs):
                if arg.annotation is not None:
                    out.append((arg.arg, arg.annotation, node.lineno, False))
            if node.returns is not None:
                out.append((node.name, node.returns, node.lineno, False))
        elif isinstance(node, ast.ClassDef):
            dataclass = any("dataclass" in ast.unparse(d) for d in node.decorator_list)
            for st in node.body:
                if isinstance(st, ast.AnnAssign) and isinstance(st.target, ast.Name):
                    out.append((st.target.id, st.annotation, st.lineno, dataclass))
    return out


def test_no_untyped_value_is_handed_down() -> None:
    """A module is never passed as a value (``ModuleType``: the import graph would not see
    the dependency), and what the layers above hand the formats (a dataclass field of
    ``formats/``) is never a bare ``Any``."""
    bad = []
    for module, path in MODULES.items():
        rel = path.relative_to(SRC).as_posix()
        for name, ann, line, field in _annotations(ast.parse(path.read_text("utf-8"))):
            text = ast.unparse(ann).strip("'\"")
            untyped = "ModuleType" in text or (
                field and _unit(module) == "formats" and text == "Any")
            if untyped and (rel, name) not in PENDING_UNTYPED:
                bad.append(f"{rel}:{line}: {name}: {text}")
    assert not bad, "untyped values handed down:\n  " + "\n  ".join(bad)


def test_the_walk_sees_deferred_imports() -> None:
    """The walk is not blind to imports inside functions (a guard for this test itself)."""
    deferred = [b for b, _ in GRAPH["rotframes.formats.rrd"]]
    assert "rotframes.formats.rrd.writer" in deferred
    deferred = [b for b, _ in GRAPH["rotframes.formats.mcap"]]
    assert "rotframes.formats.mcap.writer" in deferred


#: the units a file format may import (besides its own): the format layer stands on these
FORMAT_DEPENDENCIES = {"errors", "_version", "exitcodes", "progress", "kinematics", "rotations",
                       "schemas", "run", "display"}


def test_formats_import_no_checks_scenarios_recorders_or_replay() -> None:
    """A format's reader and writer know files and Runs, nothing of what uses them."""
    bad = [_edge(a, b, line) for a, edges in GRAPH.items() if _unit(a) == "formats"
           for b, line in edges if _unit(b) not in FORMAT_DEPENDENCIES | {"formats"}]
    assert not bad, "formats importing above themselves:\n  " + "\n  ".join(bad)


def test_one_list_of_extensions() -> None:
    """The extensions rotframes writes are listed once, in formats/registry.py (and declared
    by each format there): no other module holds a collection of them."""
    from rotframes.formats.registry import EXTENSIONS

    bad = []
    for module, path in MODULES.items():
        if module == "rotframes.formats.registry":
            continue
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if isinstance(node, ast.Tuple | ast.List | ast.Set):
                items = {e.value for e in node.elts if isinstance(e, ast.Constant)}
                if len(items & set(EXTENSIONS)) >= 2:
                    bad.append(f"{path.relative_to(SRC.parent)}:{node.lineno}")
    assert not bad, "lists of extensions outside the registry:\n  " + "\n  ".join(bad)


#: the calls that name a check's class (their second argument)
_CLASS_CALLS = {"judge", "judge_worst", "skipped", "failed", "Part", "CheckResult"}


def test_check_classes_are_registered_names_not_free_strings() -> None:
    """A check line's class is the ``CLS`` its module registers (``check_class``), never a
    string written at the call: a misspelt class would make a silent new one."""
    bad = []
    for module, path in MODULES.items():
        if not module.startswith("rotframes.replay.checks"):
            continue
        for node in ast.walk(ast.parse(path.read_text("utf-8"))):
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
                    and node.func.id in _CLASS_CALLS and len(node.args) >= 2
                    and isinstance(node.args[1], ast.Constant)):
                bad.append(f"{path.relative_to(SRC.parent)}:{node.lineno}: "
                           f"{node.func.id}(..., {node.args[1].value!r}, ...)")
    assert not bad, "check classes as free strings:\n  " + "\n  ".join(bad)
