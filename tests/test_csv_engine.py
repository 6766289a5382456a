"""The trajectory CSV engine (``minjerk_cli.output.csv``): exact text, refusals, precise errors.

* Round trip: every finite float64 (subnormals, extremes, -0.0) written and read
  back is the same bit pattern, through a file, a text stream and raw bytes.
* Writing refuses a non-finite value before anything exists on disk.
* Reading refuses, in one line naming the line/column/value: bytes that are not
  UTF-8, an empty input, a headerless table, unclean or duplicate column names,
  ragged rows, non-numeric and non-finite cells — also deep inside a large file.
"""

from __future__ import annotations

import io
import re
import sys

import numpy as np
import pytest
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


def bits(a) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=np.float64).view(np.uint64)


def assert_same_bits(got, want):
    got, want = np.asarray(got), np.asarray(want)
    assert got.shape == want.shape
    assert np.array_equal(bits(got), bits(want)), np.argwhere(bits(got) != bits(want))[:5]


def stream_text(times, samples, joints, derivatives=None) -> str:
    """What ``--out -`` writes: a TextIOWrapper with a byte buffer, like sys.stdout."""
    raw = io.BytesIO()
    fh = io.TextIOWrapper(raw, encoding="utf-8", newline="")
    write_rows(fh, times, samples, joints, derivatives)
    fh.flush()
    return raw.getvalue().decode("utf-8")


def joints_of(n: int) -> tuple[str, ...]:
    return tuple(f"j{i + 1}" for i in range(n))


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
# reading: refusals


GOOD = b"time,a,b\n0,1,2\n0.5,3,4\n"


@pytest.mark.parametrize("data, pattern", [
    (b"", r"^f\.csv: empty CSV; expected a header with a time column$"),
    (b"\n \r\n\n", r"^f\.csv: empty CSV"),
    (b"\xef\xbb\xbf", r"^f\.csv: empty CSV"),
    (b"\n0,1\n", r"^f\.csv: line 1: is blank; expected a header"),
    (b"time,a\xff\n0,1\n1,2\n", r"^f\.csv: line 1: not UTF-8: byte 0xff at byte offset 6; save the file as UTF-8$"),
    (b"time,a\n0,1\n1,\xc3\x28\n", r"^f\.csv: line 3: not UTF-8: byte 0xc3 at byte offset 13;"),
    (b"0,1,2\n0.5,3,4\n", r"^f\.csv: no header row: the first line is numbers; add a header with a time column and the joint names$"),
    (b"1e-3,nan,-4\n", r"no header row: the first line is numbers"),
    (b"time, a,b\n0,1,2\n", r"^f\.csv: header: column 2 name ' a' has leading or trailing whitespace; remove it$"),
    (b"time,a ,b\n0,1,2\n", r"header: column 2 name 'a ' has leading or trailing whitespace"),
    (b"time,a,\xc2\xa0b\n0,1,2\n", r"header: column 3 name '\\xa0b' has leading or trailing whitespace"),
    (b"time,a\tb\n0,1\n", r"^f\.csv: header: column 2 name 'a\\tb' contains the control character U\+0009$"),
    (b"time,a\x00\n0,1\n", r"header: column 2 name 'a\\x00' contains the control character U\+0000"),
    (b"time,a\xe2\x80\x8b\n0,1\n", r"header: column 2 name 'a\\u200b' contains the control character U\+200B"),
    (b"time,a\r1,2\r", r"header: a bare carriage return"),
    (b"time,a,b,a\n0,1,2,3\n", r"^f\.csv: header: duplicate column name 'a' \(columns 2 and 4\)$"),
    (b"time,a,time\n0,1,2\n", r"duplicate column name 'time' \(columns 1 and 3\)"),
    (b"time,,b\n0,1,2\n", r"^f\.csv: header: column 2 has no name$"),
    (b"t,a\n0,1\n1,2\n", r"^f\.csv: header: no 'time' column \(columns: t, a\)$"),
    (b'time,"a\n0,1\n', r"^f\.csv: header: malformed CSV"),
    (b"time,a,b\n0,1,2\n0.5,3\n", r"^f\.csv: line 3: has 2 values but the header has 3 columns$"),
    (b"time,a,b\n0,1,2\n0.5,3,4,5\n", r"^f\.csv: line 3: has 4 values but the header has 3 columns$"),
    (b"time,a,b\n0,1,2\n0.5,x,4\n", r"^f\.csv: line 3: non-numeric value 'x'$"),
    (b"time,a,b\n0,1,2\n0.5,,4\n", r"^f\.csv: line 3: non-numeric value ''$"),
    (b"time,a,b\n0,1,2\n0.5,1_0x,4\n", r"line 3: non-numeric value '1_0x'"),
    (b"time,a,b\n0,1,2\n0.5,3,nan\n", r"^f\.csv: line 3, column b: non-finite value nan$"),
    (b"time,a,b\n0,-inf,2\n0.5,3,4\n", r"^f\.csv: line 2, column a: non-finite value -inf$"),
    (b"time,a,b\n\n0,1,2\n\n0.5,Infinity,4\n", r"^f\.csv: line 5, column a: non-finite value inf$"),
    (b'time,a,b\n0,1,2\n"0.5",x,4\n', r"^f\.csv: line 3: non-numeric value 'x'$"),
    (b"time,a,b\n0,1,2\n", r"^f\.csv: needs at least 2 rows of samples, got 1$"),
    (b"time,a,b\n", r"^f\.csv: needs at least 2 rows of samples, got 0$"),
    (b"time,a,b", r"needs at least 2 rows of samples, got 0"),
])
def test_reader_refusals(data, pattern):
    with pytest.raises(InputError, match=pattern) as info:
        read_trajectory_bytes(data, "f.csv")
    assert "\n" not in str(info.value) and exit_status(type(info.value)) == 2


