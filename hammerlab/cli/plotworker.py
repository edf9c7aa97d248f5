"""The plotting child of `hammerlab run`: forked as the command starts, so that importing
matplotlib and loading its fonts (about a third of a second) overlap this process's own
imports and the simulation on the other core instead of following them.

The child waits on a pipe for its jobs (each a module-level drawing function and its
arguments, pickled, framed by its length), runs each as it comes and exits at the end of
the pipe; the parent writes the CSV and HDF5 files meanwhile. Jobs before the last are
early ones (`render_early`): a figure whose data exist before the test is over (the force
figure, after the first run) is drawn into memory while the parent still identifies the
modes, and the last job writes it (`take_early`) instead of drawing it after the test.
A job of several figures (`draw_parallel`) draws each in its own fork of the warmed
child, so the figures are drawn side by side on both cores.
A parent that has no job for it (an error before the plots, no plots wanted) stops it at
once (`cancel`), a parent that fails or is interrupted while it draws stops it too
(`stop`), and a parent that dies makes it leave at the end of its imports (end of file on
the pipe). The child and its forks ignore SIGINT: a terminal's Ctrl-C reaches the whole
process group, and only the parent answers it (one line, exit 130: `hammerlab.cli`). The child and its forks are `multiprocessing` processes of the fork
context, which end a forked process without the parent's exit handlers. Where fork is
missing, or HAMMERLAB_NO_FORK=1 is set, the plots are drawn in the calling process
(`bench/bench_against.py` compares both; docs/performance.md has the figure).
"""

from __future__ import annotations

import multiprocessing
import os
import pickle
import sys

#: exit code of the plotting child when the disk filled up
CHILD_DISK_FULL = 3
#: set in the plotting child (and its forks): `draw_parallel` may fork there
_IN_CHILD: list = []


class _DrawingFailed(Exception):
    """A fork of the child failed its figure (it printed why); ``code`` its exit code."""

    def __init__(self, code: int):
        super().__init__(code)
        self.code = code


def _folder_removed(exc: BaseException) -> bool:
    """Whether ``exc`` is a figure's file that could not be opened because its folder is
    gone (a run's staging folder, removed by the run on its way out)."""
    name = getattr(exc, "filename", None) if isinstance(exc, FileNotFoundError) else None
    return bool(name) and not os.path.isdir(os.path.dirname(os.fspath(name)) or ".")


def _exit_code(exc: BaseException) -> int:
    """The child's exit code for a failure, its traceback printed unless already shown."""
    if isinstance(exc, _DrawingFailed):
        return exc.code
    if isinstance(exc, SystemExit):           # stopped by `cancel` (SIGTERM): no traceback
        return exc.code if isinstance(exc.code, int) else 1
    from ..outputs import is_disk_full
    if is_disk_full(exc):
        return CHILD_DISK_FULL
    if _folder_removed(exc):       # the run removed its staging folder (it was interrupted
        return 1                   # or failed) while this figure was drawn: nothing to say
    import traceback
    traceback.print_exc()
    return 1


def draw_parallel(jobs) -> list:
    """Draw the figures ``jobs`` (``[(draw, args), ...]``, each ``draw(*args)`` writing one
    figure and returning its path). In the plotting child every job but the first runs in a fork of
    it (warm matplotlib, the arguments shared copy-on-write) and nothing is returned (the
    parent knows the paths: `write_beside_plots`'s ``pngs``); elsewhere the jobs run one
    after the other and the paths of all are returned, in order."""
    jobs = list(jobs)
    if not (_IN_CHILD and hasattr(os, "fork")) or len(jobs) < 2:
        return [draw(*args) for draw, args in jobs]
    sys.stdout.flush()
    sys.stderr.flush()
    ctx = multiprocessing.get_context("fork")
    procs = [ctx.Process(target=_draw_job, args=(draw, args, os.getpid()),
                         name="hammerlab-figure") for draw, args in jobs[1:]]
    for proc in procs:
        proc.start()
    failure = None
    try:
        jobs[0][0](*jobs[0][1])
    except BaseException as exc:
        failure = exc
    codes = []
    for proc in procs:
        proc.join()
        codes.append(proc.exitcode)
    if failure is not None:
        raise failure
    bad = [c for c in codes if c != 0]
    if bad:
        raise _DrawingFailed(CHILD_DISK_FULL if CHILD_DISK_FULL in bad else 1)
    return []


