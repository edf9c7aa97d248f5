"""The hostile-input fuzz in CI: a bounded, seeded sample of the mutants of
every shipped config kind, run through the real CLI two at a time, each judged by the
oracle (``tests/fuzzing/oracle.py``). ``bench/fuzz_cli.py`` runs the full set.

The first tests check the harness itself (determinism, coverage, an oracle that does
catch the failures it is meant to catch) so that a green fuzz run means something.
"""

from __future__ import annotations

import collections

import pytest

import fuzzing
from fuzzing import bounded, faults, oracle, proc
from fuzzing.generate import KIND_FILES
from fuzzing.mutant import ACCEPT, REJECT, Mutant
from fuzzing.oracle import CONFIGS

SEED = 11
SAMPLE_SIZE = 80
#: the mutation kinds, each present in the full set
ISSUE_KINDS = {"unknown_key", "missing_key", "renamed_key", "drop_unit", "wrong_unit",
               "misspelt_unit", "nan", "inf", "zero", "negative", "huge", "tiny", "wrong_type",
               "duplicate_key", "alias_bomb", "deep_nesting", "garbage", "bad_name",
               "bad_path", "absurd_size", "control", *bounded.CATEGORIES}
#: every config kind, the survey included (its file is edited by `fuzzing.bounded` only)
KINDS = set(KIND_FILES) | set(bounded.EXTRA_FILES)

ALL = fuzzing.generate(SEED)
SAMPLE = fuzzing.sample(ALL, SAMPLE_SIZE, SEED)


# ----------------------------------------------------------------------- the harness
def test_generator_is_deterministic():
    again = fuzzing.generate(SEED)
    assert [(m.id, m.content, m.argv) for m in again] == [(m.id, m.content, m.argv)
                                                          for m in ALL]
    assert [m.id for m in fuzzing.sample(again, SAMPLE_SIZE, SEED)] == [m.id for m in SAMPLE]


def test_full_set_covers_every_kind_file_and_mutation_of_the_issue():
    assert len(ALL) >= 1000
    files = {m.file for m in ALL}
    assert files == {f"configs/{rel}" for kinds in (KIND_FILES, bounded.EXTRA_FILES)
                     for rels in kinds.values() for rel in rels}
    assert ISSUE_KINDS <= {m.category for m in ALL}
    commands = collections.Counter(m.command for m in ALL)
    assert set(commands) == {"run", "modes", "campaign", "bearing", "calibrate"}
    for kind in KIND_FILES:
        outcomes = {m.expect for m in ALL if m.kind == kind}
        assert outcomes == {ACCEPT, REJECT}, kind
    for category in ("alias_bomb", "text_bomb", "wide_list", "special_file"):
        assert KINDS <= {m.kind for m in ALL if m.category == category}, category
    # the kinds whose name names a folder (a stage's name is a title; calibration has none)
    assert {m.kind for m in ALL if m.category == "long_name"} == {"test", "survey",
                                                                 "campaign", "bearing"}
    where = {m.keypath for m in ALL if m.kind == "campaign" and m.category == "alias_bomb"}
    assert {"studies[].set", "studies[].grid"} <= where
    specials = " ".join(m.description for m in ALL if m.category == "special_file")
    for what in ("fifo", "zero", "folder", "sparse", "big_text"):
        assert f"({what})" in specials, what


def test_special_files_are_made_as_named(tmp_path):
    oracle.make_special(tmp_path / "p", bounded.FIFO)
    oracle.make_special(tmp_path / "d", bounded.FOLDER)
    oracle.make_special(tmp_path / "s", "sparse:5000000000")
    oracle.make_special(tmp_path / "l", "link:/dev/zero")
    import stat
    assert stat.S_ISFIFO((tmp_path / "p").stat().st_mode) and (tmp_path / "d").is_dir()
    assert (tmp_path / "s").stat().st_size == 5_000_000_000
    assert (tmp_path / "s").stat().st_blocks * 512 < 2 ** 20      # nothing written
    assert stat.S_ISCHR((tmp_path / "l").stat().st_mode)


def test_every_mutant_changes_its_file_and_blames_a_real_file():
    names = {p.name for p in CONFIGS.rglob("*.yaml")}
    for m in ALL:
        made = {rel.rsplit("/", 1)[-1] for rel, _ in m.setup}
        if m.keypath.startswith("argv."):    # the command line names a special file
            assert any(made_name in " ".join(m.argv) for made_name in made), m.id
        else:
            assert m.content != (CONFIGS / m.file.removeprefix("configs/")).read_bytes(), \
                m.id
        assert set(m.blame) <= names | made | {"zero"}, m.id


def test_sample_spans_every_config_kind_and_both_outcomes():
    assert len(SAMPLE) == SAMPLE_SIZE == len({m.id for m in SAMPLE})
    assert {m.kind for m in SAMPLE} == KINDS
    assert {m.expect for m in SAMPLE} == {ACCEPT, REJECT}
    assert {m.category for m in SAMPLE} == {m.category for m in ALL}


