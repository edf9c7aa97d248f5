"""The oracle, applied to every run of a mutant.

For every run: no traceback, no exit code other than 0 and 2, no death by signal, no hang
(`mutant.REJECT_TIMEOUT_S` before the refusal), peak resident memory under
`MAX_RSS_BYTES`, no processes left behind. For a mutant that must be refused: exit 2,
exactly one line on stderr of at most `MAX_LINE_CHARS` (the sandbox path not counted),
naming the file that holds the value (and the key where there is one), and nothing
written anywhere in the sandbox. For a control mutant: exit 0, and writes only inside the
output folder.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path

from . import proc
from .mutant import ACCEPT, REJECT, SANDBOX, Mutant

ROOT = Path(__file__).resolve().parents[2]
CONFIGS = ROOT / "configs"

MAX_RSS_BYTES = proc.GIB
#: "about 200 characters", counted without the sandbox's own path
MAX_LINE_CHARS = 250


@dataclass(frozen=True)
class Failure:
    """One broken promise: ``check`` is the class, ``signature`` groups failures of one
    cause across mutants, ``detail`` is what this run did."""

    check: str
    signature: str
    detail: str


@dataclass(frozen=True)
class Verdict:
    mutant: Mutant
    run: proc.Run
    changes: tuple
    failures: tuple

    @property
    def ok(self) -> bool:
        return not self.failures

    def explain(self) -> str:
        m, r = self.mutant, self.run
        head = (f"{m.id}: {m.description} [expect {m.expect}; exit {r.returncode}, "
                f"signal {r.signal}, {r.elapsed_s:.1f} s, {r.peak_rss_bytes / 2**20:.0f} MiB]")
        body = [f"  - {f.check}: {f.detail}" for f in self.failures]
        return "\n".join([head, *body])


# ----------------------------------------------------------------------- sandbox
def make_sandbox(root: Path, mutant: Mutant) -> Path:
    """A fresh copy of the shipped configs tree with the mutant written in it; the run's
    working folder is ``work/`` and its output folder ``work/out`` (not created)."""
    sb = Path(root) / ("sb-" + hashlib.sha1(mutant.id.encode()).hexdigest()[:10])
    if sb.exists():
        shutil.rmtree(sb)
    shutil.copytree(CONFIGS, sb / "configs")
    (sb / "work").mkdir()
    for rel, data in (*mutant.setup, (mutant.file, mutant.content)):
        target = sb / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(data, str):
            make_special(target, data.replace(SANDBOX, str(sb)))
        else:
            target.write_bytes(data.replace(SANDBOX.encode(), str(sb).encode()))
    return sb


def make_special(target: Path, token: str) -> None:
    """A file that bytes cannot describe: ``fifo`` (a named pipe), ``folder``,
    ``sparse:<bytes>`` (a file of that size with no data written) or ``link:<target>``."""
    if token == "fifo":
        os.mkfifo(target)
    elif token == "folder":
        target.mkdir()
    elif token.startswith("sparse:"):
        with open(target, "wb") as fh:
            fh.truncate(int(token.split(":", 1)[1]))
    elif token.startswith("link:"):
        os.symlink(token.split(":", 1)[1], target)
    else:
        raise ValueError(f"unknown special file {token!r}")


def snapshot(folder: Path) -> dict:
    """Every entry under ``folder``: relative path -> (type, size, mtime_ns, mode, target)."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(folder, followlinks=False):
        for name in dirnames + filenames:
            p = os.path.join(dirpath, name)
            st = os.lstat(p)
            link = os.readlink(p) if os.path.islink(p) else ""
            kind = "l" if link else ("d" if os.path.isdir(p) else "f")
            out[os.path.relpath(p, folder)] = (kind, st.st_size if kind == "f" else 0,
                                               st.st_mtime_ns if kind == "f" else 0,
                                               st.st_mode, link)
    return out


def diff(before: dict, after: dict) -> tuple:
    """Changes as ``+path`` (new), ``-path`` (gone), ``~path`` (modified)."""
    out = [f"+{p}" for p in after if p not in before]
    out += [f"-{p}" for p in before if p not in after]
    out += [f"~{p}" for p in before if p in after and before[p] != after[p]]
    return tuple(sorted(out, key=lambda c: c[1:]))