def _draw_job(draw, args, parent_pid: int) -> None:
    """One figure of `draw_parallel` in a fork of the child; the exit code says how it
    went (`_exit_code`). It dies with the child (`hammerlab.lifeline`)."""
    from ..lifeline import die_with_parent
    die_with_parent(parent_pid)
    code = 0
    try:
        draw(*args)
    except BaseException as exc:
        code = _exit_code(exc)
    finally:
        sys.stderr.flush()
    sys.exit(code)


def _warm() -> None:
    """Import the plotting stack before the job; `_prepare`'s frame loads the fonts.

    It used to draw a small figure of its own with mathtext tick labels. That cost 0.1 s
    more CPU on a core the parent's imports need, for caches the frame fills anyway
    (measured in a child-like process: 0.69 -> 0.55-0.62 s before the job, figures
    unchanged). Mathtext's parser (70-80 ms to build) is not needed at all now: log axes
    are labelled in plain text (`frfplot.decade_label`), and the stabilization diagram's
    letters are glyph paths (`stabilization_plot.letter_marker`)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: F401
    from matplotlib.figure import Figure  # noqa: F401

    from ..export import frfplot, plots, stabilization_plot  # noqa: F401


#: figure frames made ready while the child waits for its job (`take_prepared`)
_PREPARED: dict = {}


def _prepare(fd: int | None = None) -> None:
    """While no job has come yet (on ``fd``, if given): an FRF figure frame drawn once
    empty (`frfplot.warm_frame`), so the tick objects of the run's largest figure exist
    before its data (0.42 -> 0.33 s of CPU for that figure). Not done if the job is
    already there: it would only delay it. Frames for the two smaller figures were
    tried too; their empty draws cost more CPU than they saved on two busy cores
    (A/B of the whole command, docs/performance.md)."""
    import select
    if fd is not None and select.select([fd], [], [], 0)[0]:
        return
    from ..export.frfplot import frf_frame, warm_frame
    frame = frf_frame()
    warm_frame(frame)
    _PREPARED["frf"] = frame


def take_prepared(name: str):
    """The prepared frame ``name`` (once), or None where there is none (not in the
    plotting child, the job came first, or it was taken)."""
    return _PREPARED.pop(name, None)


#: figures drawn ahead of the last job, as PNG bytes (`render_early`, `take_early`)
_EARLY: dict = {}
#: bytes of a job's length before the job (big-endian)
_FRAME = 8


def render_early(name: str, draw, args: tuple) -> None:
    """An early job: ``draw(*args, file)`` into memory, kept as ``name`` for the last job
    (`take_early`). A failure is left for the last job, which then draws the figure
    itself and reports it in the usual way."""
    import io
    buf = io.BytesIO()
    try:
        draw(*args, buf)
    except Exception:
        return
    _EARLY[name] = buf.getvalue()


def take_early(name: str):
    """The PNG bytes `render_early` made for ``name`` (once), or None (not in the plotting
    child, not sent, or it failed)."""
    return _EARLY.pop(name, None)


def _read_exactly(fd: int, n: int) -> bytes | None:
    """``n`` bytes from ``fd``, or None at the end of the pipe before them (a parent that
    closed it, or died: a cut job is not run)."""
    chunks, got = [], 0
    while got < n:
        b = os.read(fd, min(n - got, 1 << 20))
        if not b:
            return None
        chunks.append(b)
        got += len(b)
    return b"".join(chunks)


def _read_job(fd: int):
    """The next ``(draw, args)`` on the pipe, or None at its end."""
    head = _read_exactly(fd, _FRAME)
    if head is None:
        return None
    data = _read_exactly(fd, int.from_bytes(head, "big"))
    return None if data is None else pickle.loads(data)


def _terminated(signum, frame):
    """SIGTERM (`PlotWorker.cancel`, `PlotWorker.stop`): unwind and leave, the figure forks
    of a job stopped first (each has this handler too). The child's standard error goes to
    the null device first: a child stopped in the middle of its imports may have matplotlib
    print a warning as they unwind ("Unable to import Axes3D", seen once in a test run),
    and a refused input must leave the user its one line, nothing else."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, 2)
        os.close(null)
    except OSError:
        pass
    for fork in multiprocessing.active_children():   # the figure forks of `draw_parallel`
        fork.terminate()
    _STOPPED.append(128 + signum)
    raise SystemExit(128 + signum)


