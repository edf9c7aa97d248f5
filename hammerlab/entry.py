"""The `hammerlab` console script (and `python -m hammerlab`): the command line of
`hammerlab.cli`, with two process-level settings that only a whole process can make.

1. **BLAS on one thread.** Before numpy is imported, every BLAS thread setting of
   `threads.SINGLE_THREAD_ENV` the user has not set is set to 1. hammerlab's matrices are
   small (24 to a few hundred rows), and on a 2-core machine a second OpenBLAS thread,
   spinning between the small products, takes the core the other half of the work needs:
   the plotting child of `run`, a campaign's second worker, the other process on a
   shared machine. On `run test3` it cost 0.3-0.5 s of CPU and 0.1-0.2 s of wall time
   (measured A/B, docs/performance.md); the chain itself ran no slower on one thread.
   A user's own value (OPENBLAS_NUM_THREADS=2 hammerlab ...) wins.
2. **No interpreter teardown.** Once the command has returned, the `atexit` handlers
   have run and the output is flushed, the process leaves with `os._exit`, skipping the
   interpreter's clearing of every module of numpy, scipy and h5py (80-100 ms,
   measured). That also skips HDF5's own exit (H5close) and finalizers, so it is done
   only when nothing could need them: no HDF5 object open (hammerlab's writers close
   theirs in ``with`` blocks), no other non-daemon thread, no child process of
   `multiprocessing`. Otherwise the process exits the normal way.
"""

from __future__ import annotations

import os
import sys


def single_thread_env() -> None:
    """BLAS and OpenMP on one thread where the user has not chosen (before numpy loads)."""
    from .threads import SINGLE_THREAD_ENV
    for name, value in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(name, value)


def main() -> None:
    single_thread_env()
    from .cli import main as cli_main
    try:
        cli_main()
        code = 0
    except SystemExit as exc:
        code = exc.code
    if not isinstance(code, int):          # sys.exit("text"): printed, exit status 1
        if code is not None:
            print(code, file=sys.stderr)
        code = 0 if code is None else 1
    _leave(code)


def _alone() -> bool:
    """Nothing but this thread runs (no other non-daemon thread, no worker process) and no
    HDF5 file is open (the normal exit's H5close would flush it)."""
    import threading
    if any(t is not threading.main_thread() and not t.daemon and t.is_alive()
           for t in threading.enumerate()):
        return False
    mp = sys.modules.get("multiprocessing")
    if mp is not None and mp.active_children():
        return False
    if "h5py" in sys.modules:
        from h5py import h5f
        if h5f.get_obj_count(h5f.OBJ_ALL, h5f.OBJ_FILE):     # files still open
            return False
    return True


def _leave(code: int) -> None:
    if not _alone():
        sys.exit(code)
    import atexit
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None:
                stream.flush()
        except (OSError, ValueError):  # a closed or broken stream (hammerlab ... | head)
            code = code or 1
    os._exit(code)
