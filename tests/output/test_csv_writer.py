"""The trajectory CSV writer (``minjerk_cli.output.csv``): exact text that reads back bit for bit, refusals.

* Round trip: every finite float64 (subnormals, extremes, -0.0) written and read
  back is the same bit pattern, through a file, a text stream and raw bytes.
* Writing refuses a non-finite value before anything exists on disk.
* Without polars, the pure-Python writer and reader are just as exact.

The reader's refusals and line numbers are in ``tests/io/test_csv_reader.py``.
"""

from __future__ import annotations

import io
import re
import sys

import numpy as np
import pytest
from conftest import assert_same_bits, joints_of
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from minjerk_cli.cli.common import exit_status
from minjerk_cli.errors import InputError, NumericalError
from minjerk_cli.io.trajectory_csv import read_trajectory_bytes, read_trajectory_path
from minjerk_cli.output.csv import header, write_rows, write_trajectory

EXTREMES = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 2.225073858507201e-308,
            1.7976931348623157e308, -1.7976931348623157e308, 1e-7, 1e-5, 1e15, 1e16, 0.1, 1 / 3,
            0.30000000000000004, 123456789012345.6, 9007199254740993.0, -1e-300]


def stream_text(times, samples, joints, derivatives=None) -> str:
    """What ``--out -`` writes: a TextIOWrapper with a byte buffer, like sys.stdout."""
    raw = io.BytesIO()
    fh = io.TextIOWrapper(raw, encoding="utf-8", newline="")
    write_rows(fh, times, samples, joints, derivatives)
    fh.flush()
    return raw.getvalue().decode("utf-8")