#: the exit code of a `_terminated` child: the SystemExit its handler raises is lost when
#: the signal lands in a finalizer (garbage collection during the imports: Python only
#: prints "Exception ignored"), and the child then ran its early jobs and exited 0 (seen
#: on loaded cores, `test_cancel_stops_a_child_still_taking_a_large_early_job`); the job
#: loop checks this before every job
_STOPPED: list = []


def _child(fd: int, parent_end: int, parent_pid: int) -> None:
    """The plotting child (a `multiprocessing` target): its jobs from ``fd`` until the
    pipe ends, exit code 0 or `_exit_code`'s. It dies with the command (a kill -9 of the
    command, whose survey workers may hold the pipe open: `hammerlab.lifeline`)."""
    import signal
    # a terminal's Ctrl-C reaches the whole process group: the parent handles it (it stops
    # this child with SIGTERM and removes the half-written folder); this child and its
    # figure forks ignore it. SIGINT was blocked across the fork (`PlotWorker.start`): a
    # Ctrl-C that came meanwhile is discarded here, then it is let through again
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGTERM, _terminated)   # `cancel`, `stop`: unwind, then leave
    os.close(parent_end)
    from ..lifeline import die_with_parent
    die_with_parent(parent_pid)
    code = 0
    _IN_CHILD.append(True)
    try:
        try:
            _warm()
            _prepare(fd)                                  # while no job has come
        except Exception:       # drawn without the warm-up; a real failure shows below
            _PREPARED.clear()
        while not _STOPPED and (job := _read_job(fd)) is not None:
            draw, args = job
            draw(*args)
        if _STOPPED:
            code = _STOPPED[0]
    except BaseException as exc:  # report in the parent's terms, then exit non-zero
        code = _exit_code(exc)
    finally:
        sys.stderr.flush()
    sys.exit(code)


