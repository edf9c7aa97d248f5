"""Results folders: written whole, swapped in atomically, never touching what is not ours.

`hammerlab run` writes each test into ``OUT/<test>/``. The policy (docs/limits.md):

* the folder is written under a hidden temporary name in ``OUT`` and then swapped in with
  one atomic exchange (Linux ``renameat2(RENAME_EXCHANGE)``), so at every instant
  ``OUT/<test>`` is either the complete old folder or the complete new one; where the
  exchange is not available (macOS, an old kernel or file system, no ctypes), the old
  folder is renamed aside just before the new one takes its name (a window of two renames
  in which ``OUT/<test>`` is missing; the old folder is put back if the second fails);
* every folder hammerlab writes lists its files in `MANIFEST`. Files in an existing
  results folder that hammerlab did not write (a notebook beside the results) are never
  deleted: without ``--force`` the run refuses before it simulates; with ``--force`` they
  are moved into the new folder;
* symbolic links are not followed inside ``OUT``: a link at ``OUT/<test>`` (dangling or
  not) is refused, never replaced or written through. ``OUT`` itself, which the user
  names, may be a link;
* temporaries left by a killed run (``.<test>.tmp-<pid>-*``, ``.<test>.old-<pid>-*``) are
  removed by the next run once their process is gone;
* before anything is simulated, ``OUT`` must be writable and hold the estimated size of the
  results; a disk that fills up anyway is one error line, the old results intact.

`staged` is the one writer of folders: the results folders above (``whole=True``,
`write_folder`) and the folders of ``report``, ``identify``, ``campaign-report``,
``calibrate --report-dir`` and ``bearing --out`` (``whole=False``: such a folder may be
one of the user's that holds other files, so the new files are staged in a hidden folder
inside it, on its own file system even where it is a mount point, and move in one by one,
each atomically, once all are written; a link at any of their names is refused before
anything moves, and nothing else there is touched).

What the system refuses while writing (a full disk, a read-only file system, no
permission, a name longer than 255 bytes) is one line naming the path
(`environment_error`, which the CLI's ``main`` applies to any such OSError); the
temporaries go, so no partial file is left.
"""

from __future__ import annotations

import contextlib
import errno
import json
import os
import re
import shutil
import sys
import tempfile
from glob import escape as glob_escape
from pathlib import Path

from .atomic import temp_stem, umask_mode
from .errors import InputError
from .limits import human_bytes

__all__ = ["MANIFEST", "KNOWN_OUTPUTS", "prepare_root", "check_target", "clean_stale",
           "in_results_folder", "derived_folder",
           "new_temp", "write_manifest", "commit", "disk_full_error", "is_disk_full",
           "exchange", "undo_root", "pid_alive", "staged", "write_folder",
           "environment_error", "refuse_link", "refuse_links", "check_free",
           "named_target", "SPACE_MARGIN"]

MANIFEST = ".hammerlab-manifest.json"
#: what a results folder of `hammerlab run` holds when it has no manifest (older versions)
KNOWN_OUTPUTS = ("summary.csv", "frf.csv", "hits.csv", "modes.csv", "frf.png", "force.png",
                 "stabilization.png", "report")
SPACE_MARGIN = 1.25                # free space wanted over the estimate

_AT_FDCWD = -100
_RENAME_EXCHANGE = 2
_TEMP = re.compile(r"^\.(?P<name>.+)\.(?:tmp|old)-(?P<pid>\d+)-")


