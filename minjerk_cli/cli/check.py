"""``minjerk check``: a CI gate on a trajectory CSV (exit 0 pass, 1 fail, 2 bad input)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

import minjerk_cli.cli.lib as lib
from minjerk_cli.cli.app import app
from minjerk_cli.cli.common import EXIT_FAILED, JointLimitsOption, UrdfOption, handle_errors, read_trajectory_input
from minjerk_cli.errors import InputError


@app.command("check")
@handle_errors
def check_command(
    trajectory: Annotated[str, typer.Argument(metavar="TRAJ", help="Trajectory CSV; '-' reads stdin (e.g. from minjerk plan --out -).", show_default=False)],
    knots: Annotated[Path, typer.Option("--knots", "-k", metavar="KNOTS", help="The knot table to check against.", show_default=False)],
    urdf: UrdfOption = None,
    joint_limits: JointLimitsOption = None,
    timestamps: Annotated[str, typer.Option("--timestamps", metavar="HOW", help="For a CSV with unequal time steps: as-written (the samples were taken at these times) or nominal (they are evenly spaced and the times carry clock noise).")] = "as-written",
    max_knot_error: Annotated[Optional[float], typer.Option("--max-knot-error", metavar="X", help="Fail when any joint misses a knot by more than this [units].")] = None,
    max_cost: Annotated[Optional[float], typer.Option("--max-cost", metavar="X", help="Fail when any joint's jerk cost exceeds this [units^2/s^5].")] = None,
    cost_kind: Annotated[str, typer.Option("--cost", metavar="KIND", help="Which cost --max-cost gates: controller (the jerk a controller executes through the samples) or paper (Eq. 20's stencil).")] = "controller",
    limits: Annotated[bool, typer.Option("--limits", help="Fail on any violation of the joint limits (implied by --urdf and --joint-limits).")] = False,
    effort: Annotated[bool, typer.Option("--effort", help="Fail where any joint's |torque| exceeds its effort limit (needs the arm's dynamics: --urdf, or the knot file's urdf:, with link inertias).")] = False,
    quiet: Annotated[bool, typer.Option("--quiet", "-q", help="No 'ok' line when everything holds.")] = False,
) -> None:
    """Check a trajectory against knots, limits and effort: exit 0 when every criterion holds, 1 (one line per failure) when not."""
    if cost_kind not in lib.COST_KINDS:
        raise InputError(f"--cost {cost_kind!r}: expected one of {', '.join(lib.COST_KINDS)}")
    # a robot description is given to be checked against
    limits = limits or urdf is not None or joint_limits is not None
    criteria = lib.Criteria(max_knot_error=max_knot_error, max_cost=max_cost, limits=limits, cost_kind=cost_kind,
                            effort=effort)
    if not criteria.any():
        raise InputError("check: give at least one criterion: --max-knot-error, --max-cost, --limits or --effort")
    for name, value in (("--max-knot-error", max_knot_error), ("--max-cost", max_cost)):
        if value is not None and not value >= 0:
            raise InputError(f"{name}: must be a number >= 0, got {value!r}")
    times, values, columns, source = read_trajectory_input(trajectory)
    traj = lib.assess(times, values, columns, knots, source, urdf=urdf, joint_limits=joint_limits,
                      timestamps=timestamps)
    failures = lib.check(traj, criteria, urdf=urdf)
    flags = {"max_knot_error": "--max-knot-error", "max_cost": "--max-cost"}
    for f in failures:
        bound = f" exceeds {flags[f.criterion]} {f.bound:g}" if f.bound is not None else ""
        sys.stdout.write(f"FAIL {source}: {f.joint}: {f.what}{bound}\n")
    if failures:
        raise typer.Exit(EXIT_FAILED)
    if not quiet:
        held = [f"knot error <= {max_knot_error:g}" if max_knot_error is not None else None,
                f"{cost_kind} cost <= {max_cost:g}" if max_cost is not None else None,
                "joint limits" if limits else None, "effort limits" if effort else None]
        sys.stdout.write(f"ok {source}: {', '.join(h for h in held if h)}\n")
