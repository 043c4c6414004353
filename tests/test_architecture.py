"""The house: every package is one floor of the block diagram and data flows downward.

Walks the source (every ``import`` of a swerve module, at module level or inside a function)
and fails on an import from a lower floor to a higher one, between two packages of the same
floor, or on a cycle between modules; on a source file over MAX_LINES; on a public class name
defined twice; and on more than MAX_LONG functions over LONG_LINES, each of which must say why
in its docstring (docs/architecture.md has the floors).
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "swerve"
FLOORS = {
    "errors": 0, "units": 0, "geometry": 0, "runtime": 0,
    "vehicle": 1, "road": 1,
    "control": 2, "planning": 2,
    "scenarios": 3, "export": 3,
    "sim": 4,
    "report": 5,
    "experiments": 6,
    "bench": 7,
    "cli": 8,
}
"""Floor of each top-level module or package (``swerve/__init__`` is the ground)."""
MAX_LINES = 700
LONG_LINES = 80
MAX_LONG = 3


def _modules() -> dict[str, Path]:
    out = {}
    for p in sorted(SRC.rglob("*.py")):
        rel = p.relative_to(SRC.parent).with_suffix("")
        name = ".".join(rel.parts)
        out[name.removesuffix(".__init__")] = p
    return out


MODULES = _modules()
TREES = {name: ast.parse(p.read_text(), str(p)) for name, p in MODULES.items()}


def _resolve(target: str) -> str | None:
    """The swerve module an import names (a ``from pkg import name`` may name a module)."""
    while target and target not in MODULES:
        target = target.rpartition(".")[0]
    return target or None


def _imports(name: str) -> set[str]:
    """Every swerve module ``name`` imports, anywhere in its body."""
    out = set()
    for node in ast.walk(TREES[name]):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] != "swerve":
                continue
            for a in node.names:  # ``from swerve.x import y``: y may be a module
                dep = _resolve(f"{node.module}.{a.name}")
                if dep is not None:
                    out.add(dep)
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "swerve":
                    dep = _resolve(a.name)
                    if dep is not None:
                        out.add(dep)
    out.discard(name)
    return out


def _floor(name: str) -> tuple[str, int]:
    parts = name.split(".")
    if len(parts) == 1:  # swerve/__init__: the ground (only its version and errors)
        return "swerve", 0
    assert parts[1] in FLOORS, f"{name}: add its package to FLOORS (and docs/architecture.md)"
    return parts[1], FLOORS[parts[1]]


GRAPH = {name: _imports(name) for name in MODULES}


def test_every_import_goes_down_a_floor():
    bad = []
    for name, deps in GRAPH.items():
        pkg, floor = _floor(name)
        if pkg == "swerve":
            assert deps <= {"swerve.errors"}, f"swerve/__init__ imports {deps}"
            continue
        for dep in deps:
            dpkg, dfloor = _floor(dep)
            if dpkg == "swerve" or dpkg == pkg:
                continue
            if dfloor >= floor:
                bad.append(f"{name} (floor {floor}) imports {dep} (floor {dfloor})")
    assert not bad, "imports that do not go down:\n" + "\n".join(sorted(bad))


def test_no_import_cycle():
    # iterative DFS over the module graph; a back edge is a cycle
    state: dict[str, int] = {}
    cycles = []
    for root in sorted(GRAPH):
        if root in state:
            continue
        stack = [(root, iter(sorted(GRAPH[root])))]
        path = [root]
        state[root] = 1
        while stack:
            node, it = stack[-1]
            nxt = next(it, None)
            if nxt is None:
                state[node] = 2
                stack.pop()
                path.pop()
                continue
            if state.get(nxt) == 1:
                cycles.append(" -> ".join(path[path.index(nxt):] + [nxt]))
            elif nxt not in state:
                state[nxt] = 1
                stack.append((nxt, iter(sorted(GRAPH[nxt]))))
                path.append(nxt)
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_no_source_file_over_the_limit():
    big = {str(p.relative_to(SRC)): n for p in MODULES.values()
           if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not big, f"files over {MAX_LINES} lines: {big}"


def test_no_public_class_defined_twice():
    where: dict[str, list[str]] = {}
    for name, tree in TREES.items():
        for node in tree.body:
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                where.setdefault(node.name, []).append(name)
    twice = {k: v for k, v in where.items() if len(v) > 1}
    assert not twice, f"public classes defined more than once: {twice}"


def test_few_long_functions_each_saying_why():
    long = []
    for name, tree in TREES.items():
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                n = node.end_lineno - node.lineno + 1
                if n > LONG_LINES:
                    long.append((n, f"{name}.{node.name}", ast.get_docstring(node) or ""))
    assert len(long) <= MAX_LONG, (
        f"more than {MAX_LONG} functions over {LONG_LINES} lines: "
        + ", ".join(f"{q} ({n})" for n, q, _ in sorted(long, reverse=True)))
    unexplained = [q for _, q, doc in long if "long because" not in doc.lower()]
    assert not unexplained, ("a function over the limit says why in its docstring "
                             f"('Long because ...'): {unexplained}")


def test_the_floor_map_covers_the_tree():
    top = {p.name.removesuffix(".py") for p in SRC.iterdir()
           if p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists())}
    top.discard("__init__")
    assert top == set(FLOORS), f"packages without a floor or floors without a package: " \
                               f"{sorted(top ^ set(FLOORS))}"
