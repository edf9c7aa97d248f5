"""The `hammerlab` command line: thin click commands over the domain modules.

Every command lives in its own module here and is registered below. User mistakes are
`InputError`s; `main` prints them as one line on stderr and exits with code 2, as it does
an output the environment refuses (a full disk, a read-only file system, no permission, a
name too long: `hammerlab.outputs.environment_error`, naming the path).

A Ctrl-C (SIGINT; a terminal sends it to the whole process group) is one line on stderr,
``hammerlab: aborted``, and exit code 130, whatever the command was doing: the commands
clean up on the way out (`hammerlab.outputs.staged` removes a half-written folder, the
plotting child and the survey's workers ignore SIGINT and are stopped by this process).
Python loses a KeyboardInterrupt raised inside a finaliser or weak-reference callback
("Exception ignored in ..."): such a one is sent again (`_unraisable`), and the SIGINT
handler records every interrupt, which a command checks before a results folder takes
its name (`raise_if_interrupted`) and `main` after the command.
"""

from __future__ import annotations

import signal
import sys
from functools import partial

import click

from .. import __version__
from ..errors import HammerlabError, InputError


ABORTED = "hammerlab: aborted"
#: s after a swallowed KeyboardInterrupt before the signal is sent again (`_unraisable`)
RESEND_S = 0.05
#: set once a SIGINT came (`_on_interrupt`)
_INTERRUPTED: list = []
#: set once `aborted` has said its line (a later interrupt while the process leaves says
#: nothing more: `hammerlab.entry`)
_SAID: list = []


def _on_interrupt(signum, frame):
    _INTERRUPTED.append(signum)
    raise KeyboardInterrupt


def raise_if_interrupted() -> None:
    """KeyboardInterrupt if a SIGINT came during this command, even one whose exception
    Python swallowed: called before a results folder is committed."""
    if _INTERRUPTED:
        raise KeyboardInterrupt


class _Interrupted(Exception):
    """A KeyboardInterrupt inside a command, carried past click (which would print an
    empty line before its own Abort)."""


class _Group(click.Group):
    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            raise _Interrupted() from None


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"],
                                           "max_content_width": 100})
@click.version_option(__version__, prog_name="hammerlab")
def cli():
    """hammerlab: virtual modal impact tests on the Bao & Mao (2016) air-bearing dual stage."""


