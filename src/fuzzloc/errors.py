"""The error of bad input: one message naming the file, the entry and the reason."""

from __future__ import annotations

__all__ = ["ScenarioError"]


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
        where = f"{source}: {_one_line(entry)}" if entry else source
        super().__init__(f"{where}: {_one_line(reason)}")


def _one_line(text: str) -> str:
    """``text`` with its control characters escaped (a key read from a file may hold a newline)."""
    text = str(text)
    return text if text.isprintable() else text.encode("unicode_escape").decode("ascii")
