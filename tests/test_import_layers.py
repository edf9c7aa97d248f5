"""The package's import structure: no cycle between modules or between subpackages, and no
import from a lower layer to a higher one.

Every module of ``hammerlab`` is read with `ast` (nothing is imported, so no import-time
side effect counts): every ``import`` and ``from ... import`` of a ``hammerlab`` module, at
module level, inside functions or under ``if TYPE_CHECKING``, is an edge. Importing
``a.b.c`` also runs the packages ``a.b`` and ``a`` that the importer is not itself inside:
edges to them too. ``from package import name`` goes to the submodule ``name`` if there is
one, or to the submodule a package's lazy attribute table (``_WHERE``, PEP 562) names for
it. Imports with computed names (the command registry of `hammerlab.cli`) are not seen;
they stay inside their layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import hammerlab

ROOT = Path(hammerlab.__file__).parent

#: the layers, bottom first; a module may import from its own layer or a lower one only.
#: A name is a module or a subpackage (with everything under it).
LAYERS = (
    # no physics: errors, units and quantities, read-only arrays, atomic writes, thread
    # and memory settings, table-row declarations, config reading and key paths
    ("foundation", ("hammerlab", "hammerlab.errors", "hammerlab.units", "hammerlab.arrays",
                    "hammerlab.atomic", "hammerlab.threads", "hammerlab.memory",
                    "hammerlab.columns", "hammerlab.limits", "hammerlab.configio",
                    "hammerlab.keypath", "hammerlab.outputs")),
    # formulas every model shares: the pole-residue engine, the shape indicators
    ("formulas", ("hammerlab.poleres", "hammerlab.modal_metrics")),
    # the physics and the signal processing, each stage on its own
    ("models", ("hammerlab.bearing", "hammerlab.structure", "hammerlab.excitation",
                "hammerlab.sensors", "hammerlab.frf", "hammerlab.identification",
                "hammerlab.comparison")),
    # what composes the stages: a virtual test, a survey, a calibration against the table,
    # a measured FRF set read and identified like a virtual test
    ("pipeline", ("hammerlab.virtual_test", "hammerlab.survey", "hammerlab.calibration",
                  "hammerlab.measured")),
    # files, figures and pages from the results (reads results, writes them out)
    ("output", ("hammerlab.export",)),
    # the applications: batch campaigns (run tests, write files) and the commands
    ("application", ("hammerlab.campaigns", "hammerlab.cli")),
    ("entry", ("hammerlab.entry", "hammerlab.__main__")),
)


def _modules() -> dict:
    """``{dotted name: (path, is package)}`` of every module of the package."""
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        out[".".join(parts)] = (path, is_pkg)
    return out


def _lazy_table(tree) -> dict:
    """A package's ``_WHERE = {name: submodule}`` table of lazily imported names, if any."""
    for node in tree.body:
        if (isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "_WHERE"
                                                 for t in node.targets)
                and isinstance(node.value, ast.Dict)):
            return {k.value: v.value for k, v in zip(node.value.keys, node.value.values)
                    if isinstance(k, ast.Constant) and isinstance(v, ast.Constant)}
    return {}


def _ancestors(name: str) -> list:
    parts = name.split(".")
    return [".".join(parts[:i]) for i in range(1, len(parts))]


def import_graph() -> dict:
    """``{module: set of hammerlab modules it imports}`` (module doc)."""
    mods = _modules()
    trees = {name: ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
             for name, (path, _) in mods.items()}
    lazy = {name: _lazy_table(trees[name]) for name, (_, is_pkg) in mods.items() if is_pkg}

    def known(target: str) -> str:
        while target not in mods and "." in target:
            target = target.rpartition(".")[0]
        return target

    graph = {}
    for name, (_, is_pkg) in mods.items():
        package = name if is_pkg else name.rpartition(".")[0]
        targets = set()
        for node in ast.walk(trees[name]):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names if a.name.split(".")[0] == "hammerlab")
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")[:len(package.split(".")) - node.level + 1]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                if module.split(".")[0] != "hammerlab":
                    continue
                for alias in node.names:
                    sub = f"{module}.{alias.name}"
                    if sub in mods:
                        targets.add(sub)
                    elif alias.name in lazy.get(module, {}):
                        targets.add(f"{module}.{lazy[module][alias.name]}")
                    else:
                        targets.add(module)
        own = set(_ancestors(name))
        edges = set()
        for t in targets:
            t = known(t)
            edges.update(a for a in _ancestors(t) + [t] if a not in own and a != name)
        graph[name] = edges
    return graph


def _cycles(graph: dict) -> list:
    """The strongly connected components of more than one node (Tarjan), sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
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
    return sorted(out)


def layer_of(module: str):
    """Index in `LAYERS` of the module's layer (the longest name that holds it), or None."""
    best, depth = None, -1
    for i, (_, names) in enumerate(LAYERS):
        for n in names:
            inside = module == n or (n != "hammerlab" and module.startswith(n + "."))
            if inside and n.count(".") > depth:
                best, depth = i, n.count(".")
    return best


def _packages(graph: dict) -> dict:
    """The graph between the package's first-level subpackages and modules."""
    def top(m):
        return ".".join(m.split(".")[:2])
    out: dict = {}
    for a, targets in graph.items():
        for b in targets:
            if top(a) != top(b):
                out.setdefault(top(a), set()).add(top(b))
    return out


@pytest.fixture(scope="module")
def graph():
    return import_graph()


def test_the_graph_sees_the_imports_it_must(graph):
    """The walk finds module-level, function-level, relative, package and lazy imports."""
    assert "hammerlab.structure.modal" in graph["hammerlab.virtual_test.chain"]    # module
    assert "hammerlab.comparison.matching" in graph["hammerlab.cli.modes"]         # function
    assert "hammerlab.identification.cholesky" in graph["hammerlab.identification.refine"]
    assert "hammerlab.identification.wideband" in graph["hammerlab.identification.doubt"]
    assert "hammerlab.entry" in graph["hammerlab.__main__"]
    # importing a submodule runs the packages above it
    assert "hammerlab.export.hdf5" in graph["hammerlab.export.uff"]
    # `from ..survey import run_survey` reaches the submodule of the lazy table
    assert "hammerlab.survey.runner" in graph["hammerlab.cli.survey"]
    # and a cycle is found when there is one
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_every_module_has_a_layer(graph):
    assert [m for m in graph if layer_of(m) is None] == []


def test_no_cycle_between_modules(graph):
    assert _cycles(graph) == []


def test_no_cycle_between_subpackages(graph):
    assert _cycles(_packages(graph)) == []


def test_no_import_from_a_lower_layer_to_a_higher_one(graph):
    up = sorted(f"{a} ({LAYERS[layer_of(a)][0]}) -> {b} ({LAYERS[layer_of(b)][0]})"
                for a, targets in graph.items() for b in targets
                if layer_of(b) > layer_of(a))
    assert up == []
