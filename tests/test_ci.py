"""CI is a newcomer: `.ci/run` runs the README's own commands in a new venv, and the
project's declared dependencies hold every third-party package the tests import."""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib import metadata
from pathlib import Path

from packaging.requirements import Requirement

ROOT = Path(__file__).resolve().parents[1]


def _readme_commands() -> list[str]:
    text = (ROOT / "README.md").read_text()
    head = text.split("## Commands")[0]            # the "On a fresh machine" part
    return re.findall(r"```\n(python3 -m pip install[^\n]*)\n```", head)


def test_ci_runs_the_readme_s_test_command_in_a_new_venv():
    cmds = _readme_commands()
    assert len(cmds) == 2, cmds                     # install-and-run, install-and-test
    test_cmd = next(c for c in cmds if "pytest" in c)
    ci = (ROOT / ".ci" / "run").read_text()
    lines = [ln.strip() for ln in ci.splitlines() if not ln.lstrip().startswith("#")]
    assert test_cmd in lines                        # word for word
    venv_at = next(i for i, ln in enumerate(lines) if "-m venv" in ln)
    activate_at = next(i for i, ln in enumerate(lines) if "bin/activate" in ln)
    assert venv_at < activate_at < lines.index(test_cmd)


def _requirement_names(reqs) -> set[str]:
    return {Requirement(r).name.lower().replace("_", "-") for r in reqs}


def _provided(declared_reqs) -> set[str]:
    """The distributions the requirements ``declared_reqs`` install: themselves, and what
    the installed ones require in turn (with the extras asked for), to any depth."""
    seen, todo = set(), [Requirement(r) for r in declared_reqs]
    while todo:
        req = todo.pop()
        name = req.name.lower().replace("_", "-")
        key = (name, frozenset(req.extras))
        if key in seen:
            continue
        seen.add(key)
        try:
            requires = metadata.requires(name) or []
        except metadata.PackageNotFoundError:
            continue
        for r in map(Requirement, requires):
            envs = [{"extra": e} for e in req.extras] or [{"extra": ""}]
            if r.marker is None or any(r.marker.evaluate(env) for env in envs):
                todo.append(r)
    return {name for name, _ in seen}


def _imports(skippable: bool) -> set[str]:
    """Top-level modules the tests import (``skippable``: those through
    `pytest.importorskip`, which skip, saying why, where the package is missing)."""
    out = set()
    for path in (ROOT / "tests").rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if skippable:
                if (isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "importorskip"
                        and node.args and isinstance(node.args[0], ast.Constant)):
                    out.add(node.args[0].value.split(".")[0])
            elif isinstance(node, ast.Import):
                out |= {a.name.split(".")[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                out.add(node.module.split(".")[0])
    local = {p.stem for d in ("tests", "bench") for p in (ROOT / d).rglob("*.py")}
    local |= {p.name for p in (ROOT / "tests").iterdir() if p.is_dir()} | {"hammerlab"}
    return {m for m in out - local if m not in sys.stdlib_module_names}


def test_the_test_extras_hold_every_package_the_tests_import():
    """Every package a test imports comes with ``pip install -e ".[test]"``; one a test
    only tries (`pytest.importorskip`, a peer too heavy for every machine) is at least
    declared in an extra."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    extras = project["optional-dependencies"]
    declared = _provided(project["dependencies"] + extras["test"])
    anywhere = declared | _requirement_names(r for v in extras.values() for r in v)
    assert _missing(_imports(False) - _imports(True), declared) == []
    assert _missing(_imports(True), anywhere) == []


def _missing(modules, declared) -> list[str]:
    """The modules no distribution of ``declared`` provides."""
    provides = metadata.packages_distributions()
    return [m for m in sorted(modules)
            if not {d.lower().replace("_", "-") for d in provides.get(m, [m])} & declared]
