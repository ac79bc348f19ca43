"""The import structure: every import of every module (function-level ones included), read
with ast, must follow the layers below. lang/ turns text into checked objects and runtime/ runs
them, so runtime never imports lang; runtime's parts form the stack LAYERS, each importing only
parts of lower layers (no cycle can form)."""

from __future__ import annotations

import ast
from collections import defaultdict
from itertools import pairwise
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
HALVES = {"cegis": ROOT / "cegis", "cegis.lang": ROOT / "lang", "cegis.runtime": ROOT / "runtime"}

#: runtime's packages and top-level modules, lowest first. A part imports only parts of lower
#: layers; parts of one layer are independent of each other.
LAYERS = (
    ("settings", "expr", "trace", "progress"),
    ("mtl",),  # formulas and their monitors
    ("scenario",),  # the compiled scenario (its specs are mtl formulas)
    ("cube", "plugin"),  # the parameter cube; what a plugin declares
    ("builtins",),
    ("registry",),
    ("surrogate",),  # the model: error model, the one rollout, phi_M's safe set
    ("sim", "synthesis"),  # the simulator (and identify) and synthesis use the model
    ("falsify",),  # campaigns on the simulator
    ("learning",),  # learning the error model from campaigns' counterexamples
    ("loop",),  # Algorithm 1
    ("report",),  # the run's page
)
#: What runtime may import from the cegis package outside runtime.
RUNTIME_MAY_USE = {"cegis.diagnostics", "cegis.files"}


def _modules() -> dict[str, Path]:
    modules = {}
    for package, folder in HALVES.items():
        for path in folder.rglob("*.py"):
            parts = list(path.relative_to(folder).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            modules[".".join([package, *parts])] = path
    return modules


MODULES = _modules()


def imports(name: str, path: Path) -> list[tuple[str, int]]:
    """(imported module, line) for every import statement in the module, at any depth."""
    found = []
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            for alias in node.names:
                full = f"{module}.{alias.name}"
                found.append((full if full in MODULES else module, node.lineno))
    return found


def part(module: str) -> str | None:
    """The runtime part a module belongs to (`falsify`, `trace`, ...), None outside runtime."""
    pieces = module.split(".")
    if pieces[:2] != ["cegis", "runtime"] or len(pieces) < 3:
        return None
    return pieces[2]


def edges() -> list[tuple[str, str, str]]:
    """(importing module, imported module, "path:line") for every import of a cegis module."""
    out = []
    for name, path in sorted(MODULES.items()):
        for module, line in imports(name, path):
            if module == "cegis" or module.startswith("cegis."):
                out.append((name, module, f"{path.relative_to(ROOT)}:{line}"))
    return out


def test_every_runtime_part_has_a_layer():
    parts = {part(name) for name in MODULES} - {None, "runtime"}
    layered = {p for layer in LAYERS for p in layer}
    assert parts == layered


def test_runtime_never_imports_lang_or_the_commands():
    bad = [
        f"{where}: {name} imports {module}"
        for name, module, where in edges()
        if name.startswith("cegis.runtime")
        and not module.startswith("cegis.runtime")
        and module not in RUNTIME_MAY_USE
    ]
    assert not bad, "\n".join(bad)


def test_lang_never_imports_pybullet_or_torch():
    bad = [
        f"{path.relative_to(ROOT)}:{line}: {module}"
        for name, path in MODULES.items()
        if name.startswith("cegis.lang")
        for module, line in imports(name, path)
        if module.split(".")[0] in ("pybullet", "torch")
    ]
    assert not bad, "\n".join(bad)


def test_runtime_parts_import_only_lower_layers():
    rank = {p: i for i, layer in enumerate(LAYERS) for p in layer}
    bad = [
        f"{where}: {name} ({part(name)}) imports {module} ({part(module)})"
        for name, module, where in edges()
        if part(name) and part(module) and part(name) != part(module)
        if rank[part(module)] >= rank[part(name)]
    ]
    assert not bad, "\n".join(bad)


def test_no_cycle_between_runtime_parts():
    graph: dict[str, dict[str, str]] = defaultdict(dict)
    for name, module, where in edges():
        if part(name) and part(module) and part(name) != part(module):
            graph[part(name)].setdefault(part(module), where)
    assert find_cycle(graph) == []


def find_cycle(graph: dict[str, dict[str, str]]) -> list[str]:
    """One cycle as its edges' "part -> part (path:line)", or [] when the graph has none."""
    state: dict[str, str] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str]:
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, {})):
            if state.get(nxt) == "open":
                loop = [*stack[stack.index(nxt) :], nxt]
                return [f"{a} -> {b} ({graph[a][b]})" for a, b in pairwise(loop)]
            if nxt not in state and (found := visit(nxt)):
                return found
        state[node] = "done"
        stack.pop()
        return []

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return []


@pytest.mark.parametrize(
    ("graph", "expected"),
    [
        ({"a": {"b": "x:1"}, "b": {"c": "y:2"}}, []),
        ({"a": {"b": "x:1"}, "b": {"a": "y:2"}}, ["a -> b (x:1)", "b -> a (y:2)"]),
    ],
)
def test_find_cycle_reports_the_cycle_with_its_imports(graph, expected):
    assert find_cycle(graph) == expected
