"""``minjerk sweep``: one plan per value of a config key, in the layout of the paper's Table 3."""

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
    default_outdir,
    emit_table,
    fmt,
    handle_errors,
    load_table,
    plan_options,
    warn,
)
from minjerk_cli.output.tables import printable, to_csv


@app.command("sweep")
@handle_errors
def sweep_command(
    knots: Annotated[Path, typer.Argument(metavar="KNOTS", help="Knot table (.yaml/.yml or .csv).", show_default=False)],
    set_range: Annotated[str, typer.Option("--set-range", metavar="SECTION.KEY=RANGE", help="section.key=start:stop:step (stop included) or section.key=v1,v2,...", show_default=False)],
    joint: Annotated[Optional[list[str]], typer.Option("--joint", "-j", metavar="JOINT", help="Report only this joint (repeatable; default all).")] = None,
    solver: Annotated[str, typer.Option("--solver", "-s", metavar="METHOD", help="Method to plan with.")] = "network",
    config_file: ConfigOption = None,
    sets: SetOption = None,
    out: Annotated[Optional[str], typer.Option("--out", "-o", metavar="PATH", help="Folder for sweep.csv, sweep.json and sweep.png (default minjerk-out/<stem>/sweep/).")] = None,
    fmt_name: FormatOption = "table",
    plots: Annotated[bool, typer.Option("--plots/--no-plots", help="Write sweep.png.")] = True,
    sample_period: SamplePeriodOption = None,
    duration: DurationOption = None,
    tolerance: ToleranceOption = None,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No table (the files are still written).")] = False,
    snap_times: SnapTimesOption = False,
) -> None:
    """Plan once per value of a numeric config key; print cost and knot errors (the paper's Table 3)."""
    check_format(fmt_name)
    config = lib.load_config(config_file, sets or (), sets_name="--set")
    section, key, values = lib.parse_range(set_range, "--set-range")
    plan_options(solver, tolerance)
    table = load_table(knots, sample_period, duration, tolerance, snap_times)
    outdir = Path(out) if out is not None else default_outdir(knots) / "sweep"
    lib.check_target(outdir)

    result = lib.sweep(table, config, section, key, values, solver, joint)
    rows = result.rows()
    # every text is made (and every number checked finite) before the folder is touched;
    # sweep.json goes in last and marks a complete set
    csv_text = to_csv(lib.SweepResult.COLUMNS, rows, str(outdir / "sweep.csv"))
    json_text = lib.to_json(result.to_dict(), source=str(outdir / "sweep.json"))
    with lib.OutputFolder(outdir, marker="sweep.json") as folder:
        lib.write_text(folder.path("sweep.csv"), csv_text)
        if plots:
            lib.plot_sweep(folder.path("sweep.png"), result.key, result.values, result.cost, result.knot_error_rms,
                       result.knot_error_max, result.joints, result.units)
        lib.write_text(folder.path("sweep.json"), json_text)
    if not (quiet and fmt_name == "table"):
        emit_table(fmt_name, lib.SweepResult.COLUMNS, rows, result.to_dict(), lambda: _rich_table(result, outdir))
    stalled = [f"{v:g}" for v, c in zip(result.values, result.converged, strict=True) if c is False]
    if stalled:
        warn(f"the {solver} solver did not converge for {result.key} = {', '.join(stalled)} "
             "(figures are where it stopped; see sweep.json solver_info)")


def _rich_table(result, outdir: Path):
    from rich import box
    from rich.markup import escape as markup
    from rich.table import Table

    def escape(text: str) -> str:  # neither rich markup nor terminal control sequences from the knot file
        return markup(printable(text))

    unit = result.units or "units"
    many = len(result.joints) > 1
    title = f"{result.solver} solver: effect of {result.key} -> {outdir}"
    t = Table(title=escape(title), title_justify="left", box=box.SIMPLE_HEAD,
              caption=escape(f"objective = 1/2 sum (jerk^2) h on the grid [{unit}²/s⁵]"), caption_justify="left")
    t.add_column(escape(result.key), justify="right")
    if many:
        t.add_column("joint")
    for head in ("objective function value", f"RMS knot error ({unit})", f"max knot error ({unit})", "converged"):
        t.add_column(escape(head), justify="right")
    for value, name, cost, rms, worst, conv in result.rows():
        cells = [f"{value:g}"] + ([escape(name)] if many else [])
        cells += [fmt(cost), fmt(rms), fmt(worst), "-" if conv is None else ("yes" if conv else "no")]
        t.add_row(*cells)
    return t



