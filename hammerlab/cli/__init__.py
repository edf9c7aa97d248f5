"""The `hammerlab` command line: thin click commands over the domain modules.

Every command lives in its own module here and is registered below. User mistakes are
`InputError`s; `main` prints them as one line on stderr and exits with code 2.

A Ctrl-C (SIGINT; a terminal sends it to the whole process group) is one line on stderr,
``hammerlab: aborted``, and exit code 130, whatever the command was doing: the commands
clean up on the way out (`hammerlab.outputs.staged` removes a half-written folder, the
plotting child and the survey's workers ignore SIGINT and are stopped by this process).
Python may lose a KeyboardInterrupt raised inside a finaliser or weak-reference callback
("Exception ignored in ..."), so the SIGINT handler also records the interrupt: a command
checks it before a results folder takes its name (`raise_if_interrupted`), and `main`
after the command.
"""

from __future__ import annotations

import sys

import click

from .. import __version__
from ..errors import HammerlabError, InputError


ABORTED = "hammerlab: aborted"
#: set once a SIGINT came (`_on_interrupt`)
_INTERRUPTED: list = []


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
    for name in ("run", "identify", "bearing", "export", "campaign", "calibrate"):
        try:
            mod = __import__(f"hammerlab.cli.{name}", fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name == f"hammerlab.cli.{name}":
                continue
            raise
        mod.register(cli)


#: the one-line summaries `hammerlab --help` lists (click would cut the docstrings)
SHORT_HELP = {
    "run": "Run virtual impact tests (hammer, sensors, DAQ, H1, peaks) and compare with Table 2.",
    "identify": "Re-identify a stored test's modes (wide-band pLSCF or peaks), per run.",
    "modes": "Modes of the stage model at a pose; --compare matches them to Table 2.",
    "inspect": "Show a result file: key settings and the HDF5 tree with units.",
    "report": "Redraw the plots and an HTML page from a result file alone.",
    "export": "Export a result file as a universal file (UFF).",
    "campaign": "Run a batch campaign of virtual tests (sweeps, repeats; local or Dask).",
    "campaign-report": "Summarise a campaign folder: tables and plots per swept value.",
    "calibrate": "Fit the stage's free parameters to the paper's modal table.",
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
    import signal
    import threading
    _INTERRUPTED.clear()
    previous = None
    if threading.current_thread() is threading.main_thread() and \
            signal.getsignal(signal.SIGINT) is signal.default_int_handler:   # not if ignored
        previous = signal.signal(signal.SIGINT, _on_interrupt)
    try:
        _main(argv)
    finally:
        if previous is not None and not _INTERRUPTED:
            signal.signal(signal.SIGINT, previous)


def _main(argv) -> None:
    try:
        cli.main(args=argv, prog_name="hammerlab", standalone_mode=False)
    except (_Interrupted, KeyboardInterrupt, click.exceptions.Abort):
        aborted()
    except InputError as exc:
        click.echo(f"hammerlab: error: {exc.one_line()}", err=True)
        sys.exit(2)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except HammerlabError as exc:
        click.echo(f"hammerlab: error: {exc}", err=True)
        sys.exit(1)
    if _INTERRUPTED:               # a KeyboardInterrupt that Python swallowed
        aborted()
    sys.exit(0)


def aborted() -> None:
    """The one line of an interrupted command, exit code 130 (128 + SIGINT). A second
    Ctrl-C while it leaves is ignored: the line stays the only one."""
    import signal
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    click.echo(ABORTED, err=True)
    sys.exit(130)
