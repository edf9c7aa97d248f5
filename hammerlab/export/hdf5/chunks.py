"""Chunks of time records compressed ahead of their write, on a thread of their own.

A full file stores each hit's record as one chunk through HDF5's filters: byte shuffle
(optional), deflate, fletcher32. That filtering is a large part of the HDF5 write
(docs/virtual-test.md), and the write comes after the simulation, when the figures are
drawn on the other core. While the simulation runs, the other core is idle. So the
command hands each run's records to a `RecordCompressor` as soon as they are made. Its
thread builds the chunks (zlib releases the GIL), and `codec.dataset` later writes them
as they are (`write_direct_chunk`).

The chunk bytes are exactly HDF5's:
- the shuffle is HDF5's byte transposition;
- deflate is zlib at the same level;
- the checksum is HDF5's Fletcher-32 (16-bit big-endian words, sums modulo 65535 with
  end-around carry, sum2 << 16 | sum1), stored little-endian.

So every chunk is byte for byte the one the filters would write, and so is every
dataset (tests/test_export_hdf5.py). The file's metadata may be laid out a little
differently, because HDF5 writes object headers in another order on this path. Anything
the compressor was not given, or was given with other settings, goes through the filters
as before.
"""

from __future__ import annotations

import contextlib
import contextvars
import zlib

import numpy as np

__all__ = ["fletcher32", "record_chunks", "RecordCompressor", "precompressing",
           "precompressed"]


_FLETCHER_BLOCK = 1 << 20


def fletcher32(data: bytes) -> int:
    """HDF5's Fletcher-32 checksum of ``data`` (H5_checksum_fletcher32).

    The C code sums the 16-bit big-endian words and their running sums in blocks of 360,
    folding each sum with ``(s & 0xffff) + (s >> 16)`` after every block. Folding keeps a
    sum congruent modulo 65535, and a sum that is positive stays in 1..65535. So each
    final sum is the exact integer sum ``S`` reduced to 1..65535 (0 only when ``S`` is 0):
    ``S1 = sum w_i`` and ``S2 = sum (m - i) w_i`` over the ``m`` words. An odd last byte
    counts as the high byte of a word."""
    n = len(data)
    words = np.frombuffer(data, dtype=">u2", count=n // 2)
    m = words.size + n % 2
    s1 = s2 = 0
    # blocks of 2^20 words, each summed exactly in int64 (2^20 * 2^20 * 2^16 / 2 < 2^63)
    # and added up as Python integers, so no chunk size overflows:
    # sum_i (m - i) w_i = sum_blocks [(m - o) sum_j w_j - sum_j j w_j], o the block offset
    for o in range(0, words.size, _FLETCHER_BLOCK):
        w = words[o:o + _FLETCHER_BLOCK].astype(np.int64)
        j = np.arange(w.size, dtype=np.int64)
        t = int(w.sum())
        s1 += t
        s2 += (m - o) * t - int(np.dot(j, w))
    if n % 2:                                   # the last word: its high byte only
        t = data[-1] << 8
        s1 += t
        s2 += t

    def reduce(s: int) -> int:
        return 0 if s == 0 else (s - 1) % 65535 + 1
    return (reduce(s2) << 16) | reduce(s1)


def record_chunks(data: np.ndarray, level: int, shuffle: bool) -> list[bytes]:
    """The HDF5 chunk of each record ``data[i]`` (chunks ``(1,) + data.shape[1:]``) through
    shuffle (if ``shuffle``), deflate at ``level`` and fletcher32."""
    data = np.ascontiguousarray(data)
    out = []
    for row in data:
        raw = row.reshape(-1)
        if shuffle and raw.dtype.itemsize > 1:
            raw = raw.view(np.uint8).reshape(-1, raw.dtype.itemsize).T.copy()
        z = zlib.compress(raw.tobytes(), level)
        out.append(z + fletcher32(z).to_bytes(4, "little"))
    return out


def _same_bytes(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and \
        np.array_equal(a.reshape(-1).view(np.uint8), np.ascontiguousarray(b).reshape(-1)
                       .view(np.uint8))


class RecordCompressor:
    """Builds the chunks of records on one background thread (`submit`), for `take`.

    An array is found again by its content (the same bytes, shape and dtype): the result
    a file is written from holds read-only copies of the records it was handed."""

    def __init__(self):
        from concurrent.futures import ThreadPoolExecutor
        self._pool = ThreadPoolExecutor(max_workers=1,
                                        thread_name_prefix="hammerlab-chunks")
        self._jobs: list = []

    def submit(self, data: np.ndarray, level: int, shuffle: bool) -> None:
        data = np.asarray(data)
        if data.ndim < 2 or level <= 0:
            return
        # held, not copied: the caller hands over records nobody writes to any more
        self._jobs.append((data, int(level), bool(shuffle),
                           self._pool.submit(record_chunks, data, int(level), bool(shuffle))))

    def take(self, data: np.ndarray, level: int, shuffle: bool) -> list[bytes] | None:
        """The chunks of ``data`` built with these settings, or None if there are none."""
        data = np.asarray(data)
        for i, (a, lv, sh, fut) in enumerate(self._jobs):
            if lv == int(level) and sh == bool(shuffle) and _same_bytes(a, data):
                del self._jobs[i]
                try:
                    return fut.result()
                except Exception:      # (memory, ...): the filters write it instead
                    return None
        return None

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._jobs.clear()


_CURRENT: contextvars.ContextVar = contextvars.ContextVar("hammerlab_precompressed",
                                                          default=None)


@contextlib.contextmanager
def precompressing():
    """Within the block, `codec.dataset` writes the chunks of the yielded
    `RecordCompressor` directly where it has them. The thread is joined at the end."""
    comp = RecordCompressor()
    token = _CURRENT.set(comp)
    try:
        yield comp
    finally:
        _CURRENT.reset(token)
        comp.close()


def precompressed(data: np.ndarray, level: int, shuffle: bool) -> list[bytes] | None:
    """The prebuilt chunks of ``data`` in the current `precompressing` block, if any."""
    comp = _CURRENT.get()
    return None if comp is None else comp.take(data, level, shuffle)
