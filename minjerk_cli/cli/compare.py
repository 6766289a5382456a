"""``minjerk compare``: the paper's Table 2 for any knot table, every method on one metric."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

import minjerk_cli.cli.lib as lib
from minjerk_cli.cli.app import app
from minjerk_cli.cli.common import (
    ConfigOption,
    DurationOption,
    FormatOption,
    SamplePeriodOption,
    SetOption,
    SnapTimesOption,
    ToleranceOption,
    check_format,
    emit_table,
    fmt,
    handle_errors,
    load_table,
    network_progress,
    plan_options,
    warn,
)
from minjerk_cli.errors import InputError
from minjerk_cli.output.tables import printable, to_csv


@app.command("compare")
@handle_errors
def compare_command(
    knots: Annotated[Path, typer.Argument(metavar="KNOTS", help="Knot table (.yaml/.yml or .csv).", show_default=False)],
    trig: Annotated[bool, typer.Option("--trig", help="Include the minimum-jerk trigonometric spline (the paper's baseline).")] = False,
    quintic: Annotated[bool, typer.Option("--quintic", help="Include the quintic spline (the continuous optimum).")] = False,
    solver: Annotated[str, typer.Option("--solver", "-s", metavar="METHOD", help="The method judged against the baseline (network: the paper's; exact: its optimum, at any rate).")] = "exact",
    config_file: ConfigOption = None,
    sets: SetOption = None,
    fmt_name: FormatOption = "table",
    out: Annotated[Optional[str], typer.Option("--out", "-o", metavar="PATH", help="Also write compare.csv, compare.json and overlay PNGs here.")] = None,
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="With --out: write the overlay PNGs.")] = True,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No progress bar.")] = False,
    sample_period: SamplePeriodOption = None,
    duration: DurationOption = None,
    tolerance: ToleranceOption = None,
    snap_times: SnapTimesOption = False,
) -> None:
    """Compare a solver with the trig spline (and the quintic) per joint, as in the paper's Table 2."""
    check_format(fmt_name)
    if not (trig or quintic):
        raise InputError("compare: choose a baseline: --trig (the paper's) and/or --quintic")
    config = lib.load_config(config_file, sets or (), sets_name="--set")
    plan_options(solver, None)
    outdir = Path(out) if out is not None else None
    if outdir is not None:
        lib.check_target(outdir)
    table = load_table(knots, sample_period, duration, tolerance, snap_times)
    with network_progress(not quiet) as progress:
        result = lib.compare(table, config, solver, trig=trig, quintic=quintic, progress=progress)
    columns, rows, data = result.flat_columns(), result.flat_rows(), result.to_dict()
    if outdir is not None:
        # every text is made (and every number checked finite) before the folder is touched;
        # compare.json goes in last and marks a complete set
        csv_text = to_csv(columns, rows, str(outdir / "compare.csv"))
        json_text = lib.to_json(data, source=str(outdir / "compare.json"))
        with lib.OutputFolder(outdir, marker="compare.json") as folder:
            lib.write_text(folder.path("compare.csv"), csv_text)
            if plots:
                series = {m: {"position": p.result.samples, **p.derivatives} for m, p in result.plans.items()}
                lib.plot_compare(folder.path("compare.png"), result.plans[result.baseline].times, series, table.times,
                             table.values, table.joints, table.units)
            lib.write_text(folder.path("compare.json"), json_text)
    emit_table(fmt_name, columns, rows, data, lambda: _rich_table(result, outdir))
    for m, p in result.plans.items():
        if p.diagnostics.converged is False:
            warn(f"the {m} solver did not converge: {p.diagnostics.reason or 'stopped early'}")


def _rich_table(result, out: Path | None):
    """Two tables of at most eight short columns, so 80 columns show every number whole.

    The first is the paper's Table 2 (Eq. 20 costs, the decrease, the paper's
    mixed metric); the second what a robot sees: each method's controller jerk
    cost and knot error, and how far the baseline is from Eq. 20's constraints.
    """
    from rich import box
    from rich.console import Group
    from rich.markup import escape as markup
    from rich.table import Table

    def escape(text: str) -> str:  # neither rich markup nor terminal control sequences from the knot file
        return markup(printable(text))

    base, judged = result.baseline, result.solver
    methods = [base, judged, *[m for m in result.methods if m not in (base, judged)]]
    unit = result.knots.units or "units"
    where = f" -> {out}" if out is not None else ""

    def pct(v: float | None) -> str:
        return "-" if v is None else f"{v:.1f}"

    def num(v: float | None) -> str:
        return "-" if v is None else fmt(v)

    rows = [*result.rows, {"joint": "average", **result.average}]
    paper = Table(
        title=escape(f"{result.knots.name}: {judged} vs {base}, h={result.knots.sample_period:g}s{where}"),
        title_justify="left", box=box.SIMPLE_HEAD, caption_justify="left", pad_edge=False,
        caption=escape(f"Eq. 20 cost of every method on the grid, 1/2 sum (jerk^2) h [{unit}²/s⁵]; decr = "
                       f"decrease from {base}; paper = {base} by its ∫ jerk², {judged} by Eq. 20 (the mixture "
                       "of the paper's Table 2)"),
    )
    paper.add_column("joint", no_wrap=True)
    for m in methods:
        paper.add_column(escape(m[:9]), justify="right", no_wrap=True)
    for head in ("decr %", f"{base[:5]} ∫", "paper %"):
        paper.add_column(escape(head), justify="right", no_wrap=True)
    robot = Table(
        title="what the controller executes", title_justify="left", box=box.SIMPLE_HEAD, caption_justify="left",
        pad_edge=False,
        caption=escape(f"ctrl = 1/2 sum (Δ³θ/h³)² h over the samples [{unit}²/s⁵]; knot = {judged}'s largest knot "
                       f"error [{unit}]; |g| = how far the {base}'s samples are from Eq. 20's constraints [{unit}]"),
    )
    robot.add_column("joint", no_wrap=True)
    for m in methods:
        robot.add_column("ctrl\n" + escape(m[:9]), justify="right", no_wrap=True)
    robot.add_column("knot\n" + escape(judged[:9]), justify="right", no_wrap=True)
    robot.add_column("|g|\n" + escape(base[:9]), justify="right", no_wrap=True)
    for row in rows:
        last = row is result.rows[-1]
        paper.add_row(escape(row["joint"][:12]), *[num(row[m]["cost"]) for m in methods],
                      pct(row["decrease_percent"]), num(row[base]["cost_continuous"]),
                      pct(row["decrease_percent_paper_metric"]), end_section=last)
        robot.add_row(escape(row["joint"][:12]), *[num(row[m]["cost_controller"]) for m in methods],
                      num(row[judged]["knot_error_max"]), num(row[base]["discrete_constraint_error_max"]),
                      end_section=last)
    return Group(paper, robot)
