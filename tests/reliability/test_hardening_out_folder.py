"""The command line's reliability contract, 1: never outside the output folder.

The contract (``docs/reliability.md`` lists every guarantee with the test that holds it):

* bad input: exit 2, one ``minjerk: error:`` line, no traceback, nothing written;
* numerical trouble (overflow, memory, OS write errors): exit 3, one line naming the file;
* never a NaN or an infinity in any output; outputs published as a unit, never outside
  the output folder; batches survive their members; Ctrl-C is exit 130 and one line.

The shared helpers (the CLI in a child process or in-process, the one-line check,
snapshots, leftovers, complete sets) are in ``hardening_helpers.py``.
"""

from __future__ import annotations

import shutil

import pytest
from conftest import PUMA, SAMPLE_KNOTS
from hardening_helpers import assert_complete_set, leftovers, run, write

pytestmark = pytest.mark.slow  # every test here starts the real command line in child processes


PICK = SAMPLE_KNOTS / "pick_place_limits.yaml"


@pytest.mark.parametrize("how", ["files", "folder", "default-out"])
def test_a_member_named_dotdot_plans_inside_out(tmp_path, how):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(PICK, inputs / "...yaml")  # its stem is ".."
    shutil.copy(PUMA, inputs / "puma.yaml")
    out = tmp_path / "out"
    out.mkdir()
    # user files beside --out and inside it, named like files a plan writes
    user = {}
    for folder in (tmp_path, out):
        for name in ("energy.png", "joint_x.png", "knots_fitted.yaml", "report.json"):
            user[folder / name] = write(folder / name, f"user file {name}\n").read_bytes()
    args = {"files": [inputs / "...yaml", inputs / "puma.yaml", "--out", out],
            "folder": [inputs, "--out", out],
            "default-out": [inputs]}[how]
    before = set(p.name for p in tmp_path.iterdir())
    r = run(["plan", *args, "--solver", "exact", "--fit-duration", "-q"], tmp_path)
    base = tmp_path / "minjerk-out" if how == "default-out" else out
    # pick-and-place fits its limits; PUMA has none to fit: it fails, the batch goes on
    assert r.returncode == 1 and "Traceback" not in r.stderr, r.stderr
    assert "puma.yaml: limits: fitting the duration needs joint limits" in r.stderr
    assert_complete_set(base / "knots")
    assert (base / "knots" / "knots_fitted.yaml").is_file() and (base / "knots" / "overview.png").is_file()
    assert sorted(p.name for p in base.iterdir() if p.is_dir()) == ["knots"]
    for path, content in user.items():
        assert path.read_bytes() == content, path
    assert set(p.name for p in tmp_path.iterdir()) - before <= {"minjerk-out"}
    assert not leftovers(tmp_path)


def test_a_single_dotdot_file_plans_into_a_sanitized_default_folder(tmp_path):
    shutil.copy(PUMA, tmp_path / "...yaml")
    write(tmp_path / "report.json", "mine\n")
    r = run(["plan", "...yaml", "--solver", "exact", "-q", "--no-plots"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert_complete_set(tmp_path / "minjerk-out" / "knots")
    assert (tmp_path / "report.json").read_text() == "mine\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["...yaml", "minjerk-out", "report.json"]
