"""Mutants of small inputs with large costs: whatever a config is, the work done before
it is judged stays bounded.

The generic generator (`generate.Generator`) edits values and keys of each shipped file;
these are the hostile inputs it does not make, for every config kind (test, survey,
stage, campaign with its ``set:`` and ``grid``, bearing, calibration):

``alias_bomb``
    an alias bomb under a key the reader knows (the generic ones sit under an unknown key);
``text_bomb``
    a 1 MiB text echoed by 20 aliases (20 MiB expanded from 1 MiB on disk);
``wide_list``
    a flat list of 150,000 numbers (no alias: the file alone is large);
``special_file``
    ``extends:`` or a file reference naming a FIFO, ``/dev/zero``, a folder, a 3 GiB
    sparse file or a 9 MiB text file, and the same files given on the command line;
``extends_chain``
    legitimate chains of 8 and 12 distinct files (must run), a chain of 34 files and a
    loop through a symbolic link (must be refused);
``long_name``
    names within the character limit whose UTF-8 form is too long for a folder name
    (must be refused) or just fits (must run).

Special files are made by `oracle.make_sandbox` from the setup tokens `FIFO`, `FOLDER`,
``sparse:<bytes>`` and ``link:<target>``.
"""

from __future__ import annotations

import copy

from . import yamltext
from .mutant import ACCEPT, REJECT, SANDBOX, Mutant
from .oracle import CONFIGS

R, A = REJECT, ACCEPT

