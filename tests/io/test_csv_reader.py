"""The trajectory CSV reader (``minjerk_cli.io.trajectory_csv``): refusals, what it accepts, precise errors.

Reading refuses, in one line naming the line/column/value: bytes that are not
UTF-8, an empty input, a headerless table, unclean or duplicate column names,
ragged rows, non-numeric and non-finite cells — also deep inside a large file
(written by ``minjerk_cli.output.csv``; the round trip itself is in
``tests/output/test_csv_writer.py``).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import assert_same_bits, joints_of

from minjerk_cli.cli.common import exit_status
from minjerk_cli.errors import InputError
from minjerk_cli.io.trajectory_csv import read_trajectory_bytes, read_trajectory_path
from minjerk_cli.output.csv import write_trajectory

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


@pytest.mark.slow  # each case edits and parses the 200 001-row file twice (most of a second)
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


@pytest.mark.slow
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