def _renameat2():
    """libc's ``renameat2`` with its argument types, or None where there is none: not
    Linux, no ctypes, a libc without it (glibc before 2.28, musl)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        import ctypes
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (ImportError, OSError, TypeError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                   ctypes.c_uint]
    return fn


def exchange(a: Path, b: Path) -> bool:
    """Swap two paths atomically (renameat2 RENAME_EXCHANGE); False where unsupported."""
    fn = _renameat2()
    if fn is None:
        return False
    import ctypes
    rc = fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE)
    if rc == 0:
        return True
    err = ctypes.get_errno()
    if err in (errno.ENOSYS, errno.EINVAL, errno.ENOTSUP, errno.EOPNOTSUPP):
        return False
    raise OSError(err, os.strerror(err), str(b))


#: what the system says when the output cannot be written, in words for the user
_ENVIRONMENT = {errno.ENOSPC: "the disk is full", errno.EDQUOT: "the disk quota is exceeded",
                errno.EROFS: "the file system is read-only",
                errno.EACCES: "permission denied", errno.EPERM: "permission denied",
                errno.ENAMETOOLONG: "the name is too long for the file system (at most 255 "
                                    "bytes a name)",
                errno.EXDEV: "the output spans two file systems"}
#: the same causes as the HDF5 library words them (its errors carry no errno)
_HDF5_WORDS = (("no space left", errno.ENOSPC), ("disk quota", errno.EDQUOT),
               ("read-only file system", errno.EROFS), ("permission denied", errno.EACCES),
               ("file name too long", errno.ENAMETOOLONG))


def environment_error(exc: BaseException) -> InputError | None:
    """The one error line for an output that the environment refused (a full disk, a
    read-only file system, no permission, a name too long), naming the path the system
    names; None for any other error, which stays what it is."""
    if not isinstance(exc, OSError):
        return None
    code = exc.errno if exc.errno in _ENVIRONMENT else None
    if code is None:
        text = str(exc).lower()
        code = next((c for words, c in _HDF5_WORDS if words in text), None)
    if code is None:
        return None
    path = exc.filename
    shown = os.fsdecode(path) if path else None
    if shown and code == errno.ENAMETOOLONG:
        shown = _elided(shown)
    if code in (errno.ENOSPC, errno.EDQUOT):
        free = _free_bytes(Path(path)) if path else float("nan")
        why = f"{_ENVIRONMENT[code]} ({human_bytes(free)} free)" if free == free \
            else _ENVIRONMENT[code]
    else:
        why = _ENVIRONMENT[code]
    return InputError(f"cannot write: {why}; nothing of it was kept", file=shown)


def _elided(path: str, keep: int = 24) -> str:
    """``path`` with every name longer than 64 bytes shown by its ends and its length
    (a 300-byte name would fill the error line)."""
    def short(name: str) -> str:
        n = len(os.fsencode(name))
        return name if n <= 64 else f"{name[:keep]}...{name[-keep:]} ({n} bytes)"
    return "/".join(short(x) for x in path.split("/"))


def refuse_link(path) -> None:
    """An InputError if ``path`` is a symbolic link (dangling or not): hammerlab never
    writes through, replaces or deletes a link inside its output."""
    if Path(path).is_symlink():
        raise InputError("is a symbolic link; hammerlab does not write through links in "
                         "its output (remove it or choose another --out)", key="--out",
                         value=str(path))


def refuse_links(folder, names) -> None:
    """`refuse_link` for each of ``names`` in ``folder``: the files a command is about to
    write, checked before it computes them."""
    for name in names:
        refuse_link(Path(folder) / name)


def named_target(path) -> Path:
    """A folder the user named (``--out DIR``): a link there is followed once, to the
    folder it names, which is then written like any other (links inside it refused)."""
    path = Path(path)
    return path.resolve() if path.is_symlink() else path


def check_free(path, need_bytes: int) -> None:
    """Before a file of exactly ``need_bytes`` is written at ``path``: an InputError naming
    it if its file system has less free space than that (no margin: the size is exact)."""
    free = _free_bytes(Path(path).parent)
    if free == free and free < need_bytes:
        raise InputError(f"not enough free disk space: the file needs {human_bytes(need_bytes)}"
                         f" ({need_bytes} B), {human_bytes(free)} are free; nothing was "
                         f"written", file=str(path))


def is_disk_full(exc: BaseException) -> bool:
    if isinstance(exc, OSError) and exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return True
    text = str(exc).lower()
    return "no space left" in text or "disk quota" in text


def disk_full_error(where: Path, need_bytes: float | None = None) -> InputError:
    free = _free_bytes(where)
    need = f"; the results need about {human_bytes(need_bytes)}" if need_bytes else ""
    return InputError(f"the disk is full ({human_bytes(free)} free{need}); nothing was "
                      f"replaced", key="--out", value=str(where))


def _free_bytes(where: Path) -> float:
    p = Path(where)
    while not p.exists() and p != p.parent:
        p = p.parent
    try:
        return float(shutil.disk_usage(p).free)
    except OSError:
        return float("nan")


def prepare_root(out: Path, need_bytes: float = 0.0) -> Path:
    """Create ``OUT`` if needed and check, before anything runs, that it is a writable
    folder with room for about ``need_bytes``."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("exists and is not a folder", key="--out", value=str(out))
    if out.is_symlink() and not out.exists():
        raise InputError("is a dangling symbolic link", key="--out", value=str(out))
    created = []
    p = out
    while not p.exists():
        created.append(p)
        p = p.parent
    CREATED[out] = created
    try:
        out.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=out, prefix=".hammerlab-write-test-")
        os.close(fd)
        os.unlink(probe)
    except PermissionError:
        undo_root(out)
        raise InputError("the output folder is not writable", key="--out",
                         value=str(out)) from None
    except OSError as exc:
        undo_root(out)
        if is_disk_full(exc):
            raise disk_full_error(out, need_bytes) from None
        if exc.errno == errno.EROFS:
            raise InputError("the output folder is on a read-only file system", key="--out",
                             value=str(out)) from None
        raise InputError(f"cannot write in the output folder: {exc.strerror or exc}",
                         key="--out", value=str(out)) from None
    free = _free_bytes(out)
    if need_bytes and free == free and free < SPACE_MARGIN * need_bytes:
        undo_root(out)
        raise InputError(f"not enough free disk space: the results need about "
                         f"{human_bytes(need_bytes)}, with the margin of x {SPACE_MARGIN:g} "
                         f"that a run wants {human_bytes(SPACE_MARGIN * need_bytes)}, and "
                         f"{human_bytes(free)} are free", key="--out", value=str(out))
    return out


