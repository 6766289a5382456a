"""The command line's reliability contract, 2: bounded YAML.

The contract (``docs/reliability.md`` lists every guarantee with the test that holds it):

* bad input: exit 2, one ``minjerk: error:`` line, no traceback, nothing written;
* numerical trouble (overflow, memory, OS write errors): exit 3, one line naming the file;
* never a NaN or an infinity in any output; outputs published as a unit, never outside
  the output folder; batches survive their members; Ctrl-C is exit 130 and one line.

The shared helpers (the CLI in a child process or in-process, the one-line check,
snapshots, leftovers, complete sets) are in ``hardening_helpers.py``.
"""

from __future__ import annotations

import re
import shutil
import sys

import pytest
from conftest import PUMA, SAMPLE_KNOTS
from hardening_helpers import BASE_KNOTS, assert_complete_set, assert_one_error, invoke, peak_rss_run, run, write

REST = SAMPLE_KNOTS / "rest_to_rest.yaml"

#: A 342-byte "billion laughs": nine levels of nine aliases, 9**9 strings once expanded.
BOMB = "\n".join(['a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]']
                 + [f"{c}: &{c} [" + ",".join([f"*{p}"] * 9) + "]" for p, c in zip("abcdefgh", "bcdefghi", strict=True)]) + "\n"
#: The same bomb as one flow-style line, for a ``--set`` value.
BOMB_FLOW = "[" + ", ".join(["&a [lol,lol,lol,lol,lol,lol,lol,lol,lol]"]
                            + [f"&{c} [" + ",".join([f"*{p}"] * 9) + "]"
                               for p, c in zip("abcdefgh", "bcdefghi", strict=True)]) + "]"


def test_bomb_is_the_classic_342_bytes():
    assert len(BOMB.encode()) == 342


@pytest.mark.slow
@pytest.mark.parametrize("where", ["knot file", "--config", "--set"])
def test_alias_bomb_is_refused_fast_in_little_memory(tmp_path, where):
    bomb = write(tmp_path / "bomb.yaml", BOMB)
    out = tmp_path / "o"
    args = {"knot file": ["plan", bomb],
            "--config": ["plan", PUMA, "--config", bomb],
            "--set": ["plan", PUMA, "--set", f"network.step={BOMB_FLOW}"]}[where]
    r, rss, wall = peak_rss_run([sys.executable, "-m", "minjerk_cli", *map(str, args), "--out", str(out)], tmp_path)
    assert_one_error(r, 2, r"document too large: more than 1000000 nodes once aliases are expanded")
    # the memory bound shows the aliases were never expanded (the time: bench/bench_refusals.py)
    assert rss < 300, rss
    assert not out.exists()


@pytest.mark.slow
def test_an_alias_of_a_large_list_gives_a_short_line(tmp_path):
    big = "[" + ",".join(str(i) for i in range(50_000)) + "]"
    nested = "[" + ",".join(f"[{i}]" for i in range(50_000)) + "]"
    cases = [f"joints: [a]\nsample_period: 0.1\nknots: &big {big}\ntimes: *big\n",
             f"joints: [a]\nsample_period: 0.1\ndescription: &big {big}\ntimes: *big\nknots: [[0], [1]]\n",
             f"joints: [a]\nsample_period: 0.1\ntolerance: &big {nested}\ntimes: *big\nknots: *big\n"]
    for i, text in enumerate(cases):
        knots = write(tmp_path / f"k{i}.yaml", text)
        assert_one_error(invoke(["plan", knots, "--out", tmp_path / "o"]), 2)
    assert not (tmp_path / "o").exists()


#: Our depth limit, or newer libyaml's own one for flow nesting (PyYAML >= 6.0.4): one line either way.
DEEP = r"(?:nested deeper than 64 levels|exceeded maximum nesting depth)"


@pytest.mark.parametrize("text, pattern", [
    (BASE_KNOTS.replace("duration: 1.0", "duration: !!timestamp 45"), r"cannot read '45' as !!timestamp"),
    (BASE_KNOTS.replace("duration: 1.0", "duration: !!int abc"), r"cannot read 'abc' as !!int"),
    (BASE_KNOTS.replace("duration: 1.0", 'duration: !!float ""'), r"cannot read '' as !!float"),
    (BASE_KNOTS + "x: " + "[" * 3000 + "]" * 3000 + "\n", DEEP),
    (BASE_KNOTS + "x:\n" + "".join("  " * (i + 1) + "k:\n" for i in range(3000)), DEEP),
    (BASE_KNOTS + "duration: 2.0\n", r"duplicate key 'duration' \(first on line 3\)"),
], ids=["timestamp", "int", "float", "deep-flow", "deep-block", "duplicate-key"])
def test_bad_yaml_is_one_line(tmp_path, text, pattern):
    knots = write(tmp_path / "k.yaml", text)
    out = tmp_path / "o"
    assert_one_error(invoke(["plan", knots, "--out", out]), 2, pattern)
    config = write(tmp_path / "c.yaml", text.replace("joints: [a]", "network: {step: 0.005}"))
    assert_one_error(invoke(["plan", PUMA, "--config", config, "--out", out]), 2)
    assert not out.exists()


@pytest.mark.parametrize("value, pattern", [
    ("!!timestamp 45", r"cannot read '45' as !!timestamp"),
    ("!!int abc", r"cannot read 'abc' as !!int"),
    ('!!float ""', r"cannot read '' as !!float"),
    ("[" * 3000 + "]" * 3000, DEEP),
    ("{a: 1, a: 2}", r"duplicate key 'a'"),
], ids=["timestamp", "int", "float", "deep", "duplicate-key"])
def test_bad_set_values_are_one_line(tmp_path, value, pattern):
    out = tmp_path / "o"
    assert_one_error(invoke(["plan", PUMA, "--set", f"network.step={value}", "--out", out]), 2,
                     r"^minjerk: error: --set network\.step: invalid value: .*" + pattern)
    assert not out.exists()


@pytest.mark.slow
def test_a_bomb_in_a_batch_fails_alone(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(PUMA, inputs / "a.yaml")
    write(inputs / "b.yaml", BOMB)
    shutil.copy(REST, inputs / "c.yaml")
    for jobs in ("1", "2"):
        out = tmp_path / f"out{jobs}"
        r = run(["plan", inputs, "--solver", "exact", "--no-plots", "--out", out, "--jobs", jobs], tmp_path)
        assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
        assert re.search(r"^minjerk: error: .*b\.yaml: invalid YAML: .*document too large", r.stderr, re.M)
        assert "1 of 3 knot files failed" in r.stderr
        assert_complete_set(out / "a") and assert_complete_set(out / "c")
        assert not (out / "b").exists()
