"""Campaign files (configs/campaigns/*.yaml) -> a validated list of `Case`s.

A campaign names one or more *studies*; each study names base tests, settings applied to
all its cases (``set``) and a sweep over config values addressed by key path:

* ``grid``: the cartesian product of listed values (in the order written);
* ``random``: ``draws`` seeded draws from distributions (`distributions`), the same draws
  for every test and grid point of the study (common random numbers);
* ``repeats: N``: N cases per point with ``seed`` 1..N (new hammer and noise realisations).

A key path (`hammerlab.keypath`, the dialect calibration uses too) addresses the test
config (``sensor.model``, ``acquisition.hits_per_run``, ``pose.x``, ``seed``) or, under
``stage.``, the stage YAML (``stage.bearings.coarse_vertical.stiffness``,
``stage.bodies[1].parts[0].density``). Every case is validated before anything runs: its
`TestSpec` is built and its stage must load, every error naming the campaign file and the
key that set the value. A case's id is the first 12 hex digits of the SHA-256 of the
canonical JSON of its test name and settings (`case_id`), so a rerun finds it.

``store: full | frf | summary`` (top level, default ``frf``) says what each case's HDF5
file keeps (`hammerlab.export.hdf5.layout.STORE_MODES`, docs/hdf5-layout.md): ``frf`` all
but the time records, ``summary`` the tables only (docs/campaigns.md gives the sizes).
It is no part of the case id: the same case stored differently is the same case.
"""

from __future__ import annotations

import hashlib
import itertools
import math
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import keypath
from ..configio import Section, load_yaml, resolve_config, shipped
from ..errors import InputError
from ..limits import MAX_CAMPAIGN_CASES, MAX_SEED, allow_large
from .distributions import parse_distribution

CAMPAIGNS_DIR = shipped("campaign")
STAGE_PREFIX = "stage."
ID_LENGTH = 12
#: what a campaign's case files keep unless its ``store:`` says otherwise
DEFAULT_STORE = "frf"


@dataclass(frozen=True)
class Case:
    """One virtual test of a campaign."""

    case_id: str
    study: str
    test: str
    params: dict          # swept key path -> value as written in the campaign file / drawn
    overrides: dict       # key path -> value for `load_test(test, overrides)` (set + swept)
    test_path: str = ""   # the test config file the name resolved to

    def payload(self) -> dict:
        """What a worker needs (plain, picklable, small)."""
        return {"case_id": self.case_id, "test": self.test_path or self.test,
                "overrides": self.overrides}


@dataclass(frozen=True)
class Campaign:
    name: str
    description: str
    file: str
    cases: tuple
    swept: tuple                         # all swept key paths, in order of appearance
    table_path: str = ""
    studies: tuple = field(default=())   # study names
    store: str = DEFAULT_STORE           # what each case file keeps (STORE_MODES)


