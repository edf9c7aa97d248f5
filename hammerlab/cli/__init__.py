"""The `hammerlab` command line: thin click commands over the domain modules.

Every command lives in its own module here and is registered below. User mistakes are
`InputError`s; `main` prints them as one line on stderr and exits with code 2.
"""

from __future__ import annotations

import sys

import click

from .. import __version__
from ..errors import HammerlabError, InputError


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="hammerlab")
def cli():
    """hammerlab: virtual modal impact tests on the Bao & Mao (2016) air-bearing dual stage."""


def _register():
    from . import modes as _modes
    cli.add_command(_modes.modes)
    for name in ("run", "bearing", "export", "campaign", "calibrate"):
        try:
            mod = __import__(f"hammerlab.cli.{name}", fromlist=["register"])
        except ModuleNotFoundError as exc:
            if exc.name == f"hammerlab.cli.{name}":
                continue
            raise
        mod.register(cli)


_register()


def main(argv=None):
    """Entry point of the console script: InputError -> one line and exit 2."""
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
