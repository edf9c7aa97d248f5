"""Is a file a complete, intact hammerlab-impact HDF5 file of a version this code reads?

`check_file` checks the layout name and version, that every group, dataset and attribute
the readers rely on is there, that the YAML attributes are plain YAML (no Python tags), and
the checksums (`verify`): each dataset's content against its ``sha256`` attribute (HDF5's
fletcher32 guards the numeric chunks too) and every attribute against the root's
``attributes_sha256``. Anything wrong is one `InputError` naming the file and the object.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import h5py
import numpy as np
import yaml

from ... import __version__
from ...errors import InputError
from ...configio import load_stored_yaml
from .codec import (ATTRS_DIGEST_ATTR, DIGEST_ATTR, attributes_digest, content_digest,
                    file_digest)
from .layout import (FORMAT, FORMAT_NAME, FORMAT_VERSION, IMPACT, STORE_ATTR, STORE_MODES,
                     SYNTHESIS, SYNTHESIS_MODEL, TIME_RECORDS, USERBLOCK_MAGIC,
                     USERBLOCK_SIZE, concrete)

__all__ = ["check_file", "verify", "store_mode", "unsealed"]

#: the first bytes of an HDF5 file without a user block (the format's signature)
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"


def store_mode(f) -> str:
    """The store mode of an open file (its root attribute ``store``; ``full`` without)."""
    v = f.attrs.get(STORE_ATTR, "full")
    return v.decode() if isinstance(v, bytes) else str(v)


def open_checks(path, seal: bool = True, strict: bool = False) -> Path:
    """``path`` as a Path, after the checks before opening it: it exists, is a file, is
    HDF5, and (``seal``) its user block's SHA-256 matches the rest of the file. A file
    without a seal (`unsealed`) passes unless ``strict`` (module doc, "Seal policy")."""
    p = Path(path)
    if not p.exists():
        raise InputError("no such file", file=str(p))
    if p.is_dir():
        raise InputError("is a folder, not an HDF5 file", file=str(p))
    try:
        ok = h5py.is_hdf5(p)
    except OSError as exc:
        raise InputError(f"cannot read: {exc}", file=str(p)) from None
    if not ok:
        raise InputError("not an HDF5 file", file=str(p))
    why = unsealed(p) if seal or strict else None
    if why and strict:
        raise InputError(f"not sealed: {why}; --strict reads only sealed files",
                         file=str(p))
    if why:                  # no seal to check before parsing: parsed apart first
        damage = verify_apart(p)
        if damage:
            raise InputError(f"corrupt file: {damage}", file=str(p))
    elif seal:
        _check_seal(p)
    return p


def root_format(f) -> str | None:
    """The root's ``format`` attribute as text (None if missing)."""
    fmt = f.attrs.get("format")
    return fmt.decode() if isinstance(fmt, bytes) else fmt


@contextlib.contextmanager
def reading(p: Path):
    """``h5py.File(p, "r")`` for checking: a failure to read the file, or anything in it,
    is one `InputError` naming the file (an `InputError` raised inside passes as it is)."""
    try:
        with h5py.File(p, "r") as f:
            yield f
    except InputError:
        raise
    except (OSError, KeyError, ValueError, TypeError, RuntimeError) as exc:
        raise InputError(f"corrupt or unreadable HDF5 file: {str(exc).splitlines()[0]}",
                         file=str(p)) from None


def check_file(path, verify_content: bool = True, strict: bool = False) -> Path:
    """Raise `InputError` unless ``path`` is a complete, intact hammerlab-impact HDF5 file
    of a version this code reads (the checksums are checked unless ``verify_content`` is
    False; with ``strict`` it must be sealed too)."""
    p = open_checks(path, verify_content, strict)
    with reading(p) as f:
        fmt = root_format(f)
        if not isinstance(fmt, str) or not fmt.startswith(FORMAT_NAME + "/"):
            raise InputError(f"an HDF5 file of another layout; expected the root attribute "
                             f"format = '{FORMAT}'", file=str(p), key="/@format",
                             value=fmt, has_value=True)
        version = fmt.split("/", 1)[1]
        if version != str(FORMAT_VERSION):
            raise InputError(f"layout version not supported by hammerlab {__version__} "
                             f"(reads {FORMAT})", file=str(p), key="/@format", value=fmt)
        if "sections" not in f or "model" not in f or len(f["sections"]) != 1:
            raise InputError("incomplete hammerlab-impact file: expected /model and one "
                             "/sections/<test>", file=str(p))
        _complete(f, str(p))
        if verify_content:
            verify(f, str(p))
    return p


