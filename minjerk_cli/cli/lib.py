"""The library as the command line uses it, each name loaded on first use.

``minjerk --help`` and shell completion must not pay for numpy and the
library's seventy modules: they only need the commands' options.  So the
command modules reach the library through this table, like the package's own
facade (``import minjerk_cli as mj``) and the solver registry do: a name
imports its module the first time a command uses it.  The table is the
command line's whole view of the library below it; ``tests/test_architecture.py``
checks that every entry exists and that nothing else in ``cli/`` imports the
library's numerical modules directly.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

__all__ = ["WHERE"]

#: name -> the module that defines it.
WHERE: dict[str, str] = {
    **dict.fromkeys(("COST_KINDS", "Criteria", "assess", "check", "intervals_text", "nominal_times", "sample_period",
                     "check_timestamps", "trajectory_columns"), "minjerk_cli.api.assess"),
    "compare": "minjerk_cli.api.compare",
    **dict.fromkeys(("SweepResult", "parse_range", "sweep"), "minjerk_cli.api.sweep"),
    **dict.fromkeys(("expand_inputs", "plan_file", "plan_many"), "minjerk_cli.batch"),
    "resample": "minjerk_cli.core.resample",
    "snap_nearest": "minjerk_cli.core.snap",
    "load_config": "minjerk_cli.io.config",
    "load_knots": "minjerk_cli.io.knot_file",
    **dict.fromkeys(("read_trajectory_bytes", "read_trajectory_path"), "minjerk_cli.io.trajectory_csv"),
    **dict.fromkeys(("write_rows", "write_trajectory"), "minjerk_cli.output.csv"),
    **dict.fromkeys(("to_json", "write_text"), "minjerk_cli.output.files"),
    **dict.fromkeys(("OutputFolder", "check_target", "child_folder", "publish_single", "safe_folder_name"),
                    "minjerk_cli.output.folder"),
    **dict.fromkeys(("draw_beside", "plot_compare", "plot_sweep"), "minjerk_cli.output.plots"),
    "report": "minjerk_cli.output.report",
    "write_stream": "minjerk_cli.output.writer",
}


def __getattr__(name: str) -> Any:
    if name in WHERE:
        value = getattr(import_module(WHERE[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'minjerk_cli.cli.lib' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(WHERE))
