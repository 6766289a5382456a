"""The Typer application object the commands register on."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="minjerk",
    help=(
        "Plan minimum-jerk robot joint trajectories through knots "
        "(after D. Simon, 1993: the continuous optimum, the paper's discrete problem, its Platt-Barr "
        "neural network and spline baselines). Exit status: 0 ok, 1 a check or a "
        "batch member failed, 2 bad input, 3 numerical trouble."
    ),
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    # plain click help: typer's rich help formatter imports rich, markdown-it and pygments
    # (~100 ms), which would put `minjerk --help` over its 0.3 s budget
    rich_markup_mode=None,
)


@app.callback()
def _root() -> None:
    """Plan minimum-jerk robot joint trajectories through knots."""
