#!/usr/bin/env python
"""How fast hostile or oversized input is refused (the times the tests leave out: they check the refusal).

* the billion-laughs YAML (342 bytes) refused in-process by ``io.yaml.load``;
* deep flow nesting, base-60 integers and ``messages.brief`` of huge values;
* a 5,000-knot YAML read by ``io.yaml.load`` against ``yaml.CSafeLoader``;
* ``minjerk plan`` of a problem too large for memory (refused before allocating), as a process.

Quick run:  python bench/bench_refusals.py --repeats 3
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import REPO, median, table  # noqa: E402

sys.path.insert(0, str(REPO))

BOMB = "\n".join(["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
                 + [f"{chr(98 + i)}: &{chr(98 + i)} [*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, "
                    f"*{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}, *{chr(97 + i)}]" for i in range(8)])


def timed(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def refused(text: str) -> None:
    from minjerk_cli.errors import InputError
    from minjerk_cli.io.yaml import load

    try:
        load(text, "bench.yaml")
    except InputError:
        return
    raise SystemExit("bench: expected a refusal")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    import yaml

    from minjerk_cli.io.yaml import load
    from minjerk_cli.messages import brief

    knots = "joints: [a]\nsample_period: 0.01\nduration: 10\nknots:\n" + "".join(f"  - [{i}]\n" for i in range(5000))
    rows = []
    cases = {
        "billion laughs (342 bytes)": lambda: refused(BOMB),
        "flow nesting 200,000 deep": lambda: refused("[" * 200_000 + "]" * 200_000),
        "base-60 integer of 150,000 characters": lambda: refused("1" + ":59" * 50_000),
        "brief() of a 10^6-item list": lambda: brief(list(range(10**6)), limit=20),
        "5,000-knot YAML, minjerk's loader": lambda: load(knots, "k.yaml"),
        "5,000-knot YAML, yaml.CSafeLoader": lambda: yaml.load(knots, Loader=yaml.CSafeLoader),
    }
    for name, fn in cases.items():
        fn()  # warm-up
        t = timed(fn, args.repeats)
        rows.append([name, f"{median(t) * 1e3:.2f} ms", f"{min(t) * 1e3:.2f} ms"])
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "huge.yaml"
        path.write_text("joints: [a, b]\nsample_period: 1.0e-9\nduration: 1000.0\nknots:\n  - [0, 0]\n  - [1, 1]\n")
        cmd = [sys.executable, "-m", "minjerk_cli", "plan", str(path), "--solver", "exact", "--no-plots", "-q",
               "--out", str(Path(d) / "o")]
        t = timed(lambda: subprocess.run(cmd, capture_output=True, cwd=REPO), args.repeats)
        rows.append(["`minjerk plan` of 10^12 samples (refused, whole process)", f"{median(t):.2f} s",
                     f"{min(t):.2f} s"])
    print(table(["case", "median", "min"], rows))


if __name__ == "__main__":
    main()