def random_bit_patterns(rows: int, cols: int, seed: int = 0) -> np.ndarray:
    """Uniform over all finite doubles (so mostly huge/tiny exponents) plus subnormals and extremes."""
    rng = np.random.default_rng(seed)
    a = rng.integers(0, 2**64, size=(rows, cols), dtype=np.uint64).view(np.float64)
    a[~np.isfinite(a)] = -2.5
    k = rows // 4
    a[:k, 0] = rng.integers(1, 2**52, k, dtype=np.uint64).view(np.float64) * rng.choice([-1.0, 1.0], k)
    a[k:2 * k, -1] = rng.standard_normal(k) * 10.0 ** rng.integers(-20, 20, k)
    a[:len(EXTREMES), cols // 2] = EXTREMES
    return a


# ---------------------------------------------------------------------------
# round trip


finite = st.floats(allow_nan=False, allow_infinity=False, allow_subnormal=True, width=64)


@pytest.mark.slow
@settings(max_examples=150, deadline=None)
@given(table=st.integers(1, 5).flatmap(
    lambda j: hnp.arrays(np.float64, st.tuples(st.integers(2, 12), st.just(j + 1)),
                         elements=st.one_of(finite, st.sampled_from(EXTREMES)))))
def test_round_trip_is_bit_identical(table):
    joints = joints_of(table.shape[1] - 1)
    text = stream_text(table[:, 0], table[:, 1:], joints)
    times, values, names = read_trajectory_bytes(text.encode(), "s")
    assert names == joints
    assert_same_bits(times, table[:, 0])
    assert_same_bits(values, table[:, 1:])
    # and Python's float reads the same text to the same bits (the text is standard decimal)
    parsed = np.array([[float(c) for c in line.split(",")] for line in text.splitlines()[1:]])
    assert_same_bits(parsed, table)


@pytest.mark.parametrize("cols", [2, 3, 7, 13])
def test_random_bit_patterns_round_trip_through_a_file(tmp_path, cols):
    a = random_bit_patterns(5000, cols, seed=cols)
    path = tmp_path / "t.csv"
    write_trajectory(path, a[:, 0], a[:, 1:], joints_of(cols - 1))
    times, values, names = read_trajectory_path(path)
    assert names == joints_of(cols - 1)
    assert_same_bits(times, a[:, 0])
    assert_same_bits(values, a[:, 1:])
    assert values.flags.c_contiguous and values.flags.writeable and times.flags.writeable
    # the stream writer writes the same bytes as the file writer
    assert stream_text(a[:, 0], a[:, 1:], joints_of(cols - 1)).encode() == path.read_bytes()


def test_text_is_shortest_round_trip(tmp_path):
    """Each cell has no more significant digits than Python's repr (the shortest round trip)."""
    a = random_bit_patterns(2000, 4, seed=7)
    text = stream_text(a[:, 0], a[:, 1:], joints_of(3))

    def digits(s: str) -> int:
        return len(re.split(r"[eE]", s.lstrip("-"))[0].replace(".", "").strip("0")) or 1

    cells = [c for line in text.splitlines()[1:] for c in line.split(",")]
    assert len(cells) == a.size
    assert all(digits(c) <= digits(repr(float(c))) for c in cells)
    assert "nan" not in text.lower() and "inf" not in text.lower()


def test_grid_times_read_as_written():
    times = np.round(np.arange(6) * 0.1, 12)
    text = stream_text(times, np.zeros((6, 1)), ("a",))
    assert [line.split(",")[0] for line in text.splitlines()[1:]] == ["0.0", "0.1", "0.2", "0.3", "0.4", "0.5"]


def test_derivative_columns(tmp_path):
    rng = np.random.default_rng(3)
    times = np.arange(4) / 4
    samples = rng.standard_normal((4, 2))
    derivs = {"velocity": rng.standard_normal((4, 2)), "acceleration": rng.standard_normal((4, 2)),
              "jerk": rng.standard_normal((4, 2))}
    path = tmp_path / "d.csv"
    write_trajectory(path, times, samples, ("a", "b"), derivs)
    want_head = ["time", "a", "b", "a_velocity", "b_velocity", "a_acceleration", "b_acceleration",
                 "a_jerk", "b_jerk"]
    assert header(("a", "b"), derivs) == want_head
    assert path.read_text().splitlines()[0] == ",".join(want_head)
    t, values, names = read_trajectory_path(path)
    assert list(names) == want_head[1:]
    assert_same_bits(t, times)
    assert_same_bits(values, np.hstack([samples, *derivs.values()]))


def test_stream_paths_agree_and_keep_order():
    """A TextIOWrapper (stdout-like) gets bytes after its pending text; StringIO gets the same text."""
    a = random_bit_patterns(300, 3, seed=1)
    raw = io.BytesIO()
    fh = io.TextIOWrapper(raw, encoding="utf-8", newline="")
    fh.write("# before\n")  # pending in the text layer: must stay first
    write_rows(fh, a[:, 0], a[:, 1:], ("x", "y"))
    fh.write("# after\n")
    fh.flush()
    text = raw.getvalue().decode()
    assert text.startswith("# before\ntime,x,y\n") and text.endswith("# after\n")
    plain = io.StringIO()
    write_rows(plain, a[:, 0], a[:, 1:], ("x", "y"))
    assert "# before\n" + plain.getvalue() + "# after\n" == text
    assert len(text.splitlines()) == 303  # before, header, 300 rows, after


def test_sys_stdout(capfdbinary):
    write_rows(sys.stdout, np.array([0.0, 0.5]), np.array([[1.0], [2.5]]), ("a",))
    sys.stdout.flush()
    assert capfdbinary.readouterr().out == b"time,a\n0.0,1.0\n0.5,2.5\n"


def test_names_needing_quotes_round_trip(tmp_path):
    path = tmp_path / "q.csv"
    write_trajectory(path, np.arange(3.0), np.ones((3, 2)), ('a,b', 'say "hi"'))
    assert path.read_text().splitlines()[0] == 'time,"a,b","say ""hi"""'
    assert read_trajectory_path(path)[2] == ("a,b", 'say "hi"')


# ---------------------------------------------------------------------------
# writing refuses non-finite values, writing nothing


@pytest.mark.parametrize("where, column, line", [
    ("samples", "j2", 5), ("times", "time", 3), ("velocity", "j1_velocity", 2),
])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_refused_before_writing(tmp_path, where, column, line, bad):
    times = np.arange(6) * 0.5
    samples = np.zeros((6, 2))
    derivs = {"velocity": np.zeros((6, 2))}
    if where == "samples":
        samples[line - 2, 1] = bad
        samples[4, 0] = np.nan  # a later row, an earlier column: the first row wins
        derivs["velocity"][5, 1] = np.inf  # a later row in a later block
    elif where == "times":
        times[line - 2] = bad
    else:
        derivs["velocity"][line - 2, 0] = bad
    target = tmp_path / "t.csv"
    pattern = (rf"^{re.escape(str(target))}: line {line}, column {column}: non-finite value "
               rf"{re.escape(repr(float(bad)))} at sample {line - 2} .*nothing written")
    with pytest.raises(NumericalError, match=pattern) as info:
        write_trajectory(target, times, samples, ("j1", "j2"), derivs)
    assert exit_status(type(info.value)) == 3
    assert list(tmp_path.iterdir()) == []  # no target, no temporary
    raw = io.BytesIO()
    fh = io.TextIOWrapper(raw, encoding="utf-8")
    with pytest.raises(NumericalError, match=rf"^<stdout>: line {line}, column {column}: "):
        write_rows(fh, times, samples, ("j1", "j2"), derivs)
    fh.flush()
    assert raw.getvalue() == b""


def test_non_finite_checked_before_the_file_is_opened(tmp_path):
    with pytest.raises(NumericalError, match=r"missing.t\.csv: line 2, column a: non-finite value nan"):
        write_trajectory(tmp_path / "missing" / "t.csv", np.arange(2.0), np.array([[np.nan], [1.0]]), ("a",))


def test_non_finite_names_the_destination(tmp_path):
    with pytest.raises(NumericalError, match=r"^out/trajectory\.csv: line 3, column a: "):
        write_trajectory(tmp_path / ".staging.tmp", np.arange(2.0), np.array([[0.0], [np.inf]]), ("a",),
                         destination="out/trajectory.csv")
    with pytest.raises(NumericalError, match=r"^-: line 2, column a: "):
        write_rows(io.StringIO(), np.arange(2.0), np.array([[np.nan], [0.0]]), ("a",), destination="-")
    assert list(tmp_path.iterdir()) == []


def test_non_finite_keeps_an_existing_file(tmp_path):
    target = tmp_path / "t.csv"
    target.write_text("old\n")
    with pytest.raises(NumericalError, match="line 3, column a"):
        write_trajectory(target, np.arange(3.0), np.array([[0.0], [np.nan], [1.0]]), ("a",))
    assert target.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["t.csv"]


# ---------------------------------------------------------------------------
# without polars: the pure-Python fallback is just as exact


@pytest.fixture
def no_polars(monkeypatch):
    import minjerk_cli.io.csv_engine as engine
    import minjerk_cli.io.trajectory_csv as reader
    import minjerk_cli.output.csv as writer

    for module in (engine, reader, writer):
        monkeypatch.setattr(module, "polars_or_none", lambda need=0: None)
    assert engine.engine() == "python"


def test_python_fallback_round_trips_and_refuses(no_polars, tmp_path):
    a = random_bit_patterns(3000, 5, seed=5)
    path = tmp_path / "p.csv"
    write_trajectory(path, a[:, 0], a[:, 1:], joints_of(4))
    times, values, _ = read_trajectory_path(path)
    assert_same_bits(times, a[:, 0])
    assert_same_bits(values, a[:, 1:])
    assert stream_text(a[:, 0], a[:, 1:], joints_of(4)).encode() == path.read_bytes()
    plain = io.StringIO()
    write_rows(plain, a[:, 0], a[:, 1:], joints_of(4))
    assert plain.getvalue().encode() == path.read_bytes()
    lines = path.read_text().split("\n")
    lines[1234] = ",".join(["0", "1", "nan", "2", "3"])
    with pytest.raises(InputError, match=r"^f: line 1235, column j2: non-finite value nan$"):
        read_trajectory_bytes("\n".join(lines).encode(), "f")
    with pytest.raises(NumericalError, match=r"line 4, column j1"):
        write_trajectory(tmp_path / "n.csv", np.arange(3.0), np.array([[0.0], [1.0], [np.nan]]), ("j1",))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.csv"]
