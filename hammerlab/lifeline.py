"""Worker processes that die with the process that started them.

A pool's workers (a survey's measurements, a campaign's cases) block on a pipe shared with
their siblings: a parent killed with SIGKILL runs no clean-up, and the pipe stays open in
the other workers, so without help they would wait for work forever. `die_with_parent`,
run first in each worker (a pool's initializer), makes sure they do not:

* on Linux the kernel sends the worker SIGKILL the moment its parent dies
  (``prctl(PR_SET_PDEATHSIG)``, through ctypes);
* where that is not enough (macOS has no such call, and a campaign's workers are
  children of a fork server, not of the campaign) a daemon thread checks every
  `WATCH_INTERVAL_S` that the process named and the worker's own parent are still there,
  and kills the worker if not.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
import time

from .outputs import pid_alive

__all__ = ["die_with_parent", "pool_worker", "ready", "WATCH_INTERVAL_S"]

#: s between two looks of a worker's watch thread at its parent
WATCH_INTERVAL_S = 0.5
#: prctl option of Linux: the signal a process gets when its parent dies
PR_SET_PDEATHSIG = 1


_PRCTL: list = []


def ready() -> None:
    """Load what `die_with_parent` needs (ctypes and the C library's prctl) in the parent,
    before it forks: the child then sets its signal in microseconds (a child that must be
    stoppable at once, the plotting child, starts as fast as before)."""
    if _PRCTL or not sys.platform.startswith("linux"):
        return
    import ctypes
    try:
        _PRCTL.append(ctypes.CDLL(None, use_errno=True).prctl)
    except (OSError, AttributeError):      # no prctl in this C library: the watch alone
        _PRCTL.append(None)


def _parent_death_signal() -> bool:
    """SIGKILL on the parent's death (Linux): whether it is set (not where the call does
    not exist)."""
    ready()
    prctl = _PRCTL[0] if _PRCTL else None
    return prctl is not None and prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) == 0


def die_with_parent(owner_pid: int) -> None:
    """Make this (worker) process end once ``owner_pid`` (the command that started the
    pool) or its own parent is gone (module doc). Called in the worker, before any work.

    The watch thread is started only where the kernel's signal does not cover it all: no
    such signal, or a parent that is not the owner (a fork server). A process that is
    only the owner's child stays single-threaded (signals such as `PlotWorker.cancel`'s
    SIGTERM then reach its main thread, as they did before)."""
    signalled = _parent_death_signal()
    ppid = os.getppid()

    def orphaned() -> bool:
        return os.getppid() != ppid or not pid_alive(owner_pid)

    if orphaned():                          # the parent died before the signal was set
        os.kill(os.getpid(), signal.SIGKILL)
    if signalled and ppid == owner_pid:
        return

    def watch():
        while not orphaned():
            time.sleep(WATCH_INTERVAL_S)
        os.kill(os.getpid(), signal.SIGKILL)
    threading.Thread(target=watch, name="hammerlab-parent-watch", daemon=True).start()


def pool_worker(owner_pid: int) -> None:
    """The initializer of a pool's worker (a survey's measurements, a campaign's cases):
    it ignores SIGINT, since a terminal's Ctrl-C reaches the whole process group and the
    owner, which handles it, ends the pool (a worker's own KeyboardInterrupt would print
    its traceback); and it dies with the owner (`die_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    die_with_parent(owner_pid)
