"""Hostile input, faults and paths. One regression test per numbered finding
(1-10) and per bullet of "Paths and files" and "Faults and integrity".

Each test states the behaviour the issue demands and asserts outcomes, not wording: the
exit code, one line on stderr, the file (and key) that line names, which files exist or
are intact afterwards, which processes are left. Every command is the real CLI in a child
process (``fuzzing.proc``: own process group, 10 s limit, peak RSS from wait4) on a
sandbox copy of ``configs/`` (``fuzzing.oracle``), so ``extends:`` and relative paths
behave as shipped. These tests describe the fixed behaviour; on the code of the day they
were written they fail.
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import h5py
import pytest

from fuzzing import oracle, proc, yamltext
from fuzzing.faults_output import can_mount as _can_mount
from fuzzing.faults_output import state as tree_state
from fuzzing.generate import alias_bomb, deep_mapping
from fuzzing.mutant import REJECT, Mutant

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
#: a refusal comes within this time ("no run over 10 s ... before the error")
REFUSAL_S = 10.0
#: after the kill -9 of a campaign's parent its workers exit within this time
PARENT_DEATH_GRACE_S = 5.0
CHEAP = ("--runs", "1", "--hits", "3", "--no-plots")
RESULT_FILES = ("summary.csv", "frf.csv", "hits.csv", "test3.h5")


# ----------------------------------------------------------------------- commands
def run_cmd(test="test3", cheap=True):
    return ("run", f"{{configs}}/tests/{test}.yaml", "--out", "{out}", *(CHEAP if cheap else ()))


MODES = ("modes", "--config", "{configs}/stage.yaml")


def campaign_cmd(name="smoke"):
    return ("campaign", f"{{configs}}/campaigns/{name}.yaml", "--out", "{out}", "--workers", "1")


def bearing_cmd(name, gap=True):
    return ("bearing", f"{{configs}}/bearings/{name}.yaml", *(("--gap", "8um") if gap else ()))


CALIBRATE = ("calibrate", "--config", "{configs}/stage.yaml", "--params",
             "{configs}/calibration.yaml", "--table", "{configs}/modal_table.yaml",
             "--tests-dir", "{configs}/tests", "--out", "{out}/stage.calibrated.yaml",
             "--report-dir", "{out}/calibration", "--starts", "1")


# ----------------------------------------------------------------------- mutants
def edited(rel: str, change) -> bytes:
    """configs/<rel> with ``change`` applied: a function of the parsed mapping, or text
    appended to the file."""
    text = (CONFIGS / rel).read_text(encoding="utf-8")
    if isinstance(change, str):
        return (text + "\n" + change).encode()
    data = yamltext.load(text)
    change(data)
    return yamltext.dump(data).encode()


def setter(path: str, value):
    """A change that writes ``value`` at a dotted key path (``a.b[0].c``)."""
    keys = []
    for part in path.split("."):
        name, *idx = part.replace("]", "").split("[")
        keys += [name, *(int(i) for i in idx)]

    def change(data):
        node = data
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return change


def refusal(label: str, rel: str, change, argv, *, key: str | None, blame: str | None = None,
            setup=()) -> Mutant:
    """A mutant of configs/<rel> that must be refused: exit 2, one line naming ``blame``
    (default: the mutated file) and ``key``, nothing written."""
    return Mutant(id=label, kind="hostile", category="regression", file=f"configs/{rel}",
                  content=edited(rel, change), argv=tuple(argv), expect=REJECT,
                  blame=(blame or Path(rel).name,), keys=(key,) if key else (),
                  description=label, setup=tuple(setup))


def assert_all_refused(mutants, tmp_path):
    """Run the mutants two at a time; every one must keep every promise of the oracle."""
    verdicts = oracle.run_all(mutants, tmp_path, workers=2)
    bad = [v.explain() for v in verdicts if not v.ok]
    assert not bad, f"{len(bad)} of {len(verdicts)} broke the promise:\n" + "\n".join(bad)


# ----------------------------------------------------------------------- helpers
@pytest.fixture
def tree(tmp_path):
    """A sandbox: configs/ copied, work/ the working folder."""
    shutil.copytree(CONFIGS, tmp_path / "configs")
    (tmp_path / "work").mkdir()
    return tmp_path


def hl(args, cwd, timeout=REFUSAL_S, env=None, **kw) -> proc.Run:
    return proc.run(proc.hammerlab_argv() + [str(a) for a in args], cwd=cwd,
                    timeout_s=timeout, env=env, **kw)


def problems_of_refusal(r: proc.Run, root: Path, *names: str) -> list[str]:
    """What is wrong with ``r`` as a refusal: exit 2, one line of at most
    `oracle.MAX_LINE_CHARS` naming every one of ``names``, no traceback, no hang."""
    out = []
    line = r.stderr_lines[-1] if r.stderr_lines else ""
    shown = line.replace(str(root), "")
    if r.timed_out:
        out.append(f"no refusal within {REFUSAL_S:g} s")
    if "Traceback (most recent call last)" in r.stderr:
        out.append(f"traceback: {oracle.traceback_signature(r.stderr)}")
    if r.returncode != 2:
        out.append(f"exit {r.returncode} (signal {r.signal}), not 2: {shown[:160]}")
    if len(r.stderr_lines) != 1:
        out.append(f"{len(r.stderr_lines)} lines on stderr, not 1: "
                   + " | ".join(x.replace(str(root), "")[:80] for x in r.stderr_lines[:3]))
    if len(shown) > oracle.MAX_LINE_CHARS:
        out.append(f"a {len(shown)}-character line")
    out += [f"does not name {n!r}: {shown[:200]}" for n in names if n not in line]
    if r.peak_rss_bytes > oracle.MAX_RSS_BYTES:
        out.append(f"peak RSS {r.peak_rss_bytes / 2**20:.0f} MiB")
    return out


def assert_refused(r: proc.Run, root: Path, *names: str):
    probs = problems_of_refusal(r, root, *names)
    assert not probs, "\n".join(probs)


def assert_no_crash(r: proc.Run, root: Path):
    """Exit 0 or a clean refusal, never a traceback, a signal or a hang."""
    probs = []
    if r.timed_out:
        probs.append(f"hang: killed after {r.elapsed_s:.0f} s")
    if "Traceback (most recent call last)" in r.stderr:
        probs.append(f"traceback: {oracle.traceback_signature(r.stderr)}")
    if r.returncode not in (0, 2):
        probs.append(f"exit {r.returncode}, signal {r.signal}")
    if r.returncode == 2:
        probs += problems_of_refusal(r, root)
    assert not probs, "\n".join(probs)


@pytest.fixture(scope="module")
def result_h5(tmp_path_factory):
    """A small real result file (test3, 1 run of 3 hits), made by the CLI."""
    d = tmp_path_factory.mktemp("result")
    shutil.copytree(CONFIGS, d / "configs")
    r = hl(["run", d / "configs/tests/test3.yaml", "--out", d / "out", "--seed", "5", *CHEAP],
           cwd=d, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    return d / "out" / "test3" / "test3.h5"


@pytest.fixture
def h5copy(result_h5, tmp_path):
    p = tmp_path / "test3.h5"
    shutil.copyfile(result_h5, p)
    return p


# ======================================================================= 1-10
def test_01_bounded_error_line_for_alias_bomb_long_string_and_deep_mapping(tmp_path):
    """An alias bomb under an unknown key is refused at once by every command; a 4 MB
    string or a 200-deep mapping is shortened in the one error line."""
    bomb = lambda data: data.__setitem__("lol", alias_bomb())  # noqa: E731
    assert_all_refused([
        refusal("bomb in common.yaml (run)", "tests/common.yaml", bomb, run_cmd(), key="lol"),
        refusal("bomb in stage.yaml (modes)", "stage.yaml", bomb, MODES, key="lol"),
        refusal("bomb in smoke.yaml (campaign)", "campaigns/smoke.yaml", bomb,
                campaign_cmd(), key="lol"),
        refusal("bomb in air_foot.yaml (bearing)", "bearings/air_foot.yaml", bomb,
                bearing_cmd("air_foot"), key="lol"),
        refusal("bomb in calibration.yaml (calibrate)", "calibration.yaml", bomb, CALIBRATE,
                key="lol"),
        refusal("4 MB string", "tests/common.yaml", setter("notes", "x" * 4 * 2 ** 20),
                run_cmd(), key="notes"),
        refusal("200-deep mapping", "tests/common.yaml", setter("deep", deep_mapping()),
                run_cmd(), key="deep"),
    ], tmp_path)


def test_02_deep_nesting_is_refused_without_recursion_error(tmp_path):
    deep = "deep: " + "[" * 5000 + "]" * 5000 + "\n"
    assert_all_refused([
        refusal("5000-deep list in common.yaml", "tests/common.yaml", deep, run_cmd(),
                key="deep"),
        refusal("5000-deep list in stage.yaml", "stage.yaml", deep, MODES, key="deep"),
    ], tmp_path)


INTEGER_KEYS = [  # (file, key path, command, key named) for .nan / .inf
    ("tests/common.yaml", "acquisition.runs", run_cmd(cheap=False), "runs"),
    ("tests/common.yaml", "acquisition.hits_per_run", run_cmd(cheap=False), "hits_per_run"),
    ("tests/common.yaml", "acquisition.max_hits_per_run", run_cmd(cheap=False),
     "max_hits_per_run"),
    ("tests/common.yaml", "acquisition.adc_bits", run_cmd(), "adc_bits"),
    ("tests/common.yaml", "seed", run_cmd(), "seed"),
    ("stage.yaml", "bearings.air_foot.pads[0].ring.count", MODES, "count"),
    ("campaigns/paper.yaml", "studies[0].sweep.repeats", campaign_cmd("paper"), "repeats"),
    ("campaigns/smoke.yaml", "studies[1].sweep.random.draws", campaign_cmd(), "draws"),
    ("bearings/coarse_vertical.yaml", "grid.cells_x", bearing_cmd("coarse_vertical"),
     "cells_x"),
    ("bearings/coarse_vertical.yaml", "grid.cells_y", bearing_cmd("coarse_vertical"),
     "cells_y"),
    ("bearings/air_foot.yaml", "springs", bearing_cmd("air_foot"), "springs"),
]


def test_03_nan_and_inf_in_integer_keys_are_refused(tmp_path):
    cases = []
    for i, (rel, path, argv, key) in enumerate(INTEGER_KEYS):
        for value in ((float("nan"), float("inf")) if i == 4 else
                      ((float("nan"),) if i % 2 == 0 else (float("inf"),))):
            cases.append(refusal(f"{rel} {path}: {value}", rel, setter(path, value), argv,
                                 key=key))
    assert_all_refused(cases, tmp_path)


def test_04_nan_is_refused_by_every_bound_check(tmp_path):
    nan = float("nan")
    assert_all_refused([
        refusal("force_cv .nan", "tests/common.yaml", setter("hammer.force_cv", nan),
                run_cmd(), key="force_cv"),
        refusal("hollow_fraction .nan", "stage.yaml",
                setter("bodies[0].parts[1].hollow_fraction", nan), MODES,
                key="hollow_fraction"),
        refusal("damping_ratio .nan", "stage.yaml",
                setter("bearings.coarse_vertical.damping_ratio", nan), MODES,
                key="damping_ratio"),
        refusal("prominence_db .nan", "tests/common.yaml",
                setter("processing.prominence_db", nan), run_cmd(), key="prominence_db"),
        refusal("min_coherence .nan", "tests/common.yaml",
                setter("processing.min_coherence", nan), run_cmd(), key="min_coherence"),
        refusal("autorange_headroom .nan", "tests/common.yaml",
                setter("acquisition.autorange_headroom", nan), run_cmd(),
                key="autorange_headroom"),
        refusal("measurement_uncertainty .nan", "calibration.yaml",
                setter("measurement_uncertainty", nan), CALIBRATE,
                key="measurement_uncertainty"),
    ], tmp_path)


def test_05_sizes_beyond_the_documented_limits_are_refused_before_allocating(tmp_path):
    """Refused within 10 s and under 1 GiB, naming the key."""
    assert_all_refused([
        refusal("resolution 1e-5 Hz", "tests/common.yaml",
                setter("acquisition.resolution", "1e-5 Hz"), run_cmd(), key="resolution"),
        refusal("resolution 0.001 Hz", "tests/common.yaml",
                setter("acquisition.resolution", "0.001 Hz"), run_cmd(), key="resolution"),
        refusal("bandwidth 1 GHz", "tests/common.yaml",
                setter("acquisition.bandwidth", "1 GHz"), run_cmd(), key="bandwidth"),
        refusal("hits_per_run 1e9", "tests/common.yaml",
                setter("acquisition.hits_per_run", 10 ** 9), run_cmd(cheap=False),
                key="hits_per_run"),
        refusal("runs 1e9", "tests/common.yaml", setter("acquisition.runs", 10 ** 9),
                run_cmd(cheap=False), key="runs"),
        refusal("ring.count 1e9", "stage.yaml",
                setter("bearings.air_foot.pads[0].ring.count", 10 ** 9), MODES, key="count"),
        refusal("draws 1e9", "campaigns/smoke.yaml",
                setter("studies[1].sweep.random.draws", 10 ** 9), campaign_cmd(),
                key="draws"),
        refusal("repeats 1e6", "campaigns/paper.yaml",
                setter("studies[0].sweep.repeats", 10 ** 6), campaign_cmd("paper"),
                key="repeats"),
        refusal("1e9 grid cells", "bearings/coarse_vertical.yaml",
                setter("grid", {"cells_x": 40000, "cells_y": 25000}),
                bearing_cmd("coarse_vertical"), key="cells"),
        refusal("cells_x 20000", "bearings/coarse_vertical.yaml",
                setter("grid.cells_x", 20000), bearing_cmd("coarse_vertical"), key="cells_x"),
    ], tmp_path)


def test_06_values_that_would_crash_later_or_give_absurd_physics_are_refused(tmp_path):
    assert_all_refused([
        refusal("seed 1e300", "tests/common.yaml", setter("seed", 1e300), run_cmd(),
                key="seed"),
        refusal("resolution 1e-300 Hz", "tests/common.yaml",
                setter("acquisition.resolution", "1e-300 Hz"), run_cmd(), key="resolution"),
        refusal("density 1e-300", "stage.yaml",
                setter("bodies[0].parts[0].density", "1e-300 kg/m^3"), MODES, key="density"),
        refusal("density 1e300", "stage.yaml",
                setter("bodies[0].parts[0].density", "1e300 kg/m^3"), MODES, key="density"),
        refusal("stiffness 1e300", "stage.yaml",
                setter("bearings.coarse_vertical.stiffness", "1e300 N/um"), MODES,
                key="stiffness"),
        refusal("gaps [1e300] um", "bearings/coarse_vertical.yaml",
                setter("analysis.gaps", "[1e300] um"), bearing_cmd("coarse_vertical", False),
                key="gaps"),
    ], tmp_path)


def _second_stiffness(text: str) -> str:
    lines = text.splitlines()
    i = next(i for i, line in enumerate(lines) if line.strip().startswith("stiffness: 75"))
    return "\n".join(lines[:i + 1] + [lines[i].replace("75 N/um", "80 N/um")] + lines[i + 1:])


def test_07_duplicate_keys_are_refused(tmp_path):
    stage = _second_stiffness((CONFIGS / "stage.yaml").read_text())
    common = (CONFIGS / "tests/common.yaml").read_text() + "\nseed: 7\n"
    mutants = [
        Mutant("second stiffness in stage.yaml", "hostile", "regression", "configs/stage.yaml",
               stage.encode(), MODES, REJECT, ("stage.yaml",), ("stiffness",)),
        Mutant("second seed in common.yaml", "hostile", "regression",
               "configs/tests/common.yaml", common.encode(), run_cmd(), REJECT,
               ("common.yaml",), ("seed",)),
    ]
    assert_all_refused(mutants, tmp_path)


def test_08_campaign_validation_builds_every_case_before_running(tmp_path):
    """A campaign whose cases would fail is refused (exit 2, the campaign file and key
    named) before its folder is created."""
    def grid(data):
        data["studies"][0]["sweep"]["grid"]["excitation.point"] = ["nowhere"]

    def set_res(data):
        data["studies"][0]["set"]["acquisition.resolution"] = "1e-5 Hz"
    assert_all_refused([
        refusal("grid excitation.point [nowhere]", "campaigns/smoke.yaml", grid,
                campaign_cmd(), key="excitation.point"),
        refusal("set acquisition.resolution 1e-5 Hz", "campaigns/smoke.yaml", set_res,
                campaign_cmd(), key="resolution"),
    ], tmp_path)


def test_09_errors_come_before_the_simulation_and_name_the_file_that_holds_the_value(tmp_path):
    assert_all_refused([
        refusal("missing table file", "tests/common.yaml",
                setter("table", "../no_such_table.yaml"), run_cmd(), key="table"),
        refusal("pose z in test3.yaml", "tests/test3.yaml", setter("pose", {"z": "5 mm"}),
                run_cmd(), key="pose"),
        refusal("hammer.force negative in common.yaml", "tests/common.yaml",
                setter("hammer.force", "-150 N"), run_cmd(), key="force"),
        refusal("trigger above the hits in common.yaml", "tests/common.yaml",
                setter("acquisition.trigger_level", "1000 N"), run_cmd(),
                key="trigger_level"),
        refusal("max_frequency above bandwidth in common.yaml", "tests/common.yaml",
                setter("processing.max_frequency", "5000 Hz"), run_cmd(),
                key="max_frequency"),
        refusal("unit of noise.response in common.yaml", "tests/common.yaml",
                setter("noise.response", "0.003 m/s"), run_cmd(), key="response"),
    ], tmp_path)


def _flip_name(path: Path, name: bytes) -> None:
    """Change one byte of ``name`` where it is stored as a link name (NUL-terminated in
    the group's name heap, not inside an attribute's text), as a flipped metadata block
    would."""
    data = bytearray(path.read_bytes())
    i = data.find(b"\0" + name + b"\0")
    assert i >= 0, name
    data[i + len(name)] ^= 0x01
    path.write_bytes(bytes(data))


def test_10_damaged_result_files_are_refused_by_inspect_report_and_export(h5copy, tmp_path):
    """A python tag in /@config_yaml, a missing summary dataset, a flipped link name:
    report and export refuse with one line naming the file (writing nothing); inspect
    refuses the tag and never crashes."""
    tagged, nosummary, flipped = (tmp_path / n for n in ("tagged.h5", "nosummary.h5",
                                                          "flipped.h5"))
    for p in (tagged, nosummary, flipped):
        shutil.copyfile(h5copy, p)
    with h5py.File(tagged, "r+") as f:
        f.attrs["config_yaml"] = "rerun_hook: !!python/object/apply:os.getpid []\n" + \
            f.attrs["config_yaml"]
    with h5py.File(nosummary, "r+") as f:
        del f["sections/test3/summary"]
    _flip_name(flipped, b"summary")
    bad = []
    for p, need in ((tagged, ()), (nosummary, ("summary",)), (flipped, ())):
        for cmd in ("inspect", "report", "export"):
            extra = {"report": ["--out", tmp_path / f"{p.stem}_report"],
                     "export": ["--uff", tmp_path / f"{p.stem}.uff"]}.get(cmd, [])
            r = hl([cmd, p, *extra], cwd=tmp_path)
            if cmd == "inspect" and p is not tagged:
                if r.returncode == 0 and "Traceback" not in r.stderr:
                    continue
            probs = problems_of_refusal(r, tmp_path, p.name, *need)
            if cmd == "report" and (tmp_path / f"{p.stem}_report").exists():
                probs.append("report wrote files before refusing: " + ", ".join(
                    x.name for x in (tmp_path / f"{p.stem}_report").iterdir()))
            if cmd == "export" and (tmp_path / f"{p.stem}.uff").exists():
                probs.append("export wrote a UFF from a damaged file")
            bad += [f"{cmd} {p.name}: {x}" for x in probs]
    assert not bad, "\n".join(bad)


# ======================================================================= paths and files
def test_name_traversal_never_touches_files_outside_the_output_folder(tmp_path):
    """``name: a/../../victim`` (test) and ``name: ../../victim`` (campaign, default
    folder under results/campaigns/) are refused; the user's file in victim/ survives."""
    victim = (("work/victim/notes.txt", b"the user's notes\n"),)
    assert_all_refused([
        refusal("test name a/../../victim", "tests/test3.yaml", setter("name", "a/../../victim"),
                run_cmd(), key="name", setup=victim),
        refusal("campaign name ../../victim", "campaigns/smoke.yaml",
                setter("name", "../../victim"),
                ("campaign", "{configs}/campaigns/smoke.yaml", "--workers", "1"),
                key="name", setup=victim),
    ], tmp_path)


