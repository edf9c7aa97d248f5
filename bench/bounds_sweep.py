"""Every unit-carrying value of the shipped configs, set far outside any physical range:
does its reader refuse it, naming the key?

For each leaf of each shipped config (tests, stage files, bearings, campaigns, the survey
geometry, the modal table, the calibration parameters) written as a number with a unit (or a plain number), the value is replaced by
1e30 (and, with --tiny, 1e-30) of the same unit in a copy of the config folder, and the file's reader is run in process. A
mutant is *kept* when the reader raises an `InputError` whose key path ends in the
mutated key; *slipped* when the reader accepts it. Prints one line per slipped key.

    python bench/bounds_sweep.py [--tiny]     # --tiny also tries 1e-30 of the unit
"""
from __future__ import annotations

import re
import shutil
import sys
import tempfile
from pathlib import Path

import yaml

from hammerlab import units
from hammerlab.configio import shipped
from hammerlab.errors import InputError


VECTOR = re.compile(r"\s*\[([^\[\]]*)\]\s*(\S.*?)\s*")


def leaves(obj, path=()):
    """(key tuple, value, entries, unit) of every number-with-unit text and every plain
    number (unit "") under ``obj``."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from leaves(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from leaves(v, path + (i,))
    elif isinstance(obj, (int, float)) and not isinstance(obj, bool):
        yield path, obj, 1, ""
    elif isinstance(obj, str):
        m = units.NUMBER_UNIT.fullmatch(obj)
        if m and m.group("unit"):
            yield path, obj, 1, m.group("unit")
        v = VECTOR.fullmatch(obj)
        if v:
            yield path, obj, len(v.group(1).split(",")), v.group(2)


def assign(obj, path, value):
    for p in path[:-1]:
        obj = obj[p]
    obj[path[-1]] = value


def value_of(number: str, n: int, unit: str):
    """``number`` as a value of ``n`` entries in ``unit`` (a plain number for unit "")."""
    if not unit:
        return float(number)
    return f"{number} {unit}" if n == 1 else f"[{', '.join([number] * n)}] {unit}"


def dotted(path) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def reader(rel: str, root: Path):
    from hammerlab.bearing.config import load_bearing
    from hammerlab.campaigns.spec import load_campaign
    from hammerlab.structure.config import load_stage
    from hammerlab.virtual_test.config import load_test
    from hammerlab.survey.geometry import load_geometry
    p = root / rel
    if rel.startswith("bearings/"):
        return lambda: load_bearing(p)
    if rel.startswith("campaigns/"):
        return lambda: load_campaign(p)
    if rel.startswith("tests/survey"):
        from hammerlab.survey.config import load_survey
        return lambda: load_survey(p)
    if rel == "tests/common.yaml":                     # read through a test that extends it
        return lambda: load_test(root / "tests" / "test3.yaml")
    if rel.startswith("tests/"):
        return lambda: load_test(p)
    if rel.startswith("stage"):
        return lambda: load_stage(p)
    if rel.startswith("calibration"):
        from hammerlab.calibration.parameters import check_bounds, load_parameters
        from hammerlab.configio import load_tree
        stage = root / {"calibration.servo.yaml": "stage.servo.yaml",
                        "calibration.revised.yaml": "stage.revised.yaml"}.get(rel, "stage.yaml")

        def calibration():                # what `hammerlab calibrate` reads before a fit
            data = load_tree(stage, "stage")
            check_bounds(load_parameters(p, data), stage, data)
        return calibration
    if rel == "modal_table.yaml":
        from hammerlab.comparison.table import load_table
        return lambda: load_table(p)
    if rel.startswith("geometry"):
        return lambda: load_geometry(p, load_stage(root / "stage.yaml"))
    return None


def main(argv):
    factors = ["1e30"] + (["1e-30"] if "--tiny" in argv else [])
    src = shipped("stage", "stage").parent
    tmp = Path(tempfile.mkdtemp(prefix="bounds-sweep-"))
    root = tmp / "configs"
    shutil.copytree(src, root)
    slipped, kept, total = [], 0, 0
    for f in sorted(root.rglob("*.yaml")):
        rel = str(f.relative_to(root))
        run = reader(rel, root)
        if run is None:
            continue
        text = f.read_text()
        data = yaml.safe_load(text)
        for path, value, n, unit in leaves(data):
            for fac in factors:
                total += 1
                mutant = value_of(fac, n, unit)
                d2 = yaml.safe_load(text)
                assign(d2, path, mutant)
                f.write_text(yaml.safe_dump(d2, sort_keys=False))
                try:
                    run()
                    slipped.append((rel, dotted(path), mutant, "accepted"))
                except InputError as exc:
                    kept += 1
                    named = path[:-1] if isinstance(path[-1], int) else path
                    if not (exc.key or "").endswith(dotted(named[-1:])):
                        slipped.append((rel, dotted(path), mutant, f"named {exc.key!r}: {exc}"))
                except Exception as exc:     # a traceback
                    slipped.append((rel, dotted(path), mutant, f"{type(exc).__name__}: {exc}"))
                finally:
                    f.write_text(text)
    shutil.rmtree(tmp)
    for s in slipped:
        print(" | ".join(map(str, s))[:400])
    print(f"{total} mutants, {total - len(slipped)} refused naming their key, "
          f"{len(slipped)} not")
    return 1 if slipped else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
