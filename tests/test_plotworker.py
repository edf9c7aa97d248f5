"""The plotting child of `hammerlab run` and `run survey` (cli/plotworker.py): the PNGs
it draws are the ones the process itself draws, a worker without a job leaves at once,
and a failed drawing is reported, not lost."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from hammerlab.cli.plotworker import PlotWorker, write_beside_plots
from hammerlab.errors import HammerlabError

pytestmark = pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")


def draw_text(path: str, text: str) -> list:
    """A module-level drawing job (pickled by reference into the child)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(2, 1), dpi=50)
    FigureCanvasAgg(fig)
    fig.text(0.1, 0.5, text)
    fig.savefig(path)
    return [Path(path)]


def draw_fails(path: str) -> list:
    raise RuntimeError("a drawing that fails")


def test_the_child_draws_what_the_process_draws(tmp_path, monkeypatch):
    a, b = tmp_path / "child.png", tmp_path / "here.png"
    files = write_beside_plots(draw_text, (str(a), "12.5 Hz"),
                               lambda: [tmp_path / "table.csv"], [a], plots=True,
                               name="t")
    assert files == [tmp_path / "table.csv", a]
    monkeypatch.setenv("HAMMERLAB_NO_FORK", "1")
    assert PlotWorker.start() is None
    write_beside_plots(draw_text, (str(b), "12.5 Hz"), lambda: [], [b], plots=True,
                       name="t")
    assert a.read_bytes() == b.read_bytes() and a.stat().st_size > 100


def test_a_worker_without_a_job_leaves_and_is_reaped():
    w = PlotWorker.start()
    pid = w.pid
    w.cancel()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)          # reaped: no zombie left behind


def test_a_failed_drawing_is_an_error_after_the_files_are_written(tmp_path, capfd):
    written = []
    with pytest.raises(HammerlabError, match="drawing the plots of t failed"):
        write_beside_plots(draw_fails, (str(tmp_path / "x.png"),),
                           lambda: written.append(1) or [], [], plots=True, name="t")
    assert written == [1]
    assert "a drawing that fails" in capfd.readouterr().err


def test_no_plots_cancels_a_started_worker(tmp_path):
    w = PlotWorker.start()
    pid = w.pid
    files = write_beside_plots(draw_text, (str(tmp_path / "x.png"), "x"),
                               lambda: [tmp_path / "a.csv"], [], plots=False, name="t",
                               worker=w)
    assert files == [tmp_path / "a.csv"] and not (tmp_path / "x.png").exists()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)


def draw_one(path: str, text: str) -> Path:
    return draw_text(path, text)[0]


def draw_disk_full(path: str) -> Path:
    import errno
    raise OSError(errno.ENOSPC, "No space left on device", path)


def test_several_figures_are_drawn_side_by_side_as_the_process_draws_them(tmp_path,
                                                                          monkeypatch):
    """A `draw_parallel` job: in the child every figure but the first is drawn by a fork
    of it; the PNGs are byte for byte those drawn one after the other in the process."""
    from hammerlab.cli.plotworker import draw_parallel
    forked = [tmp_path / f"f{i}.png" for i in range(3)]
    jobs = [(draw_one, (str(p), f"{i} Hz")) for i, p in enumerate(forked)]
    files = write_beside_plots(draw_parallel, (jobs,), lambda: [], forked, plots=True,
                               name="t")
    assert files == forked
    monkeypatch.setenv("HAMMERLAB_NO_FORK", "1")
    here = [tmp_path / f"h{i}.png" for i in range(3)]
    jobs = [(draw_one, (str(p), f"{i} Hz")) for i, p in enumerate(here)]
    assert write_beside_plots(draw_parallel, (jobs,), lambda: [], here, plots=True,
                              name="t") == here
    for a, b in zip(forked, here):
        assert a.read_bytes() == b.read_bytes() and a.stat().st_size > 100


