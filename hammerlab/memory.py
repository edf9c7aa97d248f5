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
"""

from __future__ import annotations

import ctypes

__all__ = ["tune_malloc", "TRIM_BYTES"]

_M_TRIM_THRESHOLD, _M_MMAP_MAX = -1, -4           # glibc mallopt parameters
#: freed heap glibc keeps before returning it to the system
TRIM_BYTES = 1 << 30
_TUNED: list = []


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
