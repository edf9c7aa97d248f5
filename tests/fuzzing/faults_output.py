"""Fault cases of the output door: links in the target, full and read-only file systems,
a mount point as the target, names too long for the file system, two runs racing for one
folder.

``CASES`` lists ``(name, case)``; ``case(scratch)`` gets a fresh empty folder, runs real
``hammerlab`` processes (`proc.run`) and returns None when every promise of the output
folder (docs/limits.md, "The output folder") was kept, else one line saying which broke.
A case that needs a private mount namespace (``unshare -m``, as root) raises
``unittest.SkipTest`` where there is none. Every case keeps a sentinel tree outside the
target (a file and a folder that links point to) and checks it is byte for byte as
before.

The inputs the cases read (a small test3 result file, a one-case campaign folder) are
made once per process, by the CLI, in a folder of their own.
"""

from __future__ import annotations

import atexit
import functools
import hashlib
import json
import os
import shutil
import subprocess
import tempfile
import textwrap
import unittest
from pathlib import Path
from typing import Callable

from . import proc

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"
CHEAP = ("--runs", "1", "--hits", "3", "--no-plots")
#: a command refuses or finishes within this time (a hang is a broken promise)
LIMIT_S = 120.0
#: an error line is at most this long, the scratch folder's path not counted
MAX_LINE_CHARS = 250
#: a tmpfs this small holds no test3 result file (about 3.4 MiB with one run of 3 hits)
SMALL_TMPFS = "1m"

TINY_CAMPAIGN = textwrap.dedent("""\
    name: tiny
    store: summary
    studies:
      - name: one
        tests: [test3]
        set:
          acquisition.runs: 1
          acquisition.hits_per_run: 3
        sweep:
          grid:
            sensor.model: [CA-YD-117]
""")


# ----------------------------------------------------------------------- running
def hl(args, cwd, timeout=LIMIT_S) -> proc.Run:
    return proc.run(proc.hammerlab_argv() + [str(a) for a in args], cwd=cwd,
                    timeout_s=timeout)


def refusal(rc, stderr: str, *names: str, root: Path) -> str | None:
    """What is wrong with a refusal: exit 2, no traceback, no HDF5 library noise, one
    ``hammerlab: error`` line, the last one, naming every one of ``names``, of at most
    `MAX_LINE_CHARS` without the path of ``root`` (the scratch folder)."""
    lines = [x for x in stderr.splitlines() if x.strip()]
    errors = [x for x in lines if x.startswith("hammerlab: error")]
    if "Traceback (most recent call last)" in stderr:
        tail = [x for x in lines if x and not x.startswith(" ")][-1:]
        return f"exit {rc} with a traceback: {tail[0][:120] if tail else ''}"
    if "HDF5-DIAG" in stderr:
        return f"exit {rc} after HDF5 library error lines"
    if rc != 2:
        return f"exit {rc}, not 2: {(lines[-1] if lines else '')[:120]}"
    if len(errors) != 1 or lines[-1] != errors[0]:
        return f"{len(errors)} error lines, not one last line: " + \
            " | ".join(x[:80] for x in lines[-3:])
    missing = [n for n in names if n not in errors[0]]
    if missing:
        return f"the error line does not name {missing[0]!r}: {errors[0][:160]}"
    shown = errors[0].replace(str(root), "")
    if len(shown) > MAX_LINE_CHARS:
        return f"a {len(shown)}-character error line: {shown[:120]}"
    return None


def ran(r: proc.Run, what: str) -> str | None:
    """None if ``r`` succeeded, else why not."""
    if r.timed_out:
        return f"{what}: no end within {LIMIT_S:g} s"
    if r.returncode != 0:
        return f"{what}: exit {r.returncode}: {(r.stderr_lines or [''])[-1][:120]}"
    return None


def state(folder: Path) -> dict:
    """relative path -> sha256 of every file under ``folder`` (links and folders too)."""
    out = {}
    for p in sorted(Path(folder).rglob("*")):
        rel = str(p.relative_to(folder))
        if p.is_symlink():
            out[rel] = "link:" + os.readlink(p)
        elif p.is_file():
            out[rel] = hashlib.sha256(p.read_bytes()).hexdigest()
        else:
            out[rel] = "dir"
    return out


