"""The Typer application object the commands register on."""

from __future__ import annotations

import typer
from typer import core as _typer_core

from minjerk_cli import __version__


def _usage_name(self) -> str:
    # "KNOTS..." and "[TRAJ]" instead of typer's plain-help "{knots}..."
    name = self.metavar or self.name.upper()
    return name if self.required else f"[{name}]"


# the argument rows of the help show the metavar alone, not typer's "<list[Path]>" type label
_typer_core.TyperArgument._usage_display_name = _usage_name
_typer_core.TyperArgument.display_type_rich = lambda self, ctx: None

app = typer.Typer(
    name="minjerk",
    help=(
        "Plan minimum-jerk robot joint trajectories through knots "
        "(after D. Simon, 1993: the continuous optimum, the paper's discrete problem, its Platt-Barr "
        "neural network and spline baselines). Exit status: 0 ok, 1 a check or a "
        "batch member failed, 2 bad input, 3 numerical trouble."
    ),
    no_args_is_help=True,
    add_completion=True,
    context_settings={"help_option_names": ["-h", "--help"]},
    pretty_exceptions_enable=False,
    # plain click help: typer's rich help formatter imports rich, markdown-it and pygments,
    # which would cost `minjerk --help` more than everything else it does
    rich_markup_mode=None,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"minjerk {__version__}")
        raise typer.Exit()


@app.callback()
def _root(
    version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                 help="Print the version and exit."),
) -> None:
    """Plan minimum-jerk robot joint trajectories through knots."""
