"""Checks of the solvers' arguments shared by ``contract`` / ``localize`` and ``track``.

An index or a count must be an integer of the right range: a bool is refused (``True`` is 1 to
Python), and so is a float (``1.5`` would be truncated or fail deep inside the engine).
"""

from __future__ import annotations

import numpy as np

__all__ = ["is_integer", "check_robot", "check_count"]


def is_integer(x) -> bool:
    """Whether ``x`` is a Python or numpy integer (not a bool)."""
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def check_robot(reference, n: int) -> None:
    """Raise ``ValueError`` unless ``reference`` is a robot index ``0..n-1``."""
    if not is_integer(reference) or not 0 <= reference < n:
        raise ValueError(f"reference robot {reference!r} is not in 0..{n - 1}")


def check_count(value, name: str, note: str = "") -> None:
    """Raise ``ValueError`` unless ``value`` is an integer ``>= 0`` (``note``: what else it may be)."""
    if not is_integer(value) or value < 0:
        raise ValueError(f"{name} must be an integer >= 0{note}, got {value!r}")
