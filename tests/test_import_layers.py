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
    # no physics: errors, units and quantities, read-only arrays, atomic writes,
    # table-row declarations, config reading and key paths
    ("foundation", ("hammerlab", "hammerlab.errors", "hammerlab.units", "hammerlab.arrays",
                    "hammerlab.atomic", "hammerlab.columns", "hammerlab.limits", "hammerlab.configio",
                    "hammerlab.keypath", "hammerlab.outputs", "hammerlab.lifeline")),
    # formulas every model shares: the pole-residue engine, the shape indicators
    ("formulas", ("hammerlab.poleres", "hammerlab.modal_metrics")),
    # the physics and the signal processing, each stage on its own
    ("models", ("hammerlab.bearing", "hammerlab.structure", "hammerlab.excitation",
                "hammerlab.sensors", "hammerlab.frf", "hammerlab.identification",
                "hammerlab.comparison")),
    # what composes the stages: a virtual test, a survey, a calibration against the table,
    # a measured FRF set read and identified like a virtual test
    # and the correlation of two modal data sets (a measured one, a model, a test)
    ("pipeline", ("hammerlab.virtual_test", "hammerlab.survey", "hammerlab.calibration",
                  "hammerlab.measured", "hammerlab.correlation")),
    # files, figures and pages from the results (reads results, writes them out)
    # (the correlation's file readers and writers: they read results and write pages)
    ("output", ("hammerlab.export", "hammerlab.correlation.load",
                "hammerlab.correlation.files")),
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
    assert "hammerlab.poleres" in graph["hammerlab.identification.refine"]           # relative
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


# ------------------------------------------------------------------ public APIs only
THIRD_PARTY = ("numpy", "h5py", "matplotlib", "atexit", "scipy", "pandas")


def _private(name: str) -> bool:
    return any(p.startswith("_") and not (p.startswith("__") and p.endswith("__"))
               for p in name.split("."))


def private_uses(source: str) -> list[str]:
    """The private names of `THIRD_PARTY` libraries ``source`` reaches: ``from
    numpy._x import y``, ``import h5py._hl``, ``np._set_x(...)`` (through the module's
    alias), ``from matplotlib import _docstring``."""
    tree = ast.parse(source)
    aliases, found = {}, []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] in THIRD_PARTY:
                    if _private(a.name):
                        found.append(a.name)
                    aliases[a.asname or a.name.split(".")[0]] = a.name if a.asname else \
                        a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] in THIRD_PARTY:
                for a in node.names:
                    full = f"{node.module}.{a.name}"
                    if _private(full):
                        found.append(full)
                    elif a.asname or a.name:
                        aliases[a.asname or a.name] = full
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and _private(node.attr):
            chain, base = [node.attr], node.value
            while isinstance(base, ast.Attribute):
                chain.append(base.attr)
                base = base.value
            if isinstance(base, ast.Name) and base.id in aliases:
                found.append(".".join([aliases[base.id], *reversed(chain)]))
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
              and node.func.id in ("getattr", "setattr", "hasattr") and len(node.args) >= 2
              and isinstance(node.args[1], ast.Constant) and isinstance(node.args[1].value, str)
              and _private(node.args[1].value)):
            base = node.args[0]
            while isinstance(base, ast.Attribute) or (
                    isinstance(base, ast.Call) and isinstance(base.func, ast.Name)
                    and base.func.id == "getattr" and base.args):
                base = base.value if isinstance(base, ast.Attribute) else base.args[0]
            if isinstance(base, ast.Name) and base.id in aliases:
                found.append(f"{aliases[base.id]}...{node.args[1].value}")
    return found


def test_the_private_api_check_sees_what_it_must():
    src = ("import numpy as np\nimport h5py\nfrom h5py._hl.filters import fill_dcpl\n"
           "import atexit\natexit._run_exitfuncs()\nnp.core._x = 1\n"
           "from matplotlib import _docstring\nnp.linalg.solve\n"
           "getattr(getattr(np, m, None), '_set_madvise_hugepage', None)\n")
    assert sorted(private_uses(src)) == sorted([
        "h5py._hl.filters.fill_dcpl", "atexit._run_exitfuncs", "numpy.core._x",
        "matplotlib._docstring", "numpy..._set_madvise_hugepage"])


def test_the_package_uses_no_private_api_of_its_libraries():
    bad = {str(p.relative_to(ROOT.parent)): private_uses(p.read_text())
           for p in ROOT.rglob("*.py")}
    assert {k: v for k, v in bad.items() if v} == {}