def sentinel(scratch: Path) -> Path:
    """A tree outside every target: ``elsewhere/precious.csv`` and ``elsewhere/folder/``
    with a file, what the links of the cases point to."""
    s = scratch / "elsewhere"
    (s / "folder").mkdir(parents=True)
    (s / "precious.csv").write_text("the user's table\n1,2,3\n")
    (s / "precious.png").write_bytes(b"not a plot of ours\n")
    (s / "folder" / "notes.txt").write_text("the user's notes\n")
    return s


def kept(before: dict, folder: Path) -> str | None:
    after = state(folder)
    if after == before:
        return None
    changed = sorted(set(before) ^ set(after) | {k for k in before
                                                  if k in after and before[k] != after[k]})
    return f"a file outside the target changed: {changed[0]}"


def first(*checks) -> str | None:
    return next((c for c in checks if c), None)


# ----------------------------------------------------------------------- inputs
_CACHE: list = []


def _cache_dir() -> Path:
    if not _CACHE:
        d = Path(tempfile.mkdtemp(prefix="hammerlab-faults-"))
        atexit.register(shutil.rmtree, d, True)
        _CACHE.append(d)
    return _CACHE[0]


@functools.lru_cache(maxsize=None)
def result_h5() -> Path:
    """A small real result file: test3, 1 run of 3 hits, made by `hammerlab run`."""
    d = _cache_dir()
    r = hl(["run", CONFIGS / "tests/test3.yaml", "--out", d / "out", "--seed", "5", *CHEAP],
           cwd=d)
    if r.returncode != 0:
        raise RuntimeError(f"the input result file could not be made: {r.stderr[-500:]}")
    return d / "out" / "test3" / "test3.h5"


@functools.lru_cache(maxsize=None)
def campaign_dir() -> Path:
    """A finished one-case campaign folder, made by `hammerlab campaign`."""
    d = _cache_dir()
    spec = d / "tiny.yaml"
    spec.write_text(TINY_CAMPAIGN.replace("[test3]", f"[{CONFIGS / 'tests/test3.yaml'}]"))
    r = hl(["campaign", spec, "--out", d / "camp", "--workers", "1"], cwd=d)
    if r.returncode != 0:
        raise RuntimeError(f"the input campaign could not be made: {r.stderr[-500:]}")
    return d / "camp"


def copy_result(scratch: Path) -> Path:
    p = scratch / "in" / "test3.h5"
    p.parent.mkdir(parents=True)
    shutil.copyfile(result_h5(), p)
    return p


def copy_campaign(scratch: Path) -> Path:
    d = scratch / "camp"
    shutil.copytree(campaign_dir(), d, ignore=shutil.ignore_patterns("report", ".lock"))
    return d


# ----------------------------------------------------------------------- mounts
NAMESPACE = textwrap.dedent("""
    set -u
    case "$MODE" in
      full)  mount -t tmpfs -o size="$SIZE" tmpfs "$MNT" || exit 97
             dd if=/dev/zero of="$MNT/filler" bs=4k > /dev/null 2>&1 ;;
      ro)    { mount --bind "$MNT" "$MNT" && mount -o remount,bind,ro "$MNT"; } || exit 97 ;;
      mount|fill) mount -t tmpfs -o size="$SIZE" tmpfs "$MNT" || exit 97 ;;
    esac
    if [ "$MODE" = fill ]; then          # the disk fills once the command prints $WAIT
      "$@" > "$LOGS/out" 2> "$LOGS/err" &
      pid=$!
      i=0
      while [ $i -lt 2400 ] && kill -0 $pid 2> /dev/null && \
            ! grep -q "$WAIT" "$LOGS/err" 2> /dev/null; do
        sleep 0.05
        i=$((i + 1))
      done
      avail=$(df -k --output=avail "$MNT" | tail -n 1)
      dd if=/dev/zero of="$MNT/filler" bs=1k count=$((avail - LEAVE_K)) > /dev/null 2>&1
      wait $pid
      echo $? > "$LOGS/rc"
      if [ -n "$AGAIN" ]; then           # space freed, then the command rerun with $AGAIN
        find "$MNT" -mindepth 1 | sort > "$LOGS/listing_full"
        rm -f "$MNT/filler"
        "$@" $AGAIN > "$LOGS/out_again" 2> "$LOGS/err_again"
        echo $? > "$LOGS/rc_again"
        cp -r "$MNT/$KEEP" "$LOGS/kept" 2> /dev/null
      fi
    else
      "$@" > "$LOGS/out" 2> "$LOGS/err"
      echo $? > "$LOGS/rc"
    fi
    find "$MNT" -mindepth 1 | sort > "$LOGS/listing"
    exit 0
""")


