"""The `hammerlab` command line: thin click commands over the domain modules.

Every command lives in its own module here and is registered below. User mistakes are
`InputError`s; `main` prints them as one line on stderr and exits with code 2.
"""

from __future__ import annotations

import sys

import click

from .. import __version__
from ..errors import HammerlabError, InputError


@click.group(context_settings={"help_option_names": ["-h", "--help"],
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
    "run": "Run virtual impact tests (hammer, sensors, DAQ, H1, peaks) and compare with Table 2.",
    "identify": "Re-identify a stored test's modes (wide-band pLSCF or peaks), per run.",
    "modes": "Modes of the stage model at a pose; --compare matches them to Table 2.",
    "inspect": "Show a result file: key settings and the HDF5 tree with units.",
    "report": "Redraw the plots and an HTML page from a result file alone.",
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
    """Entry point of the console script: InputError -> one line and exit 2."""
    import warnings
    # numerical warnings (an overflow in a rejected trial, a 0/0 on a line without force)
    # are the code's business, not lines for the user; errors are reported as errors
    warnings.simplefilter("ignore", RuntimeWarning)
    try:
        cli.main(args=argv, prog_name="hammerlab", standalone_mode=False)
    except InputError as exc:
        click.echo(f"hammerlab: error: {exc.one_line()}", err=True)
        sys.exit(2)
    except click.exceptions.Abort:
        click.echo("hammerlab: aborted", err=True)
        sys.exit(130)
    except click.ClickException as exc:
        exc.show()
        sys.exit(exc.exit_code)
    except HammerlabError as exc:
        click.echo(f"hammerlab: error: {exc}", err=True)
        sys.exit(1)
    except KeyboardInterrupt:
        click.echo("hammerlab: interrupted", err=True)
        sys.exit(130)
    sys.exit(0)
