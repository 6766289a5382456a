"""Solver parameters: defaults, YAML merge, ``--set`` overrides, validation.

The schema below is the single source of truth.  ``configs/default.yaml`` is
generated from it (:func:`default_yaml`) and a test keeps the two identical,
so every parameter that exists is in that file with its comment.  A config is
a plain nested dict ``{section: {key: value}}`` after validation; it goes
verbatim into every report.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from minjerk_cli.errors import InputError
from minjerk_cli.io.files import read_text
from minjerk_cli.io.yaml import load
from minjerk_cli.messages import brief

__all__ = ["Param", "apply_set", "default_yaml", "defaults", "from_options", "load_config", "merge", "option_names", "parse_assignment"]


@dataclass(frozen=True)
class Param:
    """One configuration key.

    Attributes
    ----------
    default : Any
        The value used when nothing overrides it; its type types ``--set``.
    doc : str
        The comment written next to the key in ``configs/default.yaml``.
    choices : tuple
        Allowed values for a string key.
    minimum, maximum : float or None
        Inclusive bounds for numbers.
    positive : bool
        Require a number > 0.
    weights : bool
        Accept one positive number or a list of positive numbers.
    """

    default: Any
    doc: str
    choices: tuple = ()
    minimum: float | None = None
    maximum: float | None = None
    positive: bool = False
    weights: bool = False


SCHEMA: dict[str, dict[str, Param]] = {
    "exact": {
        "method": Param(
            "auto",
            "auto | piecewise | banded. piecewise: kernel pieces per knot interval, accurate at any "
            "sampling rate. banded: Cholesky in the sample basis, allowed only up to 20 samples per knot "
            "interval (its condition number grows like M^6). auto = banded where it is accurate to 1e-10 of "
            "the span (at most 20 samples per interval, no run of 50,000 samples without a fixed sample of "
            "each parity: docs/exact_solver.md), else piecewise",
            choices=("auto", "piecewise", "banded"),
        ),
    },
    "network": {
        "integrator": Param(
            "rk4",
            "rk4 | stiff. rk4 = classical fourth-order Runge-Kutta with a fixed step, as in the "
            "paper (section 4); stiff = implicit (scipy solve_ivp, see stiff_method) for fine grids",
            choices=("rk4", "stiff"),
        ),
        "step": Param(0.005, "RK4 step in network time units (the paper: 5 msec, section 4)", positive=True),
        "constraint_weight": Param(
            1.0,
            "c of Eq. (24): one positive number for every constraint, or a list of L+2 numbers in "
            "sample order (theta_1, theta_2, interior knots, theta_N-2, theta_N-1)",
            weights=True,
        ),
        "tolerance": Param(
            1e-9, "relative to each joint's knot span: converged when max|dtheta/dt|, max|g| and the distance "
            "max|theta - theta*| to the network's fixed point (the exact optimum) are all below this times the span",
            positive=True,
        ),
        "max_time": Param(
            1e5, "stop at this network time even if not converged (reported as converged: false; minjerk plan "
            "then exits 3 unless --allow-unconverged); at most 1e12",
            positive=True, maximum=1e12,
        ),
        "init": Param(
            "trig",
            "initial theta: trig (the paper's choice: the minimum-jerk trigonometric spline), "
            "quintic, linear or zeros",
            choices=("trig", "quintic", "linear", "zeros"),
        ),
        "lambda_initial": Param(0.0, "initial value of every lambda neuron (the paper: 0)"),
        "check_every": Param(
            64, "rk4: steps between convergence checks (and energy records) early in a run; "
            "later checks are spaced by at most 1/64 of the elapsed steps", minimum=1,
        ),
        "dense_limit": Param(
            1024, "rk4: largest neuron count for which the RK4 map is powered as a matrix "
            "(many steps at once, dense: at most 8192); above it the network is stepped one step at a time",
            minimum=1, maximum=8192,
        ),
        "max_neuron_steps": Param(
            2e10, "rk4 stepped one step at a time: refuse runs whose neurons x steps would exceed this",
            positive=True,
        ),
        "stiff_method": Param("BDF", "stiff: BDF or Radau (scipy.integrate.solve_ivp)", choices=("BDF", "Radau")),
        "rtol": Param(1e-6, "stiff: relative tolerance of the implicit integrator (>= 1e-13); the run stops "
                      "at the network's fixed point, so integration error does not accumulate there, and "
                      "tighter values only shrink the steps (at M = 20, 1e-10 does not finish in 300 s)",
                      minimum=1e-13),
        "atol": Param(1e-6, "stiff: absolute tolerance of the implicit integrator", positive=True),
    },
    "annealing": {
        "enabled": Param(True, "restart the converged network from perturbed states (section 3)"),
        "restarts": Param(10, "how many further minima to find after the first (the paper: 10; at most 1000)",
                          minimum=0, maximum=1000),
        "perturbation": Param(
            10.0,
            "largest perturbation, as an RMS over the theta neurons in the knot units: each restart "
            "adds r*u*sqrt(n) with u uniform on the unit sphere and r uniform in [0, perturbation] (at most 1e6)",
            minimum=0.0, maximum=1e6,
        ),
        "seed": Param(0, "random seed for the perturbations (same seed, same run; >= 0)", minimum=0),
    },
    "limits": {
        "mode": Param(
            "auto",
            "auto | keep | report-only. keep: plan the least jerk within the joint limits for all t "
            "(position, velocity, acceleration, jerk; methods that can: quintic); auto = keep where "
            "the method can and limits are known, else report; report-only = plan, then report violations",
            choices=("auto", "keep", "report-only"),
        ),
        "refine": Param(8, "keep: pieces per knot interval of the kept-limits quintic B-spline (the cost at "
                        "twice this is reported as the discretization gap); 1 to 64", minimum=1, maximum=64),
        "solver": Param("clarabel", "keep: the sparse QP solver (clarabel: interior point, chosen by measurement "
                        "in docs/limits.md; osqp and proxsuite if installed)",
                        choices=("clarabel", "osqp", "proxsuite")),
    },
    "torque_change": {
        "jerk_weight": Param(0.01, "rho: the torque-change method minimizes 1/2 int |dtau/dt|^2 + mu 1/2 int |jerk|^2 "
                             "with mu = rho C_tau / C_jerk of the minimum-jerk plan; 0 only when asked (ill-posed where "
                             "a joint barely changes any torque, docs/dynamics.md)", minimum=0.0),
        "starts": Param(1, "how many starts: the quintic's knot velocities and accelerations, then perturbed ones "
                        "(the paper's annealing restarts); the best is kept and the spread between them reported; 1 to 100",
                        minimum=1, maximum=100),
        "start_scale": Param(0.5, "size of a further start's Gaussian perturbation, times each joint's largest knot "
                             "velocity and acceleration", minimum=0.0, maximum=100.0),
        "start_seed": Param(0, "random seed for the perturbed starts (>= 0)", minimum=0),
    },
    "soft": {
        "knot_weight": Param(
            1.0,
            "w: the soft solver minimizes sum S_i^2 + (w/2) sum (theta_k - phi_k)^2 over the interior "
            "knots (the paper's objective and the penalty its constraint weight c applies); end values "
            "and rest samples stay exact; at most 1e12 (for exact knots use the exact solver)",
            positive=True, maximum=1e12,
        ),
    },
}


def _fresh(value: Any) -> Any:
    """A copy of a config value that shares nothing mutable (a plan may edit its config; the defaults stay)."""
    if isinstance(value, (bool, int, float, str, type(None))):
        return value
    if isinstance(value, dict):
        return {k: _fresh(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_fresh(v) for v in value]
    return copy.deepcopy(value)


def defaults() -> dict:
    """A fresh copy of every default, ``{section: {key: value}}``."""
    return {section: {k: _fresh(p.default) for k, p in keys.items()} for section, keys in SCHEMA.items()}


def _coerce(section: str, key: str, value: Any, source: str) -> Any:
    """Validate ``value`` for ``section.key`` and return it in the default's type."""
    param = SCHEMA[section][key]
    where = f"{section}.{key}"
    default = param.default

    def number(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float, str)):
            raise InputError.at(source, where, f"expected a number, got {brief(v)}")
        try:
            out = float(v)
        except OverflowError:  # an integer beyond the float range
            out = math.inf
        except ValueError:
            raise InputError.at(source, where, f"expected a number, got {brief(v)}") from None
        if not math.isfinite(out):
            raise InputError.at(source, where, f"expected a finite number, got {brief(v)}")
        if param.positive and out <= 0:
            raise InputError.at(source, where, f"must be positive, got {brief(v)}")
        if param.minimum is not None and out < param.minimum:
            raise InputError.at(source, where, f"must be >= {param.minimum:g}, got {brief(v)}")
        if param.maximum is not None and out > param.maximum:
            raise InputError.at(source, where, f"must be <= {param.maximum:g}, got {brief(v)}")
        return out

    if param.weights:
        if isinstance(value, (list, tuple)):
            if not value:
                raise InputError.at(source, where, "an empty list; give one number or one per constraint")
            out = [number(v) for v in value]
            if any(v <= 0 for v in out):
                raise InputError.at(source, where, f"every weight must be positive, got {brief(value)}")
            return out
        out = number(value)
        if out <= 0:
            raise InputError.at(source, where, f"must be positive, got {brief(value)}")
        return out
    if isinstance(default, bool):
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false", "yes", "no", "on", "off"):
            return value.lower() in ("true", "yes", "on")
        raise InputError.at(source, where, f"expected true or false, got {brief(value)}")
    if isinstance(default, int):
        out = number(value)
        if out != int(out):
            raise InputError.at(source, where, f"expected a whole number, got {brief(value)}")
        return int(out)
    if isinstance(default, float):
        return number(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise InputError.at(source, where, f"expected one of {', '.join(param.choices)}, got {brief(value)}")
        if param.choices and value not in param.choices:
            raise InputError.at(source, where, f"unknown value {brief(value)}; expected one of {', '.join(param.choices)}")
        return value
    raise AssertionError(f"schema type for {where} not handled")  # programming error, not user input


def _check_key(section: str, key: str | None, source: str) -> None:
    if section not in SCHEMA:
        raise InputError.at(source, section, f"unknown section; known sections: {', '.join(SCHEMA)}")
    if key is not None and key not in SCHEMA[section]:
        raise InputError.at(
            source, f"{section}.{key}", f"unknown key; keys of {section}: {', '.join(SCHEMA[section])}"
        )


def merge(config: dict, overrides: dict, source: str) -> dict:
    """Validate ``overrides`` ({section: {key: value}}) and apply them to a copy of ``config``."""
    out = _fresh(config)
    if overrides is None:
        return out
    if not isinstance(overrides, dict):
        raise InputError(f"{source}: expected a mapping of sections ({', '.join(SCHEMA)})")
    for section, keys in overrides.items():
        _check_key(str(section), None, source)
        if keys is None:
            continue
        if not isinstance(keys, dict):
            raise InputError.at(source, str(section), f"expected a mapping of keys, got {brief(keys)}")
        for key, value in keys.items():
            _check_key(section, str(key), source)
            out[section][key] = _coerce(section, key, value, source)
    return out


def parse_assignment(text: str, option: str = "sets") -> tuple[str, str, str]:
    """Split ``section.key=value`` and check the key exists; ``option`` names the argument in messages."""
    if "=" not in text:
        raise InputError(f"{option} {brief(text)}: expected section.key=value, e.g. network.step=0.001")
    dotted, raw = text.split("=", 1)
    parts = dotted.strip().split(".")
    if len(parts) != 2 or not all(parts):
        raise InputError(f"{option} {brief(text)}: expected section.key=value, e.g. network.step=0.001")
    section, key = parts
    _check_key(section, key, option)
    return section, key, raw.strip()


def apply_set(config: dict, text: str, option: str = "sets") -> dict:
    """Apply one ``section.key=value`` (the value is read as YAML, then typed)."""
    section, key, raw = parse_assignment(text, option)
    value = load(raw, f"{option} {section}.{key}", what="value") if raw else raw
    return merge(config, {section: {key: value}}, option)


def load_config(path: str | Path | None = None, sets: list[str] | tuple[str, ...] = (), *,
                sets_name: str = "sets") -> dict:
    """Defaults, then the YAML file at ``path`` merged over them, then each ``section.key=value`` of ``sets``.

    ``sets_name`` names the assignments in messages (the command line passes its ``--set``).

    Raises
    ------
    InputError
        For a missing or invalid file, an unknown section or key, or a value of
        the wrong type or range, naming the file (or option) and the key.
    """
    config = defaults()
    if path is not None:
        path = Path(path)
        if not path.exists() and not path.is_symlink():
            raise InputError(f"{path}: config file not found")
        text = read_text(path, "a config file (YAML)")
        config = merge(config, load(text, str(path)) or {}, str(path))
    for text in sets:
        config = apply_set(config, text, sets_name)
    return config


#: Flat option names that would be ambiguous next to ``mj.plan``'s own arguments.
_RESERVED = ("method", "tolerance", "mode", "solver")


def option_names() -> dict[str, tuple[str, str]]:
    """Every keyword ``mj.plan`` takes for a config key: ``name -> (section, key)``.

    ``section_key`` always works (``network_step``); the bare key too where it
    is unique across sections and not one of ``mj.plan``'s own arguments
    (``step``, ``restarts``; but ``exact_method`` and ``network_tolerance``).

    Examples
    --------
    >>> option_names()["restarts"], option_names()["network_tolerance"]
    (('annealing', 'restarts'), ('network', 'tolerance'))
    """
    out: dict[str, tuple[str, str]] = {}
    counts: dict[str, int] = {}
    for keys in SCHEMA.values():
        for key in keys:
            counts[key] = counts.get(key, 0) + 1
    for section, keys in SCHEMA.items():
        for key in keys:
            out[f"{section}_{key}"] = (section, key)
            if counts[key] == 1 and key not in _RESERVED:
                out[key] = (section, key)
    return out


def from_options(config: dict | str | Path | None, options: dict[str, Any], source: str = "options") -> dict:
    """A validated config from a base (dict, YAML path or None) and keyword options.

    Raises
    ------
    InputError
        For an unknown option (listing the valid ones) or a value of the wrong
        type or range (naming the option).

    Examples
    --------
    >>> from_options(None, {"restarts": 3})["annealing"]["restarts"]
    3
    """
    if config is None:
        base = defaults()
    elif isinstance(config, (str, Path)):
        base = load_config(config)
    elif isinstance(config, dict):
        base = merge(defaults(), config, "config")
    else:
        raise InputError(f"config: expected a mapping of sections, a YAML path or None, got {type(config).__name__}")
    if not options:
        return base  # already a fresh, validated copy
    names = option_names()
    overrides: dict[str, dict[str, Any]] = {}
    for name, value in options.items():
        if name not in names:
            raise InputError(f"{source}: unknown option {brief(name)}; valid options: {', '.join(sorted(names))}",
                             keyword=name)
        section, key = names[name]
        overrides.setdefault(section, {})[key] = value
    return merge(base, overrides, source)


def _yaml_scalar(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if value == 0 or 1e-3 <= abs(value) < 1e6:
            return repr(value)
        digits = next(d for d in range(1, 18) if float(f"{value:.{d}e}") == value)  # shortest exact form
        mantissa, exponent = f"{value:.{digits}e}".split("e")  # YAML 1.1 floats need the dot: 1.0e-9
        return f"{mantissa}e{exponent[0]}{int(exponent[1:])}"
    return str(value)


def default_yaml() -> str:
    """The text of ``configs/default.yaml``: every key, its default and its comment."""
    import textwrap

    lines = [
        "# minjerk default configuration: every solver parameter that exists, with its default.",
        "# Generated from minjerk_cli/io/config.py (SCHEMA); tests keep this file identical to it.",
        "# Use:  minjerk plan KNOTS --config FILE   (FILE may hold any subset of these keys)",
        "#       minjerk plan KNOTS --set section.key=value",
    ]
    for section, keys in SCHEMA.items():
        lines.append("")
        lines.append(f"{section}:")
        for key, param in keys.items():
            for chunk in textwrap.wrap(param.doc, 92):
                lines.append(f"  # {chunk}")
            lines.append(f"  {key}: {_yaml_scalar(param.default)}")
    return "\n".join(lines) + "\n"
