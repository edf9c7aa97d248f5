"""The seeded mutant generator over every shipped config kind.

`generate(seed)` returns the full, deterministic set: for each shipped file
(configs/tests/*.yaml including common.yaml, configs/stage*.yaml, configs/campaigns/*.yaml,
configs/bearings/*.yaml, configs/calibration*.yaml) and each key the schema
(`schema.py`) knows, the value mutations of its class (NaN, inf, zero, negative, 1e-300,
1e300, absurd sizes, dropped / wrong-dimension / misspelt units, wrong types, bad names
and paths), the key mutations (unknown, missing, renamed), the file-level ones (duplicate
keys, aliases and alias bombs, deep nesting, a 4 MB string, binary garbage, truncation)
and benign controls that must still run (equivalent units, CRLF and comments, reordered
keys, YAML aliases, valid alternative values). `sample(mutants, n, seed)` draws a
stratified subset for CI.

Each mutant names the command that reads it (``hammerlab run PATH/test.yaml``,
``modes --config``, ``campaign FILE``, ``bearing FILE``, ``calibrate --params``), whether
that command must refuse it (exit 2) or run it (exit 0), and the file the error must name.
"""

from __future__ import annotations

import copy
import dataclasses
import random
import re
from pathlib import Path

from . import bounded, schema, yamltext
from .bounded import alias_bomb
from .mutant import ACCEPT, REJECT, SANDBOX, Mutant
from .oracle import CONFIGS

R, A = REJECT, ACCEPT
TESTS = [f"test{i}" for i in range(1, 8)]
KIND_FILES = {
    "test": ["tests/common.yaml"] + [f"tests/{t}.yaml" for t in TESTS],
    "stage": ["stage.yaml", "stage.revised.yaml", "stage.calibrated.yaml", "stage.film.yaml"],
    "campaign": ["campaigns/smoke.yaml", "campaigns/paper.yaml"],
    "bearing": ["bearings/air_foot.yaml", "bearings/coarse_horizontal.yaml",
                "bearings/coarse_vertical.yaml"],
    "calibration": ["calibration.yaml", "calibration.revised.yaml"],
}
CALIBRATION_STAGE = {"calibration.yaml": "stage.yaml",
                     "calibration.revised.yaml": "stage.revised.yaml"}
#: test keys the cheap-run flags (--runs 1 --hits 3) would override
HEAVY_TEST_KEYS = ("acquisition.runs", "acquisition.hits_per_run",
                   "acquisition.max_hits_per_run")
CHEAP_RUN = ("--runs", "1", "--hits", "3")
#: sections whose removal must be refused, per kind (other sections are not deleted)
REQUIRED_SECTIONS = {
    "test": {"hammer", "acquisition", "noise", "processing", "excitation", "responses"},
    "stage": {"bodies", "parts", "pose_axes", "points", "bearings", "pads", "ring"},
    "bearing": {"gas", "restrictor", "geometry", "chamber"},
    "campaign": {"studies", "parameters", "tests"},
    "calibration": {"parameters"},
}
#: sections of a test file (not common.yaml) whose removal leaves a valid test
TEST_FILE_OPTIONAL = {"sensor", "shows", "description", "name"}
#: per file, mutation kind and outcome at most this many mutants (seeded choice), so that
#: the big stage files do not drown the small ones and the full set stays near 1000 runs
CAP = {"tests/common.yaml": 7, "tests/test3.yaml": 5, "stage.yaml": 6, "stage.film.yaml": 4,
       "stage.revised.yaml": 2, "stage.calibrated.yaml": 2, "campaigns/smoke.yaml": 7,
       "campaigns/paper.yaml": 4, "calibration.yaml": 5, "calibration.revised.yaml": 3}
CAP_DEFAULT = {"test": 2, "bearing": 4}
BOGUS = "bogus_key"


# ----------------------------------------------------------------------- data helpers
def _get(data, path):
    for k in path:
        data = data[k]
    return data


def _set(data, path, value):
    _get(data, path[:-1])[path[-1]] = value


def _delete(data, path):
    del _get(data, path[:-1])[path[-1]]


def _rename(data, path, new):
    parent = _get(data, path[:-1])
    items = [(new if k == path[-1] else k, v) for k, v in parent.items()]
    parent.clear()
    parent.update(items)