#: setup tokens (instead of a file's bytes): a named pipe, an empty folder
FIFO = "fifo"
FOLDER = "folder"
SPARSE_BYTES = 3 * 1024 ** 3
#: a real text file just above the 8 MiB a config file may have
BIG_TEXT = b"# padding, a comment line of a config file that is too large\n" * (
    9 * 1024 ** 2 // 62)

#: the files these mutants edit, beyond the generator's `generate.KIND_FILES`
EXTRA_FILES = {"survey": ["tests/survey.yaml"]}

CHEAP = ("--runs", "1", "--hits", "3")
COMMANDS = {
    "test": ("run", "{configs}/tests/test3.yaml", "--out", "{out}", *CHEAP, "--no-plots"),
    "survey": ("run", "{configs}/tests/survey.yaml", "--out", "{out}"),
    "stage": ("modes", "--config", "{configs}/stage.yaml"),
    "campaign": ("campaign", "{configs}/campaigns/smoke.yaml", "--workers", "1", "--out",
                 "{out}"),
    "bearing": ("bearing", "{configs}/bearings/air_foot.yaml", "--gap", "8um"),
    "calibration": ("calibrate", "--config", "{configs}/stage.yaml", "--params",
                    "{configs}/calibration.yaml", "--table", "{configs}/modal_table.yaml",
                    "--tests-dir", "{configs}/tests", "--out", "{out}/stage.calibrated.yaml",
                    "--report-dir", "{out}/calibration", "--starts", "1"),
}
FILES = {"test": "tests/test3.yaml", "survey": "tests/survey.yaml", "stage": "stage.yaml",
         "campaign": "campaigns/smoke.yaml", "bearing": "bearings/air_foot.yaml",
         "calibration": "calibration.yaml"}


def alias_bomb(depth: int = 9, width: int = 9):
    """``&a [lol x9]`` nested ``depth`` deep as shared lists: a few hundred bytes of YAML
    (anchors and aliases), width**depth items expanded."""
    node = ["lol"] * width
    for _ in range(depth - 1):
        node = [node] * width
    return node


def _load(rel: str):
    return yamltext.load((CONFIGS / rel).read_text(encoding="utf-8"))


def _text(rel: str) -> str:
    return (CONFIGS / rel).read_text(encoding="utf-8")


class _Maker:
    def __init__(self):
        self.out: list[Mutant] = []

    def add(self, kind, category, rel, content, expect, *, keys=(), keypath, description,
            blame=None, argv=None, setup=()):
        if isinstance(content, (dict, list)):
            content = yamltext.dump(content)
        if isinstance(content, str):
            content = content.encode("utf-8")
        stem = rel.rsplit("/", 1)[-1].removesuffix(".yaml")
        self.out.append(Mutant(
            f"{kind}/{stem}/{category}/{keypath}", kind, category, f"configs/{rel}", content,
            tuple(argv or COMMANDS[kind]), expect,
            tuple(blame or (rel.rsplit("/", 1)[-1],)), tuple(keys), keypath, description,
            tuple(setup)))


def _bombs(mk: _Maker) -> None:
    """An alias bomb under a key each reader knows; a text bomb and a wide list in each."""
    bomb = alias_bomb()
    places = {
        "test": (("acquisition", "runs"), ("runs", "acquisition")),
        "survey": (("survey", "references"), ("references",)),
        "stage": (("pose_axes",), ("pose_axes",)),
        "bearing": (("gas",), ("gas",)),
        "calibration": (("measurement_uncertainty",), ("measurement_uncertainty",)),
    }
    for kind, (path, keys) in places.items():
        data = _load(FILES[kind])
        node = data
        for k in path[:-1]:
            node = node.setdefault(k, {})
        node[path[-1]] = bomb
        where = ".".join(path)
        mk.add(kind, "alias_bomb", FILES[kind], data, R, keys=keys, keypath=where,
               description=f"{FILES[kind]} {where}: an alias bomb (9^9 items expanded)")
    for where, key in (("set", "acquisition.runs"), ("grid", "pose.x")):
        data = _load(FILES["campaign"])
        study = data["studies"][0]
        (study["set"] if where == "set" else study["sweep"]["grid"])[key] = bomb
        mk.add("campaign", "alias_bomb", FILES["campaign"], data, R, keys=(where,),
               keypath=f"studies[].{where}",
               description=f"smoke.yaml studies[0].{where}: {key}: an alias bomb")
    for kind, rel in FILES.items():
        text = _text(rel)
        body = "x" * 2 ** 20
        mk.add(kind, "text_bomb", rel, text + f"\nlong_text: &t {body}\necho: ["
               + ", ".join(["*t"] * 20) + "]\n", R, keys=("echo", "long_text"),
               keypath="echo", description=f"{rel}: a 1 MiB text and 20 aliases of it")
        mk.add(kind, "wide_list", rel, text + "\nwide: [" + "0, " * 150_000 + "0]\n", R,
               keys=("wide",), keypath="wide",
               description=f"{rel}: wide: a flat list of 150,001 numbers")


def _specials(mk: _Maker) -> None:
    """Special and huge files where a config names another file, and on the command line."""
    targets = {          # what `extends:` (or a file key) names -> setup, and the blame
        "fifo": ("fifo.yaml", FIFO),
        "zero": ("/dev/zero", None),
        "folder": ("folder.yaml", FOLDER),
        "sparse": ("big.yaml", f"sparse:{SPARSE_BYTES}"),
        "big_text": ("big.yaml", BIG_TEXT),
    }

    def setup_for(folder: str, name: str, token):
        return () if token is None else ((f"configs/{folder}{name}", token),)

    # extends: (test, survey, stage)
    for kind, rel, folder, chosen in (("test", FILES["test"], "tests/", targets),
                                      ("survey", FILES["survey"], "tests/",
                                       ("fifo", "sparse")),
                                      ("stage", "stage.film.yaml", "", ("zero", "folder"))):
        for what in chosen:
            name, token = targets[what]
            data = _load(rel)
            data["extends"] = name
            argv = COMMANDS[kind] if kind != "stage" else ("modes", "--config",
                                                          "{configs}/stage.film.yaml")
            base = rel.rsplit("/", 1)[-1]
            mk.add(kind, "special_file", rel, data, R, keys=("extends",),
                   keypath=f"extends.{what}", argv=argv, blame=(base, name.rsplit("/")[-1]),
                   setup=setup_for(folder, name, token),
                   description=f"{base} extends: {name} ({what})")
    # other file references: a stage's geometry, a campaign's tests, a bearing solver
    for kind, rel, path, what, keys in (
            ("stage", "stage.yaml", ("geometry",), "fifo", ("geometry",)),
            ("campaign", FILES["campaign"], ("studies", 0, "tests"), "sparse", ("tests",)),
            ("stage", "stage.film.yaml", None, "zero", ("solver",))):
        name, token = targets[what]
        folder = "campaigns/" if kind == "campaign" else ""
        if path is None:                          # the film stage's first bearing solver
            text = _text(rel).replace("{solver: bearings/coarse_vertical.yaml}",
                                      f"{{solver: {name}}}", 1)
            content, argv = text, ("modes", "--config", "{configs}/stage.film.yaml")
            where = "bearings.*.stiffness.solver"
        else:
            content = _load(rel)
            node = content
            for k in path[:-1]:
                node = node[k]
            node[path[-1]] = [name] if path[-1] == "tests" else name
            argv, where = None, ".".join(map(str, path))
        base = rel.rsplit("/", 1)[-1]
        mk.add(kind, "special_file", rel, content, R, keys=keys, keypath=f"{where}.{what}",
               argv=argv, blame=(base, name.rsplit("/")[-1]),
               setup=setup_for(folder, name, token),
               description=f"{base} {where}: {name} ({what})")
    # the file on the command line is itself special (its own file is left as shipped)
    for kind, rel, argv_of in (
            ("test", FILES["test"], lambda p: ("run", p, "--out", "{out}", *CHEAP)),
            ("survey", FILES["survey"], lambda p: ("run", p, "--out", "{out}")),
            ("stage", "stage.yaml", lambda p: ("modes", "--config", p)),
            ("campaign", FILES["campaign"], lambda p: ("campaign", p, "--out", "{out}")),
            ("bearing", FILES["bearing"], lambda p: ("bearing", p, "--gap", "8um")),
            ("calibration", FILES["calibration"],
             lambda p: ("calibrate", "--config", "{configs}/stage.yaml", "--params", p,
                        "--out", "{out}/stage.calibrated.yaml", "--report-dir",
                        "{out}/calibration"))):
        folder = rel.rsplit("/", 1)[0] + "/" if "/" in rel else ""
        for what, name, token in (("fifo", "fifo.yaml", FIFO),
                                  ("zero", "zero.yaml", "link:/dev/zero"),
                                  ("folder", "folder.yaml", FOLDER),
                                  ("sparse", "big.yaml", f"sparse:{SPARSE_BYTES}")):
            if kind not in ("test", "bearing") and what in ("zero", "folder"):
                continue                          # two kinds of each are enough
            path = f"{{configs}}/{folder}{name}"
            mk.add(kind, "special_file", rel, (CONFIGS / rel).read_bytes(), R,
                   keypath=f"argv.{what}", argv=argv_of(path), blame=(name,),
                   setup=((f"configs/{folder}{name}", token),),
                   description=f"hammerlab {argv_of(name)[0]} on {name} ({what})")


def _chains(mk: _Maker) -> None:
    """``extends`` chains: long legitimate ones run; an over-long one or a loop is refused."""
    test3 = _load(FILES["test"])

    def chain(n: int, last: str, prefix="chain"):
        names = [f"{prefix}{i:02d}.yaml" for i in range(1, n + 1)]
        setup = tuple((f"configs/tests/{a}", f"extends: {b}\n".encode())
                      for a, b in zip(names, names[1:] + [last]))
        return names, setup

    for n, expect in ((11, A), (33, R)):          # 12 and 34 files with test3.yaml
        names, setup = chain(n, "common.yaml")
        data = copy.deepcopy(test3)
        data["extends"] = names[0]
        mk.add("test", "extends_chain", FILES["test"], data, expect, keys=("extends",),
               keypath=f"extends.{n + 1}", setup=setup, blame=("test3.yaml", *names),
               description=f"test3.yaml extends a chain of {n} files to common.yaml "
                           f"({n + 2} files in all)")
    # a loop that only a real path shows: the chain comes back through a link
    names, setup = chain(3, "again.yaml")
    data = copy.deepcopy(test3)
    data["extends"] = names[0]
    mk.add("test", "extends_chain", FILES["test"], data, R, keys=("extends",),
           keypath="extends.loop", blame=("test3.yaml", *names, "again.yaml"),
           setup=setup + (("configs/tests/again.yaml", f"link:{SANDBOX}/configs/tests/"
                                                       f"test3.yaml"),),
           description="test3.yaml extends 3 files, the last a link back to test3.yaml")
    # a stage extending a chain of 7 files down to stage.yaml (8 files with its own)
    names = [f"stage.chain{i}.yaml" for i in range(1, 7)]
    setup = tuple((f"configs/{a}", f"extends: {b}\n".encode())
                  for a, b in zip(names, names[1:] + ["stage.yaml"]))
    data = _load("stage.film.yaml")
    data["extends"] = names[0]
    mk.add("stage", "extends_chain", "stage.film.yaml", data, A, keypath="extends.8",
           argv=("modes", "--config", "{configs}/stage.film.yaml"), setup=setup,
           description="stage.film.yaml extends a chain of 6 files to stage.yaml (8 files)")


def _names(mk: _Maker) -> None:
    """Names within 100 characters but beyond 200 bytes in UTF-8 (a folder name has 255)."""
    for kind, rel, value, expect, extra in (
            ("test", FILES["test"], "\u00e9" * 100, A, ()),           # 200 bytes: fits
            ("test", FILES["test"], "\u65e5" * 100, R, ()),           # 300 bytes
            ("test", FILES["test"], "\u65e5" * 67, R, ()),            # 201 bytes
            ("survey", FILES["survey"], "\U00020000" * 60, R, ()),    # 240 bytes
            ("campaign", FILES["campaign"], "\u00fc" * 30 + "\u65e5" * 50, R, ()),
            ("bearing", FILES["bearing"], "\u0416" * 96 + "\u65e5" * 3, R,
             ("--out", "{out}"))):
        data = _load(rel)
        data["name"] = value
        n = len(value.encode("utf-8"))
        mk.add(kind, "long_name", rel, data, expect, keys=() if expect == A else ("name",),
               keypath=f"name.{n}B", argv=COMMANDS[kind] + extra,
               description=f"{rel} name: {len(value)} characters, {n} bytes in UTF-8")


def bounded_mutants() -> list[Mutant]:
    """Every mutant of this module (deterministic: no random choice)."""
    mk = _Maker()
    _bombs(mk)
    _specials(mk)
    _chains(mk)
    _names(mk)
    return mk.out


#: the mutation kinds of this module
CATEGORIES = ("alias_bomb", "text_bomb", "wide_list", "special_file", "extends_chain",
              "long_name")
