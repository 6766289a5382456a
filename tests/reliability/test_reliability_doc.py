"""``docs/reliability.md`` and the tests under ``tests/reliability/`` name each other both ways."""

from __future__ import annotations

import re
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]


def test_reliability_doc_names_only_tests_that_exist():
    """Every test the doc names is defined under tests/reliability/, and every test defined there is named.

    Tests are matched by name, whichever file of the folder holds them.  A test file the doc names is
    matched by its file name under ``tests/reliability/``, whatever folder the doc gives it (the tests were
    once at ``tests/``); ``test_hardening.py`` stands for the ``test_hardening_*.py`` files it was split
    into, and a glob such as ``test_fuzz*.py`` must match a file.
    """
    doc = (ROOT / "docs" / "reliability.md").read_text(encoding="utf-8")
    named = set(re.findall(r"`(test_\w+)", doc))
    defined = set()
    for path in sorted(HERE.rglob("*.py")):
        defined |= set(re.findall(r"^def (test_\w+)", path.read_text(encoding="utf-8"), re.M))
    assert named <= defined, sorted(named - defined)
    missing = sorted(defined - named - {"test_reliability_doc_names_only_tests_that_exist"})
    assert not missing, missing
    for path in sorted(set(re.findall(r"\btests/[\w./*-]*\.py\b", doc))):
        name = path.rsplit("/", 1)[-1]
        found = list(HERE.glob(name)) or list(HERE.glob(name.removesuffix(".py") + "_*.py"))
        assert found, f"docs/reliability.md names {path}: no such test file under tests/reliability/"