def argv_for(mutant: Mutant, sb: Path) -> list[str]:
    fill = {"configs": str(sb / "configs"), "out": str(sb / "work" / "out"),
            "work": str(sb / "work"), "sandbox": str(sb)}
    return [a.format(**fill) if "{" in a else a for a in mutant.argv]


def run_mutant(mutant: Mutant, root: Path, keep: bool = False) -> Verdict:
    """Build the mutant's sandbox under ``root``, run its command, judge the run."""
    sb = make_sandbox(root, mutant)
    try:
        before = snapshot(sb)
        r = proc.run(proc.hammerlab_argv() + argv_for(mutant, sb), cwd=sb / "work",
                     timeout_s=mutant.timeout_s)
        changes = diff(before, snapshot(sb))
        return Verdict(mutant, r, changes, tuple(judge(mutant, r, changes, sb)))
    finally:
        if not keep:
            shutil.rmtree(sb, ignore_errors=True)


# ----------------------------------------------------------------------- judging
_TB_FRAME = re.compile(r'^\s*File "(?P<file>[^"]+)", line (?P<line>\d+), in (?P<func>\S+)')
_TB_LAST = re.compile(r"^(?P<exc>[A-Za-z_][\w.]*(?:Error|Exception|Exit|Interrupt|Warning|"
                      r"Iteration|error))(?::|$)")
_YAML_NAME = re.compile(r"[\w.+-]{1,200}\.(?:ya?ml|h5|uff)\b")


def traceback_signature(stderr: str) -> str:
    """``ExcType at hammerlab/pkg/module.py:LINE (function)``: the innermost frame in
    hammerlab's own code (or the innermost frame at all) of the last traceback."""
    lines = stderr.splitlines()
    start = max(i for i, line in enumerate(lines) if line.startswith("Traceback"))
    frames, exc = [], "?"
    for line in lines[start:]:
        m = _TB_FRAME.match(line)
        if m:
            frames.append(m)
            continue
        m2 = _TB_LAST.match(line)
        if m2:
            exc = m2.group("exc").rsplit(".", 1)[-1]
    own = [f for f in frames if "/hammerlab/" in f.group("file")
           and "/tests/" not in f.group("file")]
    f = (own or frames or [None])[-1]
    if f is None:
        return f"{exc}"
    path = f.group("file")
    path = path[path.rfind("/hammerlab/") + 1:] if "/hammerlab/" in path else Path(path).name
    return f"{exc} at {path}:{f.group('line')} ({f.group('func')})"


def normalise(text: str, sb: Path | str | None = None) -> str:
    """A message with its particulars removed, so that one cause reads the same across
    mutants: sandbox path, quoted values, numbers, random suffixes."""
    text = text[:400]               # regexes below must stay linear on a 4 MB echo
    if sb:
        text = text.replace(str(sb), "<sb>")
    text = re.sub(r"\(got .*\)\s*$", "(got …)", text)
    text = re.sub(r"'[^']*'|\"[^\"]*\"", "'…'", text)
    text = re.sub(r"(?<![\w.])[-+]?\d[\d.eE+-]*", "#", text)
    text = re.sub(r"tmp-[\w]+|old-\d+|\.partial\b|\.[\w]{8}\.partial", "*", text)
    return text[:110]


def _error_line(run: proc.Run) -> str:
    lines = run.stderr_lines
    return lines[-1] if lines else ""