def test_a_figure_failing_in_a_fork_is_reported_and_a_full_disk_is_one_error(tmp_path,
                                                                            capfd):
    from hammerlab.cli.plotworker import draw_parallel
    ok = tmp_path / "ok.png"
    jobs = [(draw_one, (str(ok), "x")), (draw_fails, (str(tmp_path / "x.png"),))]
    with pytest.raises(HammerlabError, match="drawing the plots of t failed"):
        write_beside_plots(draw_parallel, (jobs,), lambda: [], [], plots=True, name="t")
    assert "a drawing that fails" in capfd.readouterr().err
    assert ok.stat().st_size > 100                   # the other figures were drawn
    jobs = [(draw_one, (str(ok), "x")), (draw_disk_full, (str(tmp_path / "y.png"),))]
    with pytest.raises(OSError) as err:
        write_beside_plots(draw_parallel, (jobs,), lambda: [], [], plots=True, name="t")
    assert err.value.errno == __import__("errno").ENOSPC


def test_a_figure_whose_folder_its_run_removed_fails_without_a_traceback(tmp_path, capfd):
    """An interrupted run removes its staging folder while a figure fork may still be
    drawing into it: that fork's FileNotFoundError is a failure (exit code 1) but not a
    bug, so nothing is printed; the same error with its folder still there (a real bug)
    prints its traceback."""
    from hammerlab.cli.plotworker import _exit_code
    gone = tmp_path / "staging"
    try:
        open(gone / "stabilization.png", "w+b")
    except FileNotFoundError as exc:
        assert _exit_code(exc) == 1
    assert capfd.readouterr().err == ""
    try:
        open(tmp_path / "missing" / "x.png", "w+b")
    except FileNotFoundError as exc:
        (tmp_path / "missing").mkdir()          # the folder exists: something else failed
        assert _exit_code(exc) == 1
    assert "FileNotFoundError" in capfd.readouterr().err


def test_the_job_is_handed_over_without_waiting_for_the_child(tmp_path):
    """A test's job (14 MB pickled) is far more than a pipe holds, and the child takes it
    only once its imports are done: the files must be written meanwhile, not after. The
    child is stopped (SIGSTOP) until the parent's `write` runs, which resumes it; a
    blocking hand-off would hang here instead of reaching `write`."""
    import signal
    import numpy as np
    w = PlotWorker.start()
    os.kill(w.pid, signal.SIGSTOP)
    big = np.arange(4_000_000, dtype=float)          # 32 MB of arguments
    png = tmp_path / "x.png"
    order = []

    def write():
        order.append("write")
        os.kill(w.pid, signal.SIGCONT)
        return [tmp_path / "a.csv"]

    files = write_beside_plots(draw_text_big, (str(png), "x", big), write, [png],
                               plots=True, name="t", worker=w)
    assert order == ["write"] and files == [tmp_path / "a.csv", png]
    assert png.stat().st_size > 100 and not w.lost


def draw_text_big(path: str, text: str, big) -> list:
    assert big[-1] == 3_999_999.0                  # the whole job arrived
    return draw_text(path, text)


def test_a_child_gone_before_its_job_leaves_the_figures_to_the_process(tmp_path):
    import signal
    w = PlotWorker.start()
    os.kill(w.pid, signal.SIGKILL)
    os.waitid(os.P_PID, w.pid, os.WEXITED | os.WNOWAIT)    # dead, not yet reaped
    png = tmp_path / "x.png"
    files = write_beside_plots(draw_text, (str(png), "x"), lambda: [tmp_path / "a.csv"],
                               [png], plots=True, name="t", worker=w)
    assert w.lost and files == [tmp_path / "a.csv", png] and png.stat().st_size > 100