class PlotWorker:
    """A forked plotting child waiting for its jobs (`start`, then `submit` early jobs and
    the last one, or `cancel`)."""

    def __init__(self, proc, fd: int):
        self._proc, self._fd = proc, fd
        #: the child's process id while it is not yet waited for, then None
        self.pid = proc.pid
        self._sender = None
        self._last_sent = False
        #: the child was gone before it took the whole last job (the caller draws instead)
        self.lost = False

    @classmethod
    def start(cls) -> "PlotWorker | None":
        if "fork" not in multiprocessing.get_all_start_methods() or \
                os.environ.get("HAMMERLAB_NO_FORK"):
            return None
        import signal

        from ..lifeline import ready
        ready()                         # the child's parent-death signal, loaded here
        sys.stdout.flush()
        sys.stderr.flush()
        r, w = os.pipe()
        proc = multiprocessing.get_context("fork").Process(
            target=_child, args=(r, w, os.getpid()), name="hammerlab-plots")
        # SIGINT blocked across the fork: the child must not see a Ctrl-C before it has
        # set it aside (`_child`); one that comes meanwhile reaches this process after it
        # holds the child (which `stop` then ends)
        mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            proc.start()
        except BaseException:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)
            os.close(r)
            os.close(w)
            raise
        os.close(r)
        os.set_inheritable(w, False)
        worker = cls(proc, w)
        try:
            signal.pthread_sigmask(signal.SIG_SETMASK, mask)   # a pending Ctrl-C: here
        except BaseException:
            worker.stop()
            raise
        return worker

    def submit(self, draw, args: tuple, last: bool = True) -> None:
        """Hand the job ``draw(*args)`` to the child, from a thread of this process.

        The child reads a job only once its own imports are done, and a job is more
        than a pipe holds (test3's figure views: 0.56 MB; its whole result, 14 MB,
        stopped this process for 0.26 s). The thread blocks instead (`os.write` releases
        the GIL) while this process goes on; jobs are sent in the order submitted. After
        the ``last`` one the pipe is closed; `wait` joins the thread, and `lost` then says
        whether the child was gone before it took the last job. An early job
        (``last=False``) the child cannot take is dropped: the last job does its work."""
        import threading
        if self._last_sent:
            raise RuntimeError("the plotting child has its last job already")
        data = pickle.dumps((draw, args), protocol=5)
        frame = memoryview(len(data).to_bytes(_FRAME, "big") + data)
        self._last_sent = last          # once the job is made (a job that cannot be
        #                                 pickled leaves `cancel` able to stop the child)
        self._sender = threading.Thread(target=self._send,
                                        args=(frame, self._sender, last),
                                        name="hammerlab-plot-job", daemon=True)
        self._sender.start()

    def _send(self, data: memoryview, before, last: bool) -> None:
        if before is not None:        # the jobs go in order
            before.join()
        try:
            if self._fd is None:
                raise BrokenPipeError
            while data:
                n = os.write(self._fd, data)
                data = data[n:]
        except OSError:               # the child is gone (EPIPE) or the pipe failed
            if last:
                self.lost = True
            self._close()
        finally:
            if last:
                self._close()

    def cancel(self) -> int:
        """No job: the child is stopped at once and reaped. It has written nothing, and it
        may still be importing matplotlib, which a refused input must not wait for. It
        gets SIGTERM, which the child turns into SystemExit (`_child`): the imports unwind
        through their ``finally`` blocks, so matplotlib's font-cache lock file does not
        stay behind (with SIGKILL it did, and every later matplotlib process then waited
        5 s for it). A last job already handed over is left to finish (only waited for);
        early jobs are not: their figures are in the child's memory only. Returns the
        child's exit code (`wait`)."""
        if self._last_sent:
            return self.wait()
        # stopped first: an early job still being written (more than a pipe holds, to a
        # child that reads only after its imports) then fails at once instead of waiting
        if self.pid is not None:
            self._proc.terminate()
        return self._reap()

    def _reap(self) -> int:
        """The jobs' hand-off joined, the pipe closed, the child's exit code (`wait`)."""
        if self._sender is not None:
            self._sender.join()
            self._sender = None
        self._close()
        return self.wait()

    def stop(self) -> int:
        """The command failed or was interrupted: the child is stopped (SIGTERM, as in
        `cancel`) even if it has its last job, since what it would write goes with the
        temporary folder; its figure forks go with it (`_terminated`). Returns its exit
        code once reaped."""
        if self.pid is not None and self._proc.exitcode is None:
            self._proc.terminate()
        return self._reap()

    def wait(self) -> int:
        """The child's exit code (`multiprocessing.Process.exitcode`: ``-N`` if signal N
        ended it); the jobs' hand-off joined first and the pipe closed (a child given no
        last job leaves after its early ones)."""
        if self._sender is not None:
            self._sender.join()
            self._sender = None
        self._close()
        self._proc.join()
        self.pid = None
        return self._proc.exitcode

    def _close(self) -> None:
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None


def write_beside_plots(draw, args: tuple, write, pngs, *, plots: bool, name: str,
                       worker: PlotWorker | None = None) -> list:
    """``write()`` (the tables and files of a result) while ``draw(*args)`` draws its PNGs
    in a plotting child (``worker``, or one forked here); in this process where there is
    no fork. Returns the paths written: ``write()``'s, then ``draw``'s (``pngs``, the
    paths the child writes)."""
    from ..errors import HammerlabError
    if not plots:
        if worker is not None:
            worker.cancel()
        return list(write())
    if worker is None:
        worker = PlotWorker.start()
    if worker is not None:
        worker.submit(draw, args)
    drawn = list(draw(*args)) if worker is None else []
    status = 0
    try:
        files = list(write())
        if worker is not None:
            status = worker.wait()
    except BaseException:        # a failure or a Ctrl-C: the child stops drawing at once
        if worker is not None:
            worker.stop()
        raise
    if worker is not None and worker.lost:     # the child died before its job: draw here
        return files + list(draw(*args))
    if worker is not None:
        if status == CHILD_DISK_FULL:
            import errno
            raise OSError(errno.ENOSPC, "No space left on device", name)
        if status != 0:
            raise HammerlabError(f"drawing the plots of {name} failed (see above)")
        drawn = list(pngs)
    return files + drawn