def _run_test3(tree, out, seed, extra=(), env=None, timeout=120):
    return hl(["run", tree / "configs/tests/test3.yaml", "--out", out, "--seed", seed,
               *CHEAP, *extra], cwd=tree / "work", timeout=timeout, env=env)


def test_a_users_file_beside_the_results_survives_a_rerun(tree):
    """OUT/test3/notebook.ipynb is kept by a rerun, or the rerun is refused with one line
    (and --force would be the user's explicit choice)."""
    out = tree / "work" / "out"
    assert _run_test3(tree, out, 1).returncode == 0
    note = out / "test3" / "notebook.ipynb"
    note.write_text('{"cells": []}\n')
    r = _run_test3(tree, out, 2)
    assert_no_crash(r, tree)
    assert note.exists() and note.read_text() == '{"cells": []}\n', \
        f"the user's notebook is gone (exit {r.returncode})"


KILL_AFTER_RENAME = textwrap.dedent("""
    import os, signal, sys
    from pathlib import Path
    out, k = Path(sys.argv[1]).resolve(), int(sys.argv[2])
    count = [0]
    def hook(real):
        def renamed(src, dst, *a, **kw):
            r = real(src, dst, *a, **kw)
            if out in (Path(os.fsdecode(src)).resolve().parent,
                       Path(os.fsdecode(dst)).resolve().parent):
                count[0] += 1
                if count[0] == k:
                    os.kill(os.getpid(), signal.SIGKILL)
            return r
        return renamed
    os.replace, os.rename = hook(os.replace), hook(os.rename)
    from hammerlab.cli import main
    sys.argv = ["hammerlab"] + sys.argv[3:]
    main()
""")


