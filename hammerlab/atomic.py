"""Atomic file writes: a file appears under its final name complete or not at all."""

from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


#: bytes of a name kept whole in temporary names: a file system's 255 bytes a name less
#: room for the temporary's own marks (``.<name>.tmp-<pid>-<random>``, ``.partial``)
TEMP_NAME_BYTES = 200


def temp_stem(name: str) -> str:
    """``name`` as it appears in temporary names: itself, or where it is longer than
    `TEMP_NAME_BYTES` (a final name of up to 255 bytes must leave room for the marks) its
    first characters and 12 hex digits of its SHA-256."""
    raw = os.fsencode(name)
    if len(raw) <= TEMP_NAME_BYTES:
        return name
    import hashlib
    short = name
    while len(os.fsencode(short)) > TEMP_NAME_BYTES - 13:
        short = short[:-1]
    return f"{short}~{hashlib.sha256(raw).hexdigest()[:12]}"


def umask_mode(base: int = 0o666) -> int:
    """``base`` permissions less the process umask (what open() or mkdir() would give);
    0o666 for files, 0o777 for folders."""
    mask = os.umask(0)
    os.umask(mask)
    return base & ~mask


@contextlib.contextmanager
def atomic_path(final: str | os.PathLike):
    """Yield a temporary path next to ``final``; on success it is fsynced, given the usual
    permissions (mkstemp's are 0600) and renamed over ``final``; on any error it is removed
    and ``final`` (old content, if any) is left untouched."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=final.parent, prefix=f".{temp_stem(final.name)}.",
                               suffix=".partial")
    os.close(fd)
    try:
        yield Path(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.chmod(tmp, umask_mode())
        os.replace(tmp, final)
    except BaseException as exc:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename is None and exc.errno:
            raise OSError(exc.errno, exc.strerror, str(final)) from None   # a write's
        raise                                                               # error, named
