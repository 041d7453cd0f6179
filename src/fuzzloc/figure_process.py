"""The localization figure drawn in a process of its own, started before the fixed point.

Importing matplotlib costs about as much as loading the compiled engine (about 1.1 s and
1.5 s on the 2-core machine of ``docs/benchmarks.md``), and both hold the interpreter: in
one process they add up, even with the import in a thread. ``fuzzloc localize --plot``
starts this process first. It imports what the figure draws with while the parent reads
the scenario, loads the engine and solves; then it receives the result through its stdin
(pickled: the parent's own objects, never a file's), draws it, saves it and answers one
line on its stdout: ``ok``, or the reason the figure file could not be written. Where the
process cannot start or fails in any other way, the parent draws the figure itself, as
before (and reports what goes wrong there).

    python -m fuzzloc.figure_process   # the process's side; nothing for users to call
"""

from __future__ import annotations

import pickle
import subprocess
import sys

__all__ = ["FigureProcess", "DPI"]

#: the resolution of the localization figure (PNG)
DPI = 130
_OK = "ok"


def save_localization_figure(result, path, paving_depth):
    """Draw ``result``'s localization figure and save it to ``path``; ``None``, or the
    reason the file could not be written."""
    from .plot import localization_figure

    fig = localization_figure(result, paving_depth=paving_depth)
    try:
        fig.savefig(path, dpi=DPI)
    except (OSError, ValueError) as exc:
        return f"cannot write the figure ({exc})"
    return None


def _command():
    """The figure process's command line: this module, by the parent's interpreter."""
    return [sys.executable, "-m", __name__]


class FigureProcess:
    """A process that imports matplotlib now and draws one figure later (:meth:`draw`).

    Use it as a context manager: leaving the block (a result drawn, bad input, an
    interrupt) ends the process.
    """

    def __init__(self):
        try:
            self._proc = subprocess.Popen(_command(), stdin=subprocess.PIPE,
                                          stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        except OSError:  # no process to spare: the parent draws
            self._proc = None

    def draw(self, result, path, paving_depth):
        """Send the result to the process and wait for its figure.

        Returns ``(done, error)``: ``done`` is False where the process could not draw it
        (the caller draws in-process then); ``error``, the reason the file could not be
        written, or ``None``.
        """
        if self._proc is None:
            return False, None
        try:
            out, _ = self._proc.communicate(pickle.dumps((result, str(path), paving_depth), protocol=pickle.HIGHEST_PROTOCOL))
        except (OSError, pickle.PicklingError):
            return False, None
        line = out.decode("utf-8", "replace").strip()
        if self._proc.returncode != 0 or not line:
            return False, None
        return True, (None if line == _OK else line)

    def close(self):
        """End the process (if it still runs) and close its pipes."""
        if self._proc is None:
            return
        if self._proc.poll() is None:
            self._proc.kill()
        self._proc.communicate()  # waits, and closes the pipes

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _serve():
    """The process's side: import the figure's modules, then draw the one result sent."""
    from . import plot

    for name in plot._MODULES:
        __import__(name)
    payload = sys.stdin.buffer.read()
    if not payload:  # the parent stopped before it had a result (bad input, an interrupt)
        return 0
    result, path, paving_depth = pickle.loads(payload)
    error = save_localization_figure(result, path, paving_depth)
    sys.stdout.write((error or _OK) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(_serve())
