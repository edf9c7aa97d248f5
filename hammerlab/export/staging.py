"""Review folders drawn whole: every file of a report is written into a hidden temporary
folder beside its final folder and moved in once all of it is drawn, so a failure leaves
no half report (`staged`). The temporary name (``.<name>.tmp-<pid>-*``) is the one
`hammerlab.outputs` cleans up after a killed run."""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from pathlib import Path

__all__ = ["staged"]


@contextlib.contextmanager
def staged(final):
    """Yield a temporary folder beside ``final``; when the block ends without an error,
    everything in it moves into ``final`` (created if needed, subfolders kept, files of
    the same name replaced, others left alone). The temporary folder goes either way."""
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{final.name}.tmp-{os.getpid()}-", dir=final.parent))
    try:
        yield tmp
        final.mkdir(exist_ok=True)
        for p in sorted(tmp.rglob("*"), key=lambda q: len(q.parts)):
            rel = p.relative_to(tmp)
            if p.is_dir():
                (final / rel).mkdir(exist_ok=True)
            else:
                os.replace(p, final / rel)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
