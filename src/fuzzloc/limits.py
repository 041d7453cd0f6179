"""Resource limits: a run too large for the machine is refused before it starts, with the reason."""

from __future__ import annotations

import os
from functools import lru_cache

from .arguments import is_real
from .constraints.triples import DEFAULT_BUDGET

__all__ = ["ResourceLimitError", "estimated_memory_mb", "check_resources"]


class ResourceLimitError(ValueError):
    """The problem exceeds a resource limit (robots, memory); the message says which and how to lift it."""


def estimated_memory_mb(n: int, L: int, variables: int, entries: int | None = None) -> float:
    """A generous estimate of the peak memory of the fixed point, in MB.

    Matrices and their copies across a sweep (about 24 arrays of L x ``entries`` doubles per
    variable matrix; ``entries``, the stored pairs, is n² by default), plus the larger of the
    reference engine's triple chunks (about 60 temporaries of the chunk budget) and the compiled
    engine's tables: for each of two triple relations, about ``entries x mean degree / 2``
    instances, each with its arguments and incidence (48 bytes) and a queue slot per level
    (5 bytes).
    """
    entries = n * n if entries is None else max(int(entries), n)
    matrices = 24 * variables * L * entries * 8
    chunks = 60 * min(DEFAULT_BUDGET, L * n**3) * 8
    instances = 2 * entries * (entries / max(n, 1)) / 2
    tables = instances * (48 + 5 * L)
    return (matrices + max(chunks, tables)) / 2**20


@lru_cache(maxsize=1)
def _physical_memory_mb() -> float | None:
    """The machine's memory, asked once (``sysconf`` reads the system each time, at times slowly)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**20
    except (ValueError, OSError, AttributeError):
        return None


def check_resources(n: int, L: int, variables: int, max_robots: int, max_memory_mb: float | None, entries: int | None = None):
    """Raise :class:`ResourceLimitError` if ``n`` robots exceed ``max_robots``, or the estimated
    memory (:func:`estimated_memory_mb`) of ``L`` levels exceeds ``max_memory_mb`` (default: 80 %
    of the machine's memory)."""
    if max_memory_mb is not None and (not is_real(max_memory_mb) or not max_memory_mb > 0):
        # NaN too: it would refuse nothing; a string does not compare
        raise ValueError(f"max_memory_mb must be a positive number of MB, got {max_memory_mb!r}")
    if n > max_robots:
        raise ResourceLimitError(f"{n} robots exceed the limit of {max_robots} (raise max_robots / --max-robots)")
    if max_memory_mb is None:
        phys = _physical_memory_mb()
        max_memory_mb = 0.8 * phys if phys else None
    if max_memory_mb is not None:
        need = estimated_memory_mb(n, L, max(variables, 1), entries)
        if need > max_memory_mb:
            raise ResourceLimitError(
                f"{n} robots at {L} levels need about {need:,.0f} MB, above the limit of {max_memory_mb:,.0f} MB "
                "(use fewer levels, or raise max_memory_mb / --max-memory)"
            )