def test_the_prepared_frf_frame_gives_the_pixels_of_a_fresh_figure(tmp_path):
    """The plotting child draws an FRF frame once, empty, while it waits for its job
    (`_prepare`, `frfplot.warm_frame`); the run's FRF figure drawn in it must be pixel
    for pixel the one drawn in a new frame, and a frame is handed out once."""
    import numpy as np
    from PIL import Image

    from hammerlab.cli import plotworker
    from hammerlab.export.frfplot import FRFView
    from hammerlab.export.plots import save_frf
    f = np.arange(0, 800.5, 0.5)         # other limits than the frame was drawn with
    s = 2j * np.pi * f
    H = -(s ** 2) / (-(2 * np.pi * 640.0) ** 2 + s ** 2 + 0.02 * 2 * np.pi * 640.0 * s)
    H = H[None, :] * 1e-7
    view = FRFView(test="t", title="t: a single mode", reference="r", channels=("c",),
                   frequency_hz=f, average_h1=H, coherence=np.ones_like(f)[None, :],
                   gff=np.ones_like(f), n_averages=20, run_names=("run_01", "run_02"),
                   runs_h1=(H * 1.01, H * 0.99), expected_h1=H, modes=((0, 640.0),),
                   table=((6, 645.0, frozenset({0})), (7, 700.0, frozenset())),
                   analysis_band_hz=(20.0, 700.0), min_coherence=0.9,
                   outside_band=((0, 750.0),), method="polymax")
    plotworker._prepare()
    frame = plotworker.take_prepared("frf")
    assert frame is not None and plotworker.take_prepared("frf") is None
    save_frf(view, tmp_path / "fresh.png")
    save_frf(view, tmp_path / "prepared.png", frame=frame)
    a = np.asarray(Image.open(tmp_path / "fresh.png"))
    b = np.asarray(Image.open(tmp_path / "prepared.png"))
    assert a.shape == b.shape and np.array_equal(a, b)


def test_a_cancelled_child_unwinds_so_no_lock_file_is_left(tmp_path, monkeypatch):
    """`cancel` stops a child that is still in its imports with SIGTERM, which the child
    turns into SystemExit: ``finally`` blocks run, as matplotlib's font-cache lock needs
    (SIGKILL left the lock behind, and every later matplotlib process waited 5 s on it).
    The imports are stood in for by a slow warm-up that holds a lock file."""
    import time

    from hammerlab.cli import plotworker
    lock = tmp_path / "fontlist.json.matplotlib-lock"

    def slow_warm():
        lock.write_text("")
        try:
            time.sleep(60)
        finally:
            lock.unlink()
    monkeypatch.setattr(plotworker, "_warm", slow_warm)
    w = PlotWorker.start()
    for _ in range(500):
        if lock.exists():
            break
        time.sleep(0.01)
    assert lock.exists()
    pid = w.pid
    w.cancel()
    assert not lock.exists()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)


# ------------------------------------------------------------- early jobs (force figure)
def draw_text_to(text: str, file) -> None:
    """An early drawing: a small figure into the binary ``file`` `render_early` gives."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(2, 1), dpi=50)
    FigureCanvasAgg(fig)
    fig.text(0.1, 0.5, text)
    fig.savefig(file, format="png")


def write_what_came_early(path: str, name: str) -> list:
    """A last job: writes the bytes drawn early as ``name`` (or a marker if none)."""
    from hammerlab.cli.plotworker import take_early
    png = take_early(name)
    Path(path).write_bytes(b"none" if png is None else png)
    assert take_early(name) is None                 # handed out once
    return [Path(path)]


def test_an_early_job_is_drawn_before_the_last_and_handed_to_it(tmp_path):
    """Jobs before the last run in the child as they come (framed on the pipe, in order);
    the last job finds the early figure's bytes, the same bytes as drawn here."""
    from hammerlab.cli.plotworker import render_early
    w = PlotWorker.start()
    w.submit(render_early, ("fig", draw_text_to, ("early",)), last=False)
    w.submit(render_early, ("other", draw_text_to, ("second",)), last=False)
    out = tmp_path / "got.png"
    files = write_beside_plots(write_what_came_early, (str(out), "fig"), lambda: [], [out],
                               plots=True, name="t", worker=w)
    assert files == [out] and not w.lost
    import io
    here = io.BytesIO()
    draw_text_to("early", here)
    assert out.read_bytes() == here.getvalue() and len(here.getvalue()) > 100
    with pytest.raises(RuntimeError, match="last job"):
        w.submit(draw_text, (str(tmp_path / "late.png"), "x"))