def _leaves(data, path=()):
    """(path, value) of every scalar, and of every list of scalars, in ``data``."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(data, list) and data and all(isinstance(x, (dict, list)) for x in data):
        for i, v in enumerate(data):
            yield from _leaves(v, path + (i,))
    else:
        yield path, data


def _mappings(data, path=()):
    if isinstance(data, dict):
        yield path, data
        for k, v in data.items():
            yield from _mappings(v, path + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield from _mappings(v, path + (i,))


def _text_path(path) -> str:
    s = ""
    for k in path:
        s += f"[{k}]" if isinstance(k, int) else (f".{k}" if s else str(k))
    return s


def _leaf_key(path) -> str:
    for k in reversed(path):
        if isinstance(k, str):
            return k
    return ""


def _typo(key: str) -> str:
    return key[:-2] + key[-1] if len(key) > 3 else key + "x"


def deep_mapping(depth: int = 200, width: int = 4):
    """A mapping ``depth`` levels deep with ``width`` keys per level (small as text, long
    when echoed)."""
    node: dict = {f"leaf{i}": "x" * 8 for i in range(width)}
    for i in range(depth):
        node = {"level": node, **{f"k{j}": j for j in range(width - 1)}}
    return node


# ----------------------------------------------------------------------- sources
class Source:
    """A shipped config file and how the CLI is pointed at its sandbox copy."""

    def __init__(self, kind: str, rel: str):
        self.kind = kind
        self.rel = rel                       # relative to configs/
        self.file = f"configs/{rel}"         # relative to the sandbox
        self.text = (CONFIGS / rel).read_text(encoding="utf-8")
        self.data = yamltext.load(self.text)
        self.base = Path(rel).name
        self.stem = Path(rel).stem

    def test_data(self, name: str) -> dict:
        return yamltext.load((CONFIGS / "tests" / f"{name}.yaml").read_text(encoding="utf-8"))


class Generator:
    """Collects the mutants of one source file (ids unique within the file)."""

    def __init__(self, seed: int):
        self.seed = seed
        self.mutants: list[Mutant] = []
        self.raw: dict = {}
        self._ids: set = set()

    def rng_for(self, src: Source, *parts) -> random.Random:
        """A random stream of its own per file and key, so that a change to one key's rule
        does not reshuffle the mutants of the others."""
        return random.Random(":".join(map(str, (self.seed, src.rel, *parts))))

    # -- commands ------------------------------------------------------------------
    def command(self, src: Source, rng: random.Random, *, keypath: str = "", expect=R,
                category: str = "", test: str | None = None) -> tuple:
        """The hammerlab arguments that make the CLI read ``src`` (a cheap run where the
        mutant allows it: 1 run of 3 hits, no plots for most controls)."""
        if src.kind == "test":
            name = src.stem if src.stem != "common" else (test or rng.choice(TESTS))
            argv = ["run", f"{{configs}}/tests/{name}.yaml", "--out", "{out}"]
            if keypath not in HEAVY_TEST_KEYS:
                argv += CHEAP_RUN
            if expect == A and rng.random() < 0.75:
                argv.append("--no-plots")
            return tuple(argv)
        if src.kind == "stage":
            cfg = f"{{configs}}/{src.rel}"
            if src.rel == "stage.film.yaml" or expect == A or rng.random() < 0.65:
                return ("modes", "--config", cfg)
            return ("run", "{configs}/tests/test3.yaml", "--config", cfg, "--out", "{out}",
                    *CHEAP_RUN, "--no-plots")
        if src.kind == "campaign":
            argv = ["campaign", f"{{configs}}/{src.rel}", "--workers", "1"]
            if category != "bad_name":
                argv += ["--out", "{out}"]
            return tuple(argv)
        if src.kind == "bearing":
            if expect == R and category not in ("bad_name",) and rng.random() < 0.25:
                return ("modes", "--config", "{configs}/stage.film.yaml")
            argv = ["bearing", f"{{configs}}/{src.rel}"]
            if not keypath.startswith("analysis.gaps"):
                argv += ["--gap", "8um"]
            if category == "bad_name":
                argv += ["--out", "{out}"]
            return tuple(argv)
        if src.kind == "calibration":
            return ("calibrate", "--config", f"{{configs}}/{CALIBRATION_STAGE[src.rel]}",
                    "--params", f"{{configs}}/{src.rel}", "--table",
                    "{configs}/modal_table.yaml", "--tests-dir", "{configs}/tests", "--out",
                    "{out}/stage.calibrated.yaml", "--report-dir", "{out}/calibration",
                    "--starts", "1")
        raise ValueError(src.kind)

    # -- adding --------------------------------------------------------------------
    def add(self, src: Source, rng: random.Random, category: str, content, expect: str, *,
            keypath: str = "", keys=(), description: str, blame=None, setup=(), argv=None,
            test: str | None = None):
        if expect is None:
            return
        if expect == A and src.rel == "campaigns/paper.yaml":
            return                      # 160 full cases: controls run on smoke.yaml only
        if argv is None:
            argv = self.command(src, rng, keypath=keypath, expect=expect,
                                category=category, test=test)
        blame = tuple(blame) if blame else (src.base,)
        base_id = f"{src.kind}/{src.stem}/{category}/{keypath or '-'}"
        mid, n = base_id, 1
        while mid in self._ids:
            n += 1
            mid = f"{base_id}#{n}"
        self._ids.add(mid)
        self.raw[mid] = content          # written out only if the mutant survives the cap
        self.mutants.append(Mutant(mid, src.kind, category, src.file, b"", tuple(argv),
                                   expect, blame, tuple(k for k in keys if k), keypath,
                                   description, tuple(setup)))

    def finish(self, cap: int, rng: random.Random, whole: bool) -> list[Mutant]:
        """The capped mutants with their file contents as bytes."""
        out = []
        for m in _cap(self.mutants, cap, rng, whole):
            content = self.raw[m.id]
            if isinstance(content, (dict, list)):
                content = yamltext.dump(content)
            if isinstance(content, str):
                content = content.encode("utf-8")
            out.append(dataclasses.replace(m, content=content))
        return out

    def data_for(self, src: Source, expect: str):
        """The mapping a mutant starts from: the shipped one, or for calibration controls
        the first parameter alone (a full calibration takes 20 s; one parameter 2 s)."""
        data = copy.deepcopy(src.data)
        if src.kind == "calibration" and expect == A:
            first = next(iter(data["parameters"]))
            data["parameters"] = {first: data["parameters"][first]}
        return data

    # -- value mutations -------------------------------------------------------------
    def values(self, src: Source):
        for path, value in list(_leaves(src.data)):
            rng = self.rng_for(src, "value", path)
            rule = schema.rule_for(src.kind, path)
            if rule is None or rule.cls == "skip":
                continue
            pat = schema.pattern(path, schema.SCHEMAS[src.kind][1])
            key = _leaf_key(path)
            where = f"{src.base} {_text_path(path)}"
            test = rng.choice(TESTS) if src.stem == "common" else None
            if test and _has(src.test_data(test), path):
                continue               # every test overrides it (sensor.model): no effect
            if src.kind == "calibration" and path[0] == "parameters" and \
                    list(src.data["parameters"]).index(path[1]) != 0:
                accept_ok = False      # controls keep the first parameter only
            else:
                accept_ok = True

            def put(category, new, expect, what, _path=path, _pat=pat, _key=key, _test=test):
                if expect == A and not accept_ok:
                    return
                data = self.data_for(src, expect)
                _set(data, _path, new)
                self.add(src, rng, category, data, expect, keypath=_pat, keys=(_key,),
                         description=f"{where} = {what}", test=_test)

            if rule.cls in schema.DEFAULTS:
                for category, new, what in _numeric_variants(value, rule):
                    put(category, new, rule.outcome(what), _show(new))
            for v in rule.absurd:
                put("absurd_size", _with_first(value, v), R, _show(v))
            for v in rule.bad:
                put("bad_path" if rule.cls == "path" else "bad_value", v, R, _show(v))
            for v in rule.good:
                put("control", _with_first(value, v) if rule.cls not in ("enum", "path")
                    else v, A, _show(v))
            if rule.cls == "name":
                continue
            for new in _wrong_types(value, rule, rng):
                put("wrong_type", new, R, _show(new))

    # -- key mutations -----------------------------------------------------------------
    def keys(self, src: Source):
        kind = src.kind
        for path, node in list(_mappings(src.data)):
            rng = self.rng_for(src, "keys", path)
            where = f"{src.base} {_text_path(path) or '(top level)'}"
            test = rng.choice(TESTS) if src.stem == "common" else None
            data = copy.deepcopy(src.data)
            _get(data, path)[BOGUS] = 1
            # in a mapping of free names (points, key paths) the error may name the mapping
            parent = (_leaf_key(path),) if schema.is_free_mapping(kind, path) else ()
            self.add(src, rng, "unknown_key", data, R, keypath=_text_path(path + (BOGUS,)),
                     keys=(BOGUS, *parent), description=f"{where}: added {BOGUS}: 1",
                     test=test)
            if schema.is_free_mapping(kind, path):
                continue
            for key, value in list(node.items()):
                kp = path + (key,)
                pat = schema.pattern(kp, schema.SCHEMAS[kind][1])
                expect = self._missing_outcome(src, kp, value, test)
                if expect is not None:
                    data = self.data_for(src, expect)
                    if _has(data, kp):
                        _delete(data, kp)
                        blame = (src.base, f"{test}.yaml") if src.stem == "common" else None
                        # without extends the first missing key is named; without
                        # studies the file is one study and its tests are missing
                        named = {"extends": (), "studies": ("studies", "tests")}.get(key, (key,))
                        self.add(src, rng, "missing_key", data, expect, keypath=pat,
                                 keys=named, description=f"{where}: removed {key}",
                                 blame=blame, test=test)
                if key in ("extends",):
                    continue
                data = copy.deepcopy(src.data)
                _rename(data, kp, _typo(key))
                self.add(src, rng, "renamed_key", data, R, keypath=pat,
                         keys=(key, _typo(key)), description=f"{where}: {key} -> {_typo(key)}",
                         test=test)

    def _missing_outcome(self, src: Source, kp, value, test):
        kind = src.kind
        key = kp[-1]
        if not isinstance(key, str):
            return None
        if isinstance(src.data.get("extends"), str) and kind == "stage" and \
                _has(yamltext.load((CONFIGS / src.data["extends"]).read_text()), kp):
            return A                     # the file it extends supplies the key
        if isinstance(value, dict) or (isinstance(value, list) and value
                                        and isinstance(value[0], dict)):
            if kind == "test" and src.stem != "common":
                return A if key in TEST_FILE_OPTIONAL else (
                    R if key in REQUIRED_SECTIONS["test"] else None)
            if kind == "test" and src.stem == "common" and _has(src.test_data(test), kp):
                given = _get(src.test_data(test), kp)
                lost = [k for k in value if k not in given]
                rules = [schema.rule_for(kind, kp + (k,)) for k in lost]
                return A if all(r is not None and r.optional for r in rules) else R
            if kind == "bearing" and key == "feeds":
                return R
            return R if key in REQUIRED_SECTIONS[kind] else None
        if kind == "test" and src.stem != "common":
            if key in TEST_FILE_OPTIONAL or key == "model":
                return A
            if key == "extends":
                return R
        if kind == "test" and src.stem == "common" and _has(src.test_data(test), kp):
            return A
        rule = schema.rule_for(kind, kp)
        if rule is None:
            return None
        if kind == "stage" and kp[0] == "joints" and len(kp) == 4:
            joint = src.data["joints"][kp[1]]
            n = sum(len(joint.get(k) or {}) for k in ("stiffness", "rotational_stiffness"))
            return R if n == 1 else A          # a joint needs one non-zero stiffness
        if rule.cls == "skip":
            return R if key == "name" else None
        return A if rule.optional else R

    # -- file-level mutations ---------------------------------------------------------------
    def text_level(self, src: Source, rng: random.Random):
        base, text = src.base, src.text
        test = rng.choice(TESTS) if src.stem == "common" else None

        def pick(what):                  # an own stream per mutation
            return self.rng_for(src, "text", what)
        both = (src.base, f"{test}.yaml") if src.stem == "common" else None
        lines = text.splitlines()
        # duplicate keys: a line with a scalar value written twice (last one would win)
        cand = [i for i, line in enumerate(lines) if _KEY_LINE.match(line)]
        for i in pick("duplicate").sample(cand, min(3, len(cand))):
            key = _KEY_LINE.match(lines[i]).group("key")
            new = lines[:i + 1] + [lines[i]] + lines[i + 1:]
            self.add(src, rng, "duplicate_key", "\n".join(new) + "\n", R, keypath=key,
                     keys=(key,), description=f"{base}: line {i + 1} ({key}) written twice",
                     test=test)
        # benign aliases: a repeated scalar written once with an anchor
        alias = _alias_text(lines)
        if alias is not None and src.kind != "calibration":
            self.add(src, rng, "control", self._control_text(src, alias), A,
                     keypath="alias", description=f"{base}: a repeated value as &anchor/*alias",
                     test=test)
        # alias bombs: under an unknown key, and as the value of a known text key
        data = copy.deepcopy(src.data)
        data["lol"] = alias_bomb()
        self.add(src, rng, "alias_bomb", data, R, keypath="lol", keys=("lol",),
                 description=f"{base}: lol: &a [lol x9] nested 9 deep (unknown key)", test=test)
        tkey = next((k for k in ("description", "name") if isinstance(src.data.get(k), str)),
                    None)
        if tkey:
            data = copy.deepcopy(src.data)
            data[tkey] = alias_bomb()
            self.add(src, rng, "alias_bomb", data, R, keypath=tkey, keys=(tkey,),
                     description=f"{base}: {tkey}: an alias bomb", test=test)
        # deep nesting and long values under an unknown key
        self.add(src, rng, "deep_nesting", text + "\ndeep: " + "[" * 5000 + "]" * 5000 + "\n",
                 R, keypath="deep", keys=("deep",), description=f"{base}: deep: [[[...5000...]]]",
                 test=test)
        data = copy.deepcopy(src.data)
        data["deep"] = deep_mapping()
        self.add(src, rng, "deep_nesting", data, R, keypath="deep", keys=("deep",),
                 description=f"{base}: deep: a 200-deep mapping", test=test)
        data = copy.deepcopy(src.data)
        data["notes"] = "x" * (4 * 2 ** 20)
        self.add(src, rng, "long_value", data, R, keypath="notes", keys=("notes",),
                 description=f"{base}: notes: a 4 MB string", test=test)
        # binary garbage, truncation, bad encodings, empty, not a mapping
        noise = pick("garbage")
        garbage = b"\xff" + bytes(noise.randrange(256) for _ in range(4095))
        self.add(src, rng, "garbage", garbage, R, keypath="", description=f"{base}: 4 KB of "
                 "random bytes", test=test)
        self.add(src, rng, "garbage", text.encode() + b"\xfe" +
                 bytes(noise.randrange(256) for _ in range(63)), R, keypath="",
                 description=f"{base}: 64 random bytes appended", test=test)
        mid = len(text) // 2
        cut = text.index("\n", mid) if "\n" in text[mid:] else mid
        self.add(src, rng, "garbage", (text[:cut] + "\0" + text[cut:]).encode(), R, keypath="",
                 description=f"{base}: a NUL byte at character {cut}", test=test)
        flow = [i for i, line in enumerate(lines) if re.search(r":\s*[\[{]", line)]
        if flow:
            i = pick("truncate").choice(flow)
            j = re.search(r":\s*[\[{]", lines[i]).end()
            self.add(src, rng, "garbage", "\n".join(lines[:i] + [lines[i][:j]]) + "\n", R,
                     keypath="", description=f"{base}: truncated inside the list/mapping of "
                     f"line {i + 1}", test=test)
        # a line that starts a key or a list item (not the continuation of a quoted text)
        ind = [i for i, line in enumerate(lines)
               if re.match(r"^ +(?:- )?[A-Za-z_][\w.\[\]-]*:(?: |$)", line)]
        if ind:
            i = pick("tab").choice(ind)
            new = lines[:i] + ["\t" + lines[i].lstrip(" ")] + lines[i + 1:]
            self.add(src, rng, "garbage", "\n".join(new) + "\n", R, keypath="",
                     description=f"{base}: tab indentation on line {i + 1}", test=test)
        micro = [i for i, line in enumerate(lines) if re.search(r"\d\s*(mm|um)\b", line)]
        if micro:
            i = pick("latin-1").choice(micro)
            new = lines[:i] + [re.sub(r"(\d\s*)(mm|um)\b", "\\1\u00b5m", lines[i], count=1)] \
                + lines[i + 1:]
            self.add(src, rng, "garbage", ("\n".join(new) + "\n").encode("latin-1", "replace"),
                     R, keypath="", description=f"{base}: latin-1 'µm' on line {i + 1} (not "
                     "UTF-8)", test=test)
        self.add(src, rng, "garbage", b"", R, keypath="", blame=both,
                 description=f"{base}: empty file", test=test)
        self.add(src, rng, "wrong_type", "- a\n- b\n", R, keypath="",
                 description=f"{base}: a list at the top level", test=test)
        # controls: the same file written differently
        self.add(src, rng, "control", self._control_text(src, "\r\n".join(
            ["# a comment line", *lines, "# trailing comment", ""])), A, keypath="crlf",
                 description=f"{base}: CRLF line ends and extra comments", test=test)
        self.add(src, rng, "control", self._control_text(src, None), A, keypath="roundtrip",
                 description=f"{base}: parsed and written back as plain YAML", test=test)
        data = self.data_for(src, A)
        self.add(src, rng, "control", dict(reversed(list(data.items()))), A, keypath="reorder",
                 description=f"{base}: top-level keys in reverse order", test=test)

    def _control_text(self, src: Source, text: str | None) -> str:
        """A control's text: for calibration files the one-parameter version (written as
        plain YAML), otherwise ``text`` (or the file written back as plain YAML)."""
        if src.kind == "calibration" or text is None:
            body = yamltext.dump(self.data_for(src, A))
            return body if text is None or src.kind != "calibration" else \
                "\r\n".join(["# a comment line", *body.splitlines(), ""])
        return text

    # -- names -------------------------------------------------------------------------------
    def names(self, src: Source, rng: random.Random):
        victim = (("work/victim/notes.txt", b"the user's notes\n"),)
        absolute = ((f"abs_victim/notes.txt", b"the user's notes\n"),)
        existing_out = (("work/out/keep.txt", b"an earlier result\n"),)
        if src.kind == "test" and src.stem in ("test3", "test7"):
            bad = [("a/../../victim", victim), ("../victim", victim),
                   (f"{SANDBOX}/abs_victim", absolute), ("", existing_out),
                   (".", existing_out), ("..", existing_out), ("a/b", ()),
                   ("te\0st", ()), ("x" * 300, ())]
            good = ["test 3 (repeat)", "t\u00ebst3"]
        elif src.kind == "campaign":
            bad = [("../../victim", victim), (f"{SANDBOX}/abs_victim", absolute),
                   ("", ()), ("..", ()), ("a/b", ())]
            good = ["smoke repeat"]
        elif src.kind == "bearing":
            bad = [("../victim", victim), (f"{SANDBOX}/abs_victim/x", absolute), ("a/b", ()),
                   ("", ())]
            good = []
        else:
            return
        for value, setup in bad:
            data = copy.deepcopy(src.data)
            data["name"] = value
            self.add(src, rng, "bad_name", data, R, keypath="name", keys=("name",),
                     description=f"{src.base}: name = {value[:40]!r}", setup=setup)
        for value in good:
            data = copy.deepcopy(src.data)
            data["name"] = value
            self.add(src, rng, "control", data, A, keypath="name",
                     description=f"{src.base}: name = {value!r}")

    # -- known hostile inputs the generic rules do not produce --------------------
    def specific(self, src: Source, rng: random.Random):
        d = copy.deepcopy
        if src.rel == "tests/test3.yaml":
            for value, keys, what in (({"z": "5 mm"}, ("pose", "z"), "pose: {z: 5 mm}"),
                                      ({"x": "1000 mm"}, ("pose", "x"), "pose: {x: 1000 mm}"),
                                      ({"x": float("nan")}, ("pose", "x"), "pose: {x: .nan}")):
                data = d(src.data)
                data["pose"] = value
                self.add(src, rng, "bad_value", data, R, keypath="pose", keys=keys,
                         description=f"test3.yaml {what}")
            data = d(src.data)
            data["stage_overrides"] = {"bearings": {"coarse_vertical": {"stiffness": "1e300 N/um"}}}
            self.add(src, rng, "huge", data, R, keypath="stage_overrides",
                     keys=("stiffness", "stage_overrides"),
                     description="test3.yaml stage_overrides ... stiffness: 1e300 N/um")
            data = d(src.data)
            data["table_rows"] = [99]
            self.add(src, rng, "bad_value", data, R, keypath="table_rows", keys=("table_rows",),
                     description="test3.yaml table_rows: [99]")
            data = d(src.data)
            data["extends"] = "test3.yaml"
            self.add(src, rng, "bad_path", data, R, keypath="extends", keys=("extends",),
                     description="test3.yaml extends itself")
        if src.rel == "tests/common.yaml":
            for key, value in (("hits_per_run", "1e9"), ("resolution", "1e-300 Hz"),
                               ("resolution", "1e-5 Hz")):
                data = d(src.data)
                data["acquisition"][key] = value
                self.add(src, rng, "absurd_size", data, R, keypath=f"acquisition.{key}",
                         keys=(key,), description=f"common.yaml acquisition.{key}: {value}",
                         test="test3")
        if src.rel == "stage.yaml":
            lines = src.text.splitlines()
            i = next(i for i, line in enumerate(lines) if line.strip().startswith("stiffness: 75"))
            new = lines[:i + 1] + [lines[i].replace("75 N/um", "80 N/um")] + lines[i + 1:]
            self.add(src, rng, "duplicate_key", "\n".join(new) + "\n", R, keypath="stiffness",
                     keys=("stiffness",), description="stage.yaml: a second stiffness: 80 N/um "
                     "under coarse_vertical")
            for value, what in (("1e-300 kg/m^3", "density 1e-300"), ("1e300 kg/m^3",
                                                                     "density 1e300")):
                data = d(src.data)
                data["bodies"][0]["parts"][0]["density"] = value
                self.add(src, rng, "huge" if "300 " in value and "-" not in value else "tiny",
                         data, R, keypath="bodies[].parts[].density", keys=("density",),
                         description=f"stage.yaml bodies[0].parts[0].{what}")
        if src.rel == "campaigns/smoke.yaml":
            for where, key, value in (
                    ("grid", "excitation.point", ["nowhere"]),
                    ("grid", "sensor.model", ["CA-YD-106", "CA-YD-999"]),
                    ("grid", "pose.x", ["-100 mm", "1000 mm"]),
                    ("grid", "pose.x", ["nan mm"]),
                    ("grid", "stage.no_such.key", [1]),
                    ("set", "acquisition.resolution", "1e-5 Hz"),
                    ("set", "acquisition.runs", float("nan")),
                    ("set", "acquisition.hits_per_run", 1000000000),
                    ("set", "hammer.force_cv", float("nan")),
                    ("set", "processing.min_coherence", float("nan")),
                    ("set", "acquisition.bogus", 1),
                    ("set", "seed", 1e300)):
                data = d(src.data)
                study = data["studies"][0]
                if where == "grid":
                    study["sweep"]["grid"][key] = value
                else:
                    study["set"][key] = value
                self.add(src, rng, "campaign_case", data, R, keypath=f"{where}.{key}",
                         keys=(key.split(".")[-1],),
                         description=f"smoke.yaml studies[0].{where}: {key}: {_show(value)}")
            data = d(src.data)
            data["studies"][1]["sweep"]["random"]["parameters"][
                "stage.bearings.coarse_vertical.stiffness"]["mean"] = "1e300 N/um"
            self.add(src, rng, "huge", data, R, keypath="parameters.*.mean", keys=("mean",),
                     description="smoke.yaml random stiffness mean 1e300 N/um")
            for good in ({"acquisition.runs": 1}, {"acquisition.hits_per_run": 4}):
                data = d(src.data)
                data["studies"][0]["set"].update(good)
                self.add(src, rng, "control", data, A, keypath="set",
                         description=f"smoke.yaml studies[0].set {good}")
        if src.kind == "bearing" and src.data.get("type") == "rectangular":
            data = d(src.data)
            data["grid"] = {"cells_x": 40000, "cells_y": 25000}
            self.add(src, rng, "absurd_size", data, R, keypath="grid", keys=("cells_x", "grid"),
                     description=f"{src.base} grid 40000 x 25000 cells (1e9)")
        if src.rel == "calibration.yaml":
            for value, cat in ((float("nan"), "nan"), (float("inf"), "inf"), (0, "zero")):
                data = d(src.data)
                data["measurement_uncertainty"] = value
                self.add(src, rng, cat, data, R, keypath="measurement_uncertainty",
                         keys=("measurement_uncertainty",),
                         description=f"calibration.yaml measurement_uncertainty: {_show(value)}")
            data = d(src.data)
            p = data["parameters"]["joints.ground_bolts.stiffness.z"]
            p["lower"], p["upper"] = p["upper"], p["lower"]
            self.add(src, rng, "bad_value", data, R, keypath="parameters.*.lower",
                     keys=("lower", "upper"), description="calibration.yaml lower and upper "
                     "swapped")
            data = d(src.data)
            data["parameters"]["joints.ground_bolts.stiffness.z"]["start"] = "10 N/um"
            self.add(src, rng, "bad_value", data, R, keypath="parameters.*.start",
                     keys=("start",), description="calibration.yaml start outside the bounds")
            data = d(src.data)                # the 16th parameter replaced (16 at most)
            last = list(data["parameters"])[-1]
            del data["parameters"][last]
            data["parameters"]["bearings.no_such.stiffness"] = {"lower": "1 N/um",
                                                               "upper": "2 N/um"}
            self.add(src, rng, "unknown_key", data, R, keypath="parameters.*",
                     keys=("no_such",), description="calibration.yaml an unknown key path")
            data = d(src.data)
            many = {f"bearings.coarse_vertical.pads[0].at[{i}][{j}]":
                    {"lower": "-300 mm", "upper": "300 mm"} for i in range(4) for j in range(3)}
            many.update({f"bearings.coarse_vertical.pads[1].at[{i}][{j}]":
                         {"lower": "-300 mm", "upper": "300 mm"}
                         for i in range(4) for j in range(3)})
            data["parameters"] = {**many, **dict(list(data["parameters"].items())[:1])}
            self.add(src, rng, "absurd_size", data, R, keypath="parameters",
                     keys=("parameters",), description=f"calibration.yaml {len(many) + 1} "
                     "parameters (at most 24)")


_KEY_LINE = re.compile(r"^(?P<ind>\s*)(?P<key>[A-Za-z_][\w.\[\]-]*):[ \t]+(?P<val>[^#\s|>&*][^#]*?)"
                       r"\s*(?:#.*)?$")


def _alias_text(lines):
    """Lines with the first repeated ``key: scalar`` anchored and the repeats aliased."""
    seen: dict = {}
    for i, line in enumerate(lines):
        m = _KEY_LINE.match(line)
        if not m or m.group("val").startswith(("[", "{", '"', "'")):
            continue
        seen.setdefault(m.group("val"), []).append(i)
    rep = next((v for v, idx in seen.items() if len(idx) > 1), None)
    if rep is None:
        return None
    out = list(lines)
    for n, i in enumerate(seen[rep]):
        m = _KEY_LINE.match(out[i])
        head = f"{m.group('ind')}{m.group('key')}: "
        out[i] = head + ("&shared " + rep if n == 0 else "*shared")
    return "\n".join(out) + "\n"


def _has(data, path) -> bool:
    try:
        _get(data, path)
        return True
    except (KeyError, IndexError, TypeError):
        return False


def _show(v) -> str:
    if isinstance(v, float):
        return yamltext._num_text(v)
    s = repr(v)
    return s if len(s) < 40 else s[:37] + "..."


def _with_first(value, new):
    """``new`` in place of ``value``'s first number when ``value`` is a list or a
    quantity and ``new`` a bare number; otherwise ``new`` itself."""
    if isinstance(new, str) or isinstance(value, bool):
        return new
    if isinstance(value, list) and value and not isinstance(value[0], (list, dict)):
        return [new, *value[1:]]
    q = yamltext.split_quantity(value)
    if q is not None and q[1]:
        return yamltext.with_number(value, new)
    return new


_LENGTH_UNITS = {"mm", "um", "m", "km", "in", "µm", "μm"}


def _numeric_variants(value, rule):
    """(category, new value, outcome key) for the numeric mutations of ``value``."""
    q = yamltext.split_quantity(value)
    plain_list = isinstance(value, list) and value and all(
        isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
    if q is None and not plain_list:
        return []
    x = yamltext.first_number(value) if q is not None else float(value[0])
    if x is None:
        return []
    unit = q[1] if q is not None else ""
    out = []

    def num(new):
        if unit:
            return yamltext.with_number(value, new)
        if plain_list:
            return [new, *value[1:]]
        return new

    out.append(("nan", num("nan") if unit else num(float("nan")), "nan"))
    out.append(("inf", num("1e999") if unit else num(float("inf")), "inf"))
    out.append(("zero", num(0), "zero"))
    out.append(("negative", num(-abs(x) if x else -1), "negative"))
    out.append(("tiny", num(1e-300), "tiny"))
    out.append(("huge", num(1e300), "huge"))
    if rule.cls in ("count", "seed"):
        out.append(("wrong_type", num(x + 0.5), "fraction"))
    if rule.cls == "frac":
        out.append(("huge", num(1.5), "above_one"))
    if unit:
        if unit != "%":
            out.append(("drop_unit", yamltext.with_number(value, x, unit=""), "drop_unit"))
        wrong = "kg" if unit in _LENGTH_UNITS else "mm"
        out.append(("wrong_unit", yamltext.with_number(value, x, unit=wrong), "wrong_unit"))
        out.append(("misspelt_unit", yamltext.with_number(value, x, unit=_misspell(unit)),
                    "misspelt_unit"))
    return out


def _misspell(unit: str) -> str:
    m = re.search(r"[A-Za-zµμ%]+", unit)
    return unit[:m.end()] + "x" + unit[m.end():] if m else unit + "x"


def _wrong_types(value, rule, rng):
    cand = [{"oops": 1}]
    if not isinstance(value, list) and rule.cls != "list":
        cand.append([1, 2])
    if not isinstance(value, bool):
        cand.append(True)
    if rule.cls in schema.DEFAULTS or rule.cls == "bool" or rule.cls == "bound":
        cand.append("abc")
    if not rule.optional and rule.cls not in ("text",):
        cand.append(None)
    if rule.cls == "text":
        cand = [{"oops": 1}]
    return rng.sample(cand, min(2, len(cand)))


# ----------------------------------------------------------------------- entry points
def generate(seed: int = 11) -> list[Mutant]:
    """Every mutant of every shipped config file (deterministic for a ``seed``)."""
    out: list[Mutant] = []
    for kind, files in KIND_FILES.items():
        for rel in files:
            src = Source(kind, rel)
            g = Generator(seed)
            g.values(src)
            g.keys(src)
            g.text_level(src, g.rng_for(src, "text"))
            g.names(src, g.rng_for(src, "names"))
            g.specific(src, g.rng_for(src, "specific"))
            out += g.finish(CAP.get(rel, CAP_DEFAULT.get(kind)), g.rng_for(src, "cap"),
                            whole=rel in PRIMARY)
    out += bounded.bounded_mutants()
    ids = [m.id for m in out]
    assert len(ids) == len(set(ids)), "mutant ids must be unique"
    return out


#: files whose mutants of the `UNCAPPED` kinds are all kept
PRIMARY = {"tests/common.yaml", "tests/test3.yaml", "stage.yaml", "stage.film.yaml",
           "campaigns/smoke.yaml", "campaigns/paper.yaml", "calibration.yaml",
           *KIND_FILES["bearing"]}
#: categories kept whole in the primary files (each a kind of hostile input)
UNCAPPED = {"bad_name", "campaign_case", "absurd_size", "alias_bomb", "deep_nesting",
            "long_value", "duplicate_key"}


def _cap(mutants, cap, rng, whole: bool):
    """At most ``cap`` mutants per (category, expected outcome) of one file (all of the
    `UNCAPPED` kinds if ``whole``)."""
    groups: dict = {}
    for m in mutants:
        groups.setdefault((m.category, m.expect), []).append(m)
    keep = set()
    for (cat, _), ms in groups.items():
        chosen = ms if (whole and cat in UNCAPPED) or len(ms) <= cap else rng.sample(ms, cap)
        keep.update(m.id for m in chosen)
    return [m for m in mutants if m.id in keep]


def sample(mutants, n: int, seed: int = 11) -> list[Mutant]:
    """A stratified sample of ``n`` mutants: first one group of each mutation kind, then
    round robin over (kind, category, outcome) groups, in a seeded order, so that every
    mutation kind is in it (there are more groups than a CI sample has mutants)."""
    rng = random.Random(seed)
    groups: dict = {}
    for m in mutants:
        groups.setdefault((m.kind, m.category, m.expect), []).append(m)
    order = sorted(groups)
    rng.shuffle(order)
    for k in order:
        rng.shuffle(groups[k])
    out: list[Mutant] = []
    seen: set = set()
    for k in order:
        if k[1] not in seen and len(out) < n:
            seen.add(k[1])
            out.append(groups[k].pop())
    while len(out) < n and any(groups.values()):
        for k in order:
            if groups[k] and len(out) < n:
                out.append(groups[k].pop())
    return out