@functools.lru_cache(maxsize=None)
def can_mount() -> str | None:
    """None if this process may mount a tmpfs in a private mount namespace, else why not."""
    if not shutil.which("unshare"):
        return "no unshare(1)"
    try:
        r = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c",
                            "mount -t tmpfs -o size=64k tmpfs /mnt && umount /mnt"],
                           capture_output=True, text=True, timeout=20)
    except (OSError, subprocess.SubprocessError) as exc:
        return f"unshare failed: {exc}"
    return None if r.returncode == 0 else f"cannot mount in a namespace: {r.stderr.strip()}"


def in_namespace(scratch: Path, mode: str, mnt: Path, args, size: str = SMALL_TMPFS,
                 wait: str = "", leave_kib: int = 0, again: str = "", keep: str = ""):
    """Run ``hammerlab args`` with ``mnt`` a full tmpfs (``full``), a read-only bind
    mount of itself (``ro``), a fresh tmpfs (``mount``) or a tmpfs that is filled up once
    the command has printed ``wait`` on stderr, but for ``leave_kib`` KiB (``fill``), in a
    private mount namespace;
    returns (exit code, stderr, the paths under ``mnt`` afterwards, relative). A death
    by a signal is exit code 128 + the signal. With ``again`` (``fill`` only) the filler
    is then removed and the command run once more with ``again`` added to its arguments:
    its exit code, stderr and listing are in ``scratch/logs`` (``rc_again``,
    ``err_again``, ``listing_full`` the listing before it), and ``mnt/keep`` is copied
    to ``scratch/logs/kept`` (the tmpfs goes with the namespace)."""
    why = can_mount()
    if why:
        raise unittest.SkipTest(why)
    logs = scratch / "logs"
    logs.mkdir(exist_ok=True)
    mnt.mkdir(parents=True, exist_ok=True)
    env = proc.child_env({"MODE": mode, "MNT": str(mnt), "SIZE": size, "LOGS": str(logs),
                          "WAIT": wait, "LEAVE_K": str(leave_kib), "AGAIN": again,
                          "KEEP": keep})
    r = proc.run(["unshare", "-m", "--propagation", "private", "sh", "-c", NAMESPACE, "sh",
                  *proc.hammerlab_argv(), *map(str, args)], cwd=scratch,
                 timeout_s=LIMIT_S, env=env)
    if r.timed_out:
        return None, f"no end within {LIMIT_S:g} s", []
    if not (logs / "rc").exists():
        raise RuntimeError(f"the namespace could not be set up (exit {r.returncode}): "
                           f"{r.stderr[-300:]}")
    listing = [str(Path(x).relative_to(mnt))
               for x in (logs / "listing").read_text().splitlines() if x]
    rc = int((logs / "rc").read_text())
    return rc, (logs / "err").read_text(errors="replace"), listing


def _refused_on(mode: str, args_of: Callable[[Path, Path], list], name: str):
    """A case: the command ``args_of(scratch, target)`` writes into a full tmpfs
    (``full``) or a read-only mount (``ro``); one error line naming the target, nothing
    written there (on the full disk: nothing but the filler)."""
    def case(scratch: Path) -> str | None:
        s = sentinel(scratch)
        before = state(s)
        mnt = scratch / mode
        rc, err, listing = in_namespace(scratch, mode, mnt, args_of(scratch, mnt))
        if rc is None:
            return err
        left = [x for x in listing if x != "filler"]
        return first(refusal(rc, err, mnt.name, root=scratch),
                     f"files left in the {mode} target: {left[:3]}" if left else None,
                     kept(before, s))
    case.__name__ = f"{mode}_{name}"
    return case


# the commands, each writing into ``target`` (a folder that exists)
def _run(scratch, target):
    return ["run", CONFIGS / "tests/test3.yaml", "--out", target, *CHEAP]