#: the folders `prepare_root` created, per output folder (removed again on failure)
CREATED: dict = {}


def undo_root(out: Path) -> None:
    """Remove the (still empty) folders `prepare_root` created for ``out``: a failed run
    leaves nothing behind."""
    for p in CREATED.pop(Path(out), []):
        try:
            p.rmdir()
        except OSError:
            break


def _ours(folder: Path) -> set[str] | None:
    """Names hammerlab wrote in ``folder`` (its manifest), None without a manifest."""
    m = folder / MANIFEST
    if not m.is_file() or m.is_symlink():
        return None
    try:
        data = json.loads(m.read_text(encoding="utf-8"))
        return set(data["files"]) | {MANIFEST}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def in_results_folder(path) -> bool:
    """True when ``path`` is a file of a results folder that `write_folder` wrote (its
    manifest lists it): a folder the next run of that test replaces whole."""
    path = Path(path)
    ours = _ours(path.parent)
    return ours is not None and path.name in ours


def derived_folder(path, suffix: str) -> Path:
    """The default folder of what a command derives from the file ``path`` (``report``:
    ``_report``, ``identify``: ``_identify``): beside the results folder that holds
    ``path`` (``OUT/test3/test3.h5`` -> ``OUT/test3_report/``), since the next run of the
    test replaces that folder whole; next to any other file (``FILE_report/``)."""
    path = Path(path)
    if in_results_folder(path):
        return path.parent.with_name(path.parent.name + suffix)
    return path.with_name(path.stem + suffix)