def test_fault_cases_are_found_and_one_runs(tmp_path):
    cases = faults.discover()
    ids = [f"{m}:{n}" for m, n, _ in cases]
    assert len(ids) == len(set(ids)) and any(m == "faults_config" for m, _, _ in cases)
    assert all(callable(c) for _, _, c in cases)
    module, name, case = next(c for c in cases if "urandom" in c[1])
    assert faults.run_case(module, name, case, tmp_path / "case").ok
    broken = faults.run_case("self-test", "raises", lambda p: 1 / 0, tmp_path / "case")
    assert not broken.ok and "ZeroDivisionError" in broken.broken
    said = faults.run_case("self-test", "says", lambda p: "wrote\nthere", tmp_path / "c")
    assert said.broken == "wrote there" and not (tmp_path / "c").exists()


def _mutant(expect=REJECT, blame=("common.yaml",), keys=("seed",)) -> Mutant:
    return Mutant("self-test", "test", "nan", "configs/tests/common.yaml", b"", ("run",),
                  expect, blame, keys)


def _run(code=2, stderr="", timed_out=False, rss=0, signal=None, leftover=()) -> proc.Run:
    return proc.Run(("x",), code, signal, timed_out, False, 1.0, rss, "", stderr, leftover)


GOOD_LINE = "hammerlab: error: /sb/configs/tests/common.yaml: seed: not finite (got nan)\n"


@pytest.mark.parametrize("run, changes, check", [
    (_run(1, "Traceback (most recent call last):\n  File \"/x/hammerlab/configio.py\", "
             "line 171, in number\nValueError: cannot convert float NaN to integer\n"), (),
     "traceback"),
    (_run(None, "", timed_out=True, signal=9), (), "hang"),
    (_run(0, ""), (), "accepted"),
    (_run(2, GOOD_LINE + GOOD_LINE), (), "lines"),
    (_run(2, "hammerlab: error: /sb/configs/tests/test3.yaml: seed: not finite\n"), (), "file"),
    (_run(2, "hammerlab: error: /sb/configs/tests/common.yaml: not finite\n"), (), "key"),
    (_run(2, "hammerlab: error: common.yaml: seed: bad (got '" + "x" * 400 + "')\n"), (),
     "long"),
    (_run(2, GOOD_LINE), ("+work/out",), "wrote"),
    (_run(2, GOOD_LINE, rss=2 * proc.GIB), (), "memory"),
    (_run(2, GOOD_LINE, leftover=((123, "python -c forkserver"),)), (), "processes"),
    (_run(1, "hammerlab: error: drawing failed\n"), (), "exit"),
])
def test_oracle_catches_each_broken_promise(run, changes, check, tmp_path):
    found = {f.check for f in oracle.judge(_mutant(), run, changes, tmp_path)}
    assert check in found


def test_oracle_passes_a_clean_refusal_and_a_clean_run(tmp_path):
    assert oracle.judge(_mutant(), _run(2, GOOD_LINE), (), tmp_path) == []
    ok_run = _run(0, "test3 run 1/1: 3 hits accepted of 3\n")
    assert oracle.judge(_mutant(ACCEPT), ok_run, ("+work/out/test3",), tmp_path) == []
    found = {f.check for f in oracle.judge(_mutant(ACCEPT), ok_run, ("+work/stray.txt",),
                                           tmp_path)}
    assert found == {"wrote"}
    found = {f.check for f in oracle.judge(_mutant(ACCEPT), _run(2, GOOD_LINE), (), tmp_path)}
    assert found == {"refused"}


def test_process_watch_kills_a_hang_with_its_group_and_reads_peak_memory(tmp_path):
    import sys
    script = ("import os, time\nif os.fork() == 0:\n    time.sleep(60)\n"
              "x = bytearray(200 * 2**20)\nx[::4096] = b'1' * len(x[::4096])\ntime.sleep(60)\n")
    r = proc.run([sys.executable, "-c", script], cwd=tmp_path, timeout_s=2.0)
    assert r.timed_out and r.signal == 9
    assert 1.9 < r.elapsed_s < 10
    assert r.peak_rss_bytes > 200 * 2 ** 20
    assert r.leftover == ()          # the forked sleeper went with the group


# ----------------------------------------------------------------------- the fuzz sample
@pytest.fixture(scope="module")
def verdicts(tmp_path_factory):
    """Every sampled mutant run once, two at a time (2 cores)."""
    return {v.mutant.id: v for v in oracle.run_all(SAMPLE, tmp_path_factory.mktemp("fuzz"),
                                                   workers=2)}


@pytest.mark.parametrize("mutant_id", [m.id for m in SAMPLE])
def test_mutant_keeps_the_promise(verdicts, mutant_id):
    v = verdicts[mutant_id]
    assert v.ok, v.explain()