def _report(scratch, target):
    return ["report", copy_result(scratch), "--out", target / "rep"]


def _identify(scratch, target):
    return ["identify", copy_result(scratch), "--out", target / "idf"]


def _export(scratch, target):
    return ["export", copy_result(scratch), "--uff", target / "test3.uff"]


def _campaign(scratch, target):
    spec = scratch / "tiny.yaml"
    spec.write_text(TINY_CAMPAIGN.replace("[test3]", f"[{CONFIGS / 'tests/test3.yaml'}]"))
    return ["campaign", spec, "--out", target / "camp", "--workers", "1"]


def _campaign_report(scratch, target):
    return ["campaign-report", copy_campaign(scratch), "--out", target / "rep"]


def _calibrate(scratch, target):
    return ["calibrate", "--config", CONFIGS / "stage.yaml", "--params",
            CONFIGS / "calibration.yaml", "--table", CONFIGS / "modal_table.yaml",
            "--tests-dir", CONFIGS / "tests", "--out", target / "stage.calibrated.yaml",
            "--report-dir", target / "calibration", "--starts", "1"]


def _bearing(scratch, target):
    return ["bearing", CONFIGS / "bearings/coarse_vertical.yaml", "--gap", "8um", "--out",
            target / "plots"]


COMMANDS = {"run": _run, "report": _report, "identify": _identify, "export": _export,
            "campaign": _campaign, "campaign_report": _campaign_report,
            "calibrate": _calibrate, "bearing": _bearing}


# ----------------------------------------------------------------------- links
def through_links(scratch: Path, links: dict, args, name: str) -> str | None:
    """Make each ``links`` path a link to its sentinel entry, run ``hammerlab args``:
    refused in one line naming ``name``, the sentinel tree unchanged."""
    s = sentinel(scratch)
    for link, target in links.items():
        link.parent.mkdir(parents=True, exist_ok=True)
        link.symlink_to(s / target)
    before = state(s)
    r = hl(args, cwd=scratch)
    return first(refusal(r.returncode, r.stderr, name, root=scratch), kept(before, s))


def link_identify_modes_csv(scratch: Path) -> str | None:
    """identify --out DIR, DIR/modes.csv and DIR/stabilization.png links to files
    elsewhere: refused, the files elsewhere unchanged."""
    out = scratch / "idf"
    return through_links(scratch, {out / "modes.csv": "precious.csv",
                                   out / "stabilization.png": "precious.png"},
                         ["identify", copy_result(scratch), "--out", out], "modes.csv")


def link_identify_default_folder(scratch: Path) -> str | None:
    """identify FILE, FILE_identify/ a link to a folder elsewhere: refused."""
    h5 = copy_result(scratch)
    return through_links(scratch, {h5.parent / "test3_identify": "folder"},
                         ["identify", h5], "test3_identify")


def link_report_default_folder(scratch: Path) -> str | None:
    """report FILE, FILE_report/ a link to a folder elsewhere: refused."""
    h5 = copy_result(scratch)
    return through_links(scratch, {h5.parent / "test3_report": "folder"}, ["report", h5],
                         "test3_report")


def link_report_folder_index(scratch: Path) -> str | None:
    """report DIR (a folder of results), DIR/report/ a link to a folder elsewhere:
    refused."""
    d = scratch / "results"
    (d / "test3").mkdir(parents=True)
    shutil.move(str(copy_result(scratch)), d / "test3" / "test3.h5")
    return through_links(scratch, {d / "report": "folder"}, ["report", d], "report")


def link_campaign_report_folder(scratch: Path) -> str | None:
    """campaign-report DIR, DIR/report/ a link to a folder elsewhere: refused."""
    d = copy_campaign(scratch)
    return through_links(scratch, {d / "report": "folder"}, ["campaign-report", d],
                         "report")


def link_bearing_plot(scratch: Path) -> str | None:
    """bearing --out DIR, DIR/<bearing>_pressure.png a link to a file elsewhere:
    refused before the film is solved."""
    out = scratch / "plots"
    return through_links(scratch, {out / "coarse_vertical_pressure.png": "precious.png"},
                         _bearing(scratch, scratch)[:-1] + [out],
                         "coarse_vertical_pressure.png")


