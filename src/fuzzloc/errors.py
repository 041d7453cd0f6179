"""The error of bad input: one message naming the file, the entry and the reason."""

from __future__ import annotations

import json
import warnings

__all__ = ["ScenarioError", "AngleUnitWarning", "warn_degrees", "one_line"]


class AngleUnitWarning(UserWarning):
    """Angles that look like degrees: cuts beyond two turns (4π) on both ends. fuzzloc reads every
    angle in radians; a warning, not an error, since such a value is a valid (unwrapped) angle."""


def warn_degrees(where: str, level: float, count: int, noun: str = "angles", stacklevel: int = 5) -> None:
    """Warn (:class:`AngleUnitWarning`) that the angle ``where`` (and ``count - 1`` other ``noun``)
    has its cut at ``level`` beyond two turns (:func:`fuzzloc.angles.beyond_two_turns`)."""
    others = f" (as {count - 1} other {noun} are)" if count > 1 else ""
    warnings.warn(f"{where}: its cut at r = {level:g} lies beyond two turns (4π){others}: angles are in radians; "
                  "degrees would be taken for radians", AngleUnitWarning, stacklevel=stacklevel)


class ScenarioError(ValueError):
    """A scenario that cannot be used: names the file, the entry and the reason.

    Parameters
    ----------
    source : str
        The file (or ``"<scenario>"`` for one built in memory).
    entry : str or None
        The entry at fault, as the file names it (``distance[2][3]``, ``measurements[12].azimuth``).
    reason : str
    """

    def __init__(self, source: str, entry: str | None, reason: str):
        self.source, self.entry, self.reason = source, entry, reason
        where = f"{one_line(source)}: {one_line(entry)}" if entry else one_line(source)
        super().__init__(f"{where}: {one_line(reason)}")


def one_line(text: str) -> str:
    """``text`` with its control and format characters escaped (a key or a name read from a file may
    hold a newline or a right-to-left override); printable characters of any script stay."""
    text = str(text)
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def given_text(data: dict, key: str) -> str:
    """What a file wrote for ``key``, as it wrote it (:func:`shown`), or "nothing"."""
    return shown(data[key]) if key in data else "nothing"


def shown(v, limit=60) -> str:
    """A value as its JSON, shortened (its repr if it is not JSON: a dict built in Python; its kind if
    it is nested too deeply to write)."""
    try:
        text = json.dumps(v)
    except (TypeError, ValueError):
        text = repr(v)
    except RecursionError:
        text = f"{kind_of(v)} nested too deeply to show"
    return text if len(text) <= limit else text[: limit - 3] + "..."


def kind_of(v) -> str:
    """What kind of JSON value ``v`` is, in words ("a list", "null", ...)."""
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(v), type(v).__name__
    )