def _register():
    from . import modes as _modes
    cli.add_command(_modes.modes)
    for name in ("run", "identify", "bearing", "export", "campaign", "calibrate",
                 "correlate"):
        try:
            mod = __import__(f"hammerlab.cli.{name}", fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name == f"hammerlab.cli.{name}":
                continue
            raise
        mod.register(cli)


#: the one-line summaries `hammerlab --help` lists (click would cut the docstrings)
SHORT_HELP = {
    "run": "Run virtual impact tests or a modal survey (hammer, sensors, DAQ, H1, polymax "
           "modes) and compare with Table 2.",
    "identify": "Re-identify a stored test's modes (wide-band pLSCF or peaks), per run.",
    "modes": "Modes of the stage model at a pose; --compare matches them to Table 2.",
    "inspect": "Show a result file: key settings and the HDF5 tree with units.",
    "report": "Redraw the plots and an HTML page from a test's or survey's file alone.",
    "export": "Export a result file as a universal file (UFF).",
    "campaign": "Run a batch campaign of virtual tests (sweeps, repeats; local or Dask).",
    "campaign-report": "Summarise a campaign folder: tables and plots per swept value.",
    "calibrate": "Fit the stage's free parameters to the paper's modal table.",
    "correlate": "Correlate two modal data sets: MAC, pairs, differences with their std.",
    "compare": "Virtual against real side by side: one HTML page and one CSV.",
    "bearing": "Gas-film solver: load, stiffness, tilt and dynamic coefficients of a bearing.",
}

_register()
for _name, _text in SHORT_HELP.items():
    if _name in cli.commands:
        cli.commands[_name].short_help = _text


def main(argv=None):
    """Entry point of the console script: InputError -> one line and exit 2; a Ctrl-C ->
    `aborted`. The SIGINT handler is this call's (`_on_interrupt`); the one before it is
    put back after a command that was not interrupted."""
    import warnings
    # numerical warnings (an overflow in a rejected trial, a 0/0 on a line without force)
    # are the code's business, not lines for the user; errors are reported as errors
    warnings.simplefilter("ignore", RuntimeWarning)
    import threading
    _INTERRUPTED.clear()
    previous = None
    if threading.current_thread() is threading.main_thread() and \
            signal.getsignal(signal.SIGINT) is signal.default_int_handler:   # not if ignored
        previous = signal.signal(signal.SIGINT, _on_interrupt)
    hook = sys.unraisablehook
    sys.unraisablehook = partial(_unraisable, hook)
    try:
        _main(argv)
    finally:
        sys.unraisablehook = hook
        if previous is not None and not _INTERRUPTED:
            signal.signal(signal.SIGINT, previous)


def _unraisable(hook, unraisable) -> None:
    """`sys.unraisablehook` during a command: a KeyboardInterrupt Python could not raise
    (it came inside a finaliser or a weak-reference callback, h5py has many) is recorded,
    not printed ("Exception ignored in ...", a traceback), and the signal is sent again
    ``RESEND_S`` later from a thread, so that the main thread's handler raises it once out
    of the callback and of this hook (sent from here, or at once, the handler would raise
    inside the hook); anything else goes to ``hook``."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and \
            signal.getsignal(signal.SIGINT) is _on_interrupt:
        import os
        import threading
        _INTERRUPTED.append(signal.SIGINT)
        again = threading.Timer(RESEND_S, os.kill, (os.getpid(), signal.SIGINT))
        again.daemon = True
        again.start()
        return
    hook(unraisable)


def _main(argv) -> None:
    try:
        cli.main(args=argv, prog_name="hammerlab", standalone_mode=False)
    except (_Interrupted, KeyboardInterrupt, click.exceptions.Abort):
        aborted()
    except InputError as exc:
        click.echo(f"hammerlab: error: {exc.one_line()}", err=True)
        sys.exit(2)
    except click.exceptions.NoArgsIsHelpError as exc:   # a bare command: its help
        click.echo(exc.ctx.get_help(), err=True)
        sys.exit(2)
    except click.ClickException as exc:
        click.echo(f"hammerlab: error: {usage_line(exc)}", err=True)
        sys.exit(2)
    except HammerlabError as exc:
        click.echo(f"hammerlab: error: {exc}", err=True)
        sys.exit(1)
    except OSError as exc:
        from ..outputs import environment_error
        err = environment_error(exc)     # a full disk, a read-only target: exit 2
        if err is None:
            raise
        click.echo(f"hammerlab: error: {err.one_line()}", err=True)
        sys.exit(2)
    if _INTERRUPTED:               # a KeyboardInterrupt that Python swallowed
        aborted()
    sys.exit(0)


def usage_line(exc: click.ClickException) -> str:
    """A click error (an unknown option or command, a missing or bad argument) as one line:
    click's message, and for a usage error the command whose ``--help`` says more (click
    itself prints the usage, a hint and the message on three lines)."""
    text = " ".join(exc.format_message().split())
    ctx = getattr(exc, "ctx", None)
    if isinstance(exc, click.UsageError) and ctx is not None:
        text = f"{text.rstrip('.')}; see '{ctx.command_path} --help'"
    return text


def aborted() -> None:
    """The one line of an interrupted command, exit code 130 (128 + SIGINT). A second
    Ctrl-C while it leaves is ignored: the line stays the only one."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if not _SAID:
        _SAID.append(True)
        click.echo(ABORTED, err=True)
    sys.exit(130)
