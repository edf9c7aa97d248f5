"""Options shared between commands: defined once, used everywhere."""

from __future__ import annotations

import click

FORMAT = click.option("--format", "fmt", type=click.Choice(["table", "csv", "json"]),
                      default="table", show_default=True, help="Output format on stdout.")
CONFIG = click.option("--config", "config_path", type=click.Path(dir_okay=False),
                      default=None, help="Stage config YAML [default: configs/stage.yaml].")
POSE = click.option("--pose", default=None, metavar="x=..,y=..",
                    help="Stage pose with units, e.g. x=100mm,y=-50mm [default: config pose].")