def judge(m: Mutant, r: proc.Run, changes: tuple, sb: Path) -> list[Failure]:
    """Every promise that this run broke."""
    out: list[Failure] = []
    err_line = _error_line(r)
    shown = err_line.replace(str(sb), "")
    if "Traceback (most recent call last)" in r.stderr:
        sig = traceback_signature(r.stderr)
        out.append(Failure("traceback", f"traceback: {sig}", sig))
    if r.timed_out:
        last = normalise(err_line, sb) if err_line else "no output"
        out.append(Failure("hang", f"hang (> {m.timeout_s:g} s) [{m.category}]: {last}",
                           f"killed after {r.elapsed_s:.1f} s; last stderr: {shown[:160]}"))
    elif r.memory_killed:
        out.append(Failure("memory", "memory: stopped at the safety limit",
                           f"group above {proc.RSS_KILL_BYTES / proc.GIB:g} GiB"))
    elif r.signal is not None:
        out.append(Failure("signal", f"killed by signal {r.signal}", shown[:160]))
    if r.peak_rss_bytes > MAX_RSS_BYTES and not r.memory_killed:
        out.append(Failure("memory", "memory: peak RSS above 1 GiB",
                           f"{r.peak_rss_bytes / 2**20:.0f} MiB"))
    if r.leftover:
        out.append(Failure("processes", "processes left running after exit",
                           "; ".join(f"{pid} {cmd[:60]}" for pid, cmd in r.leftover[:3])))
    code = r.returncode
    has_tb = any(f.check == "traceback" for f in out)
    ended = code is not None and not r.timed_out
    if m.expect == REJECT:
        if ended and code == 0:
            out.append(Failure("accepted", f"accepted nonsense: {m.kind} {m.keypath or m.category}"
                                           f" ({m.category})", "exit 0"))
        elif ended and code == 2:
            out += _judge_line(m, r, sb)
        elif ended and not has_tb:
            out.append(Failure("exit", f"exit {code}: {normalise(err_line, sb)}", shown[:200]))
        if changes:
            pat = sorted({normalise(c, sb).split("/")[0] + "/" + "/".join(
                normalise(c, sb).split("/")[1:3]) for c in changes})
            out.append(Failure("wrote", f"wrote on error: {pat[0]}",
                               ", ".join(changes[:4]) + (" ..." if len(changes) > 4 else "")))
    else:
        if ended and code == 2:
            out.append(Failure("refused", f"refused a valid config ({m.category}): "
                                          f"{normalise(err_line, sb)}", shown[:200]))
        elif ended and code != 0 and not has_tb:
            out.append(Failure("exit", f"exit {code}: {normalise(err_line, sb)}", shown[:200]))
        outside = [c for c in changes
                   if not any(c[1:] == w or c[1:].startswith(w + "/") for w in m.allowed_writes)]
        if outside:
            out.append(Failure("wrote", "wrote outside the output folder",
                               ", ".join(outside[:4])))
    return out


def _judge_line(m: Mutant, r: proc.Run, sb: Path) -> list[Failure]:
    out = []
    lines = r.stderr_lines
    line = lines[-1] if lines else ""
    shown = line.replace(str(sb), "")
    tmpl = normalise(line, sb)
    if len(lines) != 1:
        first = normalise(lines[0], sb) if lines else "nothing"
        out.append(Failure("lines", f"stderr has {len(lines)} lines, not 1: {first[:70]}",
                           " | ".join(x.replace(str(sb), "")[:90] for x in lines[:3])))
    if len(shown) > MAX_LINE_CHARS:
        out.append(Failure("long", f"error line too long: {tmpl[:70]}",
                           f"{len(shown)} characters: {shown[:120]}..."))
    named = {Path(n).name for n in _YAML_NAME.findall(line[:2000])}
    if m.blame and not any(b in named for b in m.blame):
        what = ", ".join(sorted(named)) if named else "no file"
        out.append(Failure("file", f"names {what} for a value in {' or '.join(m.blame)}",
                           shown[:200]))
    if m.keys and not any(k in shown for k in m.keys):
        out.append(Failure("key", f"key not named: {tmpl[:80]}",
                           f"expected one of {', '.join(m.keys)}: {shown[:160]}"))
    return out


def run_all(mutants, root: Path, workers: int = 2, progress=None) -> list[Verdict]:
    """Run ``mutants`` on ``workers`` threads (each runs one child process at a time)."""
    from concurrent.futures import ThreadPoolExecutor
    Path(root).mkdir(parents=True, exist_ok=True)
    results = []
    with ThreadPoolExecutor(max_workers=workers) as ex:
        for v in ex.map(lambda mu: run_mutant(mu, root), mutants):
            results.append(v)
            if progress:
                progress(v)
    return results


__all__ = ["ACCEPT", "REJECT", "Failure", "Verdict", "run_mutant", "run_all", "judge",
           "make_sandbox", "make_special", "snapshot", "diff", "normalise", "traceback_signature"]
