"""Campaign files (configs/campaigns/*.yaml) -> a validated list of `Case`s.

A campaign names one or more *studies*; each study names base tests, settings applied to
all its cases (``set``) and a sweep over config values addressed by key path:

* ``grid``: the cartesian product of listed values (in the order written);
* ``random``: ``draws`` seeded draws from distributions (`distributions`), the same draws
  for every test and grid point of the study (common random numbers);
* ``repeats: N``: N cases per point with ``seed`` 1..N (new hammer and noise realisations).

A key path addresses the test config (``sensor.model``, ``acquisition.hits_per_run``,
``pose.x``, ``seed``) or, under ``stage.``, the stage YAML through the test's
``stage_overrides`` (``stage.bearings.coarse_vertical.stiffness``). Every case is validated
before anything runs: its `TestSpec` is built, a stage path must exist in the stage YAML,
and the overridden stage must load. A case's id is the first 12 hex digits of the SHA-256
of the canonical JSON of its test name and overrides (`case_id`), so a rerun finds it.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..configio import Section, deep_merge, load_yaml, resolve_named
from ..errors import InputError
from .distributions import parse_distribution

CAMPAIGNS_DIR = Path(__file__).resolve().parents[2] / "configs" / "campaigns"
STAGE_PREFIX = "stage."
ID_LENGTH = 12


@dataclass(frozen=True)
class Case:
    """One virtual test of a campaign."""

    case_id: str
    study: str
    test: str
    params: dict          # swept key path -> value as written in the campaign file / drawn
    overrides: dict       # nested mapping for `load_test(test, overrides)` (set + swept)

    def payload(self) -> dict:
        """What a worker needs (plain, picklable, small)."""
        return {"case_id": self.case_id, "test": self.test, "overrides": self.overrides}


@dataclass(frozen=True)
class Campaign:
    name: str
    description: str
    file: str
    cases: tuple
    swept: tuple                         # all swept key paths, in order of appearance
    table_path: str = ""
    studies: tuple = field(default=())   # study names


def case_id(test: str, overrides: dict) -> str:
    """Stable id: short SHA-256 of the canonical JSON of test name + overrides."""
    text = json.dumps({"test": test, "overrides": overrides}, sort_keys=True,
                      separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()[:ID_LENGTH]


def overrides_for(params: dict) -> dict:
    """Key paths -> the nested override mapping of `load_test` (stage paths under
    ``stage_overrides``)."""
    out: dict = {}
    for path, value in params.items():
        if path.startswith(STAGE_PREFIX):
            keys = ["stage_overrides", *path[len(STAGE_PREFIX):].split(".")]
        else:
            keys = path.split(".")
        node = out
        for k in keys[:-1]:
            node = node.setdefault(k, {})
        node[keys[-1]] = value
    return out


def resolve_campaign_path(name_or_path: str) -> Path:
    return resolve_named(name_or_path, CAMPAIGNS_DIR, "*.yaml", "campaign", "FILE")


def _check_path(sec: Section, key: str, path) -> str:
    if not isinstance(path, str) or not path or any(not p for p in path.split(".")):
        raise sec.error(key, "a key path is dotted names such as sensor.model", path)
    if path in ("stage", "stage_overrides") or path.startswith("stage_overrides."):
        raise sec.error(key, "address the stage YAML as stage.<key path>", path)
    return path


def _read_study(sec: Section, default_name: str, file: str):
    """-> (name, tests, fixed params, list of swept-param dicts, origin of each key path)."""
    name = sec.string("name", default_name)
    tests = sec.raw("tests")
    if isinstance(tests, str):
        tests = [tests]
    if not isinstance(tests, list) or not tests or not all(isinstance(t, str) for t in tests):
        raise sec.error("tests", "expected a list of test names (test1 ... test7) or files",
                        tests)
    origin: dict = {}
    fixed: dict = {}
    set_sec = sec.section("set", None)
    for k, v in set_sec.items():
        fixed[_check_path(set_sec, k, k)] = v
        origin[k] = set_sec.path + "." + k
    points = [{}]
    if sec.has("sweep"):
        sw = sec.section("sweep")
        if not sw.keys():
            raise sw.error(None, "empty sweep (give grid, random or repeats, or leave "
                                 "sweep out)", {})
        axes = []
        grid = sw.section("grid", None)
        g_items = grid.items()
        if sw.has("grid") and not g_items:
            raise grid.error(None, "empty grid", {})
        for k, v in g_items:
            _check_path(grid, k, k)
            if not isinstance(v, list) or not v:
                raise grid.error(k, "expected a non-empty list of values", v)
            axes.append([(k, x) for x in v])
            origin[k] = grid.path + "." + k
        if sw.has("repeats"):
            n = sw.number("repeats", integer=True, lo=1)
            if "seed" in origin:
                raise sw.error("repeats", "repeats sweeps seed, which is already set or swept",
                               n)
            axes.append([("seed", s) for s in range(1, n + 1)])
            origin["seed"] = sw.path + ".repeats"
        draws = []
        if sw.has("random"):
            rs = sw.section("random")
            n = rs.number("draws", integer=True, lo=1)
            seed = rs.number("seed", integer=True, lo=0)
            ps = rs.section("parameters")
            p_items = ps.items()
            if not p_items:
                raise ps.error(None, "no random parameters", {})
            dists = []
            for k, v in p_items:
                _check_path(ps, k, k)
                if k in origin:
                    raise ps.error(k, "key path also set or swept elsewhere in this study", v)
                dists.append((k, parse_distribution(v, file=file, key=f"{ps.path}.{k}")))
                origin[k] = ps.path + "." + k
            rng = np.random.default_rng(seed)
            columns = [(k, d.draw(rng, n)) for k, d in dists]
            draws = [[(k, col[i]) for k, col in columns] for i in range(n)]
            rs.finish()
        sw.finish()
        for k in fixed:
            if k in origin and origin[k] != set_sec.path + "." + k:
                raise sec.error("set", f"key path {k} is both set and swept", fixed[k])
        combos = [dict(c) for c in itertools.product(*axes)] if axes else [{}]
        points = [{**c, **dict(d)} for c in combos for d in (draws or [[]])]
    sec.finish()
    return name, tests, fixed, points, origin


def _attribute(exc: InputError, origin: dict, test: str, test_file: str, study_key: str,
               file: str, params: dict) -> InputError:
    """Re-issue a test/stage config error against the campaign file and key path."""
    key = exc.key or ""
    from_stage = exc.file is not None and exc.file != test_file
    for strict in (True, False):        # pose.x reaches the stage file as pose.x too
        for path, where in origin.items():
            is_stage = path.startswith(STAGE_PREFIX)
            if strict and is_stage != from_stage:
                continue
            target = path[len(STAGE_PREFIX):] if is_stage else path
            if key and (key == target or key.startswith(target + ".")
                        or target.startswith(key + ".")):
                return InputError(f"{exc.message} (test {test})", file=file, key=where,
                                  value=params.get(path, exc.value), has_value=True)
    return InputError(f"test {test}: {exc.one_line()}", file=file,
                      key=_join_key(study_key, "tests"))


def _join_key(prefix: str, key: str) -> str:
    return f"{prefix}.{key}" if prefix else key


def _stage_key_exists(stage_data: dict, path: str) -> bool:
    node = stage_data
    for k in path[len(STAGE_PREFIX):].split("."):
        if not isinstance(node, dict) or k not in node:
            return False
        node = node[k]
    return True


def load_campaign(name_or_path: str | Path, validate: bool = True) -> Campaign:
    """Read a campaign file and expand it into validated cases (nothing is run)."""
    from ..structure.config import load_stage
    from ..virtual_test.config import load_merged, load_test, resolve_test_path

    path = resolve_campaign_path(str(name_or_path))
    file = str(path)
    root = Section(load_yaml(path), file)
    name = root.string("name", path.stem)
    desc = root.string("description", "")
    if root.has("studies"):
        study_secs = root.sections("studies")
        if not study_secs:
            raise root.error("studies", "no studies", [])
    else:
        study_secs = [root]
    cases, swept, seen, studies = [], [], {}, []
    stage_cache: dict = {}
    table_path = ""
    for si, sec in enumerate(study_secs):
        study_key = sec.path or ""
        sname, tests, fixed, points, origin = _read_study(sec, name if sec is root else
                                                          f"study{si + 1}", file)
        studies.append(sname)
        for k in origin:
            if k not in fixed and k not in swept:
                swept.append(k)
        for test in tests:
            try:
                tpath = resolve_test_path(test)
                stage_data = load_yaml((tpath.parent / load_merged(tpath)["stage"]).resolve())
            except InputError as exc:
                raise InputError(exc.message, file=file, key=_join_key(study_key, "tests"),
                                 value=test) from None
            except KeyError:
                raise InputError("the test config names no stage file", file=file,
                                 key=_join_key(study_key, "tests"), value=test) from None
            for k in origin:
                if k.startswith(STAGE_PREFIX) and not _stage_key_exists(stage_data, k):
                    raise InputError(f"no such key in the stage config of test {test}",
                                     file=file, key=origin[k], value=k)
            for point in points:
                params = {**fixed, **point}
                ov = overrides_for(params)
                cid = case_id(test, ov)
                if cid in seen:
                    continue                # the same case from two studies: run once
                if validate:
                    try:
                        spec = load_test(test, ov)
                        if spec.stage_overrides or spec.pose_m:
                            skey = json.dumps([str(spec.stage_path), spec.stage_overrides,
                                               spec.pose_m, spec.motors], sort_keys=True)
                            if skey not in stage_cache:
                                stage_cache[skey] = True
                                load_stage(spec.stage_path, data=deep_merge(
                                    load_yaml(spec.stage_path), spec.stage_overrides),
                                    pose_override=spec.pose_m, motors_override=spec.motors)
                    except InputError as exc:
                        raise _attribute(exc, origin, test, str(tpath), study_key, file,
                                         params) from None
                    table_path = table_path or str(spec.table_path)
                seen[cid] = True
                cases.append(Case(cid, sname, test,
                                  {k: v for k, v in params.items() if k not in fixed}, ov))
    root.finish()
    if not cases:
        raise root.error(None, "the campaign has no cases")
    return Campaign(name, desc, file, tuple(cases), tuple(swept), table_path, tuple(studies))
