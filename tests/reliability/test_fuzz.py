"""A standing fuzz test of the command line: every command, fed valid, near-valid and garbage input.

Hypothesis generates knot files (YAML and CSV: valid tables, tables with one
field broken, aliases, tags, duplicate keys, other encodings, random bytes),
config files, ``--set`` values and trajectory CSVs, and drives ``plan``,
``report``, ``check``, ``resample``, ``compare --trig`` and ``sweep`` through
the real CLI (in-process for speed, plus a few child processes).  Every run
must keep the contract:

* exit status 0, 1, 2 or 3, never a traceback;
* exit 2 or 3: exactly one ``minjerk: error:`` line on stderr, nothing on
  stdout, nothing written anywhere;
* otherwise: every ``minjerk:`` line on stderr is short and files appear
  only inside the output the command was given;
* no NaN or infinity in any CSV or JSON written, and no raw escape sequence
  in any error line.

The default profile runs in well under a minute.  The long one::

    HYPOTHESIS_PROFILE=fuzz-long python -m pytest tests/reliability/test_fuzz.py

The profile is applied to these tests only (never loaded globally), so the
other property tests keep their own settings.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import string
import subprocess
import sys
import tempfile
from functools import lru_cache
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st
from hypothesis.control import currently_in_test_context
from typer.testing import CliRunner

from minjerk_cli.cli import app

settings.register_profile("minjerk-fuzz", max_examples=50, deadline=None, database=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("fuzz-long", max_examples=2000, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
_CHOSEN = os.environ.get("HYPOTHESIS_PROFILE", "")
FUZZ = settings.get_profile(_CHOSEN if _CHOSEN in ("minjerk-fuzz", "fuzz-long") else "minjerk-fuzz")
#: For the child-process test: a few examples by default, a tenth of the long profile's.
FEW = settings(FUZZ, max_examples=5 if FUZZ.max_examples <= 50 else FUZZ.max_examples // 10)

EXIT_STATUSES = {0, 1, 2, 3}
NON_FINITE = re.compile(r"(?<![A-Za-z_])(nan|inf|infinity)(?![A-Za-z_])", re.IGNORECASE)


# ---------------------------------------------------------------------------
# running and checking


def invoke(args: list, stdin: bytes | None = None):
    return CliRunner().invoke(app, [str(a) for a in args], input=stdin)


def snapshot(root: Path) -> dict[str, tuple]:
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = Path(dirpath) / name
            st_ = path.lstat()
            out[str(path.relative_to(root))] = (path.is_dir(), st_.st_size, st_.st_mtime_ns)
    return out


def check_run(result, root: Path, before: dict, outputs: list[Path], stdout_kind: str | None = None) -> int:
    """Assert the contract on one run; returns its exit status."""
    code = getattr(result, "exit_code", None)
    if code is None:
        code = result.returncode
    stdout, stderr = result.stdout, result.stderr
    exception = getattr(result, "exception", None)
    assert exception is None or isinstance(exception, SystemExit), repr(exception)
    assert code in EXIT_STATUSES, (code, stderr[-2000:])
    assert "Traceback" not in stdout and "Traceback" not in stderr, stderr[-3000:]
    lines = stderr.splitlines()
    for line in lines:  # the tables of `--out -` go to stderr too: only the minjerk lines are bounded
        if line.startswith("minjerk: "):
            assert len(line) <= 420, line[:500]
        if line.startswith("minjerk: error: "):
            assert "\x1b" not in line, line
    after = snapshot(root)
    if code in (2, 3):
        assert len(lines) == 1 and lines[0].startswith("minjerk: error: "), stderr[-3000:]
        assert stdout == "", stdout[:500]
        assert after == before, sorted(set(after.items()) ^ set(before.items()))[:10]
        return code
    allowed = [str(p.relative_to(root)) for p in outputs]
    for path in set(after) - set(before) | {p for p in before if p in after and after[p] != before[p]}:
        assert any(path == a or path.startswith(a + os.sep) for a in allowed), (path, allowed)
    for path in set(before) - set(after):
        assert any(path == a or path.startswith(a + os.sep) for a in allowed), ("removed", path)
    for out in outputs:
        for p in ([out] if out.is_file() else out.rglob("*") if out.is_dir() else []):
            if p.is_file() and p.suffix in (".csv", ".json"):
                assert_finite(p.suffix[1:], p.read_text(encoding="utf-8"), str(p))
    if stdout_kind in ("csv", "json"):
        assert_finite(stdout_kind, stdout, "<stdout>")
    return code


def _refuse_constant(name: str):
    raise AssertionError(f"non-finite JSON literal {name}")


def assert_finite(kind: str, text: str, where: str) -> None:
    """No NaN or infinity among the numbers of a CSV or JSON text (names like 'INF' are text, not numbers)."""
    if kind == "json":
        try:
            json.loads(text, parse_constant=_refuse_constant)
        except AssertionError as exc:
            raise AssertionError(f"{where}: {exc}") from None
        return
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return
    header = rows[0]
    for line, row in enumerate(rows[1:], start=2):
        for col, cell in enumerate(row):
            if col < len(header) and header[col] == "joint":
                continue  # compare's and sweep's joint names
            assert not NON_FINITE.fullmatch(cell.strip().lstrip("+-")), f"{where}: line {line}: {cell!r}"


class Sandbox:
    """A fresh folder per example, with its inputs written and a snapshot taken before each run."""

    def __init__(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="minjerk-fuzz-")
        self.root = Path(self._tmp.name)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self._tmp.cleanup()

    def write(self, name: str, data: str | bytes) -> Path:
        path = self.root / name
        if isinstance(data, str):
            data = data.encode("utf-8", "surrogatepass")
        path.write_bytes(data)
        return path

    def run(self, args: list, outputs: list[Path], stdin: bytes | None = None, stdout_kind: str | None = None) -> int:
        before = snapshot(self.root)
        code = check_run(invoke(args, stdin), self.root, before, outputs, stdout_kind)
        if currently_in_test_context():
            event(f"{args[0]}: exit {code}")  # the mix of outcomes, for --hypothesis-show-statistics
        return code


# ---------------------------------------------------------------------------
# strategies: knot files

NAME_CHARS = string.ascii_letters + string.digits + "_-"
JOINT = st.builds(str.__add__, st.sampled_from(string.ascii_letters), st.text(NAME_CHARS, max_size=5))
ANY_SCALAR = st.one_of(st.none(), st.booleans(), st.integers(-10**30, 10**30),
                       st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=12))
PLAIN = st.recursive(ANY_SCALAR, lambda inner: st.lists(inner, max_size=4)
                     | st.dictionaries(st.text(NAME_CHARS, max_size=6), inner, max_size=4), max_leaves=12)
KEYS = ("name", "description", "units", "joints", "sample_period", "duration", "times", "knots", "tolerance",
        "limits", "start", "end")


@st.composite
def valid_doc(draw) -> dict:
    """A knot table the planners accept (most of the time: the grid rules are not re-derived here)."""
    n = draw(st.integers(1, 3))
    joints = draw(st.lists(JOINT, min_size=n, max_size=n, unique=True))
    h = draw(st.sampled_from([0.1, 0.05, 0.02]))
    count = draw(st.integers(2, 4))
    per = draw(st.integers(5 if count == 2 else 3, 10))
    value = st.floats(-1000, 1000, allow_nan=False, allow_infinity=False, width=32)
    knots = draw(st.lists(st.lists(value, min_size=n, max_size=n), min_size=count, max_size=count))
    doc = {"name": draw(st.text(max_size=16)), "units": draw(st.sampled_from(["deg", "rad", "mm", "", "tick"])),
           "joints": joints, "sample_period": h, "knots": knots}
    if draw(st.booleans()):
        doc["duration"] = float(f"{(count - 1) * per * h:.10g}")
    else:
        doc["times"] = [float(f"{i * per * h:.10g}") for i in range(count)]
    if draw(st.booleans()):
        doc["tolerance"] = draw(st.floats(0, 5, allow_nan=False))
    if draw(st.booleans()):
        doc["limits"] = {j: {"velocity": draw(st.floats(1, 1e4)), "acceleration": draw(st.floats(1, 1e5)),
                             "jerk": draw(st.floats(1, 1e6))} for j in joints}
    return doc


@st.composite
def broken_doc(draw) -> dict:
    """A valid table with one field dropped or replaced by anything."""
    doc = draw(valid_doc())
    key = draw(st.sampled_from(KEYS))
    if draw(st.booleans()) and key in doc:
        del doc[key]
    else:
        doc[key] = draw(PLAIN)
    return doc


def dump(doc) -> str:
    return yaml.safe_dump(doc, allow_unicode=True, sort_keys=False, default_flow_style=None)


TEXT_EDITS = [
    # aliases: a bomb, a self-reference, an alias of the knots as the times
    lambda t, r: t + "x: &a [1, 2]\ny: &b [*a, *a, *a, *a, *a, *a, *a, *a, *a, *a]\n",
    lambda t, r: "a: &a ['lol', 'lol']\n" + "".join(f"{c}: &{c} [{', '.join(['*' + p] * 10)}]\n"
                                                     for p, c in zip("abcdefgh", "bcdefghi", strict=True)) + t,
    lambda t, r: t.replace("knots:", "knots: &k", 1) + "times: *k\n",
    lambda t, r: t + "self: &s [1, *s]\n",
    # tags
    lambda t, r: t.replace("sample_period: ", f"sample_period: {r.choice(['!!int ', '!!str ', '!!binary ', '!!timestamp ', '!foo ', '!!python/object:os.system ', '!!float '])}", 1),
    lambda t, r: t + r.choice(["extra: !!set {a, b}\n", "extra: !!omap [a: 1]\n", "when: !!timestamp 2020-13-45\n",
                               "n: !!null x\n", "b: !!bool maybe\n"]),
    # structure
    lambda t, r: t + t.splitlines(True)[r.randrange(len(t.splitlines()))] if t.strip() else t,
    lambda t, r: t + "nest: " + "[" * r.randrange(1, 200) + "]" * r.randrange(1, 200) + "\n",
    lambda t, r: t + "---\n" + t,
    lambda t, r: t[: r.randrange(len(t) + 1)],
    lambda t, r: t.replace(":", "", 1),
    lambda t, r: t.replace("\n", "\r", r.randrange(3)),
    lambda t, r: t.replace("sample_period: ", "sample_period: " + "9" * r.randrange(300, 5000) + " # ", 1),
    lambda t, r: t + "\x00\x1b[31m\n",
]


@st.composite
def knot_file(draw) -> tuple[str, bytes]:
    """(suffix, bytes) of a knot file: valid, near-valid or garbage."""
    kind = draw(st.sampled_from(["valid", "valid", "valid", "broken", "edited", "edited", "plain", "bytes",
                                 "encoded", "csv", "csv"]))
    rnd = draw(st.randoms(use_true_random=False))
    if kind == "valid":
        return ".yaml", dump(draw(valid_doc())).encode()
    if kind == "broken":
        return ".yaml", dump(draw(broken_doc())).encode()
    if kind == "edited":
        text = dump(draw(st.one_of(valid_doc(), broken_doc())))
        for _ in range(draw(st.integers(1, 3))):
            text = draw(st.sampled_from(TEXT_EDITS))(text, rnd)
        return ".yaml", text.encode("utf-8", "surrogatepass")
    if kind == "plain":
        return draw(st.sampled_from([".yaml", ".yml"])), dump(draw(PLAIN)).encode()
    if kind == "bytes":
        return draw(st.sampled_from([".yaml", ".csv"])), draw(st.binary(max_size=300))
    if kind == "encoded":
        text = dump(draw(valid_doc()))
        encoding = draw(st.sampled_from(["utf-16", "utf-8-sig", "utf-32", "latin-1", "cp1252"]))
        return ".yaml", ("name: Öl café\n" + text).encode(encoding, "replace")
    # a CSV knot table, possibly with a bad header or cell
    doc = draw(valid_doc())
    header = ["time", *doc["joints"]]
    times = doc.get("times") or [i * doc["duration"] / (len(doc["knots"]) - 1) for i in range(len(doc["knots"]))]
    rows = [[f"{t:.10g}", *(repr(v) for v in row)] for t, row in zip(times, doc["knots"], strict=True)]
    if draw(st.booleans()):
        cell = draw(st.sampled_from(["", "nan", "inf", "1e999", "x", " 1 ", "\x1b[31m", "1,2", '"']))
        target = draw(st.integers(0, len(rows)))
        if target == len(rows):
            header[draw(st.integers(0, len(header) - 1))] = cell
        else:
            rows[target][draw(st.integers(0, len(header) - 1))] = cell
    text = "\n".join(",".join(r) for r in [header, *rows]) + "\n"
    return ".csv", text.encode("utf-8", "surrogatepass")


CONFIG_KEYS = {"exact": ["method"], "network": ["integrator", "step", "constraint_weight", "tolerance", "max_time",
                                                 "init", "lambda_initial", "check_every", "dense_limit", "rtol"],
               "annealing": ["enabled", "restarts", "perturbation", "seed"], "soft": ["knot_weight"]}
SECTION_KEY = st.sampled_from([f"{s}.{k}" for s, ks in CONFIG_KEYS.items() for k in ks]
                              + ["network.nope", "nosuch.key", "network", "", ".step", "soft.knot_weight.x"])
SET_VALUE = st.one_of(st.text(max_size=20), st.sampled_from(
    ["1", "0", "-1", "1e308", "nan", ".inf", "true", "[1, 2]", "{a: 1}", "!!binary aGk=", "&a [*a]", "rk4", "stiff",
     "1" * 400, "[" * 100, "0x10", "1_000", "auto", "banded"]))


@st.composite
def set_options(draw) -> list[str]:
    out = []
    for _ in range(draw(st.integers(0, 2))):
        out += ["--set", f"{draw(SECTION_KEY)}={draw(SET_VALUE)}"]
    return out


@st.composite
def config_file(draw) -> bytes:
    kind = draw(st.sampled_from(["valid", "random", "edited", "bytes"]))
    if kind == "bytes":
        return draw(st.binary(max_size=200))
    if kind == "random":
        return dump(draw(PLAIN)).encode()
    doc = {}
    for section, keys in CONFIG_KEYS.items():
        if draw(st.booleans()):
            doc[section] = {k: draw(st.one_of(ANY_SCALAR, st.sampled_from([0.005, 1.0, 10, "rk4", True])))
                            for k in draw(st.lists(st.sampled_from(keys), max_size=3, unique=True))}
    text = dump(doc)
    if kind == "edited":
        text = draw(st.sampled_from(TEXT_EDITS))(text, draw(st.randoms(use_true_random=False)))
    return text.encode("utf-8", "surrogatepass")


# ---------------------------------------------------------------------------
# strategies: trajectory CSVs

TRAJ_KNOTS = "joints: [a, b]\nunits: deg\nsample_period: 0.1\nduration: 2.0\nknots: [[0, 0], [10, -5], [3, 4]]\n" \
             "limits: {a: {velocity: 100, acceleration: 1000, jerk: 10000}}\n"


@lru_cache(maxsize=1)
def planned_csv() -> str:
    with tempfile.TemporaryDirectory() as d:
        knots = Path(d) / "k.yaml"
        knots.write_text(TRAJ_KNOTS)
        r = invoke(["plan", knots, "--solver", "exact", "--out", "-", "-q"])
        assert r.exit_code == 0, r.stderr
        return r.stdout


CSV_EDITS = [
    lambda lines, r: lines[1:],                                   # no header
    lambda lines, r: lines[:1],                                   # no rows
    lambda lines, r: [lines[0].replace("b", r.choice(["a", " b", "b\x1b", "a_velocity", "", "time"]), 1), *lines[1:]],
    lambda lines, r: [*lines[:3], lines[3].replace(",", r.choice([",nan,", ",inf,", ",x,", ",,", ",1e999,"]), 1),
                      *lines[4:]],
    lambda lines, r: [lines[0], *reversed(lines[1:])],            # times that decrease
    lambda lines, r: lines[: r.randrange(1, len(lines) + 1)],     # truncated
    lambda lines, r: [lines[0], *lines[1:4], lines[3], *lines[4:]],  # a repeated row
    lambda lines, r: [lines[0] + ",c", *(ln + ",1" for ln in lines[1:])],
    lambda lines, r: [lines[0], *(",".join(f"{float(c) * 1e300!r}" if i else c for i, c in enumerate(ln.split(",")))
                                  for ln in lines[1:])],
    lambda lines, r: [ln + "\r" for ln in lines],
    lambda lines, r: ["\ufeff" + lines[0], *lines[1:]],
    lambda lines, r: [lines[0], "", *lines[1:], "", ""],
]


@st.composite
def trajectory_csv(draw) -> bytes:
    kind = draw(st.sampled_from(["valid", "edited", "edited", "edited", "bytes", "text"]))
    if kind == "bytes":
        return draw(st.binary(max_size=300))
    if kind == "text":
        return draw(st.text(max_size=300)).encode("utf-8", "surrogatepass")
    lines = planned_csv().splitlines()
    rnd = draw(st.randoms(use_true_random=False))
    if kind == "edited":
        for _ in range(draw(st.integers(1, 2))):
            try:
                lines = draw(st.sampled_from(CSV_EDITS))(lines, rnd) or [""]
            except (IndexError, ValueError):  # an edit that needs more rows than an earlier edit left
                pass
    data = ("\n".join(lines) + "\n").encode("utf-8", "surrogatepass")
    if kind == "edited" and draw(st.integers(0, 5)) == 0:
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at:]
    return data


# ---------------------------------------------------------------------------
# the fuzz tests


@pytest.mark.slow
@FUZZ
@given(knot=knot_file(), sets=set_options(), solver=st.sampled_from(["quintic", "exact", "trig", "soft", "tolerance"]),
       extra=st.lists(st.sampled_from([["--derivatives"], ["--format", "ros"], ["--sample-period", "0.05"],
                                       ["--tolerance", "1"], ["--output-period", "0.05"], ["-q"]]), max_size=2),
       to_stdout=st.booleans())
def test_fuzz_plan(knot, sets, solver, extra, to_stdout):
    suffix, data = knot
    with Sandbox() as box:
        path = box.write(f"knots{suffix}", data)
        options = [a for e in extra for a in e]
        if suffix == ".csv" and "--sample-period" not in options:
            options += ["--sample-period", "0.05"]
        out = box.root / "out"
        target = ["--out", "-"] if to_stdout else ["--out", out, "--no-plots"]
        box.run(["plan", path, "--solver", solver, *sets, *options, *target], [out],
                stdout_kind="csv" if to_stdout and "ros" not in options else None)


@pytest.mark.slow
@FUZZ
@given(config=config_file(), sets=set_options())
def test_fuzz_config_and_set(config, sets):
    with Sandbox() as box:
        path = box.write("config.yaml", config)
        out = box.root / "out"
        knots = box.write("k.yaml", TRAJ_KNOTS)
        box.run(["plan", knots, "--solver", "exact", "--config", path, *sets, "--out", out, "--no-plots", "-q"],
                [out])


@pytest.mark.slow
@FUZZ
@given(traj=trajectory_csv(), stdin=st.booleans(),
       command=st.sampled_from(["report", "report-json", "report-out", "check", "check-limits", "resample",
                                "resample-out"]))
def test_fuzz_trajectory_readers(traj, stdin, command):
    with Sandbox() as box:
        knots = box.write("k.yaml", TRAJ_KNOTS)
        path = box.write("t.csv", traj)
        source = "-" if stdin else path
        out = box.root / "result"
        args, kind = {
            "report": (["report", source, "--knots", knots], None),
            "report-json": (["report", source, "--knots", knots, "--format", "json"], "json"),
            "report-out": (["report", source, "--knots", knots, "--out", out], None),
            "check": (["check", source, "--knots", knots, "--max-knot-error", "0.5", "--max-cost", "1e6"], None),
            "check-limits": (["check", source, "--knots", knots, "--limits"], None),
            "resample": (["resample", source, "--period", "0.05", "--derivatives"], "csv"),
            "resample-out": (["resample", source, "--period", "0.05", "--out", out], None),
        }[command]
        code = box.run(args, [out], stdin=traj if stdin else None, stdout_kind=kind)
        if command.startswith("check") and code == 1:
            pass  # a failed criterion: FAIL lines on stdout, checked above for tracebacks


@pytest.mark.slow
@FUZZ
@given(knot=knot_file(), fmt=st.sampled_from(["table", "csv", "json", "markdown"]), with_out=st.booleans(),
       quintic=st.booleans())
def test_fuzz_compare(knot, fmt, with_out, quintic):
    suffix, data = knot
    with Sandbox() as box:
        path = box.write(f"knots{suffix}", data)
        out = box.root / "cmp"
        args = ["compare", path, "--trig", "--solver", "exact", "--format", fmt]
        args += ["--quintic"] if quintic else []
        args += ["--sample-period", "0.05"] if suffix == ".csv" else []
        args += ["--out", out, "--no-plots"] if with_out else []
        box.run(args, [out], stdout_kind=fmt)


@pytest.mark.slow
@FUZZ
@given(knot=knot_file(), fmt=st.sampled_from(["table", "csv", "json", "markdown"]),
       values=st.one_of(st.sampled_from(["1,2", "0.5:1.5:0.5", "1e300,1", "-1", "nan", "1:2", "1:2:0", "", "1," * 5]),
                        st.text(max_size=12)),
       key=st.sampled_from(["soft.knot_weight", "network.step", "network.integrator", "annealing.seed", "x.y"]))
def test_fuzz_sweep(knot, fmt, values, key):
    suffix, data = knot
    with Sandbox() as box:
        path = box.write(f"knots{suffix}", data)
        out = box.root / "sw"
        args = ["sweep", path, "--solver", "soft", "--set-range", f"{key}={values}", "--format", fmt,
                "--out", out, "--no-plots"]
        args += ["--sample-period", "0.05"] if suffix == ".csv" else []
        box.run(args, [out], stdout_kind=fmt)


@pytest.mark.slow
@FUZZ
@given(knots=st.lists(knot_file().filter(lambda k: k[0] != ".csv"), min_size=2, max_size=3),  # no per-file h
       jobs=st.sampled_from(["1", "2"]))
def test_fuzz_batch(knots, jobs):
    with Sandbox() as box:
        inputs = box.root / "in"
        inputs.mkdir()
        for i, (suffix, data) in enumerate(knots):
            box.write(f"in/k{i}{suffix}", data)
        out = box.root / "out"
        code = box.run(["plan", inputs, "--solver", "exact", "--out", out, "--no-plots", "--jobs", jobs], [out])
        assert code in (0, 1, 2)
        if code == 0:
            assert all((p / "report.json").is_file() for p in out.iterdir() if p.is_dir())


def _child(args: list, cwd: Path, stdin: bytes | None) -> subprocess.CompletedProcess:
    env = dict(os.environ, MPLBACKEND="Agg", COLUMNS="132")
    p = subprocess.run([sys.executable, "-m", "minjerk_cli", *map(str, args)], cwd=cwd, input=stdin,
                       capture_output=True, timeout=120, env=env)
    return subprocess.CompletedProcess(p.args, p.returncode, p.stdout.decode("utf-8", "replace"),
                                       p.stderr.decode("utf-8", "replace"))


@pytest.mark.slow
@FEW
@given(knot=knot_file(), traj=trajectory_csv())
def test_fuzz_real_processes(knot, traj):
    suffix, data = knot
    with Sandbox() as box:
        path = box.write(f"knots{suffix}", data)
        period = ["--sample-period", "0.05"] if suffix == ".csv" else []
        before = snapshot(box.root)
        check_run(_child(["plan", path, "--solver", "exact", *period, "--out", "-", "-q"], box.root, None),
                  box.root, before, [], "csv")
        knots = box.write("k.yaml", TRAJ_KNOTS)
        before = snapshot(box.root)
        check_run(_child(["check", "-", "--knots", knots, "--max-knot-error", "0.5"], box.root, traj),
                  box.root, before, [])
        out = box.root / "r.json"
        before = snapshot(box.root)
        check_run(_child(["report", "-", "--knots", knots, "--out", out, "--format", "json"], box.root, traj),
                  box.root, before, [out], "json")


def test_profiles_are_registered():
    assert settings.get_profile("fuzz-long").max_examples == 2000
    assert FUZZ.deadline is None
    if _CHOSEN == "fuzz-long":
        assert FUZZ.max_examples == 2000
    else:
        assert FUZZ.max_examples == 50


@pytest.mark.parametrize("edit", range(len(TEXT_EDITS)))
def test_every_text_edit_keeps_the_contract(edit):
    import random

    text = dump({"joints": ["a"], "sample_period": 0.1, "duration": 1.0, "knots": [[0.0], [1.0]]})
    edited = TEXT_EDITS[edit](text, random.Random(edit))
    with Sandbox() as box:
        path = box.write("k.yaml", edited.encode("utf-8", "surrogatepass"))
        out = box.root / "out"
        box.run(["plan", path, "--solver", "exact", "--out", out, "--no-plots", "-q"], [out])
