"""How much this process may allocate: the host-resource policy of planning.

The free memory of the machine is not enough: a process limit
(``ulimit -v``, RLIMIT_AS) or a container's cgroup ``memory.max`` may be far
lower, and a plan that ignores them ends in a MemoryError half-way.
"""

from __future__ import annotations

import os

__all__ = ["address_space_room", "available_memory", "usable_cpus", "WORKING_ARRAYS"]

#: How many (N+1) x K float64 arrays a plan may hold at once (trajectory,
#: derivatives, metrics and CSV formatting), used to refuse oversize problems
#: before allocating anything.  Measured peak: about 7 (3.37 GiB for
#: `plan --solver exact` at 10^7 x 6, docs/performance.md); 10 leaves a margin.
WORKING_ARRAYS = 10


def usable_cpus() -> int:
    """The CPUs this process may run on: its affinity mask where the system has one, else the CPU count."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _meminfo_available() -> int | None:
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return None


def _cgroup_room() -> int | None:
    """``memory.max - memory.current`` of this process's cgroup (v2), or v1's limit."""
    try:
        with open("/proc/self/cgroup", encoding="ascii") as fh:
            lines = fh.read().splitlines()
    except OSError:
        return None
    for line in lines:
        parts = line.split(":", 2)
        if len(parts) != 3:
            continue
        if parts[0] == "0" and parts[1] == "":
            base = os.path.join("/sys/fs/cgroup", parts[2].lstrip("/"))
            try:
                with open(os.path.join(base, "memory.max"), encoding="ascii") as fh:
                    text = fh.read().strip()
                if text == "max":
                    return None
                limit = int(text)
                with open(os.path.join(base, "memory.current"), encoding="ascii") as fh:
                    used = int(fh.read().strip())
                return max(0, limit - used)
            except (OSError, ValueError):
                return None
    return None


def _rlimit_room() -> int | None:
    """Address space left under RLIMIT_AS (``ulimit -v``)."""
    try:
        import resource

        soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    except (ImportError, OSError, ValueError):
        return None
    if soft in (resource.RLIM_INFINITY, -1):
        return None
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("VmSize:"):
                    return max(0, soft - int(line.split()[1]) * 1024)
    except (OSError, ValueError, IndexError):
        pass
    return soft


def address_space_room() -> int | None:
    """Bytes of address space left under ``ulimit -v`` (RLIMIT_AS), or None without such a limit.

    Examples
    --------
    >>> room = address_space_room()
    >>> room is None or room >= 0
    True
    """
    return _rlimit_room()


def available_memory() -> int:
    """Bytes this process can still allocate: the least of free memory, RLIMIT_AS and the cgroup limit.

    Examples
    --------
    >>> available_memory() > 0
    True
    """
    candidates = [v for v in (_meminfo_available(), _cgroup_room(), _rlimit_room()) if v is not None]
    return min(candidates) if candidates else 8 << 30