def test_an_early_job_that_fails_leaves_the_figure_to_the_last_job(tmp_path):
    from hammerlab.cli.plotworker import render_early
    w = PlotWorker.start()
    w.submit(render_early, ("fig", draw_fails, ()), last=False)
    out = tmp_path / "got.png"
    write_beside_plots(write_what_came_early, (str(out), "fig"), lambda: [], [out],
                       plots=True, name="t", worker=w)
    assert out.read_bytes() == b"none"


def test_a_worker_with_only_early_jobs_is_stopped_and_reaped(tmp_path):
    """A test that fails after its first run has sent the force figure early: `cancel`
    must not wait for a last job that never comes, and leaves nothing behind."""
    from hammerlab.cli.plotworker import render_early
    w = PlotWorker.start()
    pid = w.pid
    w.submit(render_early, ("fig", draw_text_to, ("early",)), last=False)
    w.cancel()
    with pytest.raises(ChildProcessError):
        os.waitpid(pid, os.WNOHANG)
    w2 = PlotWorker.start()                    # and one only waited for leaves by itself
    w2.submit(render_early, ("fig", draw_text_to, ("early",)), last=False)
    assert w2.wait() == 0 and list(tmp_path.iterdir()) == []


def test_a_child_gone_before_an_early_job_still_gets_the_figures_drawn(tmp_path):
    import signal
    from hammerlab.cli.plotworker import render_early
    w = PlotWorker.start()
    os.kill(w.pid, signal.SIGKILL)
    os.waitid(os.P_PID, w.pid, os.WEXITED | os.WNOWAIT)
    w.submit(render_early, ("fig", draw_text_to, ("early",)), last=False)
    png = tmp_path / "x.png"
    files = write_beside_plots(draw_text, (str(png), "x"), lambda: [], [png], plots=True,
                               name="t", worker=w)
    assert w.lost and files == [png] and png.stat().st_size > 100


def test_the_force_figure_drawn_early_is_the_one_drawn_from_the_result(tmp_path):
    """`hammerlab run` sends the first run's force figure as soon as the run is recorded
    (`run._early_force`, `run_test`'s ``on_run``); `_plots` then writes it instead of
    drawing it. Its bytes must be those of the figure drawn from the finished result."""
    import io
    from hammerlab.cli import plotworker, run as run_cli
    from hammerlab.export.plots import draw_force, force_view, run_force_view
    from hammerlab.virtual_test.chain import run_test
    from hammerlab.virtual_test.config import load_test
    seen = []
    result = run_test(load_test("test3", overrides={"acquisition": {"runs": 2,
                                                                    "hits_per_run": 4}}),
                      on_run=lambda run, fs: seen.append((run, fs)))
    assert [r.run for r, _ in seen] == [1, 2] and seen[0][1] == result.sample_rate_hz
    early = io.BytesIO()
    draw_force(run_force_view(seen[0][0], seen[0][1]), early)
    draw_force(force_view(result), tmp_path / "from_result.png")
    assert early.getvalue() == (tmp_path / "from_result.png").read_bytes()
    # `_plots` writes the early bytes and does not draw the force figure again
    views = run_cli._views(result, tmp_path)
    plotworker._EARLY["force"] = b"early bytes"
    try:
        run_cli._plots(*views)
    finally:
        plotworker._EARLY.clear()
    assert (tmp_path / "force.png").read_bytes() == b"early bytes"
    assert (tmp_path / "frf.png").stat().st_size > 1000


def test_run_sends_the_first_runs_force_figure_early_and_only_that():
    from functools import partial

    import numpy as np
    from hammerlab.cli import run as run_cli
    from hammerlab.cli.plotworker import render_early
    from hammerlab.export.plots import force_view
    from hammerlab.virtual_test.chain import run_test
    from hammerlab.virtual_test.config import load_test

    class Worker:
        def __init__(self):
            self.jobs = []

        def submit(self, draw, args, last=True):
            self.jobs.append((draw, args, last))

    w = Worker()
    result = run_test(load_test("test3", overrides={"acquisition": {"runs": 3,
                                                                    "hits_per_run": 4}}),
                      on_run=partial(run_cli._early_force, w))
    assert len(w.jobs) == 1
    draw, (name, fig, (view,)), last = w.jobs[0]
    assert draw is render_early and name == "force" and last is False
    want = force_view(result)
    assert view.hit == want.hit and view.run == 1 and np.array_equal(view.force_n,
                                                                       want.force_n)
    assert np.array_equal(view.gff, want.gff)


