"""glibc's malloc tuned for a process that computes virtual tests (`tune_malloc`).

A test allocates and frees arrays of 0.1 MB to a few hundred MB (records, noise, spectra,
the identification's matrices) over and over. With glibc's defaults an array above the
mmap threshold (128 kB, adapted upwards only as mapped blocks are freed, at most 32 MB)
gets its own mapping and its pages are faulted in afresh every time, and freed heap above
128 kB is trimmed and faulted in again. Measured: a test3 campaign case 0.42 s of CPU in
a local worker, 0.55-0.60 s in a Dask worker (whose nanny sets
``MALLOC_TRIM_THRESHOLD_=65536``), 0.37 s with fixed thresholds; one test of 500 hits
0.69 s with 0.32 s of it page faults in the kernel, 0.43 s and none with no mappings
(bench/bench_growth.py). So: no per-array mappings, and up to `TRIM_BYTES` of freed heap
kept for the next allocation. Linux/glibc only; elsewhere nothing changes.

Huge pages (`fresh_records`): numpy advises the kernel to back every array above 4 MB
with transparent huge pages (``madvise(MADV_HUGEPAGE)``). On a kernel whose THP ``defrag``
setting is ``madvise`` (Debian's default), a fault in such a region with no free huge page
stalls in synchronous compaction instead of falling back to small pages (numpy issue
31590). A test3 case, whose arrays are reused from the heap, is 5 % faster with the advice
(0.388 vs 0.406 s, interleaved); a run of 2000 hits, which touches 650 MB of fresh memory
for its records, spent 1.2-1.7 s of 3.1-3.6 s in the kernel with it and 0.24 s of 2.0 s
without (bench/bench_growth.py). So the advice is turned off only while a block touches
more than `HUGE_PAGE_FRESH_BYTES` of new memory.
"""

from __future__ import annotations

import contextlib
import ctypes

__all__ = ["tune_malloc", "TRIM_BYTES", "fresh_records", "HUGE_PAGE_FRESH_BYTES"]

_M_TRIM_THRESHOLD, _M_MMAP_MAX = -1, -4           # glibc mallopt parameters
#: freed heap glibc keeps before returning it to the system
TRIM_BYTES = 1 << 30
_TUNED: list = []
#: a block that touches more new memory than this runs without numpy's huge-page advice
HUGE_PAGE_FRESH_BYTES = 128 * 1024 ** 2


def tune_malloc() -> bool:
    """Set the thresholds (once per process); True where glibc took them."""
    if _TUNED:
        return _TUNED[0]
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        ok = bool(libc.mallopt(_M_MMAP_MAX, 0)) and \
            bool(libc.mallopt(_M_TRIM_THRESHOLD, TRIM_BYTES))
    except (OSError, AttributeError):
        ok = False
    _TUNED.append(ok)
    return ok


def _hugepage_switch():
    """numpy's (private, documented in its release notes as the runtime form of
    ``NUMPY_MADVISE_HUGEPAGE``) switch, or None where this numpy has none."""
    import numpy as np
    for mod in ("_core", "core"):
        f = getattr(getattr(getattr(np, mod, None), "multiarray", None),
                    "_set_madvise_hugepage", None)
        if f is not None:
            return f
    return None


@contextlib.contextmanager
def fresh_records(nbytes: float):
    """Within the block, which will touch about ``nbytes`` of new memory, numpy's
    huge-page advice is off if that is more than `HUGE_PAGE_FRESH_BYTES` (module doc);
    the setting before is restored afterwards."""
    switch = _hugepage_switch() if nbytes > HUGE_PAGE_FRESH_BYTES else None
    if switch is None:
        yield
        return
    before = switch(False)
    try:
        yield
    finally:
        switch(bool(before))
