"""The folders are floors: world -> low-level control -> skills -> strategy and agent -> training -> league.

Every import of the project's own packages is read from the source (module level and inside functions alike, since
a lazy import is a dependency too), and each must point to the same floor or one below it. Sub-packages must not
import each other in a cycle either.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: floor of each top-level package, lowest first
FLOORS = {"arena": 0, "control": 1, "policies": 2, "agent": 3, "curricula": 4, "tournament": 5}


def _package_of(path: Path) -> str:
    """The dotted name of the package (directory with __init__.py) a source file belongs to."""
    return ".".join(path.relative_to(ROOT).parent.parts)


def _imported_modules(path: Path, source: str | None = None) -> list[tuple[int, str]]:
    """(line, module) of every import of the project's packages in ``path`` (or in ``source`` read as that file)."""
    tree = ast.parse(path.read_text() if source is None else source, filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node.lineno, node.module))
        elif isinstance(node, ast.ImportFrom) and node.level > 0:
            base = path.relative_to(ROOT).parent.parts[: len(path.relative_to(ROOT).parent.parts) - node.level + 1]
            found.append((node.lineno, ".".join([*base, node.module] if node.module else base)))
    return [(line, name) for line, name in found if name.split(".")[0] in FLOORS]


def _sources() -> list[Path]:
    return sorted(p for top in FLOORS for p in (ROOT / top).rglob("*.py"))


def _package_graph() -> dict[str, set[str]]:
    packages = {_package_of(p) for p in _sources()}
    graph: dict[str, set[str]] = {p: set() for p in packages}
    for path in _sources():
        own = _package_of(path)
        for _, name in _imported_modules(path):
            parts = name.split(".")
            # the deepest package that contains the imported module
            target = next((".".join(parts[:k]) for k in range(len(parts), 0, -1) if ".".join(parts[:k]) in packages),
                          None)
            if target and target != own:
                graph[own].add(target)
    return graph


def test_every_package_has_a_floor():
    tops = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()} - {"tests", "benchmarks"}
    assert tops == set(FLOORS)


def test_no_import_from_a_higher_floor():
    offending = []
    for path in _sources():
        floor = FLOORS[path.relative_to(ROOT).parts[0]]
        for line, name in _imported_modules(path):
            if FLOORS[name.split(".")[0]] > floor:
                offending.append(f"{path.relative_to(ROOT)}:{line} imports {name}")
    assert offending == []


def test_no_cycles_between_packages():
    graph = _package_graph()
    cycles = []

    def visit(node: str, stack: list[str]) -> None:
        for nxt in sorted(graph[node]):
            if nxt in stack:
                cycles.append(" -> ".join([*stack[stack.index(nxt):], nxt]))
            elif nxt not in done:
                visit(nxt, [*stack, nxt])
        done.add(node)

    done: set[str] = set()
    for start in sorted(graph):
        if start not in done:
            visit(start, [start])
    assert cycles == []


@pytest.mark.parametrize("source, expected", [
    ("from policies import scripted\n", ["policies"]),
    ("def f():\n    import agent.strategy\n", ["agent.strategy"]),
    ("import numpy\nfrom os import path\n", []),
    ("from .ranges import TaskRanges\nfrom . import rewards\n", ["arena.tasks.ranges", "arena.tasks"]),
])
def test_import_reader(source, expected):
    """The reader sees module-level and lazy imports and ignores third-party ones (so the checks above can fail)."""
    probe = ROOT / "arena" / "tasks" / "probe.py"
    assert [name for _, name in _imported_modules(probe, source)] == expected