def case_id(test: str, overrides: dict) -> str:
    """Stable id: short SHA-256 of the canonical JSON of test name + overrides."""
    text = json.dumps({"test": test, "overrides": overrides}, sort_keys=True,
                      separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def overrides_for(params: dict) -> dict:
    """The settings of `load_test` for a case: its key paths in a canonical (sorted) order,
    so the case id does not depend on the order the campaign file lists them in."""
    return {k: params[k] for k in sorted(params)}


def resolve_campaign_path(name_or_path: str) -> Path:
    return resolve_config(name_or_path, "campaign", key="FILE")


def _check_path(sec: Section, key: str, path) -> str:
    try:
        keypath.parse(path)
    except ValueError:
        raise sec.error(key, "a key path is dotted names with [i] list indices, such as "
                             "sensor.model or stage.bodies[1].parts[0].density", path) from None
    if path in ("stage", "stage_overrides") or path.startswith("stage_overrides."):
        raise sec.error(key, "address the stage YAML as stage.<key path>", path)
    return path


def _read_study(sec: Section, default_name: str, file: str):
    """-> (name, tests, fixed params, list of swept-param dicts, origin of each key path)."""
    name = sec.name("name", default_name)
    tests = _tests(sec)
    origin: dict = {}
    fixed: dict = {}
    set_sec = sec.section("set", None)
    for k, v in set_sec.items():
        fixed[_check_path(set_sec, k, k)] = v
        origin[k] = set_sec.path + "." + k
    points = [{}]
    if sec.has("sweep"):
        points = _sweep(sec, sec.section("sweep"), set_sec.path, fixed, origin,
                        len(tests), file)
    sec.finish()
    return name, tests, fixed, points, origin


def _tests(sec: Section) -> list[str]:
    tests = sec.raw("tests")
    if isinstance(tests, str):
        tests = [tests]
    if not isinstance(tests, list) or not tests or not all(isinstance(t, str) for t in tests):
        raise sec.error("tests", "expected a list of test names (test1 ... test7) or files",
                        tests)
    return tests


def _sweep(sec: Section, sw: Section, set_path: str, fixed: dict, origin: dict,
           n_tests: int, file: str) -> list[dict]:
    """The points of a study's ``sweep`` (grid x repeats x random draws), each a
    {key path: value}; ``origin`` gets the campaign key that sweeps each key path."""
    if not sw.keys():
        raise sw.error(None, "empty sweep (give grid, random or repeats, or leave "
                             "sweep out)", {})
    axes = _grid_axes(sw, origin)
    if sw.has("repeats"):
        n = sw.number("repeats", integer=True, lo=1, hi=MAX_CAMPAIGN_CASES)
        if "seed" in origin:
            raise sw.error("repeats", "repeats sweeps seed, which is already set or swept", n)
        axes.append([("seed", s) for s in range(1, n + 1)])
        origin["seed"] = sw.path + ".repeats"
    draws = _random_draws(sw.section("random"), origin, file) if sw.has("random") else []
    sw.finish()
    for k in fixed:
        if k in origin and origin[k] != set_path + "." + k:
            raise sec.error("set", f"key path {k} is both set and swept", fixed[k])
    _check_cases(sw, math.prod(len(ax) for ax in axes) * max(1, len(draws)) * n_tests)
    combos = [dict(c) for c in itertools.product(*axes)] if axes else [{}]
    return [{**c, **dict(d)} for c in combos for d in (draws or [[]])]


def _check_cases(sw: Section, n_cases: int) -> None:
    if n_cases > MAX_CAMPAIGN_CASES and not allow_large():
        raise sw.error(None, f"{n_cases:.3g} cases in this study (limit "
                             f"{MAX_CAMPAIGN_CASES}; set HAMMERLAB_ALLOW_LARGE=1 if you "
                             f"mean it)", n_cases)


def _grid_axes(sw: Section, origin: dict) -> list[list[tuple]]:
    grid = sw.section("grid", None)
    g_items = grid.items()
    if sw.has("grid") and not g_items:
        raise grid.error(None, "empty grid", {})
    axes = []
    for k, v in g_items:
        _check_path(grid, k, k)
        if not isinstance(v, list) or not v:
            raise grid.error(k, "expected a non-empty list of values", v)
        axes.append([(k, x) for x in v])
        origin[k] = grid.path + "." + k
    return axes


def _random_draws(rs: Section, origin: dict, file: str) -> list[list[tuple]]:
    """``draws`` seeded draws of the ``parameters`` (`distributions`), each a list of
    (key path, value)."""
    n = rs.number("draws", integer=True, lo=1, hi=MAX_CAMPAIGN_CASES)
    seed = rs.number("seed", integer=True, lo=0, hi=MAX_SEED)
    ps = rs.section("parameters")
    p_items = ps.items()
    if not p_items:
        raise ps.error(None, "no random parameters", {})
    dists = []
    for k, v in p_items:
        _check_path(ps, k, k)
        if k in origin:
            raise ps.error(k, "key path also set or swept elsewhere in this study", v)
        dist = parse_distribution(v, file=file, key=f"{ps.path}.{k}")
        dists.append((k, dist))
        origin[k] = ps.path + "." + k + _blamed_parameter(v, dist)
    rng = np.random.default_rng(seed)
    columns = [(k, d.draw(rng, n)) for k, d in dists]
    rs.finish()
    return [[(k, col[i]) for k, col in columns] for i in range(n)]


def _blamed_parameter(v, dist) -> str:
    """The key under a random parameter that an implausible draw is blamed on: the draws
    take their unit from the location value (mean, low, median), but a normal whose spread
    outweighs its mean makes implausible draws by its std, and a uniform's by the end
    farther from zero."""
    if dist.kind == "choice":
        return ""
    if dist.kind == "normal" and dist.params["std"] > abs(dist.params["mean"]):
        return ".std"
    if dist.kind == "uniform" and abs(dist.params["high"]) > abs(dist.params["low"]):
        return ".high"          # draws beyond a bound come from the end farther from zero
    loc = next((x for x in ("mean", "low", "median") if isinstance(v, dict) and x in v), None)
    return f".{loc}" if loc else ""


def _attribute(exc: InputError, origin: dict, test: str, file: str,
               params: dict) -> InputError:
    """An error found while building a case, named where the bad value was written.

    Values the campaign set carry the campaign file as their origin (`configio.Tree`), so
    such an error already names ``file``; its key (a test or stage key path) is translated
    to the campaign's own key (``studies[0].sweep.grid.acquisition.resolution``). An error
    in a test or stage file itself keeps naming that file."""
    if exc.file != file:
        return InputError(f"{exc.message} (campaign case of test {test})", file=exc.file,
                          key=exc.key, value=exc.value, has_value=exc.has_value)
    key = exc.key or ""
    best = None
    for path, where in origin.items():
        target = path[len(STAGE_PREFIX):] if path.startswith(STAGE_PREFIX) else path
        for cand in (path, target):
            if key == cand or key.startswith(cand + ".") or key.startswith(cand + "[") \
                    or cand.startswith(key + "."):
                if best is None or len(cand) > len(best[0]):
                    best = (cand, path, where)
    if best is None:
        return InputError(f"{exc.message} (test {test})", file=file, key=exc.key,
                          value=exc.value, has_value=exc.has_value)
    _, path, where = best
    return InputError(f"{exc.message} (test {test})", file=file, key=where,
                      value=params.get(path, exc.value), has_value=True)


def chain_key(spec) -> str:
    """What fixes a case's chain (model, transfer functions, DAQ plan), so that cases that
    differ only in seed, hits, noise or processing share one build."""
    from ..configio import plain
    return json.dumps([str(spec.stage_path), plain(spec.stage_overrides),
                       [list(x) for x in spec.stage_settings], dict(spec.pose_m), spec.motors,
                       spec.excitation.dof_id, [r.dof_id for r in spec.responses],
                       repr(spec.hammer), repr(spec.sensor),
                       [spec.acquisition.bandwidth_hz, spec.acquisition.resolution_hz,
                        spec.acquisition.adc_bits]], sort_keys=True, default=str)


def _join_key(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def load_campaign(name_or_path: str | Path, validate: bool = True) -> Campaign:
    """Read a campaign file and expand it into validated cases (nothing is run)."""
    path = resolve_campaign_path(str(name_or_path))
    file = str(path)
    root = Section(load_yaml(path), file)
    name = root.name("name", path.stem)
    desc = root.string("description", "")
    from ..export.hdf5.layout import STORE_MODES
    store = root.string("store", DEFAULT_STORE, choices=STORE_MODES)
    if root.has("studies"):
        study_secs = root.sections("studies")
        if not study_secs:
            raise root.error("studies", "no studies", [])
    else:
        study_secs = [root]
    out = _Cases(path, validate)
    names: dict[str, str] = {}
    for si, sec in enumerate(study_secs):
        study = _read_study(sec, name if sec is root else f"study{si + 1}", file)
        if study[0] in names:               # cases and the report are grouped by study name
            raise sec.error("name", f"two studies of one name (the first is "
                                    f"{names[study[0]]})", study[0])
        names[study[0]] = sec.path
        out.add_study(sec.path or "", *study)
    root.finish()
    if not out.cases:
        raise root.error(None, "the campaign has no cases")
    return Campaign(name, desc, file, tuple(out.cases), tuple(out.swept), out.table_path,
                    tuple(out.studies), store)


class _Cases:
    """The cases of a campaign as its studies are added: each validated (its `TestSpec`
    built and, once per distinct chain, its chain), a case two studies share kept once."""

    def __init__(self, path: Path, validate: bool):
        self.path, self.file, self.validate = path, str(path), validate
        self.cases: list[Case] = []
        self.swept: list[str] = []
        self.studies: list[str] = []
        self.seen: set[str] = set()
        self.chains: set[str] = set()
        self.table_path = ""

    def add_study(self, study_key: str, sname: str, tests: list, fixed: dict, points: list,
                  origin: dict) -> None:
        self.studies.append(sname)
        self.swept += [k for k in origin if k not in fixed and k not in self.swept]
        for test in tests:
            tpath = self._test_path(test, study_key)
            for point in points:
                params = {**fixed, **point}
                ov = overrides_for(params)
                cid = case_id(test, ov)
                if cid in self.seen:
                    continue                # the same case from two studies: run once
                if self.validate:
                    self._check(tpath, test, ov, params, origin, study_key)
                self.seen.add(cid)
                self.cases.append(Case(cid, sname, str(test),
                                       {k: v for k, v in params.items() if k not in fixed},
                                       ov, str(tpath)))

    def _test_path(self, test: str, study_key: str) -> Path:
        key = _join_key(study_key, "tests")
        try:
            return resolve_config(test, "test", base_dir=self.path.parent, file=self.file,
                                  key=key)
        except InputError as exc:
            raise InputError(exc.message, file=self.file, key=key, value=test) from None

    def _check(self, tpath: Path, test: str, ov: dict, params: dict, origin: dict,
               study_key: str) -> None:
        """Build the case's spec and (once per distinct chain) its chain, short of
        simulating; an error names the campaign key that set the bad value."""
        from ..virtual_test.chain import build_chain
        from ..virtual_test.config import load_test
        try:
            spec = load_test(tpath, ov, origin=self.file)
            key = chain_key(spec)
            if key not in self.chains:
                self.chains.add(key)
                build_chain(spec)
        except InputError as exc:
            raise _attribute(exc, origin, test, self.file, params) from None
        except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            raise InputError(f"the case cannot be built: {exc} (test {test})",
                             file=self.file, key=_join_key(study_key, "sweep"),
                             value=params, has_value=True) from None
        self.table_path = self.table_path or str(spec.table_path)