def foreign_files(folder: Path, name: str) -> list[str]:
    """Entries of an existing results folder that hammerlab did not write. A review
    folder ``<name>_report`` or ``<name>_identify`` inside it (what ``report`` and
    ``identify`` wrote there before they wrote beside the folder) is the user's: kept
    like their other files (a manual pick may be in it)."""
    ours = _ours(folder)
    if ours is None:
        ours = set(KNOWN_OUTPUTS) | {f"{name}.h5", f"{name}.uff", MANIFEST}
    # what `export --uff` writes beside the results by default
    ours |= {f"{name}.uff"}
    return sorted(p.name for p in folder.iterdir() if p.name not in ours)


def check_target(out: Path, name: str, force: bool, new_names: set[str]) -> list[str]:
    """Check, before simulating, that ``OUT/<name>`` may be (re)placed; returns the foreign
    files to carry over (only with ``force``)."""
    final = Path(out) / name
    if final.is_symlink():
        raise InputError("is a symbolic link; hammerlab does not replace or write through "
                         "links in the output folder (remove it or choose another --out)",
                         key="--out", value=str(final))
    if not final.exists():
        return []
    if not final.is_dir():
        raise InputError("exists and is not a results folder (not replaced)", key="--out",
                         value=str(final))
    try:
        extra = foreign_files(final, name)
    except FileNotFoundError:                # another run replaced it just now
        return []
    if not extra:
        return []
    if not force:
        shown = ", ".join(extra[:3]) + (" ..." if len(extra) > 3 else "")
        raise InputError(f"holds files hammerlab did not write ({shown}); not replaced "
                         f"(move them, or use --force to replace the results and keep "
                         f"them)", key="--out", value=str(final))
    clash = sorted(set(extra) & new_names)
    if clash:
        raise InputError(f"holds files of yours named like new results ({', '.join(clash)});"
                         f" not replaced even with --force", key="--out", value=str(final))
    return extra                       # moved by `commit` (a link moves as a link)


