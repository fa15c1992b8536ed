"""The modules of src/vqtam import each other one way: no import circle (static, from the AST).

Every ``import`` and ``from ... import`` of a module (at any depth, ``TYPE_CHECKING`` blocks
included: a circle for the type checker is a circle of concepts) is resolved to the vqtam
module it names; the graph of the package must have no cycle outside :data:`KNOWN`, the
circles of ``robot/`` and ``study/`` that the re-layout of the house removes (STYLE.md).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"

#: Circles still in the house, each as the sorted modules of one strongly connected component.
#: The layout work removes them; a new circle, or one of these growing, fails the test.
KNOWN: list[frozenset[str]] = [
    frozenset(
        {
            "vqtam.robot.files",
            "vqtam.robot.files.journal",
            "vqtam.robot.files.log",
            "vqtam.robot.files.logfile",
        }
    ),
    frozenset({"vqtam.robot.plants.mujoco.plant", "vqtam.robot.plants.mujoco.puma"}),
    frozenset({"vqtam.robot.figures.animation", "vqtam.robot.figures.states"}),
]


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, modules: set[str]) -> set[str]:
    """The vqtam modules ``path`` imports (a package's ``from . import x`` names x if a module)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                root = ".".join(base + ([node.module] if node.module else []))
            else:
                root = node.module or ""
            targets = [f"{root}.{a.name}" for a in node.names] + [root]
        else:
            continue
        for t in targets:
            while t and t not in modules:
                t = t.rpartition(".")[0]
            if t and t != name:
                out.add(t)
    return out


def import_graph() -> dict[str, set[str]]:
    files = sorted((SRC / "vqtam").rglob("*.py"))
    modules = {module_name(p) for p in files}
    return {module_name(p): imports_of(p, modules) for p in files}


def cycles(graph: dict[str, set[str]]) -> list[frozenset[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = set()
            while True:
                w = stack.pop()
                on.discard(w)
                comp.add(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(frozenset(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _without_packages(graph: dict[str, set[str]]) -> dict[str, set[str]]:
    """Edges to a package's ``__init__`` dropped for modules inside that package: a module
    importing its sibling through ``from . import x`` is resolved to x itself above."""
    return {m: {t for t in deps if not m.startswith(t + ".")} for m, deps in graph.items()}


def test_the_resolver_sees_a_circle():
    # The attack: two modules that import each other are one component.
    graph = {"a": {"b"}, "b": {"a", "c"}, "c": set()}
    assert cycles(graph) == [frozenset({"a", "b"})]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_core_modules_have_no_import_circle():
    found = cycles(_without_packages(import_graph()))
    core = [c for c in found if not all(m.startswith(("vqtam.robot", "vqtam.study")) for m in c)]
    assert core == [], f"import circles among the core modules: {[sorted(c) for c in core]}"


def test_trajectory_context_and_selected_import_one_way():
    graph = import_graph()
    assert "vqtam.trajectory" not in graph["vqtam.selected"]
    assert "vqtam.trajectory" not in graph["vqtam._trajectory_context"]
    assert "vqtam.selected" not in graph["vqtam._trajectory_context"]


@pytest.mark.parametrize("circle", KNOWN, ids=lambda c: "+".join(sorted(c)))
def test_known_circles_are_still_listed_truthfully(circle):
    # A known circle that the layout work has removed must leave the list.
    assert circle in cycles(_without_packages(import_graph()))


def test_every_circle_is_known():
    found = cycles(_without_packages(import_graph()))
    unknown = [sorted(c) for c in found if c not in KNOWN]
    assert unknown == [], f"import circles not in KNOWN: {unknown}"
