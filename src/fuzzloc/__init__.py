"""fuzzloc: guaranteed localization of groups of robots by fuzzy matrix contractors."""

from .intervals import IntervalArray

__all__ = ["IntervalArray"]
__version__ = "0.1.0"
