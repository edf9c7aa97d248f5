"""Run small-matrix numerics with a single-threaded BLAS.

A multi-threaded BLAS loses on small matrices when the cores are shared: the film solver's
sparse factorisations and the identification's maximum-likelihood refinement (matrices of
a few hundred) were 25-60x slower with OpenBLAS's threads than with one thread on this
2-core machine under load. SuperLU (scipy.sparse.linalg.splu) calls BLAS on small
supernodes. A multi-threaded
OpenBLAS wakes its threads for each call; on a machine whose cores are shared with other
work this made one complex LU of the air-foot sector 25 times slower (2.7 s instead of
0.11 s, measured; 11 s instead of 0.18 s at a load of 4 on 2 cores). Real factorisations
were not affected. `single_thread_blas` limits every BLAS loaded in the process to one
thread for the duration of a block, with threadpoolctl (the tool scikit-learn uses for
this), and restores it afterwards.
"""

from __future__ import annotations

import contextlib
import os

from threadpoolctl import threadpool_limits

#: the environment that starts a process with one BLAS/OpenMP thread (read when the BLAS
#: library loads, so it must be set before numpy is imported: `hammerlab.entry`, the
#: campaign's forkserver)
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1"}


def single_thread_blas():
    """Context manager: every loaded BLAS runs on one thread inside the block."""
    return threadpool_limits(limits=1, user_api="blas")


@contextlib.contextmanager
def scoped_environ(values: dict):
    """Within the block, the environment variables ``values`` (name -> text) are set; the
    ones before (or their absence) are restored afterwards. For the BLAS thread settings a
    pool of worker processes is started with."""
    saved = {k: os.environ.get(k) for k in values}
    try:
        os.environ.update(values)
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