def pid_alive(pid: int) -> bool:
    """True while a process ``pid`` exists (ours or another user's)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale(out: Path, name: str) -> None:
    """Remove the temporaries of runs for ``name`` whose process is gone."""
    stem = temp_stem(name)
    for p in Path(out).glob(f".{glob_escape(stem)}.*-*-*"):
        m = _TEMP.match(p.name)
        if not m or m.group("name") != stem or int(m.group("pid")) == os.getpid():
            continue
        if not pid_alive(int(m.group("pid"))) and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)


@contextlib.contextmanager
def staged(final, *, whole: bool = False, meta: dict | None = None, carry: list[str] = ()):
    """Yield a new temporary folder (``.<name>.tmp-<pid>-*``, the name `clean_stale`
    knows) on ``final``'s own file system; when the block ends without an error:

    * ``whole``: the folder (made beside ``final``) gets its manifest (`write_manifest`,
      with ``meta``), the old folder's ``carry`` entries are moved into it and it takes
      ``final``'s place at once (`commit`); the old folder goes;
    * otherwise: the folder is made inside ``final`` (created if needed; ``final`` may be
      a mount point), and everything in it moves into ``final`` (subfolders kept, files of
      the same name replaced, others left alone). A symbolic link at ``final`` or at any
      path to be written inside it is refused before anything moves (a folder the user
      names is resolved first: `named_target`).

    On any error the temporary folder goes, folders made for it are removed again and
    ``final`` is as it was. Either way the temporary folder is gone afterwards."""
    final = Path(final)
    if whole:
        final.parent.mkdir(parents=True, exist_ok=True)
        tmp = new_temp(final.parent, final.name)
        try:
            yield tmp
            write_manifest(tmp, meta)
            commit(tmp, final, carry)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        return
    refuse_link(final)
    if final.exists() and not final.is_dir():
        raise InputError("exists and is not a folder", key="--out", value=str(final))
    made = []
    p = final
    while not (p.exists() or p.is_symlink()) and p != p.parent:
        made.append(p)
        p = p.parent
    tmp = None
    try:
        final.mkdir(parents=True, exist_ok=True)
        clean_stale(final, final.name)           # what a killed write left in it
        tmp = new_temp(final, final.name)
        yield tmp
        entries = sorted(tmp.rglob("*"), key=lambda q: len(q.parts))
        for e in entries:                        # every link refused before anything moves
            dest = final / e.relative_to(tmp)
            refuse_link(dest)
            if dest.exists() and e.is_dir() != dest.is_dir():
                raise InputError("exists and is not a " + ("folder" if e.is_dir() else
                                                           "file"), key="--out",
                                 value=str(dest))
        for e in entries:
            dest = final / e.relative_to(tmp)
            if e.is_dir():
                dest.mkdir(exist_ok=True)
            else:
                os.replace(e, dest)
        made = []
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        for p in made:                           # what a failed write made, if empty
            try:
                p.rmdir()
            except OSError:
                break


def write_folder(out: Path, name: str, write, meta: dict, carry: list[str] = (),
                 need_bytes: float | None = None) -> Path:
    """The whole protocol of one results folder ``OUT/<name>``: ``write(tmp)`` fills a new
    temporary folder, which takes the final name at once with its manifest (`staged`,
    ``whole``, moving in ``carry``). On any failure the temporary folder goes and the old
    results stay; a full disk is one error line (`disk_full_error`, with ``need_bytes``),
    and so is another run that put its folder there first."""
    final = Path(out) / name
    written = False
    try:
        with staged(final, whole=True, meta=meta, carry=carry) as tmp:
            try:
                write(tmp)
            except InputError as exc:            # named by where the file was to go
                if exc.file and exc.file.startswith(str(tmp)):
                    raise InputError(exc.message, file=str(final) + exc.file[len(str(tmp)):],
                                     key=exc.key, value=exc.value,
                                     has_value=exc.has_value) from None
                raise
            written = True
    except Exception as exc:
        if is_disk_full(exc):
            raise disk_full_error(out, need_bytes) from None
        if written and isinstance(exc, OSError) and exc.errno in _RACE:
            raise InputError("another run wrote or removed this folder at the same time; "
                             "not replaced (run again)", key="--out",
                             value=str(final)) from None
        raise
    return final


#: what taking the final name fails with when another run took or removed it meanwhile
_RACE = (errno.ENOTEMPTY, errno.EEXIST, errno.ENOENT, errno.EISDIR, errno.ENOTDIR)


def new_temp(out: Path, name: str) -> Path:
    tmp = Path(tempfile.mkdtemp(prefix=f".{temp_stem(name)}.tmp-{os.getpid()}-", dir=out))
    os.chmod(tmp, umask_mode(0o777))     # mkdtemp makes it 0700; results are for review
    return tmp


def write_manifest(folder: Path, meta: dict | None = None) -> Path:
    """List every entry of ``folder`` (written by hammerlab) in its manifest."""
    files = sorted(p.name for p in Path(folder).iterdir() if p.name != MANIFEST)
    m = Path(folder) / MANIFEST
    m.write_text(json.dumps({"written_by": "hammerlab", "files": files, **(meta or {})},
                            indent=1), encoding="utf-8")
    return m


def commit(tmp: Path, final: Path, carry: list[str] = ()) -> None:
    """Put the complete folder ``tmp`` at ``final``, atomically where the system allows.

    ``carry`` (the foreign files of the old folder, with ``--force``) are moved into the
    new folder first, so nothing of the user's is deleted.
    """
    tmp, final = Path(tmp), Path(final)
    for e in carry:
        os.replace(final / e, tmp / e)
    if final.exists() or final.is_symlink():
        if exchange(tmp, final):
            shutil.rmtree(tmp, ignore_errors=True)       # tmp now holds the old folder
            return
        old = final.with_name(f".{temp_stem(final.name)}.old-{os.getpid()}-0")
        os.replace(final, old)
        try:
            os.replace(tmp, final)
        except BaseException:
            os.replace(old, final)                       # the old folder back
            raise
        shutil.rmtree(old, ignore_errors=True)
        return
    os.replace(tmp, final)
