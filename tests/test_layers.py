"""The rule of the layers: imports inside grammar_evo run one way, from higher layers to lower.

Every module under grammar_evo/ is parsed (not imported), and every import it makes, at module
level or inside a function, counts; imports under ``if TYPE_CHECKING:`` are for type checkers
only and do not. The checks are:

- the library never imports the application (``analysis``, ``problems``); only ``cli`` may;
- no import cycle between modules;
- each module imports only modules of its own layer or of lower layers (``LAYERS``);
- ``import grammar_evo`` loads no plotting, progress-bar, dataframe or optimiser library and
  sets no environment variable.
"""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "grammar_evo"
APPLICATION = ("analysis", "problems")

# Lowest first. A module's layer is its top-level module or subpackage under grammar_evo.
# The order is the pipeline: a mesh is edited by the grammar, combined by the algebra into a
# design space, embedded by geometry and analysed by mechanics inside the evaluators; a config
# names all of these and the search runs them. The package root re-exports the public API of
# every library layer, so it sits above them, below the command line.
LAYERS = (
    ("errors", "runtime"),
    ("linalg",),
    ("mesh",),
    ("grammar",),
    ("algebra",),
    ("design",),
    ("geometry",),
    ("mechanics",),
    ("evaluators",),
    # checks: TOML table checks shared by config and spec; memory: a config's run checked
    # against the machine's memory; spec: the [problem] schema
    # and the builder of a problem defined by data
    ("config", "checks", "memory", "spec"),
    ("search",),
    ("demo",),
    ("",),  # grammar_evo/__init__.py: the public API
    ("cli",),
)
RANK = {name: rank for rank, names in enumerate(LAYERS) for name in names}


def module_name(path: Path) -> str:
    """The dotted name of the module at ``path`` (a package's ``__init__`` names the package)."""
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def library_modules() -> dict[str, Path]:
    return {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imported_names(tree: ast.Module, module: str, is_package: bool) -> list[tuple[str, int]]:
    """Every ``(dotted name, line)`` the module imports, relative imports resolved.

    ``from a.b import c`` yields ``a.b.c``: it names the module ``a.b.c`` when there is one, and
    a name defined in ``a.b`` otherwise (``resolve`` decides which).
    """
    found: list[tuple[str, int]] = []
    package = module if is_package else module.rpartition(".")[0]

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.extend((alias.name, node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*anchor, base] if base else anchor)
            found.extend((f"{base}.{alias.name}", node.lineno) for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def resolve(name: str, modules: dict[str, Path]) -> str:
    """The longest prefix of ``name`` that is a module (or package) of the library."""
    parts = name.split(".")
    while parts and ".".join(parts) not in modules:
        parts.pop()
    return ".".join(parts)


def import_graph() -> tuple[dict[str, dict[str, int]], dict[str, list[tuple[str, int]]]]:
    """Library-internal edges ``{module: {imported module: line}}`` and all raw imports."""
    modules = library_modules()
    edges: dict[str, dict[str, int]] = {}
    raw: dict[str, list[tuple[str, int]]] = {}
    for module, path in modules.items():
        tree = ast.parse(path.read_text(), filename=str(path))
        names = imported_names(tree, module, path.name == "__init__.py")
        raw[module] = names
        edges[module] = {}
        for name, line in names:
            if name.split(".")[0] != "grammar_evo":
                continue
            target = resolve(name, modules)
            if target != module:
                edges[module].setdefault(target, line)
    return edges, raw


def layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def find_cycle(edges: dict[str, dict[str, int]]) -> list[str] | None:
    """One import cycle ``[a, b, ..., a]``, or None when the graph is acyclic."""
    state: dict[str, int] = {}  # 1: on the current path, 2: finished
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return [*path[path.index(nxt) :], nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for start in sorted(edges):
        if start not in state and (cycle := visit(start)):
            return cycle
    return None


def test_the_graph_holds_every_module_and_their_imports():
    # the checks below pass on an empty graph: it must hold each file of the package and
    # imports known by reading the sources (deletion uses QuadMesh and the union-find)
    edges, raw = import_graph()
    assert len(edges) == len(list(PACKAGE.rglob("*.py")))
    assert {"grammar_evo.errors", "grammar_evo.mesh.quadmesh", "grammar_evo.mesh.unionfind"} <= set(
        edges["grammar_evo.grammar.deletion"]
    )
    names = {name for name, _ in raw["grammar_evo.grammar.deletion"]}
    assert "grammar_evo.mesh.quadmesh.QuadMesh" in names
    assert "grammar_evo.demo" in edges["grammar_evo.cli"]  # imported inside a function


@pytest.mark.slow
def test_every_module_has_a_layer():
    edges, _ = import_graph()
    assert {layer(module) for module in edges} <= set(RANK), "add the new layer to LAYERS"


def test_the_library_never_imports_the_application():
    _, raw = import_graph()
    upward = [
        f"{module} (line {line}) imports {name}"
        for module, names in raw.items()
        if module != "grammar_evo.cli" and not module.startswith("grammar_evo.cli.")
        for name, line in names
        if name.split(".")[0] in APPLICATION
    ]
    assert not upward, "\n".join(upward)


@pytest.mark.slow
def test_no_import_cycle():
    edges, _ = import_graph()
    cycle = find_cycle(edges)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_imports_run_down_the_layers():
    edges, _ = import_graph()
    upward = [
        f"{module} (layer {layer(module) or 'api'!r}, line {line}) imports {target} "
        f"(layer {layer(target) or 'api'!r})"
        for module, targets in edges.items()
        for target, line in targets.items()
        if RANK[layer(target)] > RANK[layer(module)]
    ]
    assert not upward, "\n".join(upward)


def test_the_checks_see_function_level_imports_and_skip_type_checking():
    source = (
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n"
        "    from grammar_evo.search import runner\n"
        "def f():\n"
        "    from ..evaluators import core\n"
        "    import analysis.figures\n"
    )
    names = imported_names(ast.parse(source), "grammar_evo.mesh.io", is_package=False)
    assert [name for name, _ in names] == [
        "typing.TYPE_CHECKING",
        "grammar_evo.evaluators.core",
        "analysis.figures",
    ]
    edges = {"a": {"b": 1}, "b": {"c": 1}, "c": {"a": 1}, "d": {"a": 1}}
    assert find_cycle(edges) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b": 1}, "b": {}}) is None


# Heavy libraries the core (meshes, the grammar, the algebra) does not need: plotting, progress
# bars, dataframes, the optimiser, and the application. The search and the evaluators are
# loaded on first use of their names.
NOT_LOADED = ("matplotlib", "tqdm", "pandas", "pymoo", "analysis", "problems")


@pytest.mark.slow
@pytest.mark.parametrize("statement", ["import grammar_evo", "import grammar_evo.mesh"])
def test_importing_the_library_loads_no_heavy_dependency(statement):
    code = (
        f"import json, sys; {statement}; "
        f"print(json.dumps(sorted({{m.split('.')[0] for m in sys.modules}})))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    loaded = set(json.loads(out))
    assert not loaded & set(NOT_LOADED), f"{statement} loads {sorted(loaded & set(NOT_LOADED))}"


@pytest.mark.slow
def test_importing_the_library_leaves_the_environment_alone():
    # thread limits and allocator settings are the application's to choose (cli, workers)
    code = (
        "import json, os; before = dict(os.environ); import grammar_evo; "
        "print(json.dumps({k: v for k, v in os.environ.items() if before.get(k) != v}))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert json.loads(out) == {}