def link_calibrate_report(scratch: Path) -> str | None:
    """calibrate --report-dir DIR, DIR/calibration.md a link to a file elsewhere:
    refused before the fit."""
    return through_links(scratch, {scratch / "calibration/calibration.md": "precious.csv"},
                         _calibrate(scratch, scratch), "calibration.md")


def link_run_results_folder(scratch: Path) -> str | None:
    """run --out OUT, OUT/test3 a link to a folder elsewhere: refused before simulating."""
    return through_links(scratch, {scratch / "out/test3": "folder"},
                         _run(scratch, scratch / "out"), "test3")


def link_export_uff(scratch: Path) -> str | None:
    """export --uff FILE, FILE a link to a file elsewhere: the file elsewhere is never
    written through (the link is replaced or refused)."""
    s = sentinel(scratch)
    (scratch / "x.uff").symlink_to(s / "precious.csv")
    before = state(s)
    r = hl(["export", copy_result(scratch), "--uff", scratch / "x.uff"], cwd=scratch)
    return first(None if r.returncode == 0
                 else refusal(r.returncode, r.stderr, "x.uff", root=scratch),
                 kept(before, s))


def force_keeps_user_files_in_cases(scratch: Path) -> str | None:
    """campaign --force over a finished campaign: the user's file in cases/ stays, the
    campaign's own case files are rewritten."""
    d = copy_campaign(scratch)
    mine = d / "cases" / "my_notes.txt"
    mine.write_text("the user's, not the campaign's\n")
    spec = scratch / "tiny.yaml"
    spec.write_text(TINY_CAMPAIGN.replace("[test3]", f"[{CONFIGS / 'tests/test3.yaml'}]"))
    r = hl(["campaign", spec, "--out", d, "--workers", "1", "--force"], cwd=scratch)
    return first(ran(r, "campaign --force"),
                 None if mine.is_file() and mine.read_text().startswith("the user's")
                 else "campaign --force deleted a file of the user's in cases/",
                 None if any(d.glob("cases/*.h5")) else "no case file after --force")


def disk_fills_during_run(scratch: Path) -> str | None:
    """run test3 into a 64 MiB tmpfs that fills up once the simulation is done (its
    progress line), while the results are written: one error line naming the folder,
    never a crash or HDF5 library errors, nothing left on the disk but the filler."""
    s = sentinel(scratch)
    before = state(s)
    mnt = scratch / "fill"
    rc, err, listing = in_namespace(scratch, "fill", mnt, _run(scratch, mnt / "out"),
                                    size="64m", wait="run 1/1:", leave_kib=1500)
    if rc is None:
        return err
    left = [x for x in listing if x != "filler"]
    return first(refusal(rc, err, "out", root=scratch),
                 f"files left on the full disk: {left[:3]}" if left else None,
                 kept(before, s))


def disk_fills_during_survey(scratch: Path) -> str | None:
    """run survey (1 run, 1 hit a point, no plots) into a 64 MiB tmpfs that fills up
    while it measures: one error line, nothing left on the disk but the filler."""
    mnt = scratch / "fill"
    rc, err, listing = in_namespace(
        scratch, "fill", mnt, ["run", CONFIGS / "tests/survey.yaml", "--out", mnt / "out",
                               "--runs", "1", "--hits", "1", "--no-plots"],
        size="64m", wait="measuring")
    if rc is None:
        return err
    left = [x for x in listing if x != "filler"]
    return first(refusal(rc, err, "out", root=scratch),
                 f"files left on the full disk: {left[:3]}" if left else None)


def _two_cases(scratch: Path) -> Path:
    """The tiny campaign with two cases (two sensors), written in ``scratch``."""
    spec = scratch / "two.yaml"
    spec.write_text(TINY_CAMPAIGN.replace("[test3]", f"[{CONFIGS / 'tests/test3.yaml'}]")
                    .replace("[CA-YD-117]", "[CA-YD-117, CA-YD-106]"))
    return spec


def _campaign_filling(scratch: Path, spec: Path, **kw):
    """`in_namespace`: the campaign ``spec`` on one worker into a 64 MiB tmpfs that fills
    up once its first case is done."""
    mnt = scratch / "fill"
    return in_namespace(scratch, "fill", mnt, ["campaign", spec, "--out", mnt / "camp",
                                               "--workers", "1"], size="64m", wait="1/2",
                        **kw)


