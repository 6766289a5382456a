"""The memory estimate: a problem too large for this process is refused before anything is allocated.

The host-resource policy lives at the planning entry point (``minjerk_cli.api.planner``), not in the
``Problem`` of the model layer; ``minjerk_cli.resources`` says what this process may allocate.
"""

from __future__ import annotations

import pytest
from conftest import PUMA

from minjerk_cli.api import planner as api_module
from minjerk_cli.errors import NumericalError
from minjerk_cli.io.knot_file import load_knots


def test_too_large_problem_refused_before_allocating(monkeypatch):
    """The host-resource policy lives at the planning entry point, not in Problem."""
    monkeypatch.setattr(api_module, "available_memory", lambda: 1 << 20)  # 1 MiB
    api_module.plan(load_knots(PUMA), "exact")  # 71 samples x 6 joints fit
    with pytest.raises(NumericalError, match=r"puma560\.yaml: sample_period: h = 0\.001 s gives 35,001 samples x 6"):
        api_module.plan(load_knots(PUMA, sample_period=0.001), "exact")


def test_absurd_sample_period_refused():
    with pytest.raises(NumericalError, match=r"sample_period: .*GiB of working memory"):
        api_module.plan(load_knots(PUMA, sample_period=1e-9), "exact")


def test_memory_refusal_honours_the_process_limit(monkeypatch):
    """Under RLIMIT_AS (ulimit -v) the room is what the limit leaves, not the machine's free memory."""
    from minjerk_cli import resources

    monkeypatch.setattr(resources, "_meminfo_available", lambda: 64 << 30)
    monkeypatch.setattr(resources, "_cgroup_room", lambda: None)
    monkeypatch.setattr(resources, "_rlimit_room", lambda: 1 << 20)
    assert resources.available_memory() == 1 << 20
    monkeypatch.setattr(resources, "_rlimit_room", lambda: None)
    monkeypatch.setattr(resources, "_cgroup_room", lambda: 2 << 20)
    assert resources.available_memory() == 2 << 20
