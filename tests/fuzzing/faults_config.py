"""Fault cases of the config layer that a mutant file cannot express: special files with
a process behind them, links that lead to them from elsewhere, and a whole `extends`
chain of files each near the size limit.

Each case copies the shipped configs into its scratch folder, runs the real CLI and
checks the promise of docs/limits.md: one line on stderr naming the file, exit 2, within
`TIMEOUT_S`, nothing left running, nothing written.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from . import proc
from .oracle import CONFIGS, diff, snapshot

TIMEOUT_S = 20.0
CHEAP = ["--runs", "1", "--hits", "3", "--no-plots"]


def _tree(scratch: Path) -> Path:
    shutil.copytree(CONFIGS, scratch / "configs")
    (scratch / "work").mkdir()
    return scratch / "configs"


def _refused(scratch: Path, args: list[str], names: tuple[str, ...]) -> str | None:
    """Run ``hammerlab ARGS`` in ``scratch/work``: None if it refused in one line naming
    one of ``names`` with exit 2 and wrote nothing, else what it did instead."""
    before = snapshot(scratch)
    r = proc.run(proc.hammerlab_argv() + args, cwd=scratch / "work", timeout_s=TIMEOUT_S)
    changes = [c for c in diff(before, snapshot(scratch)) if "/__pycache__" not in c]
    lines = r.stderr_lines
    last = lines[-1].replace(str(scratch), "") if lines else "nothing on stderr"
    if r.timed_out:
        return f"still running after {TIMEOUT_S:g} s; last line: {last[:120]}"
    if r.returncode != 2:
        return f"exit {r.returncode} (signal {r.signal}): {last[:160]}"
    if len(lines) != 1:
        return f"{len(lines)} lines on stderr: {' | '.join(x[:60] for x in lines[:3])}"
    if not any(n in last for n in names):
        return f"names none of {', '.join(names)}: {last[:160]}"
    if r.leftover:
        return f"left {len(r.leftover)} processes running"
    if changes:
        return f"wrote {', '.join(changes[:3])}"
    if r.peak_rss_bytes > proc.GIB:
        return f"peak memory {r.peak_rss_bytes / 2 ** 20:.0f} MiB"
    return None


def fifo_with_a_writer(scratch: Path) -> str | None:
    """``extends:`` names a FIFO that a process keeps writing zeros into: a reader that
    opened it would read for ever."""
    cfg = _tree(scratch)
    fifo = cfg / "tests" / "stream.yaml"
    os.mkfifo(fifo)
    writer = subprocess.Popen([sys.executable, "-c",
                               "import sys\nwith open(sys.argv[1], 'wb') as f:\n"
                               "    while True: f.write(bytes(65536))\n", str(fifo)],
                              stderr=subprocess.DEVNULL)
    try:
        test3 = cfg / "tests" / "test3.yaml"
        test3.write_text(test3.read_text().replace("extends: common.yaml",
                                                   "extends: stream.yaml"))
        return _refused(scratch, ["run", str(test3), "--out", "out", *CHEAP],
                        ("test3.yaml", "stream.yaml"))
    finally:
        writer.kill()
        writer.wait()


def link_to_random_device(scratch: Path) -> str | None:
    """The config on the command line is a link to ``/dev/urandom`` (endless, and binary)."""
    cfg = _tree(scratch)
    os.symlink("/dev/urandom", cfg / "tests" / "random.yaml")
    return _refused(scratch, ["run", str(cfg / "tests" / "random.yaml"), "--out", "out",
                              *CHEAP], ("random.yaml",))


def link_elsewhere_to_a_sparse_file(scratch: Path) -> str | None:
    """``extends:`` names a link, outside the config tree, to a 64 GiB sparse file."""
    cfg = _tree(scratch)
    far = scratch / "elsewhere"
    far.mkdir()
    with open(far / "huge.yaml", "wb") as fh:
        fh.truncate(64 * 1024 ** 3)
    os.symlink(far / "huge.yaml", cfg / "tests" / "base.yaml")
    stage = cfg / "tests" / "test3.yaml"
    stage.write_text(stage.read_text().replace("extends: common.yaml", "extends: base.yaml"))
    return _refused(scratch, ["run", str(stage), "--out", "out", *CHEAP],
                    ("test3.yaml", "base.yaml"))


def chain_of_large_files(scratch: Path) -> str | None:
    """A chain of 31 files, each just under the file-size cap, each a 7 MiB comment and an
    ``extends``, then a value of the wrong kind at its end: refused, naming that file,
    within the run's memory bound (nothing grows with the chain's total size)."""
    cfg = _tree(scratch)
    tests = cfg / "tests"
    pad = ("# " + "x" * 1000 + "\n") * (7 * 1024)
    names = [f"big{i:02d}.yaml" for i in range(1, 31)]
    for a, b in zip(names, names[1:] + ["bad.yaml"]):
        (tests / a).write_text(f"extends: {b}\n" + pad)
    (tests / "bad.yaml").write_text("extends: common.yaml\nacquisition: {runs: many}\n")
    test3 = tests / "test3.yaml"
    test3.write_text(test3.read_text().replace("extends: common.yaml", f"extends: {names[0]}"))
    return _refused(scratch, ["run", str(test3), "--out", "out", "--no-plots"],
                    ("bad.yaml",))


CASES = [
    ("FIFO with a writer in extends", fifo_with_a_writer),
    ("config given as a link to /dev/urandom", link_to_random_device),
    ("extends through a link to a 64 GiB sparse file", link_elsewhere_to_a_sparse_file),
    ("extends chain of 31 files of 7 MiB", chain_of_large_files),
]