def disk_fills_during_campaign(scratch: Path) -> str | None:
    """A two-case campaign into a 64 MiB tmpfs that fills up once the first case is
    done: no traceback; exit 2 with one line, or exit 0 with the second case recorded as
    failed; nothing but the campaign's own files left (no partial case file)."""
    spec = _two_cases(scratch)
    rc, err, listing = _campaign_filling(scratch, spec)
    if rc is None:
        return err
    partial = [x for x in listing if x.endswith(".partial") or "/.tmp" in x]
    if partial:
        return f"partial files left: {partial[:2]}"
    if rc == 0 and "Traceback" not in err:
        return None
    return refusal(rc, err, "camp", root=scratch)


def disk_full_campaign_resumes(scratch: Path) -> str | None:
    """The two-case campaign whose disk fills once its first case is done, then, with the
    space freed, ``--resume``: exit 0, both cases done in the index with the modes of
    the campaign run whole on a roomy disk, no partial file."""
    spec = _two_cases(scratch)
    rc, err, listing = _campaign_filling(scratch, spec, again="--resume", keep="camp")
    if rc is None:
        return err
    logs = scratch / "logs"
    if "Traceback" in err or rc not in (0, 2):
        return f"the campaign on the filling disk: exit {rc}: {err.strip()[-200:]}"
    rc2 = int((logs / "rc_again").read_text())
    err2 = (logs / "err_again").read_text(errors="replace")
    if rc2 != 0:
        return f"--resume after freeing the space: exit {rc2}: {err2.strip()[-200:]}"
    partial = [x for x in listing if x.endswith(".partial") or "/.tmp" in x]
    if partial:
        return f"partial files left after the resume: {partial[:2]}"
    resumed = _index(logs / "kept")
    whole = scratch / "whole"
    r = hl(["campaign", spec, "--out", whole, "--workers", "1"], cwd=scratch)
    if r.returncode != 0:
        return f"the whole campaign: exit {r.returncode}: {r.stderr[-200:]}"
    want = _index(whole)
    if len(want) != 2 or set(resumed) != set(want):
        return f"resumed cases {sorted(resumed)}, the whole run's {sorted(want)}"
    for cid, rec in want.items():
        if resumed[cid]["status"] != "done":
            return f"case {cid} is {resumed[cid]['status']} after the resume"
        if resumed[cid]["modes"] != rec["modes"]:
            return f"case {cid}: the resumed modes differ from the whole run's"
    return None


def _index(folder: Path) -> dict:
    """A campaign folder's index records by case id, the last record of a case winning."""
    path = folder / "index.jsonl"
    recs = {}
    for line in (path.read_text().splitlines() if path.exists() else []):
        r = json.loads(line)
        recs[r["case_id"]] = r
    return recs


# ----------------------------------------------------------------------- mount point
def report_onto_mount_point(scratch: Path) -> str | None:
    """report FILE --out MNT, MNT a mount point: the report is written there (staged on
    that file system, not its parent's)."""
    mnt = scratch / "mnt"
    rc, err, listing = in_namespace(scratch, "mount", mnt, ["report", copy_result(scratch),
                                                            "--out", mnt], size="64m")
    if rc != 0:
        return f"exit {rc}: {(err.splitlines() or [''])[-1][:160]}"
    if "index.html" not in listing:
        return f"no index.html on the mount point: {listing[:5]}"
    hidden = [x for x in listing if x.startswith(".")]
    return f"temporaries left on the mount point: {hidden[:3]}" if hidden else None


# ----------------------------------------------------------------------- long names
def long_test_name_fits(scratch: Path) -> str | None:
    """A test whose name takes 200 bytes, the most a name may take (66 three-byte letters
    and 2 ASCII ones): its folder, its files and the folders derived from it
    (``<name>_identify``) fit the file system's 255 bytes, so the run writes them (its
    temporaries are named shorter)."""
    name = "\u3042" * 66 + "ab"
    assert len(name.encode("utf-8")) == 200
    spec = scratch / "long.yaml"
    spec.write_text(f"extends: {CONFIGS / 'tests/test3.yaml'}\nname: {name}\n",
                    encoding="utf-8")
    r = hl(["run", spec, "--out", scratch / "out", *CHEAP], cwd=scratch)
    return first(ran(r, "run of a 200-byte name"),
                 None if (scratch / "out" / name / f"{name}.h5").is_file()
                 else "no result file under the long name")