def test_a_stopped_child_prints_nothing_while_it_unwinds():
    """`cancel` stops the child with SIGTERM, which may land in the middle of matplotlib's
    imports; what the unwinding prints (a library's warning in an ``except``/``finally``)
    must not reach the user's terminal, where a refused input leaves its one line."""
    import subprocess
    import sys
    code = (
        "import os, signal, sys, time\n"
        "from hammerlab.cli.plotworker import _terminated\n"
        "signal.signal(signal.SIGTERM, _terminated)\n"
        "print('ready', flush=True)\n"
        "try:\n"
        "    time.sleep(30)\n"
        "finally:\n"
        "    sys.stderr.write('a warning printed while unwinding\\n')\n"
        "    sys.stderr.flush()\n")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "ready"
    p.terminate()
    out, err = p.communicate(timeout=30)
    assert p.returncode == 128 + 15 and err == ""


def mark_and_draw(marker: str, file) -> None:
    """An early drawing that leaves a marker file when it runs."""
    Path(marker).write_text("ran")
    draw_text_to("early", file)


def test_cancel_stops_a_child_still_taking_a_large_early_job(tmp_path):
    """`cancel` stops the child before it waits for the early job's hand-off: a job larger
    than the pipe is only taken once the child's imports are done, so joining the sender
    first would let the child finish its imports and run the job before it is stopped."""
    import numpy as np
    from hammerlab.cli.plotworker import render_early
    marker = tmp_path / "ran.txt"
    w = PlotWorker.start()
    big = np.zeros(1_000_000)                        # 8 MB: far more than a pipe holds
    w.submit(render_early, ("fig", mark_and_draw, (str(marker),)), last=False)
    w.submit(render_early, ("big", draw_text_big_to, (big,)), last=False)
    assert _stopped(w.cancel())
    assert not marker.exists()


class _TermInFinalizer:
    """Sends its own process SIGTERM from its finalizer and runs bytecode there, so the
    handler's SystemExit is raised inside the finalizer, where Python drops it."""

    def __del__(self):
        import signal
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10_000):          # the pending handler runs here
            pass


def sigterm_in_a_finalizer(file) -> None:
    _TermInFinalizer()                    # collected at once: its finalizer runs now
    draw_text_to("first", file)


def test_a_sigterm_whose_exit_a_finalizer_swallowed_still_stops_the_child(tmp_path):
    """The SIGTERM of `cancel` may land while the child collects garbage (its imports make
    a lot): the handler's SystemExit is then lost in the finalizer, and the child ran its
    early jobs and exited 0 (2 runs in 3 of the process tests on loaded cores). The job
    loop must still stop before the next job, with the handler's exit code."""
    import signal
    from hammerlab.cli.plotworker import render_early
    marker = tmp_path / "ran.txt"
    w = PlotWorker.start()
    w.submit(render_early, ("fig", sigterm_in_a_finalizer, ()), last=False)
    w.submit(render_early, ("next", mark_and_draw, (str(marker),)), last=False)
    # the pipe closed after both jobs: a child that lost its stop runs "next" and exits 0
    assert w.wait() == 128 + signal.SIGTERM
    assert not marker.exists()


def _stopped(code: int) -> bool:
    """A child stopped by `cancel`'s SIGTERM: its handler's exit code, or the signal itself
    (``-SIGTERM``) when it came before the child installed the handler."""
    import signal
    return code in (128 + signal.SIGTERM, -signal.SIGTERM)


def draw_text_big_to(big, file) -> None:
    draw_text_to(str(big.size), file)


def test_a_last_job_that_cannot_be_sent_leaves_the_child_to_be_stopped():
    """A last job that does not pickle raises in `submit`; the child must still be one
    `cancel` stops (not one it waits for, as for a job handed over)."""
    import pickle
    w = PlotWorker.start()
    with pytest.raises((pickle.PicklingError, AttributeError, TypeError)):
        w.submit(lambda: None, ())
    assert _stopped(w.cancel())