def unsealed(path) -> str | None:
    """Why the file at ``path`` carries no seal, or None if it does (a seal that does not
    match is damage, `_check_seal`'s business, not this): no user block, an empty (zeroed)
    one, or one that holds something else."""
    with open(path, "rb") as fh:
        head = fh.read(USERBLOCK_SIZE)
    if head.startswith(USERBLOCK_MAGIC):
        return None
    if head.startswith(HDF5_SIGNATURE):
        return "it has no user block for the SHA-256 seal"
    if not head.strip(b"\0"):
        return f"its {USERBLOCK_SIZE}-byte user block is zeroed"
    return f"its {USERBLOCK_SIZE}-byte user block holds no hammerlab seal"


def seal_text(path) -> str:
    """The seal line of `hammerlab inspect`."""
    why = unsealed(path)
    if why is None:
        return "sealed: the SHA-256 of the whole file matches its user block"
    return (f"unsealed: {why}; each dataset's and attribute's SHA-256 was checked, not "
            f"the file as a whole (inspect --strict refuses such a file)")


def _seal(p: Path) -> str | None:
    """The digest recorded in the user block, or None for a file without one."""
    with open(p, "rb") as fh:
        head = fh.read(USERBLOCK_SIZE)
    if not head.startswith(USERBLOCK_MAGIC):
        return None
    return head[len(USERBLOCK_MAGIC):].split(b"\n", 1)[0].decode("ascii", "replace")


def _check_seal(p: Path) -> None:
    """The whole file against its user-block digest, before the HDF5 library parses it (a
    damaged HDF5 structure can crash the library). On a mismatch the damaged object is
    looked for in a child process, which a crash cannot take down with us."""
    want = _seal(p)
    if want is None or want == file_digest(p, USERBLOCK_SIZE):
        return
    where = _locate_damage(p)
    raise InputError(f"corrupt file: {where}", file=str(p))


def _locate_damage(p: Path) -> str:
    """Where a file whose digest does not match is damaged (`verify_apart`), else that
    its content does not match."""
    return verify_apart(p) or "its content does not match the checksum written with it"