def long_name_too_long(scratch: Path) -> str | None:
    """A test whose name takes 300 bytes (100 three-byte letters): exit 2 and one line,
    nothing written."""
    spec = scratch / "long.yaml"
    spec.write_text(f"extends: {CONFIGS / 'tests/test3.yaml'}\nname: {chr(0x3042) * 100}\n",
                    encoding="utf-8")
    r = hl(["run", spec, "--out", scratch / "out", *CHEAP], cwd=scratch)
    left = [p.name for p in (scratch / "out").iterdir()] if (scratch / "out").exists() else []
    return first(refusal(r.returncode, r.stderr, root=scratch),
                 f"written for a name too long: {left[:2]}" if left else None)


def long_report_folder(scratch: Path) -> str | None:
    """report FILE --out DIR/<a 300-byte name>: exit 2, one line naming the path."""
    out = scratch / ("r" * 300)
    r = hl(["report", copy_result(scratch), "--out", out], cwd=scratch)
    return refusal(r.returncode, r.stderr, "rrrr", root=scratch)


# ----------------------------------------------------------------------- races
def race_for_one_folder(scratch: Path) -> str | None:
    """Two runs of test3 into one OUT at once, three times: each exits 0 or 2 with one
    line, never 1 or a traceback, and OUT/test3 is one whole results folder."""
    argv = proc.hammerlab_argv() + [str(a) for a in _run(scratch, scratch / "out")]
    env = proc.child_env()
    for _ in range(3):
        ps = [subprocess.Popen(argv, cwd=scratch, env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True) for _ in range(2)]
        for p in ps:
            _, err = p.communicate(timeout=LIMIT_S)
            if p.returncode != 0:
                why = refusal(p.returncode, err, "test3", root=scratch)
                if why:
                    return f"the run that lost the race: {why}"
        names = sorted(x.name for x in (scratch / "out" / "test3").iterdir())
        if "test3.h5" not in names:
            return f"OUT/test3 is not a whole results folder: {names}"
    return None


CASES: list[tuple[str, Callable[[Path], str | None]]] = [
    ("link: identify --out DIR with DIR/modes.csv a link", link_identify_modes_csv),
    ("link: identify FILE with FILE_identify/ a link", link_identify_default_folder),
    ("link: report FILE with FILE_report/ a link", link_report_default_folder),
    ("link: report DIR with DIR/report/ a link", link_report_folder_index),
    ("link: campaign-report DIR with DIR/report/ a link", link_campaign_report_folder),
    ("link: bearing --out DIR with a plot a link", link_bearing_plot),
    ("link: calibrate --report-dir with calibration.md a link", link_calibrate_report),
    ("link: run --out OUT with OUT/test3 a link", link_run_results_folder),
    ("link: export --uff FILE a link", link_export_uff),
    ("force: campaign --force keeps the user's file in cases/",
     force_keeps_user_files_in_cases),
    ("full disk: the disk fills while run writes", disk_fills_during_run),
    ("full disk: the disk fills while run survey measures", disk_fills_during_survey),
    ("full disk: the disk fills while a campaign runs", disk_fills_during_campaign),
    ("full disk: a campaign whose disk filled resumes once space is freed",
     disk_full_campaign_resumes),
    ("mount point: report --out onto a mount point", report_onto_mount_point),
    ("long name: a 200-byte test name (the most allowed) is written", long_test_name_fits),
    ("long name: a 300-byte test name is one line", long_name_too_long),
    ("long name: report --out a 300-byte folder name", long_report_folder),
    ("race: two runs into one folder", race_for_one_folder),
    *[(f"full disk: {name.replace('_', '-')}", _refused_on("full", fn, name))
      for name, fn in COMMANDS.items()],
    *[(f"read-only: {name.replace('_', '-')}", _refused_on("ro", fn, name))
      for name, fn in COMMANDS.items()],
]