def test_non_utf8_through_a_file(tmp_path):
    path = tmp_path / "latin1.csv"
    path.write_bytes("time,épaule\n0,1\n1,2\n".encode("latin-1"))
    want = rf"^{re.escape(str(path))}: line 1: not UTF-8: byte 0xe9 at byte offset 5"
    with pytest.raises(InputError, match=want):
        read_trajectory_path(path)


def test_missing_file_and_folder(tmp_path):
    with pytest.raises(InputError, match=r"nope\.csv: file not found$"):
        read_trajectory_path(tmp_path / "nope.csv")
    with pytest.raises(InputError, match=r"is a folder, expected a trajectory CSV$"):
        read_trajectory_path(tmp_path, source="dir")


# ---------------------------------------------------------------------------
# reading: what is accepted


@pytest.mark.parametrize("data", [
    b"\xef\xbb\xbf" + GOOD,
    GOOD.replace(b"\n", b"\r\n"),
    GOOD + b"\n\n  \n",
    b"time,a,b\n\n0,1,2\n\n0.5,3,4",
    b'time,a,b\n"0","1",2\n0.5, 3 ,4\n',
    b"a,time,b\n1,0,2\n3,0.5,4\n",
])
def test_reader_accepts(data, tmp_path):
    times, values, joints = read_trajectory_bytes(data, "f.csv")
    assert joints == ("a", "b")
    assert_same_bits(times, [0.0, 0.5])
    assert_same_bits(values, [[1.0, 2.0], [3.0, 4.0]])
    path = tmp_path / "f.csv"
    path.write_bytes(data)
    got = read_trajectory_path(path)
    assert_same_bits(got[0], times) and got[2] == joints
    assert_same_bits(got[1], values)


def test_bom_through_every_entry_point(tmp_path):
    path = tmp_path / "bom.csv"
    path.write_bytes(b"\xef\xbb\xbf" + "time,épaule\n0,1\n1,2\n".encode())
    assert read_trajectory_path(path)[2] == ("épaule",)
    assert read_trajectory_bytes(path.read_bytes(), "b")[2] == ("épaule",)
    assert read_trajectory_bytes("\ufefftime,a\n0,1\n1,2\n".encode(), "b")[2] == ("a",)
    with pytest.raises(InputError, match=r"control character U\+FEFF"):  # only at the very start
        read_trajectory_bytes(b"time,\xef\xbb\xbfa\n0,1\n1,2\n", "b")


def test_single_column_file():
    times, values, joints = read_trajectory_bytes(b"time\n0\n0.1\n\n0.2\n", "t")
    assert joints == () and values.shape == (3, 0)
    assert_same_bits(times, [0.0, 0.1, 0.2])


# ---------------------------------------------------------------------------
# precise line numbers deep in a large file


@pytest.fixture(scope="module")
def large_file(tmp_path_factory):
    rows = 200_001
    rng = np.random.default_rng(11)
    times = np.arange(rows) / 1000
    samples = rng.standard_normal((rows, 6)) * 100
    path = tmp_path_factory.mktemp("large") / "large.csv"
    write_trajectory(path, times, samples, joints_of(6))
    return path, times, samples


def test_large_file_reads_exactly(large_file):
    path, times, samples = large_file
    t, values, names = read_trajectory_path(path)
    assert names == joints_of(6)
    assert_same_bits(t, times)
    assert_same_bits(values, samples)


@pytest.mark.parametrize("line, edit, pattern", [
    (187_654, lambda c: c[:3] + ["12x"] + c[4:], r"line 187654: non-numeric value '12x'$"),
    (199_999, lambda c: c[:5] + ["nan"] + c[6:], r"line 199999, column j5: non-finite value nan$"),
    (100_001, lambda c: c[:6], r"line 100001: has 6 values but the header has 7 columns$"),
    (200_002, lambda c: c + ["1"], r"line 200002: has 8 values but the header has 7 columns$"),
    (2, lambda c: c[:1] + [""] + c[2:], r"line 2: non-numeric value ''$"),
    (123_457, lambda c: c[:2] + ["-inf"] + c[3:], r"line 123457, column j2: non-finite value -inf$"),
])
def test_bad_cell_in_a_large_file_names_its_line(large_file, tmp_path, line, edit, pattern):
    path = large_file[0]
    lines = path.read_bytes().decode().split("\n")
    lines[line - 1] = ",".join(edit(lines[line - 1].split(",")))
    data = "\n".join(lines).encode()
    with pytest.raises(InputError, match=rf"^big\.csv: {pattern}"):
        read_trajectory_bytes(data, "big.csv")
    bad = tmp_path / "bad.csv"
    bad.write_bytes(data)
    with pytest.raises(InputError, match=rf"^{re.escape(str(bad))}: {pattern}"):
        read_trajectory_path(bad)


def test_blank_lines_keep_line_numbers_in_a_large_file(large_file):
    path = large_file[0]
    lines = path.read_bytes().decode().split("\n")
    lines[1000] = ""  # line 1001 blank: skipped, not a row
    lines[150_000 - 1] = lines[150_000 - 1].replace(",", ",oops", 1)
    with pytest.raises(InputError, match=r"^b: line 150000: non-numeric value 'oops"):
        read_trajectory_bytes("\n".join(lines).encode(), "b")
    lines[150_000 - 1] = lines[150_000 - 1].replace(",oops", ",", 1)
    times, values, _ = read_trajectory_bytes("\n".join(lines).encode(), "b")
    assert values.shape == (200_000, 6)
    assert_same_bits(times, np.delete(large_file[1], 999))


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
