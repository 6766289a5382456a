#!/usr/bin/env python
"""Benchmark the network solver (Platt-Barr network of Simon 1993, Eq. 24).

(a) PUMA sample (sample_knots/puma560.yaml, configs/simon1993.yaml): median
    wall time of ``solvers.network.solve`` in-process (after one warm-up
    call), and the whole ``minjerk plan ... --no-plots -q`` with the network
    against the same command with ``--solver exact`` (ratio; target <= 2x).
(b) Batched RK4: the module's propagation with all joints as columns
    (``RK4Stepper``, sparse, one step at a time; and ``RK4Powers``, the
    powered dense map the solver uses for small networks) against a plain
    per-joint NumPy RK4 loop written here (each joint, each step, the four
    stages with the network's sparse or dense matrix-vector product), same
    step count.
(c) Growth with samples per knot interval M (PUMA knots, sample_period = 5/M,
    annealing off, network.max_time large): network time to converge, steps,
    converged flag and wall time for integrator rk4 and stiff, each run in a
    subprocess with a timeout.

Quick run:  python bench/bench_network.py --repeats 2 --rk4-steps 2000 --ms 5,10 --timeout 60
Full run:   python bench/bench_network.py
Parts:      --parts a,b,c
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, fmt_s, machine, median, minjerk_exe, print_machine, run_child, table  # noqa: E402

PUMA = REPO / "sample_knots" / "puma560.yaml"
SIMON = REPO / "configs" / "simon1993.yaml"
TARGET_CLI_RATIO = 2.0


def load(sample_period: float | None = None, sets: tuple[str, ...] = ()):
    from minjerk_cli.io.config import load_config
    from minjerk_cli.io.knot_file import load_knots
    from minjerk_cli.model.problem import Problem

    knots = load_knots(PUMA, sample_period=sample_period)
    config = load_config(SIMON, sets)
    return knots, config, Problem.from_knots(knots)


# ---------------------------------------------------------------------------
# (a)


def part_a(args) -> tuple[str, dict]:
    from minjerk_cli.model.problem import Problem
    from minjerk_cli.solvers import exact, network

    knots, config, _ = load()
    t0 = time.perf_counter()
    first = network.solve(Problem.from_knots(knots), config)
    first_wall = time.perf_counter() - t0
    walls = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        res = network.solve(Problem.from_knots(knots), config)
        walls.append(time.perf_counter() - t0)
    info = res.info
    ex = exact.solve(Problem.from_knots(knots), config)
    diff = float(abs(res.samples - ex.samples).max())
    ex_walls = []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        exact.solve(Problem.from_knots(knots), config)
        ex_walls.append(time.perf_counter() - t0)
    del first

    exe = minjerk_exe()
    cli = {"network": [], "exact": []}
    errors = {}
    with tempfile.TemporaryDirectory(prefix="minjerk-bench-") as tmp:
        for solver in ("network", "exact"):  # warm-up: .pyc and page cache
            run_child([exe, "plan", str(PUMA), "--config", str(SIMON), "--solver", solver, "--no-plots", "-q",
                       "--out", os.path.join(tmp, solver)])
        for _ in range(args.cli_repeats):
            for solver in ("network", "exact"):  # interleaved, so load drifts hit both alike
                r = run_child([exe, "plan", str(PUMA), "--config", str(SIMON), "--solver", solver, "--no-plots",
                               "-q", "--out", os.path.join(tmp, solver)])
                if r.returncode != 0:
                    errors[solver] = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
                cli[solver].append(r.wall)
    ratio = median(cli["network"]) / median(cli["exact"])
    rows1 = [
        ["`network.solve` (PUMA, simon1993)", len(walls), fmt_s(median(walls)), fmt_s(min(walls)), fmt_s(first_wall)],
        ["`exact.solve` (same problem)", len(ex_walls), fmt_s(median(ex_walls)), fmt_s(min(ex_walls)), "-"],
    ]
    rows2 = [
        ["`minjerk plan sample_knots/puma560.yaml --config configs/simon1993.yaml --no-plots -q`",
         len(cli["network"]), fmt_s(median(cli["network"])), fmt_s(min(cli["network"])), errors.get("network", "ok")],
        ["same with `--solver exact`", len(cli["exact"]), fmt_s(median(cli["exact"])), fmt_s(min(cli["exact"])),
         errors.get("exact", "ok")],
    ]
    restarts = info["annealing"]["restarts"]
    out = [
        table(["call", "runs", "median", "min", "first call (imports)"], rows1),
        "",
        f"Network: {info['neurons']['total']} neurons, propagation: {info.get('propagation', info.get('method'))}; converged = "
        f"{info['converged']}; first run: network time {info['network_time']:g} ({info['steps']:,} RK4 steps of "
        f"{info['step']:g}); then {restarts} annealing restarts as one batch of {restarts * knots.n_joints} columns"
        + (f" (network time {info['restarts'][-1]['network_time']:g})" if restarts else "")
        + f"; max |network - exact| over all samples = {diff:.3g} deg.",
        "",
        table(["command (subprocess, wall)", "runs", "median", "min", "status"], rows2),
        "",
        f"CLI ratio network / exact = {ratio:.2f} (target <= {TARGET_CLI_RATIO:g}: "
        f"{'met' if ratio <= TARGET_CLI_RATIO else 'NOT met'}).",
    ]
    raw = {"solve": walls, "solve_first": first_wall, "exact_solve": ex_walls, "cli": cli, "ratio": ratio,
           "info": {k: info.get(k) for k in ("converged", "network_time", "steps", "method", "neurons")},
           "max_diff_vs_exact": diff}
    return "\n".join(out), raw


# ---------------------------------------------------------------------------
# (b)


def rk4_per_joint(jac, y0, forcing, h: float, steps: int):
    """Plain RK4, one joint (column) at a time: four stages of ``jac @ y + f`` per step."""
    import numpy as np

    out = np.empty_like(y0)
    for j in range(y0.shape[1]):
        y = y0[:, j].copy()
        f = forcing[:, j].copy()
        for _ in range(steps):
            k1 = jac @ y + f
            k2 = jac @ (y + 0.5 * h * k1) + f
            k3 = jac @ (y + 0.5 * h * k2) + f
            k4 = jac @ (y + h * k3) + f
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        out[:, j] = y
    return out


def rk4_batched(jac, y0, forcing, h: float, steps: int):
    """The same RK4 with all columns at once (``jac`` dense: one matmul per stage)."""
    y = y0.copy()
    for _ in range(steps):
        k1 = jac @ y + forcing
        k2 = jac @ (y + 0.5 * h * k1) + forcing
        k3 = jac @ (y + 0.5 * h * k2) + forcing
        k4 = jac @ (y + h * k3) + forcing
        y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return y


def _rk4_row(ref, steps: int, name: str, t: float, y) -> list:
    """One table row: wall, per step, speed-ups over the per-joint loops, deviation from the sparse one."""
    import numpy as np

    y_sp, scale, t_sp, t_de, label = ref
    deviation = "0 (reference)" if y is None else f"{float(np.abs(y - y_sp).max()) / scale:.1e}"
    return [label, name, fmt_s(t), f"{t / steps * 1e6:.3g}", f"{t_sp / t:.3g}", f"{t_de / t:.3g}", deviation]


def part_b(args) -> tuple[str, dict]:
    import numpy as np

    from minjerk_cli.solvers import network

    knots, config, problem = load()
    params = config["network"]
    net = network.build_network(problem, params["constraint_weight"])
    step = params["step"]
    theta0, _ = network.initial_theta(problem, params["init"])
    base_y = np.concatenate([theta0, np.full((net.n_lambda, knots.n_joints), params["lambda_initial"])], axis=0)
    steps = args.rk4_steps
    dense = net.jac.toarray()
    rows, raw = [], []
    for copies in args.copies:
        y0 = np.tile(base_y, (1, copies))
        forcing = np.tile(net.forcing, (1, copies))
        cols = y0.shape[1]

        def timed(fn, *fargs):
            t0 = time.perf_counter()
            y = fn(*fargs)
            return time.perf_counter() - t0, y

        def stepper(y, f):
            return network.RK4Stepper(net, step).bind(f).advance(y, steps)

        def powers(y, f):
            return network.RK4Powers(net, step).bind(f).advance(y, steps)

        t_batch, y_batch = timed(stepper, y0, forcing)
        t_pow, y_pow = timed(powers, y0, forcing)
        t_sp, y_sp = timed(rk4_per_joint, net.jac, y0, forcing, step, steps)
        t_de, y_de = timed(rk4_per_joint, dense, y0, forcing, step, steps)
        t_bd, y_bd = timed(rk4_batched, dense, y0, forcing, step, steps)
        scale = float(np.abs(y_sp).max())
        label = f"{cols} ({knots.n_joints} joints" + (f" x {copies} runs)" if copies > 1 else ")")
        ref = (y_sp, scale, t_sp, t_de, label)
        rows += [
            _rk4_row(ref, steps, "module `RK4Stepper`: sparse CSR, all columns at once", t_batch, y_batch),
            _rk4_row(ref, steps, "module `RK4Powers`: powered dense map (incl. building R)", t_pow, y_pow),
            _rk4_row(ref, steps, "per-joint loop, sparse CSR matvec (this script)", t_sp, None),
            _rk4_row(ref, steps, "per-joint loop, dense ndarray matvec (this script)", t_de, y_de),
            _rk4_row(ref, steps, "batched loop, dense ndarray matmul (this script, for reference)", t_bd, y_bd),
        ]
        raw.append({"columns": cols, "batched_sparse": t_batch, "powered": t_pow, "per_joint_sparse": t_sp,
                    "per_joint_dense": t_de, "batched_dense": t_bd})
    out = [
        f"{steps:,} RK4 steps of {step:g} on the PUMA network ({net.size} neurons, J nnz = {net.jac.nnz}).",
        "",
        table(["columns", "propagation", "wall", "µs / step", "x faster than per-joint sparse loop",
               "x faster than per-joint dense loop", "max rel. deviation from per-joint sparse loop"], rows, "llrrrrr"),
    ]
    return "\n".join(out), raw


# ---------------------------------------------------------------------------
# (c)


def child_m(args) -> None:
    """One network solve at M samples per interval, printed as JSON."""
    import numpy as np

    from minjerk_cli.errors import MinjerkError
    from minjerk_cli.solvers import exact, network

    m = args.child_m
    sets = ("annealing.enabled=false", f"network.max_time={args.max_time:g}", f"network.integrator={args.integrator}",
            *(args.extra_set or ()))
    # warm-up on the smallest grid: the first call imports scipy.sparse.linalg / scipy.integrate and the
    # spline modules, which would otherwise be charged to the timed run
    _, warm_config, warm_problem = load(sample_period=1.0, sets=sets)
    network.solve(warm_problem, warm_config)
    knots, config, problem = load(sample_period=5.0 / m, sets=sets)
    out = {"m": m, "integrator": args.integrator, "n": problem.n}
    t0 = time.perf_counter()
    try:
        res = network.solve(problem, config)
    except MinjerkError as exc:
        out.update({"wall": time.perf_counter() - t0, "error": str(exc)})
        json.dump(out, sys.stdout)
        return
    out["wall"] = time.perf_counter() - t0
    info = res.info
    ct = [t for t in info["converged_time"] if t is not None]
    ref = exact.solve(problem, config).samples
    out.update({
        "neurons": info["neurons"]["total"],
        "propagation": info.get("propagation", info.get("method")),
        "converged": info["converged"],
        "network_time": info["network_time"],
        "converged_time_max": max(ct) if len(ct) == len(info["converged_time"]) else None,
        "steps": info["steps"],
        "largest_eigenvalue": info["stability"]["largest_eigenvalue"],
        "dtheta_max": max(info["final_residuals"]["dtheta_max"]),
        "g_max": max(info["final_residuals"]["g_max"]),
        "max_diff_vs_exact": float(np.abs(res.samples - ref).max()),
    })
    json.dump(out, sys.stdout)


def smallest_eigenvalue(m: int) -> float:
    """Smallest eigenvalue of the theta block 2A + G^T C G (the slowest mode; sets the convergence time)."""
    import numpy as np

    from minjerk_cli.solvers import network

    _, config, problem = load(sample_period=5.0 / m)
    net = network.build_network(problem, config["network"]["constraint_weight"])
    return float(np.linalg.eigvalsh(net.hessian.toarray())[0])


def part_c(args) -> tuple[str, dict]:
    rows, raw = [], []
    for variant in args.integrators:
        integrator, *extra = variant.split("+")
        integrator_label = integrator + "".join(f" ({e})" for e in extra)
        timed_out_at = None
        for m in args.ms:
            lam = smallest_eigenvalue(m)
            if timed_out_at is not None and not args.no_skip:
                rows.append([integrator_label, m, 7 * m + 1, "-", f"{lam:.3g}", f"not run (M = {timed_out_at} timed out)",
                             "-", "-", "-", "-", "-"])
                raw.append({"m": m, "integrator": integrator_label, "skipped": True})
                continue
            print(f"[c: {integrator_label} M = {m} ...]", file=sys.stderr, flush=True)
            cmd = [sys.executable, __file__, "--child-m", str(m), "--integrator", integrator,
                   "--max-time", repr(args.max_time)] + [f"--extra-set={e}" for e in extra]
            r = run_child(cmd, timeout=args.timeout)
            if r.timed_out:
                timed_out_at = m
                rows.append([integrator_label, m, 7 * m + 1, "-", f"{lam:.3g}", f"timeout ({args.timeout:g} s)", "-", "-",
                             "-", f"> {args.timeout:g} s", "-"])
                raw.append({"m": m, "integrator": integrator_label, "timeout": args.timeout, "smallest_eigenvalue": lam})
                print(f"  timeout after {args.timeout:g} s", file=sys.stderr, flush=True)
                continue
            if r.returncode != 0:
                msg = r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"
                rows.append([integrator_label, m, 7 * m + 1, "-", f"{lam:.3g}", f"crashed: {msg}", "-", "-", "-",
                             fmt_s(r.wall), "-"])
                raw.append({"m": m, "integrator": integrator_label, "crash": msg})
                continue
            d = json.loads(r.stdout)
            d["smallest_eigenvalue"] = lam
            d["subprocess_wall"] = r.wall
            raw.append(d)
            if "error" in d:
                rows.append([integrator_label, m, d["n"] + 1, "-", f"{lam:.3g}", f"error: {d['error']}", "-", "-", "-",
                             fmt_s(d["wall"]), "-"])
                continue
            ct = d["converged_time_max"]
            rows.append([
                integrator_label, m, d["n"] + 1, d["neurons"], f"{lam:.3g}",
                f"{ct:.4g}" if ct is not None else "never", f"{d['network_time']:.4g}", f"{d['steps']:,}",
                str(d["converged"]), fmt_s(d["wall"]), f"{d['max_diff_vs_exact']:.2g}",
            ])
            print(f"  {rows[-1]}", file=sys.stderr, flush=True)
    out = [
        table(["integrator", "M", "samples", "neurons", "λ_min(2A+GᵀCG)", "network time to converge (max over joints)",
               "network_time", "steps", "converged", "solve wall", "max abs(network - exact) [deg]"], rows,
              "lrrrrrrrlrr"),
        "",
        "steps = RK4 steps for rk4, right-hand-side evaluations (sol.nfev) for stiff; solve wall = "
        "network.solve inside the child, after an untimed warm-up solve at M = 5 (so it excludes interpreter start and imports); λ_min = smallest eigenvalue of "
        "the theta block, the slowest decay rate of the network.",
    ]
    return "\n".join(out), raw


# ---------------------------------------------------------------------------


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--parts", default="a,b,c")
    ap.add_argument("--repeats", type=int, default=5, help="(a) in-process solve repeats")
    ap.add_argument("--cli-repeats", type=int, default=5, help="(a) CLI repeats per solver")
    ap.add_argument("--rk4-steps", type=int, default=20000, help="(b) RK4 steps")
    ap.add_argument("--copies", default="1,11",
                    help="(b) column batches: 1 = the 6 joints, 11 = 6 joints x 11 runs (the annealing batch is 10 restarts x 6)")
    ap.add_argument("--ms", default="5,10,20,40,80", help="(c) samples per knot interval")
    ap.add_argument("--integrators", default="rk4,stiff",
                    help="(c) integrators; 'name+section.key=value' adds config overrides to a variant")
    ap.add_argument("--max-time", type=float, default=1e9, help="(c) network.max_time")
    ap.add_argument("--timeout", type=float, default=300.0, help="(c) wall-time cap per run [s]")
    ap.add_argument("--no-skip", action="store_true",
                    help="(c) still run larger M after a timeout (default: skip them, they can only take longer)")
    ap.add_argument("--json", help="also write the raw measurements to this file")
    ap.add_argument("--child-m", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--integrator", help=argparse.SUPPRESS)
    ap.add_argument("--extra-set", action="append", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child_m:
        child_m(args)
        return
    args.copies = [int(x) for x in args.copies.split(",") if x]
    args.ms = [int(x) for x in args.ms.split(",") if x]
    args.integrators = [x for x in args.integrators.split(",") if x]
    parts = set(args.parts.split(","))

    print("## network solver\n")
    print("Command: `python " + " ".join([os.path.relpath(sys.argv[0], REPO)] + sys.argv[1:]) + "`\n")
    print_machine(machine())
    raw = {}
    for name, fn, title in (("a", part_a, "(a) PUMA sample: solve and CLI"),
                            ("b", part_b, "(b) batched RK4 vs a per-joint loop"),
                            ("c", part_c, "(c) growth with samples per knot interval M")):
        if name in parts:
            print(f"[{title} ...]", file=sys.stderr, flush=True)
            text, raw[name] = fn(args)
            print(f"### {title}\n\n{text}\n", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(raw, indent=1, default=str), encoding="utf-8")


if __name__ == "__main__":
    main()