def _complete(folder: Path) -> list[str]:
    """What is missing or broken in a results folder of test3."""
    missing = [n for n in RESULT_FILES if not (folder / n).is_file()]
    if not missing:
        try:
            with h5py.File(folder / "test3.h5", "r") as f:
                f["sections/test3/summary"][()]
        except Exception as exc:                     # noqa: BLE001 - any damage counts
            missing.append(f"test3.h5 unreadable ({exc})")
    return missing


def test_replacing_results_leaves_the_old_or_the_new_folder_complete_at_every_kill(tree):
    """kill -9 right after each rename in the output folder (1st, 2nd, ... until the run
    gets through): OUT/test3 is then always a complete results folder, old or new."""
    out = tree / "work" / "out"
    assert _run_test3(tree, out, 1).returncode == 0
    pristine = tree / "pristine"
    shutil.copytree(out, pristine)
    bad = []
    for k in range(1, 7):
        shutil.rmtree(out)
        shutil.copytree(pristine, out)
        r = proc.run([sys.executable, "-c", KILL_AFTER_RENAME, str(out), str(k), "run",
                      str(tree / "configs/tests/test3.yaml"), "--out", str(out), "--seed", "2",
                      *CHEAP], cwd=tree / "work", timeout_s=120)
        missing = _complete(out / "test3")
        if missing:
            bad.append(f"killed after rename {k}: OUT/test3 incomplete, missing "
                       f"{', '.join(missing)}; OUT holds {sorted(os.listdir(out))}")
        if r.signal != signal.SIGKILL:
            assert r.returncode == 0, r.stderr[-1000:]
            break
    assert not bad, "\n".join(bad)


