"""The house's floor plan, checked: no import circles, layers point down, old paths still work.

The import graph is read statically from the sources (every ``import`` and ``from ... import``,
at module level and inside functions alike: a lazy import is still a dependency), so the test
needs no optional extra and imports nothing it checks.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "vqtam"


def _modules() -> dict[str, Path]:
    mods = {}
    for path in PKG.rglob("*.py"):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        mods[".".join(parts)] = path
    return mods


MODULES = _modules()


def _imports(name: str, path: Path) -> set[str]:
    """The modules of vqtam that ``name`` imports (a package's own names count as the package)."""
    is_pkg = path.name == "__init__.py"
    out = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            subs = [f"{mod}.{a.name}" for a in node.names]
            targets = [t for t in subs if t in MODULES]
            if len(targets) < len(subs):
                targets.append(mod)
        else:
            continue
        out.update(t for t in targets if t in MODULES and t != name)
    return out


GRAPH = {name: _imports(name, path) for name, path in MODULES.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    comp = []
                    while True:
                        top = stack.pop()
                        on_stack.discard(top)
                        comp.append(top)
                        if top == node:
                            break
                    if len(comp) > 1:
                        found.append(sorted(comp))
    return found


def test_the_cycle_finder_finds_a_cycle():
    # the control: a circle built on purpose is found, a chain is not
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_no_module_imports_a_module_that_imports_it_back():
    assert _cycles(GRAPH) == []


def test_trajectory_context_and_selected_import_one_way():
    assert "vqtam.trajectory" not in GRAPH["vqtam.selected"]
    assert "vqtam.trajectory" not in GRAPH["vqtam._trajectory_context"]
    assert "vqtam.selected" not in GRAPH["vqtam._trajectory_context"]


@pytest.mark.parametrize(
    "lower", ["vqtam.som", "vqtam.memory", "vqtam.metrics", "vqtam.estimator", "vqtam.trajectory"]
)
def test_lower_layers_never_import_the_robot_the_study_or_the_cli(lower):
    upper = ("vqtam.robot", "vqtam.study", "vqtam.cli")
    names = [m for m in GRAPH if m == lower or m.startswith(lower + ".")]
    assert names
    for name in names:
        bad = sorted(t for t in GRAPH[name] if t.startswith(upper))
        assert not bad, f"{name} imports {bad}"


@pytest.mark.parametrize(
    ("package", "rooms"),
    [
        ("robot", {"plants", "loop", "safety", "files", "paths", "figures"}),
        ("study", {"experiments", "claims", "report", "runner"}),
    ],
)
def test_the_robot_and_the_study_are_laid_out_in_rooms(package, rooms):
    here = PKG / package
    subpackages = {p.name for p in here.iterdir() if (p / "__init__.py").exists()}
    assert rooms <= subpackages
    loose = sorted(p.name for p in here.glob("*.py") if p.name != "__init__.py")
    assert len(loose) <= 3, f"vqtam.{package} keeps modules on its top floor: {loose}"


def _moved_tables():
    import vqtam._moved as moved

    pytest.importorskip("roboticstoolbox")
    importlib.import_module("vqtam.robot")
    pytest.importorskip("joblib")
    importlib.import_module("vqtam.study")
    return [f.moved for f in __import__("sys").meta_path if isinstance(f, moved.MovedModules)]


def test_every_old_import_path_is_the_module_at_its_new_place():
    tables = _moved_tables()
    assert tables
    checked = 0
    for table in tables:
        for old, new in table.items():
            if new.endswith("mujoco") or ".mujoco." in new:
                pytest.importorskip("mujoco")
            assert importlib.import_module(old) is importlib.import_module(new), old
            checked += 1
    assert checked >= 40
