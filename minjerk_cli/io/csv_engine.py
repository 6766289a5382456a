"""The CSV engine: polars where it is installed and has room, else Python's own code.

polars writes and parses CSV in Rust (chosen by measurement, see
``bench/bench_csv.py``).  It cannot report a failed allocation — it aborts
the process — so under an address-space limit (``ulimit -v``) it is neither
imported nor used unless the data, its import and its threads fit in what is
left; the pure-Python paths then give the same values, more slowly.
"""

from __future__ import annotations

import os
import sys

from minjerk_cli.resources import address_space_room, usable_cpus

__all__ = ["ENGINE", "engine", "polars_or_none"]

#: The CSV engine of the fast paths ("python" when polars is not installed; see :func:`_polars`).
ENGINE = "polars"

#: Address space polars takes beyond the data: its import (the library and its own allocator,
#: about 380 MB), then on the first CSV call its thread pool and their allocator arenas (measured
#: on top of the import: 380 MB with one thread, 590 MB with two, 880 MB with four).
ENGINE_IMPORT_RESERVE = 512 << 20
ENGINE_RESERVE_BASE = 256 << 20
ENGINE_RESERVE_PER_THREAD = 256 << 20


def _engine_threads(polars=None) -> int:
    """The threads polars runs (or will run: POLARS_MAX_THREADS, else the CPUs this process may use)."""
    if polars is not None:
        return polars.thread_pool_size()
    try:
        return max(1, int(os.environ.get("POLARS_MAX_THREADS", "")))
    except ValueError:
        return usable_cpus()


def polars_or_none(need: int = 0):
    """The polars module, or ``None`` when it is not installed or may not have the room it needs.

    polars cannot report a failed allocation; it aborts the whole process (its
    allocator even does so while freeing).  So under an address-space limit
    (``ulimit -v``) the pure-Python paths are taken, and polars is not even
    imported, unless ``need`` bytes of data and the engine's reserve fit in
    what is left.
    """
    room = address_space_room()
    loaded = sys.modules.get("polars")
    if room is not None:
        reserve = need + ENGINE_RESERVE_BASE + ENGINE_RESERVE_PER_THREAD * _engine_threads(loaded)
        if room < reserve + (0 if loaded is not None else ENGINE_IMPORT_RESERVE):
            return None
    if loaded is not None:
        return loaded
    try:
        import polars
    except ImportError:  # pragma: no cover - polars is installed in the test environment
        return None
    return polars


def engine() -> str:
    """The engine the fast paths use: ``"polars"`` or ``"python"`` (for small data; see :func:`_polars`)."""
    return ENGINE if polars_or_none() is not None else "python"
