"""The layers hold: the import graph of ``handsdk`` (read with ``ast``, every import including
those inside functions; those under ``if TYPE_CHECKING:`` name types only and are left out) has
no cycle, and no module imports from a layer above its own (docs/architecture.md, "Layout").

Commands flow down, observations flow up: the hardware side (interfaces, control, drivers and
the hands' facts) runs on a robot PC without the simulation or torch; skills never know whether
their hand is a CAN bus or a MuJoCo model; nothing below the evaluation imports it.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "handsdk"

HARDWARE = ("interfaces", "control", "drivers", "hands")
ABOVE_HARDWARE = ("sim", "models", "training", "evaluation", "demonstrations", "skills", "replay", "data", "cli",
                  "demo", "controllers", "rig")
# The design tools beside the postures design them by simulating the pinch (and cache what they
# designed): the one part of skills/ that may use sim/. No skill imports them.
POSTURE_DESIGN = ("handsdk.skills.postures.design", "handsdk.skills.postures.cache")
# sim/tasks is above the skills (a task judges what a skill did); the rest of sim/ is a backend.
SIM_BACKEND_EXCEPT = ("handsdk.sim.tasks",)
EVALUATION_USERS = ("evaluation", "cli", "demo")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _resolve(name: str) -> str:
    """The module (or package) of ``handsdk`` that a dotted name lives in."""
    while name not in MODULES:
        name = name.rpartition(".")[0]
    return name


def _type_only(tree: ast.AST) -> set[int]:
    """The nodes under ``if TYPE_CHECKING:``."""
    return {id(n) for node in ast.walk(tree) if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test)
            for stmt in node.body for n in ast.walk(stmt)}


def imports_of(module: str) -> Iterator[str]:
    """The ``handsdk`` modules ``module`` imports (``from handsdk.x import y`` counts as ``handsdk.x.y``
    where that is a module, else as ``handsdk.x``)."""
    path = MODULES[module]
    tree = ast.parse(path.read_text())
    skip = _type_only(tree)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            yield from (_resolve(a.name) for a in node.names if a.name.split(".")[0] == "handsdk")
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(anchor + ([base] if base else []))
            if base.split(".")[0] != "handsdk":
                continue
            for alias in node.names:
                yield _resolve(f"{base}.{alias.name}") if f"{base}.{alias.name}" in MODULES else _resolve(base)


GRAPH = {m: sorted(set(imports_of(m)) - {m}) for m in MODULES}


def layer(module: str) -> str:
    """``handsdk.sim.world`` -> ``sim``; the top-level modules are their own layer (``demo``)."""
    return module.split(".")[1] if "." in module else module


def _violations(importers: tuple[str, ...], forbidden: tuple[str, ...],
                allowed: tuple[str, ...] = ()) -> list[str]:
    return [f"{m} imports {t}" for m, targets in GRAPH.items() for t in targets
            if layer(m) in importers and layer(t) in forbidden and not m.startswith(allowed)]


def test_the_graph_is_read_from_the_source() -> None:
    assert "handsdk.skills.grasp" in GRAPH["handsdk.skills"]
    assert "handsdk.sim.tasks.pinch" in GRAPH["handsdk.sim.tasks.episode"]
    assert "handsdk.hands.allegro_model" in GRAPH["handsdk.drivers.allegro_can.gravity"]
    # under TYPE_CHECKING: a type, not an import
    assert "handsdk.skills.learned" not in GRAPH["handsdk.skills"]


def test_there_is_no_import_cycle() -> None:
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in GRAPH[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = [stack.pop()]
            while component[-1] != v:
                component.append(stack.pop())
            if len(component) > 1:
                cycles.append(sorted(component))

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10 * len(GRAPH)))
    for module in GRAPH:
        if module not in index:
            visit(module)
    assert cycles == []


def test_the_hardware_side_imports_nothing_above_it() -> None:
    assert _violations(HARDWARE, ABOVE_HARDWARE) == []


def test_skills_never_import_the_simulation_or_what_uses_them() -> None:
    assert _violations(("skills",), ("sim",), allowed=POSTURE_DESIGN) == []
    assert _violations(("skills",), ("evaluation", "demonstrations", "training", "cli", "demo")) == []


def test_the_simulated_backends_import_no_skill_and_no_model() -> None:
    assert _violations(("sim",), ("skills", "models", "training", "evaluation", "demonstrations", "cli", "demo"),
                       allowed=SIM_BACKEND_EXCEPT) == []


def test_models_and_training_import_no_simulation_and_no_skill() -> None:
    assert _violations(("models", "training"), ("sim", "skills", "evaluation", "demonstrations", "cli")) == []
    assert _violations(("models",), ("training", "data")) == []


def test_nothing_below_the_evaluation_imports_it() -> None:
    offenders = [m for m, targets in GRAPH.items() for t in targets
                 if layer(t) == "evaluation" and layer(m) not in EVALUATION_USERS]
    assert offenders == []


@pytest.mark.parametrize("package", ["handsdk.drivers", "handsdk.interfaces", "handsdk.control", "handsdk.hands"])
def test_the_hardware_side_loads_without_torch(package: str) -> None:
    """Every module of the hardware side imports in a fresh interpreter without torch, the
    simulated world, the models or the skills."""
    modules = sorted(m for m in MODULES if m == package or m.startswith(package + "."))
    code = ("import importlib, sys\n"
            f"for m in {modules!r}: importlib.import_module(m)\n"
            "print(sorted(k for k in ('torch', 'handsdk.sim.world', 'handsdk.models', 'handsdk.skills') if k in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
