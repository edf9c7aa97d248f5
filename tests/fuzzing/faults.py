"""Fault cases: promises a config mutant cannot test (a full disk, a killed parent, a FIFO
with a writer behind it), each a function run in a fresh empty scratch folder.

Every module ``tests/fuzzing/faults_*.py`` exposes ``CASES``, a list of ``(name, case)``:
``case(scratch: Path) -> str | None`` returns None when the promise was kept, else one
line saying what broke. `discover` finds them; `run_case` runs one, turning an exception
of the case itself into a broken promise (a harness that cannot check has not seen the
promise kept).
"""

from __future__ import annotations

import importlib
import shutil
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

HERE = Path(__file__).resolve().parent
Case = Callable[[Path], "str | None"]


@dataclass(frozen=True)
class Outcome:
    """What one fault case gave: ``broken`` is None when its promise was kept."""

    module: str
    name: str
    broken: str | None
    elapsed_s: float

    @property
    def id(self) -> str:
        return f"{self.module}:{self.name}"

    @property
    def ok(self) -> bool:
        return self.broken is None


def discover(folder: Path = HERE) -> list[tuple[str, str, Case]]:
    """(module, case name, case) of every ``faults_*.py`` in ``folder``, in name order."""
    out = []
    for path in sorted(Path(folder).glob("faults_*.py")):
        mod = importlib.import_module(f"{__package__}.{path.stem}")
        cases = getattr(mod, "CASES", None)
        if not isinstance(cases, list):
            raise TypeError(f"{path.name} has no list CASES")
        for name, case in cases:
            out.append((path.stem, name, case))
    return out


def run_case(module: str, name: str, case: Case, scratch: Path) -> Outcome:
    """Run ``case`` in a new empty folder ``scratch`` (removed afterwards)."""
    scratch = Path(scratch)
    if scratch.exists():
        shutil.rmtree(scratch)
    scratch.mkdir(parents=True)
    t0 = time.perf_counter()
    try:
        broken = case(scratch)
    except Exception as exc:           # the case could not check: not a kept promise
        where = traceback.extract_tb(exc.__traceback__)[-1]
        broken = (f"the case raised {type(exc).__name__}: {str(exc)[:120]} "
                  f"({Path(where.filename).name}:{where.lineno})")
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    if broken is not None:
        broken = " ".join(str(broken).split())[:300]
    return Outcome(module, name, broken, time.perf_counter() - t0)


__all__ = ["Outcome", "discover", "run_case"]
