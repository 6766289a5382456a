"""``report.json``: the one place a trajectory's typed objects become a dict.

Nothing reads this dict back to decide anything; it is a serializer, like
the CSV and the plots.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from minjerk_cli.errors import InputError
from minjerk_cli.model.grid import seconds
from minjerk_cli.model.limits import JointLimits
from minjerk_cli.model.trajectory import Trajectory

if TYPE_CHECKING:
    from minjerk_cli.model.robot import RobotModel
    from minjerk_cli.model.score import Certificate, Score, Violation
    from minjerk_cli.model.torques import EffortInterval, TorqueScore

__all__ = ["METRIC", "TORQUE_METRIC", "build_report", "certificate_entry", "effort_interval_entry",
           "joint_entries", "limits_entry", "report", "robot_entry", "torque_units", "torques_entry",
           "violation_entry"]

_DERIVED = ("velocity", "acceleration", "jerk")

METRIC = "discrete jerk cost 1/2 sum (S_i/(2h^3))^2 h [units^2/s^5]"
CONTROLLER_METRIC = ("controller jerk cost 1/2 sum (Delta^3 theta_i/h^3)^2 h over the written samples, "
                     "rest extension at the ends [units^2/s^5]")
TORQUE_METRIC = ("torque-change cost 1/2 int (dtau/dt)^2 dt over [0, T] of the continuous form "
                 "[N^2 m^2/s; N^2/s for a prismatic joint]")


def _num(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def limits_entry(limits: JointLimits | None, joints: tuple[str, ...]) -> dict | None:
    """The limits per joint (``None`` where unlimited)."""
    if limits is None or not limits.any():
        return None
    return {name: {"position": [_num(limits.position_min[j]), _num(limits.position_max[j])],
                   "velocity": _num(limits.velocity[j]), "acceleration": _num(limits.acceleration[j]),
                   "jerk": _num(limits.jerk[j])} for j, name in enumerate(joints)}


def violation_entry(v: Violation) -> dict:
    """One violation as JSON: its worst sample and every interval of samples beyond the limit.

    Examples
    --------
    >>> from minjerk_cli.model.score import Interval, Violation
    >>> e = violation_entry(Violation("j1", "velocity", 3.0, 2.0, 0.4, 0, (Interval(0.3, 0.5, 3.0, 0.4),), 1))
    >>> e["intervals"], e["interval_count"]
    ([{'start': 0.3, 'end': 0.5, 'peak': 3.0, 'time': 0.4, 'limit': 2.0}], 1)
    """
    return {"joint": v.joint, "quantity": v.quantity, "peak": v.peak, "limit": v.limit, "time": seconds(v.time),
            "intervals": [{"start": seconds(i.start), "end": seconds(i.end), "peak": i.peak, "time": seconds(i.time),
                           "limit": v.limit} for i in v.intervals],
            "interval_count": v.interval_count}


def _ratio(value: float, bound: float) -> float | None:
    return float(value / bound) if np.isfinite(bound) and bound > 0 else None


def _position_ratio(low: float, high: float, lo: float, hi: float) -> float | None:
    """The reach of the range beyond its middle towards the nearer bound, over the bound's (1 on the bound).

    The middle is that of the limits, or of the trajectory's own range when one side is open.
    """
    if not (np.isfinite(lo) or np.isfinite(hi)):
        return None
    mid = 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) else 0.5 * (low + high)
    ratios = []
    for extreme, bound, sign in ((low, lo, -1.0), (high, hi, 1.0)):
        if np.isfinite(bound):
            reach = sign * (bound - mid)
            ratios.append(1.0 if extreme == bound else sign * (extreme - mid) / reach if reach > 0 else None)
    # a bound at or past the middle with the extreme beyond it has no ratio; within says which
    return None if None in ratios else float(max(ratios))


def certificate_entry(cert: Certificate, limits: JointLimits | None, joints: tuple[str, ...]) -> dict:
    """The certificate as JSON: per joint the exact extrema of the continuous trajectory and their ratio to the limits.

    ``ratio`` is the largest |value| over its limit (``None`` without a
    finite limit); for the position it is the reach beyond the middle of the
    limits (of the trajectory's range when one side is open) towards the
    nearer bound over the bound's, so ``ratio <= 1`` when the limits hold for
    all t, as ``within`` says.
    """
    out = []
    for j, name in enumerate(joints):
        lo = float(limits.position_min[j]) if limits is not None else -np.inf
        hi = float(limits.position_max[j]) if limits is not None else np.inf
        low, high = float(cert.position_min[j]), float(cert.position_max[j])
        entry: dict[str, Any] = {"name": name, "position": {
            "min": low, "min_time": seconds(cert.position_min_time[j]), "max": high,
            "max_time": seconds(cert.position_max_time[j]), "limit": [_num(lo), _num(hi)],
            "ratio": _position_ratio(low, high, lo, hi), "within": bool(lo <= low and high <= hi)}}
        for q in _DERIVED:
            bound = float(getattr(limits, q)[j]) if limits is not None else np.inf
            peak = float(cert.peak[q][j])
            entry[q] = {"max": peak, "time": seconds(cert.peak_time[q][j]), "limit": _num(bound),
                        "ratio": _ratio(peak, bound), "within": bool(peak <= bound)}
        out.append(entry)
    return {"method": cert.method, "pieces": cert.pieces, "joints": out}


def joint_entries(score: Score, joints: tuple[str, ...]) -> list[dict]:
    """The report's ``joints`` list: one JSON-ready dict per joint."""
    out = []
    for j, name in enumerate(joints):
        entry: dict[str, Any] = {
            "name": name,
            "cost_controller": float(score.cost_controller[j]),
            "cost": float(score.cost[j]),
        }
        if score.cost_continuous is not None:
            entry["cost_continuous"] = float(score.cost_continuous[j])
        entry.update({
            "peak_jerk_controller": float(score.peak_jerk_controller[j]),
            "zigzag_max": float(score.zigzag_max[j]),
            "knot_error_rms": float(score.knot_error_rms[j]),
            "knot_error_max": float(score.knot_error_max[j]),
            "endpoint": {k: [float(v[0, j]), float(v[1, j])] for k, v in score.endpoint.items()},
            "peak": {k: float(v[j]) for k, v in score.peak.items()},
            "peak_time": {k: seconds(v[j]) for k, v in score.peak_time.items()},
            "position_range": [float(score.position_min[j]), float(score.position_max[j])],
        })
        out.append(entry)
    return out


def torque_units(robot: RobotModel) -> list[str]:
    """The SI unit of each column's torque: ``"N m"`` for a revolute or continuous joint, ``"N"`` for a prismatic one.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> robot = mj.load_knots("sample_knots/puma560_torque.yaml").robot
    >>> torque_units(robot)
    ['N m', 'N m', 'N m', 'N m', 'N m', 'N m']
    """
    return ["N" if robot.kinds[c] == "prismatic" else "N m" for c in robot.columns]


def effort_interval_entry(v: EffortInterval) -> dict:
    """One stretch of samples over an effort limit as JSON (``null`` for a peak beyond double precision).

    Examples
    --------
    >>> from minjerk_cli.model.torques import EffortInterval
    >>> effort_interval_entry(EffortInterval("j2", 0.5, 0.75, 120.0, 0.61, 97.6))
    {'joint': 'j2', 'start': 0.5, 'end': 0.75, 'peak': 120.0, 'time': 0.61, 'limit': 97.6}
    """
    return {"joint": v.joint, "start": seconds(v.start), "end": seconds(v.end), "peak": _num(v.peak),
            "time": seconds(v.time), "limit": _num(v.limit)}


def robot_entry(robot: RobotModel) -> dict:
    """The dynamics model's summary: where it came from, the armature per joint, gravity and the payload.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> e = robot_entry(mj.load_knots("sample_knots/puma560_torque.yaml").robot)
    >>> e["source"], e["armature"]["j1"], e["gravity"], e["payload"]
    ('sample_knots/puma560_dynamics.urdf', 0.78403, [0.0, 0.0, -9.81], None)
    """
    payload = robot.payload
    return {"source": robot.source,
            "armature": {name: float(robot.armature[c]) for name, c in zip(robot.names, robot.columns, strict=True)},
            "gravity": [float(g) for g in robot.gravity],
            "payload": None if payload is None else {"mass": float(payload.mass),
                                                     "com": [float(c) for c in payload.com]}}


def torques_entry(tq: TorqueScore, robot: RobotModel, derivatives_from: str) -> dict:
    """The report's ``torques`` section: per joint the peak |torque|, its ratio to the effort limit and 1/2 int tau'^2.

    Everything is SI (``units`` per joint); a figure beyond double precision
    is ``null``, as are ``effort`` and ``ratio`` where a joint has no effort
    limit and ``torque_rate_cost`` without a continuous form.
    ``violations`` lists every interval over an effort limit.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> traj = mj.plan(mj.load_knots("sample_knots/puma560_torque.yaml"))
    >>> t = torques_entry(traj.torques, traj.knots.robot, "continuous")
    >>> t["joints"][1]["name"], t["joints"][1]["units"], round(t["joints"][1]["ratio"], 4), t["violations"]
    ('j2', 'N m', 0.2306, [])
    """
    units = torque_units(robot)
    rate = tq.torque_rate_cost
    joints = []
    for j, name in enumerate(robot.names):
        effort = float(tq.effort[j])
        joints.append({"name": name, "kind": robot.kinds[robot.columns[j]], "units": units[j],
                       "peak": _num(tq.peak[j]), "peak_time": seconds(tq.peak_time[j]), "effort": _num(effort),
                       "ratio": _ratio(float(tq.peak[j]), effort) if np.isfinite(tq.peak[j]) else None,
                       "torque_rate_cost": None if rate is None else _num(rate[j])})
    largest = max((e for e in joints if e["ratio"] is not None), key=lambda e: e["ratio"], default=None)
    return {"metric": TORQUE_METRIC, "derivatives_from": derivatives_from, "samples": int(tq.times.size),
            "largest_ratio": None if largest is None else {"joint": largest["name"], "ratio": largest["ratio"]},
            "torque_rate_cost": None if rate is None else _num(float(np.sum(rate))),
            "joints": joints, "violations": [effort_interval_entry(v) for v in tq.violations],
            "violation_count": len(tq.violations), "model": robot_entry(robot)}


def _at_own_times(grid: dict | None) -> bool:
    """True for a trajectory CSV scored at its own unequal times (no sample period of its own)."""
    return grid is not None and not grid["uniform"] and grid.get("timestamps") != "nominal"


def _state(state) -> dict:
    return {"velocity": state.velocity.tolist(), "acceleration": state.acceleration.tolist()}


def report(traj: Trajectory) -> dict:
    """The JSON report of a planned trajectory: what ``report.json`` holds.

    Parameters
    ----------
    traj : Trajectory
        One planned table (index a batch first: ``traj[b]``).

    Returns
    -------
    dict
        JSON-ready: per joint the controller cost, Eq. 20 cost, continuous
        cost, knot errors, end derivatives and peaks; the limits and their
        sources, every violation, the method's diagnostics; with a dynamics
        model the ``torques`` (:func:`torques_entry`).

    Raises
    ------
    InputError
        For something other than a trajectory, or a batch.

    Examples
    --------
    >>> import minjerk_cli as mj
    >>> r = mj.report(mj.plan(mj.Knots(times=[0, 1], values=[[0.0], [1.0]], sample_period=0.01)))
    >>> r["solver"], r["samples"], r["joints"][0]["name"]
    ('quintic', 101, 'j1')
    """
    check_single(traj, "report")
    return build_report(traj)


def check_single(traj: Trajectory, what: str) -> None:
    """Refuse anything but one planned table (a batch has no single report or folder)."""
    if not isinstance(traj, Trajectory):
        raise InputError(f"traj: expected a trajectory from mj.plan, got {type(traj).__name__}", keyword="traj")
    if traj.batch is not None:
        raise InputError(f"{what}: a batch of {traj.batch} tables has no single {what}; index it first, "
                         f"e.g. traj[0]", keyword="traj")


def build_report(traj: Trajectory) -> dict:
    """The report.json contents of a single (not batched) trajectory."""
    p = traj.problem
    knots = traj.knots
    diag = traj.diagnostics
    grid = diag.details.get("time_grid")  # a trajectory CSV's time steps
    info = diag.to_dict(p.column_names)
    info.pop("time_grid", None)
    report: dict[str, Any] = {
        "name": knots.name,
        "solver": traj.method,
        "units": knots.units,
        "sample_period": grid["median_step"] if _at_own_times(grid) else p.h,
        "duration": knots.duration,
        "samples": p.n + 1,
        "knots": p.n_knots,
        "knots_file": traj.knots_file,
        "knot_times": knots.times.tolist(),
        "metric": METRIC,
        "controller_metric": CONTROLLER_METRIC,
        "derivatives_from": traj.score.derivatives_from,
        "converged": diag.converged is not False,
        "config": traj.config,
        "joints": joint_entries(traj.score, knots.joints),
        "limits": limits_entry(knots.limits, knots.joints),
        "limit_sources": knots.limit_sources if knots.limit_sources else (
            {name: {q: "knot file" for q, v in spec.items() if v is not None and v != [None, None]}
             for name, spec in (limits_entry(knots.limits, knots.joints) or {}).items()} or None),
        "violations": [violation_entry(v) for v in traj.score.violations],
        "solver_info": info,
    }
    if grid is not None:
        report["time_grid"] = grid
    cert = traj.score.certificate
    if cert is not None:
        report["certificate"] = certificate_entry(cert, knots.limits, knots.joints)
    if traj.torques is not None and knots.robot is not None:
        report["torques"] = torques_entry(traj.torques, knots.robot,
                                          "continuous" if traj.result.continuous is not None else "differences")
    if not knots.at_rest:
        report["start"] = _state(knots.start)
        report["end"] = _state(knots.end)
    if traj.result.knot_targets is not None:
        report["knot_targets"] = traj.result.knot_targets.tolist()
    if knots.tolerance is not None:
        report["tolerance"] = knots.tolerance.tolist()
    if traj.output is not None or traj.output_violations:
        out = traj.output
        entry: dict[str, Any] = {"violations": [violation_entry(v) for v in traj.output_violations]}
        if out is not None:
            entry = {"period": out.period, "samples": int(out.times.size), "method": out.method, **entry}
        report["output"] = entry
    if traj.retimed is not None:
        r = traj.retimed
        report["retime"] = {"objective": r.objective, "weight": r.weight, "times": r.times.tolist(),
                            "duration": r.duration, "baseline_duration": r.baseline_duration,
                            "jerk_cost": r.jerk_cost, "baseline_jerk_cost": r.baseline_jerk_cost,
                            "optimum_duration": r.optimum_duration, "optimum_jerk_cost": r.optimum_jerk_cost,
                            "snap_jerk_cost_change": r.jerk_cost - r.optimum_jerk_cost,
                            "snap_duration_change": r.duration - r.optimum_duration,
                            "iterations": r.iterations, "seconds": r.seconds, "shape": r.shape,
                            "shaped_duration": r.shaped_duration, "refine": r.refine}
    if traj.snapped is not None:
        shift, knot = traj.snapped.largest
        report["snap_times"] = {"shifts": traj.snapped.shifts.tolist(), "largest_shift": shift, "knot": knot}
    if traj.fit is not None:
        report["fit_duration"] = {"duration": traj.fit.duration, "estimate": traj.fit.estimate,
                                  "original_duration": traj.fit.original_duration, "tried": traj.fit.tried}
    return report
