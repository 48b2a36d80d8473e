"""The package's imports obey the layers of docs/architecture.md (issue 24).

The import graph is read from the source (every ``import`` and ``from ... import``
of a gridform module, at module level or inside a function; those under ``if
TYPE_CHECKING:`` are never run and count only for private names). It must have:

* no import of another module's private name (``from .x import _y``);
* no cycle;
* no upward edge: a module imports only modules of its own layer or below, the
  layers being the table "Layers" at the top of docs/architecture.md;
* no function-level import of a gridform module without a comment on its line or
  the line above saying why (``import gridform`` imports every module anyway, so
  such an import saves no start-up time; it was there to hide a cycle).
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = SRC / "gridform"


@dataclass(frozen=True)
class Edge:
    source: str  # the importing module
    target: str  # the imported module (a package means its __init__)
    names: tuple[str, ...]  # the names taken from it ('' for ``import x``)
    line: int
    typing_only: bool  # under ``if TYPE_CHECKING:``
    in_function: bool
    reason: bool  # a comment on the import's line or the line above


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(p): p for p in [*PACKAGE.rglob("*.py"), SRC / "_gridform_entry.py"]}


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _typing_nodes(tree: ast.AST) -> set[int]:
    ids: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and ast.unparse(node.test).endswith("TYPE_CHECKING"):
            ids.update(id(sub) for stmt in node.body for sub in ast.walk(stmt))
    return ids


def _function_nodes(tree: ast.AST) -> set[int]:
    ids: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            ids.update(id(sub) for stmt in node.body for sub in ast.walk(stmt))
    return ids


def _commented(lines: list[str], lineno: int) -> bool:
    here, above = lines[lineno - 1], lines[lineno - 2].strip() if lineno > 1 else ""
    return "#" in here or above.startswith("#")


def module_edges(module: str, path: Path) -> list[Edge]:
    """Every import of a gridform module in ``path``."""
    text = path.read_text()
    tree, lines = ast.parse(text), text.splitlines()
    typing, functions = _typing_nodes(tree), _function_nodes(tree)
    edges: list[Edge] = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            base = _resolve(module, path, node)
            # a module taken by name (``from . import _style``) keeps its name: a private
            # module imported that way is a private name too
            pairs = [
                (f"{base}.{a.name}", (a.name,))
                if f"{base}.{a.name}" in MODULES
                else (base, (a.name,))
                for a in node.names
            ]
        elif isinstance(node, ast.Import):
            pairs = [(a.name, ("",)) for a in node.names]
        else:
            continue
        for target, names in pairs:
            if target.split(".")[0] != "gridform":
                continue
            flags = (id(node) in typing, id(node) in functions, _commented(lines, node.lineno))
            edges.append(Edge(module, target, names, node.lineno, *flags))
    return edges


EDGES = [e for m, p in sorted(MODULES.items()) for e in module_edges(m, p)]


def _layers() -> dict[str, int]:
    """Module prefix -> layer number, from the table under "## Layers"."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    layers: dict[str, int] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) >= 3 and cells[0].isdigit():
            for name in re.findall(r"`([^`]+)`", cells[2]):
                layers["gridform" if name == "gridform" else f"gridform.{name.strip('/')}"] = int(
                    cells[0]
                )
    return layers


LAYERS = _layers()


def layer_of(module: str) -> int:
    """The layer of ``module``: its longest listed prefix (a package lists its modules)."""
    if module == "_gridform_entry":
        return max(LAYERS.values())
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        prefix = ".".join(parts[:k])
        if prefix in LAYERS and (k > 1 or module == "gridform"):
            return LAYERS[prefix]
    raise AssertionError(f"{module} is in no layer of docs/architecture.md")


def test_the_edges_are_found():
    """The reader sees the imports it must see (a reader that saw none would pass)."""
    found = {(e.source, e.target) for e in EDGES}
    assert ("gridform.transition", "gridform.assignment") in found
    assert ("gridform.viz.step", "gridform.viz._draw") in found
    assert len(EDGES) > 300


@pytest.mark.parametrize("module", sorted(MODULES))
def test_every_module_has_a_layer(module):
    layer_of(module)


def test_no_private_name_of_another_module():
    bad = [
        f"{e.source}:{e.line} imports {e.target}.{name}"
        for e in EDGES
        for name in e.names
        if name.startswith("_") and not name.startswith("__") and e.target != e.source
    ]
    assert bad == []


def test_a_private_module_taken_by_name_is_a_private_name(tmp_path):
    """``from . import _x`` is found (the reader does not take it for a plain import)."""
    (tmp_path / "m.py").write_text("from . import _draw\nfrom ._draw import agent_colors\n")
    found = {(e.target, e.names) for e in module_edges("gridform.viz.m", tmp_path / "m.py")}
    assert ("gridform.viz._draw", ("_draw",)) in found
    assert ("gridform.viz._draw", ("agent_colors",)) in found


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` (a list of modules, first == last), or None."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph.get(v, ())):
            if state.get(w) == 1:
                return [*stack[stack.index(w) :], w]
            if w not in state and (found := visit(w)):
                return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def _packages_run(source: str, target: str) -> list[str]:
    """The sub-packages whose ``__init__`` an import of ``target`` runs first (Python
    runs ``gridform/io/__init__.py`` for ``gridform.io.x``), except those ``source``
    is inside (being imported already) and the top package (it always runs first)."""
    parts = target.split(".")
    outer = [".".join(parts[:k]) for k in range(2, len(parts))]
    return [p for p in outer if p in MODULES and p != source and not source.startswith(p + ".")]


def run_graph() -> dict[str, set[str]]:
    """What importing each module runs: its imports, and the packages they are in."""
    graph: dict[str, set[str]] = {}
    for e in EDGES:
        if not e.typing_only and e.target != e.source:
            for t in [e.target, *_packages_run(e.source, e.target)]:
                graph.setdefault(e.source, set()).add(t)
    return graph


def test_no_import_cycle():
    assert _cycle(run_graph()) is None


def test_the_cycle_finder_finds_one():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b", "c"}, "b": {"c"}}) is None


def test_no_upward_import():
    bad = [
        f"{e.source} (layer {layer_of(e.source)}):{e.line} imports "
        f"{e.target} (layer {layer_of(e.target)})"
        for e in EDGES
        if not e.typing_only and layer_of(e.target) > layer_of(e.source)
    ]
    assert bad == []


def test_function_level_imports_say_why():
    bad = [
        f"{e.source}:{e.line} imports {e.target} inside a function, with no reason"
        for e in EDGES
        if e.in_function and not e.typing_only and not e.reason
    ]
    assert bad == []