def test_stale_temporaries_of_a_killed_run_are_cleaned_by_the_next_run(tree):
    """Kill -9 a run the moment it creates anything new in OUT; the next run leaves OUT
    holding the results folder and nothing else."""
    out = tree / "work" / "out"
    assert _run_test3(tree, out, 1).returncode == 0
    before = set(os.listdir(out))
    argv = proc.hammerlab_argv() + ["run", str(tree / "configs/tests/test3.yaml"), "--out",
                                    str(out), "--seed", "2", *CHEAP]
    p = subprocess.Popen(argv, cwd=tree / "work", env=proc.child_env(),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while p.poll() is None and time.monotonic() < deadline:
            # the write probe of `outputs.prepare_root` is made and removed at once: a
            # kill sent on seeing it may land after its removal, with nothing to clean
            if {e for e in set(os.listdir(out)) - before
                    if not e.startswith(".hammerlab-write-test-")}:
                os.killpg(p.pid, signal.SIGKILL)
                break
            time.sleep(0.002)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()
    left = sorted(set(os.listdir(out)) - before)
    assert left, "the run was not caught writing (it finished first); nothing to clean"
    r = _run_test3(tree, out, 3)
    assert r.returncode == 0, r.stderr[-1000:]
    assert sorted(os.listdir(out)) == ["test3"], \
        f"after a later run OUT still holds {sorted(os.listdir(out))} (left by the kill: {left})"
    assert not _complete(out / "test3")


def test_a_dangling_link_at_the_results_folder_is_not_followed(tree):
    """A dangling link at OUT/test3 is replaced or refused (no traceback); its target,
    outside OUT, is never created."""
    out = tree / "work" / "out"
    out.mkdir()
    elsewhere = tree / "elsewhere"
    (out / "test3").symlink_to(elsewhere / "target")
    r = _run_test3(tree, out, 1)
    assert_no_crash(r, tree)
    assert not elsewhere.exists(), "the run followed the link out of the output folder"
    if r.returncode == 0:
        assert not (out / "test3").is_symlink() and not _complete(out / "test3")


def test_a_linked_cases_folder_is_not_written_through_with_force(tree):
    """``campaign --force`` on a folder whose cases/ is a link to elsewhere neither
    deletes nor writes files at the link's target."""
    work = tree / "work"
    camp = work / "camp"
    victim = tree / "victim_cases"
    victim.mkdir()
    (victim / "precious.h5").write_bytes(b"not a case file\n")
    before = tree_state(victim)
    first = hl(["campaign", tree / "configs/campaigns/smoke.yaml", "--out", camp,
                "--workers", "1"], cwd=work, timeout=180)
    assert first.returncode == 0, first.stderr[-1000:]
    shutil.rmtree(camp / "cases")
    (camp / "cases").symlink_to(victim)
    r = hl(["campaign", tree / "configs/campaigns/smoke.yaml", "--out", camp, "--workers",
            "1", "--force"], cwd=work, timeout=180)
    assert_no_crash(r, tree)
    assert tree_state(victim) == before, "--force wrote or deleted through the cases/ link"


def test_export_refuses_to_overwrite_its_input(h5copy, tmp_path):
    before = h5copy.read_bytes()
    r = hl(["export", h5copy, "--uff", h5copy], cwd=tmp_path)
    assert_refused(r, tmp_path, h5copy.name)
    assert h5copy.read_bytes() == before, "the result file was overwritten"


def test_a_read_only_output_folder_is_refused_before_simulating(tree):
    """Exit 2 and one line naming the folder, before any run is simulated (no progress
    line) and within the refusal time."""
    out = tree / "work" / "ro_out"
    out.mkdir()
    run_args = ["run", tree / "configs/tests/test3.yaml", "--out", out, *CHEAP]
    if os.geteuid() != 0:
        out.chmod(0o555)
        r = hl(run_args, cwd=tree / "work")
    else:                        # root writes through modes: mount the folder read-only
        why = _can_mount()
        if why:
            pytest.skip(f"running as root and {why}: cannot make a folder read-only")
        script = (f'mount --bind "{out}" "{out}" && mount -o remount,bind,ro "{out}" && '
                  f'exec "$@"')
        r = proc.run(["unshare", "-m", "--propagation", "private", "sh", "-c", script, "sh",
                      *proc.hammerlab_argv(), *map(str, run_args)],
                     cwd=tree / "work", timeout_s=REFUSAL_S)
    assert_refused(r, tree, out.name)
    assert os.listdir(out) == []


_PROGRESS = re.compile(r"^\S.* run \d+/\d+: \d+ hits accepted")
FULL_DISK = textwrap.dedent("""
    set -u
    mount -t tmpfs -o size=3m tmpfs "$OUT" || exit 97
    "$@" --seed 1 > /dev/null 2> "$LOGS/first.err" || { echo first > "$LOGS/fail"; exit 98; }
    cp -a "$OUT/test3" "$LOGS/before"
    dd if=/dev/zero of="$OUT/filler" bs=16k > /dev/null 2>&1
    "$@" --seed 2 > /dev/null 2> "$LOGS/second.err"
    echo $? > "$LOGS/second.rc"
    ls -A "$OUT" > "$LOGS/listing"
    cp -a "$OUT/test3" "$LOGS/after" 2> /dev/null
    exit 0
""")


def test_a_full_disk_is_one_line_and_the_old_results_stay_intact(tree):
    """On a full 3 MB tmpfs the rerun is exit 2 with one error line (after its progress
    lines) naming the output folder; OUT/test3 from the first run is unchanged and no
    partial file is left."""
    why = _can_mount()
    if why:
        pytest.skip(f"no small file system to fill: {why} (an RLIMIT_FSIZE child gives "
                    "EFBIG, not a full disk)")
    out, logs = tree / "work" / "full_out", tree / "logs"
    out.mkdir()
    logs.mkdir()
    env = proc.child_env({"OUT": str(out), "LOGS": str(logs)})
    r = proc.run(["unshare", "-m", "--propagation", "private", "sh", "-c", FULL_DISK, "sh",
                  *proc.hammerlab_argv(), "run", str(tree / "configs/tests/test3.yaml"),
                  "--out", str(out), *CHEAP], cwd=tree / "work", timeout_s=180, env=env)
    first_err = (logs / "first.err").read_text() if (logs / "first.err").exists() else ""
    assert r.returncode == 0, f"setup failed ({r.returncode}): {first_err[-1000:]}"
    # the run simulates before it writes, so its progress lines may come first; then one
    # error line, the last one
    err = (logs / "second.err").read_text()
    rc = int((logs / "second.rc").read_text())
    errors = [x for x in err.splitlines() if x.strip() and not _PROGRESS.match(x)]
    bad = [f"exit {rc}, not 2"] if rc != 2 else []
    if "Traceback (most recent call last)" in err:
        bad.append(f"traceback: {oracle.traceback_signature(err)}")
    if len(errors) != 1:
        bad.append(f"{len(errors)} lines besides the progress lines, not 1: "
                   + " | ".join(x[:80] for x in errors[:3]))
    elif out.name not in errors[0] or len(errors[0].replace(str(tree), "")) > \
            oracle.MAX_LINE_CHARS:
        bad.append(f"the line does not name {out.name} in {oracle.MAX_LINE_CHARS} "
                   f"characters: {errors[0][:200]}")
    listing = (logs / "listing").read_text().split()
    if sorted(listing) != ["filler", "test3"]:
        bad.append(f"partial files left in OUT: {sorted(listing)}")
    if tree_state(logs / "before") != (tree_state(logs / "after")
                                       if (logs / "after").exists() else {}):
        bad.append("the old results in OUT/test3 changed or went")
    assert not bad, "\n".join(bad)


# ======================================================================= faults and integrity
def test_kill_9_of_a_campaign_parent_leaves_no_workers_behind(tree):
    """Workers, forkserver and resource tracker exit within a few seconds of the parent's
    death (they are watched here by pid and killed at the end if still alive)."""
    argv = proc.hammerlab_argv() + ["campaign", str(tree / "configs/campaigns/paper.yaml"),
                                    "--out", str(tree / "work" / "camp"), "--workers", "2"]
    p = subprocess.Popen(argv, cwd=tree / "work", env=proc.child_env(),
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
    watched: dict = {}
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and p.poll() is None:
            kids = proc.descendants(p.pid)
            for pid in kids:
                watched.setdefault(pid, proc._cmdline(pid))
            if len(kids) >= 3 and (tree / "work/camp/index.jsonl").exists():
                break
            time.sleep(0.05)
        assert p.poll() is None and len(watched) >= 2, "the campaign did not start workers"
        for pid in proc.descendants(p.pid):
            watched.setdefault(pid, proc._cmdline(pid))
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        deadline = time.monotonic() + PARENT_DEATH_GRACE_S
        alive = list(watched)
        while alive and time.monotonic() < deadline:
            time.sleep(0.1)
            alive = [pid for pid in watched if proc.alive(pid)
                     and proc._cmdline(pid) == watched[pid]]
        assert not alive, (f"{len(alive)} processes alive {PARENT_DEATH_GRACE_S:g} s after "
                           "the parent's kill -9: " +
                           "; ".join(f"{pid} {watched[pid][:70]}" for pid in alive))
    finally:
        for pid, cmd in watched.items():
            if proc.alive(pid) and proc._cmdline(pid) == cmd:
                os.kill(pid, signal.SIGKILL)


def _data_offset(path: Path, name: str) -> tuple[int, int]:
    """File offset and item size of the stored bytes of dataset ``name`` (contiguous, or
    its first chunk)."""
    with h5py.File(path, "r") as f:
        ds = f[name]
        off = ds.id.get_offset()
        if off is None:
            off = ds.id.get_chunk_info(0).byte_offset
        return off, ds.dtype.itemsize


def test_a_flipped_byte_in_a_dataset_is_reported_as_corrupt(h5copy, tmp_path):
    """One flipped low-order byte in frequency_hz (a value still plausible): inspect,
    report and export refuse with one line naming the file and the dataset."""
    name = "sections/test3/runs/run_01/frf/frequency_hz"
    off, size = _data_offset(h5copy, name)
    data = bytearray(h5copy.read_bytes())
    data[off + 100 * size] ^= 0x01
    h5copy.write_bytes(bytes(data))
    bad = []
    for cmd, extra in (("inspect", []), ("report", ["--out", tmp_path / "rep"]),
                       ("export", ["--uff", tmp_path / "x.uff"])):
        r = hl([cmd, h5copy, *extra], cwd=tmp_path)
        bad += [f"{cmd}: {x}" for x in problems_of_refusal(r, tmp_path, h5copy.name,
                                                            "frequency_hz")]
    assert not bad, "\n".join(bad)


def test_source_date_epoch_gives_byte_identical_result_files(tree):
    env = proc.child_env({"SOURCE_DATE_EPOCH": "1700000000"})
    files = []
    for i in (1, 2):
        out = tree / "work" / f"out{i}"
        r = _run_test3(tree, out, 4, env=env)
        assert r.returncode == 0, r.stderr[-1000:]
        files.append((out / "test3" / "test3.h5").read_bytes())
    assert files[0] == files[1], "same seed and SOURCE_DATE_EPOCH, different .h5 bytes"