def verify_apart(p: Path) -> str | None:
    """What is damaged in the file ``p``, or None if nothing: found in a child process
    that opens and verifies it (a damaged structure can crash the HDF5 library, and with
    it the process: the child's crash is reported as such). A file of another layout is
    not judged here (the checks of its layout name it)."""
    import multiprocessing as mp
    methods = mp.get_all_start_methods()
    ctx = mp.get_context("fork" if "fork" in methods else "spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_verify_in_child, args=(str(p), child), daemon=True)
    proc.start()
    child.close()
    try:
        text = parent.recv() if parent.poll(60) else None
    except EOFError:                                  # the child died before it could say
        text = None
    proc.join(60)
    if proc.exitcode != 0 or text is None:
        return "the HDF5 structure is damaged (the HDF5 library cannot read it)"
    return text or None


def _verify_in_child(path: str, conn) -> None:
    msg = ""
    try:
        with h5py.File(path, "r") as f:
            fmt = root_format(f)
            if isinstance(fmt, str) and fmt.startswith("hammerlab-"):
                verify(f, path)
    except InputError as exc:
        msg = exc.message.removeprefix("corrupt file: ")
        msg = f"{msg} ({exc.key})" if exc.key else msg
    except BaseException as exc:                      # noqa: BLE001 - reported as damage
        msg = f"the HDF5 structure is damaged ({type(exc).__name__})"
    conn.send(msg[:2000])
    conn.close()


def _present(f, path: str) -> bool:
    if "@" in path:
        obj, attr = path.split("@", 1)
        return (obj or "/") in f and attr in f[obj or "/"].attrs
    return path in f


def _missing(f, store: str) -> str | None:
    """The first object or attribute of the layout (`layout.IMPACT`) the store mode
    ``store`` requires and the file lacks: an entry is required where its parent is there
    (a run group is there for each ``run_NN``; a reduced file's group may stand for its H2
    by the `layout.DERIVED_H2_ATTR` attribute)."""
    test = next(iter(f["sections"]))
    runs_path = f"/sections/{test}/runs"
    runs = sorted(f[runs_path]) if runs_path in f else []
    for e in IMPACT:
        if not (e.required and e.kept(store)):
            continue
        for run in (runs or ["run_01"]) if "run_NN" in e.path else [None]:
            path = concrete(e.path, test, run or "")
            parent = concrete(e.parent, test, run or "")
            if not _present(f, parent) or _present(f, path):
                continue
            if e.derived and store != "full" and e.derived in f[parent].attrs:
                continue
            return path
    return None


def _extra(f, store: str) -> str | None:
    """The first time record (`layout.TIME_RECORDS`) in a run of a reduced file."""
    sec = f["sections"][next(iter(f["sections"]))]
    for r in sec.get("runs", {}):
        rg = sec["runs"][r]
        extra = next((n for n in TIME_RECORDS if n in rg), None)
        if extra:
            return f"{rg.name}/{extra}"
    return None


def _complete(f, file: str) -> None:
    """Every object the readers use is there (what the file's store mode keeps, by the
    layout table), and the YAML attributes are plain YAML."""
    store = store_mode(f)
    gone = next((f"/@{e.path[2:]}" for e in IMPACT
                 if e.parent == "/" and e.kind == "attribute" and e.required
                 and e.path[2:] not in f.attrs), None)
    if gone:
        raise InputError("incomplete hammerlab-impact file: missing attribute",
                         file=file, key=gone)
    if store not in STORE_MODES:
        raise InputError(f"unknown store mode; expected one of {', '.join(STORE_MODES)}",
                         file=file, key=f"/@{STORE_ATTR}", value=store)
    gone = _missing(f, store)
    if gone:
        raise InputError("incomplete hammerlab-impact file: missing", file=file, key=gone)
    extra = _extra(f, store) if store != "full" else None
    if extra:
        raise InputError(f"holds time records although its store mode is {store}",
                         file=file, key=extra)
    _synthesis_complete(f["sections"][next(iter(f["sections"]))], file)
    check_stored_yaml(f, file)


def check_stored_yaml(f, file: str) -> None:
    """The stored configs (``config_yaml``, ``stage_yaml``) of a result or survey file are
    plain YAML mappings (no Python tags), within the config budget."""
    for a in ("config_yaml", "stage_yaml"):
        text = f.attrs[a]
        text = text.decode("utf-8", "replace") if isinstance(text, bytes) else str(text)
        try:
            data = load_stored_yaml(text, file, f"/@{a}")
        except yaml.YAMLError as exc:
            problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
            raise InputError(f"the stored config is not plain YAML ({problem}); not read",
                             file=file, key=f"/@{a}") from None
        if not isinstance(data, dict):
            raise InputError("the stored config is not a mapping", file=file, key=f"/@{a}")


def _synthesis_complete(sec, file: str) -> None:
    """A synthesis (`layout.SYNTHESIS`, optional: the wide-band method's; its attributes
    are checked with the layout) is H1's shape, carries one correlation and one error per
    channel, and its model is in the file."""
    if SYNTHESIS not in sec:
        return
    ds = sec[SYNTHESIS]
    key = ds.name
    h1 = sec["average/H1"]
    if ds.shape != h1.shape or ds.dtype.kind != "c":
        raise InputError(f"inconsistent file: the synthesis {ds.shape} {ds.dtype} is not "
                         f"the shape of H1 {h1.shape}, complex", file=file, key=key)
    for a in ("synthesis_correlation", "synthesis_error_pct"):
        if np.shape(ds.attrs[a]) != h1.shape[:1]:
            raise InputError(f"inconsistent file: {np.shape(ds.attrs[a])} values, one per "
                             f"channel ({h1.shape[0]}) expected", file=file, key=f"{key}@{a}")
    modes = sec.get("identification/diagram/modes")
    gone = "identification/diagram/modes" if modes is None else \
        next((f"identification/diagram/modes/{n}" for n in SYNTHESIS_MODEL
              if n not in modes), None)
    if gone:
        raise InputError("incomplete hammerlab-impact file: the synthesis's model is "
                         "missing", file=file, key=f"{sec.name}/{gone}")


def verify(f, file: str) -> None:
    """Check the checksums of an open file (module docstring)."""
    bad = []

    def check(name, obj):
        if isinstance(obj, h5py.Dataset) and DIGEST_ATTR in obj.attrs:
            try:
                ok = content_digest(obj[()]) == str(obj.attrs[DIGEST_ATTR])
            except OSError:            # fletcher32 or a filter failed on a chunk
                ok = False
            if not ok:
                bad.append(name)

    f.visititems(check)
    if bad:
        raise InputError("corrupt file: the data do not match their checksum", file=file,
                         key="/" + bad[0])
    want = f.attrs.get(ATTRS_DIGEST_ATTR)
    if want is not None and attributes_digest(f) != str(want):
        raise InputError("corrupt file: the attributes do not match their checksum",
                         file=file, key=f"/@{ATTRS_DIGEST_ATTR}")
