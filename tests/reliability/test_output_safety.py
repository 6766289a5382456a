"""Nothing of the user's is ever touched: planted links, forged manifests and look-alike files survive.

Each case plants, under ``tmp_path``, what a careless script or a hostile
neighbour could leave beside or inside an output folder, runs the real
command line, and checks that every file the user had is still there, byte
for byte, and that no file appeared outside the output folder.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

import minjerk_cli as mj
from minjerk_cli.cli import app
from minjerk_cli.output.folder import MANIFEST_NAME

ROOT = Path(__file__).resolve().parents[2]
PUMA = ROOT / "sample_knots" / "puma560.yaml"


def plan(out: Path, *extra: str):
    return CliRunner().invoke(app, ["plan", str(PUMA), "--solver", "exact", "--no-plots", "-q", "--out", str(out),
                                    *extra])


def tree(root: Path) -> dict[str, bytes | str]:
    """Every path under ``root``: a file's bytes, a link's target."""
    out: dict[str, bytes | str] = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for name in dirnames + filenames:
            path = Path(dirpath) / name
            rel = str(path.relative_to(root))
            if path.is_symlink():
                out[rel] = "-> " + os.readlink(path)
            elif path.is_file():
                out[rel] = path.read_bytes()
    return out


def user_files_survive(before: dict, after: dict) -> None:
    for rel, content in before.items():
        assert after.get(rel) == content, f"{rel} was changed or deleted"


def test_a_planted_lock_symlink_is_not_followed(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    work = tmp_path / "work"
    work.mkdir()
    (work / ".puma.lock").symlink_to(elsewhere / "created-by-minjerk")
    result = plan(work / "puma")
    assert result.exit_code == 3 and "is a symbolic link where minjerk keeps the lock" in result.stderr
    assert list(elsewhere.iterdir()) == []  # nothing created where the link points
    assert (work / ".puma.lock").is_symlink()  # and the link itself is the user's: left alone


def test_a_users_file_named_like_the_lock_is_left_alone(tmp_path):
    (tmp_path / ".puma.lock").write_text("my notes\n")
    result = plan(tmp_path / "puma")
    assert result.exit_code == 3 and "is not minjerk's lock file" in result.stderr
    assert (tmp_path / ".puma.lock").read_text() == "my notes\n"


def test_a_forged_manifest_deletes_nothing_minjerk_does_not_write(tmp_path):
    out = tmp_path / "puma"
    assert plan(out).exit_code == 0
    (out / "notes.txt").write_text("keep")
    (out / "thesis.docx").write_bytes(b"keep")
    (out / MANIFEST_NAME).write_text(json.dumps({"tool": "minjerk", "format": 1,
                                                 "files": ["notes.txt", "thesis.docx", "../victim"]}))
    (tmp_path / "victim").write_text("keep")
    before = tree(tmp_path)
    assert plan(out).exit_code in (0, 2)
    user_files_survive({k: v for k, v in before.items() if k in ("puma/notes.txt", "puma/thesis.docx", "victim")},
                       tree(tmp_path))


def test_a_symlinked_manifest_is_not_followed(tmp_path):
    out = tmp_path / "puma"
    assert plan(out).exit_code == 0
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"tool": "minjerk", "format": 1, "files": ["trajectory.csv", "report.json"]}))
    (out / MANIFEST_NAME).unlink()
    (out / MANIFEST_NAME).symlink_to(other)
    result = plan(out)
    assert result.exit_code == 2 and "exists and was not written by minjerk" in result.stderr  # not trusted
    assert json.loads(other.read_text())["files"] == ["trajectory.csv", "report.json"]


def test_hidden_user_files_that_look_like_temporaries_survive(tmp_path):
    out = tmp_path / "puma"
    assert plan(out).exit_code == 0
    for name in (".thesis.docx.abcdefgh.tmp", ".notes.backup12.tmp"):
        (out / name).write_text("keep")
    (tmp_path / ".puma.staging-1-mine").mkdir()
    (tmp_path / ".puma.staging-1-mine" / "data.csv").write_text("keep")
    before = tree(tmp_path)
    assert plan(out).exit_code == 0
    user_files_survive({k: v for k, v in before.items() if "tmp" in k or "staging" in k}, tree(tmp_path))


def test_out_that_is_a_symlink_to_a_folder_of_user_files_is_refused(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    (real / "keep.csv").write_text("keep")
    (real / "report.json").write_text("{}")
    (tmp_path / "link").symlink_to(real)
    before = tree(real)
    result = plan(tmp_path / "link")
    assert result.exit_code == 2 and "link: is a symbolic link; give the folder it points to" in result.stderr
    assert tree(real) == before


def test_a_first_run_never_overwrites_a_users_file_of_an_output_name(tmp_path):
    out = tmp_path / "puma"
    out.mkdir()
    (out / "trajectory.csv").write_text("my own trajectory")
    result = plan(out)
    assert result.exit_code == 2 and "trajectory.csv: exists and was not written by minjerk" in result.stderr
    assert (out / "trajectory.csv").read_text() == "my own trajectory"


def test_the_library_refuses_an_empty_folder_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    traj = mj.plan(mj.load_knots(PUMA), "exact")
    with pytest.raises(mj.InputError, match="outdir: expected a folder path"):
        mj.write(traj, "", plots=False)
    assert list(tmp_path.iterdir()) == []
