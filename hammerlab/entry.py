"""The `hammerlab` console script (and `python -m hammerlab`): the command line of
`hammerlab.cli`, with the one setting that only a whole process can make.

**BLAS on one thread.** Before numpy is imported, every BLAS/OpenMP thread setting of
`SINGLE_THREAD_ENV` the user has not set is set to 1 in the environment (read by the BLAS
library as it loads, and inherited by the processes the command starts: a campaign's
workers). hammerlab's matrices are small (24 to a few hundred rows); a second BLAS
thread spinning between small products takes the core the rest of the work needs
(docs/performance.md has the figure). A user's own value
(``OPENBLAS_NUM_THREADS=2 hammerlab ...``) wins.

Platforms: Linux and macOS. On Windows the command refuses with one line (exit 2).
"""

from __future__ import annotations

import os
import sys

#: the environment that starts a process with one BLAS/OpenMP thread
SINGLE_THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
                     "MKL_NUM_THREADS": "1"}


def single_thread_env() -> None:
    """BLAS and OpenMP on one thread where the user has not chosen (before numpy loads)."""
    for name, value in SINGLE_THREAD_ENV.items():
        os.environ.setdefault(name, value)


def supported(platform: str) -> bool:
    """Whether hammerlab runs on ``platform`` (a `sys.platform` value): POSIX systems
    (Linux, macOS); not Windows (file locks, signals and process handling are POSIX)."""
    return not platform.startswith(("win", "cygwin", "msys"))


def main() -> None:
    if not supported(sys.platform):
        print(f"hammerlab: error: this platform ({sys.platform}) is not supported; "
              f"hammerlab runs on Linux and macOS", file=sys.stderr)
        sys.exit(2)
    single_thread_env()
    try:
        from .cli import main as cli_main
    except KeyboardInterrupt:           # a Ctrl-C during the imports: the same one line
        import signal
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        print("hammerlab: aborted", file=sys.stderr)
        sys.exit(130)
    try:
        cli_main()
    except KeyboardInterrupt:   # one that came while the command was leaving: exit 130 too
        import signal
        from .cli import aborted
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        aborted()
