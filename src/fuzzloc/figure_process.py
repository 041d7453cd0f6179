"""The localization figure drawn in a process of its own, started before the fixed point.

Importing matplotlib costs about as much as loading the compiled engine (about 1.1 s and
1.5 s on the 2-core machine of ``docs/benchmarks.md``), and both hold the interpreter: in
one process they add up, even with the import in a thread. ``fuzzloc localize --plot``
starts this process first. It imports what the figure draws with while the parent reads
the scenario, loads the engine and solves; then it receives the result (pickled: the
parent's own objects, never a file's) and builds the figure's frame from it
(:func:`fuzzloc.plot.localization_frame`: axes, limits, labels, colour bar; and lays its
texts out, :func:`fuzzloc.plot.lay_out`, if it is still waiting), while the parent
computes the pavings of the regions (:func:`fuzzloc.plot.region_boxes`, no matplotlib
there) and sends them as a second pickle. The process adds them, saves the
figure and answers one line: ``ok``, or the reason the figure file could not be written.
Where the process cannot start or fails in any other way, the parent draws the figure
itself, as before (and reports what goes wrong there).

On Linux the process is a fork of the parent: it starts with numpy and fuzzloc imported
(half a second of CPU that a new interpreter spends again) and talks through two pipes.
Elsewhere (no ``fork``, or macOS, where system libraries may not survive one) it is a new
interpreter running this module, talking through its stdin and stdout:

    python -m fuzzloc.figure_process   # the process's side; nothing for users to call

Either way the process leaves with ``os._exit`` once its answer is written: the
interpreter's own shutdown (freeing every module and object) would add about 0.3 s to the
command, which waits for that answer.
"""

from __future__ import annotations

import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import threading
import warnings

__all__ = ["FigureProcess"]

_OK = "ok"
#: seconds the process has to answer once :meth:`FigureProcess.draw` has computed the boxes; one
#: that has not answered by then (hung: a fork can inherit a lock another thread held) is killed,
#: and the parent draws the figure itself
DRAW_TIMEOUT_S = 120.0


def save_localization_figure(result, path, paving_depth, boxes=None):
    """Draw ``result``'s localization figure and save it to ``path``; ``None``, or the
    reason the file could not be written. ``boxes``: its regions, if computed already
    (:func:`fuzzloc.plot.region_boxes`)."""
    from .plot import add_regions, localization_frame, region_boxes, write_figure

    frame = localization_frame(result)
    return write_figure(add_regions(frame, region_boxes(result, None, paving_depth) if boxes is None else boxes), path)


def _command():
    """The spawned process's command line: this module, by the parent's interpreter."""
    return [sys.executable, "-m", __name__]


def _can_fork():
    return hasattr(os, "fork") and sys.platform.startswith("linux")


#: matplotlib.projections imports matplotlib's 3D toolkit where it can (0.1 s of this
#: process's CPU: 0.658 -> 0.558 s for the imports, min of 8 alternated processes); the
#: localization figure has no 3D axes, so the process's import of it is made to fail
_NOT_IMPORTED = "mpl_toolkits.mplot3d"


def _prepare():
    """Import what the figure draws with (before the result arrives)."""
    from . import plot

    blocked = sys.modules.setdefault(_NOT_IMPORTED, None) is None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # matplotlib's "Unable to import Axes3D"
            for name in plot._MODULES:
                __import__(name)
    except ImportError:  # a matplotlib that needs it after all
        if blocked:
            del sys.modules[_NOT_IMPORTED]
        for name in plot._MODULES:
            __import__(name)


def _message(obj):
    """``obj`` pickled, after its length (8 bytes): read by :func:`_receive`."""
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    return struct.pack("<Q", len(data)) + data


def _read(fd, n):
    chunks, got = [], 0
    while got < n:
        chunk = os.read(fd, n - got)
        if not chunk:
            break
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _receive(fd):
    """The next object of :func:`_message` on the file descriptor ``fd``, ``None`` at its end
    (read without a buffer: :func:`_arrived` tells what the pipe holds)."""
    head = _read(fd, 8)
    if not head:
        return None
    size = struct.unpack("<Q", head)[0] if len(head) == 8 else -1
    data = _read(fd, size) if size > 0 else b""
    if len(data) != size:
        raise EOFError("the parent ended within a message")
    return pickle.loads(data)


def _arrived(fd):
    """True if something can be read from ``fd`` now (or the pipe cannot tell: no select)."""
    try:
        return bool(select.select([fd], [], [], 0)[0])
    except (OSError, ValueError):  # select on a pipe: not on Windows
        return True


def _answer(fd):
    """Draw the result read from ``fd`` (then its regions' boxes, in a second message); the
    line to answer, or ``None`` for none (the parent stopped before it had a result)."""
    from .plot import DPI, add_regions, lay_out, localization_frame, write_figure

    first = _receive(fd)
    if first is None:
        return None
    result, path = first
    frame = localization_frame(result)  # while the parent computes the pavings
    if not _arrived(fd):  # and lay its texts out if they still run
        lay_out(frame, DPI)
    boxes = _receive(fd)
    if boxes is None:
        raise EOFError("the parent ended before the boxes")
    return (write_figure(add_regions(frame, boxes), path) or _OK) + "\n"


def _forked_child(payload_fd, answer_fd, parent_fds):
    """The forked process's side: never returns into the parent's code."""
    code = 1
    try:
        for fd in parent_fds:  # the parent's ends: the payload's end of file comes from the parent alone
            os.close(fd)
        null = os.open(os.devnull, os.O_RDWR)
        os.dup2(null, 1)  # what the parent's stdout and stderr show is the parent's
        os.dup2(null, 2)
        _prepare()
        line = _answer(payload_fd)
        if line is not None:
            os.write(answer_fd, line.encode("utf-8"))
        code = 0
    finally:
        os._exit(code)  # also on any exception: the parent draws then


class _Writer(threading.Thread):
    """Writes ``data`` to ``stream`` beside the caller; :meth:`join` raises what writing raised."""

    def __init__(self, stream, data):
        super().__init__(daemon=True)
        self._stream, self._data, self._error = stream, data, None
        self.start()

    def run(self):
        try:
            self._stream.write(self._data)
            self._stream.flush()  # a small result would wait in the buffer for the boxes
        except OSError as exc:  # the process has ended (it failed): the caller draws
            self._error = exc

    def join(self, timeout=None):
        super().join(timeout)
        if self._error is not None:
            raise self._error


class FigureProcess:
    """A process that imports matplotlib now and draws one figure later (:meth:`draw`).

    Use it as a context manager: leaving the block (a result drawn, bad input, an
    interrupt) ends the process. ``fork``: fork this process (default: on Linux) rather
    than start a new interpreter.
    """

    def __init__(self, fork: bool | None = None):
        self._proc = self._pid = self._payload_w = self._answer_r = None
        try:
            if _can_fork() if fork is None else fork:
                self._fork()
            else:
                self._proc = subprocess.Popen(_command(), stdin=subprocess.PIPE,
                                              stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
        except OSError:  # no process to spare: the parent draws
            self._close_pipes()
            self._proc = self._pid = None

    def _fork(self):
        payload_r, self._payload_w = os.pipe()
        self._answer_r, answer_w = os.pipe()
        with warnings.catch_warnings():
            # Python 3.12+ warns of a fork with threads running (numpy's BLAS threads): the
            # child uses none of them, nor any lock they may hold (numpy and matplotlib on
            # its one thread, then os._exit).
            warnings.simplefilter("ignore", DeprecationWarning)
            try:
                pid = os.fork()
            except OSError:  # the caller closes the parent's ends
                os.close(payload_r)
                os.close(answer_w)
                raise
        if pid == 0:
            _forked_child(payload_r, answer_w, (self._payload_w, self._answer_r))
        os.close(payload_r)
        os.close(answer_w)
        self._pid = pid

    def draw(self, result, path, paving_depth):
        """Send the result to the process, compute the regions' boxes here and send them,
        and wait for its figure.

        Returns ``(done, error, boxes)``: ``done`` is False where the process could not draw
        it (the caller draws in-process then, with ``boxes`` where they were computed);
        ``error``, the reason the file could not be written, or ``None``.
        """
        from .plot import region_boxes

        if self._pid is None and self._proc is None:
            return False, None, None
        boxes, line, watchdog = None, "", None
        try:
            with self._payload_stream() as stream:
                # The result is written by a thread: a pipe holds 64 KB, and while the process
                # still imports, a larger result would keep this one from computing the boxes.
                sent = _Writer(stream, _message((result, str(path))))
                boxes = region_boxes(result, None, paving_depth)
                # From here the process has DRAW_TIMEOUT_S to take both messages and answer (the
                # pavings above are this process's time, however long): killing a hung one ends
                # its pipes, so the writes and the read below return.
                watchdog = threading.Timer(DRAW_TIMEOUT_S, self._kill, (self._pid, self._proc))
                watchdog.daemon = True
                watchdog.start()
                sent.join()
                stream.write(_message(boxes))
            with self._answer_stream() as answer:
                line = answer.read().decode("utf-8", "replace").strip()
        except Exception:  # noqa: BLE001 - the process failed, or the result would not pickle: drawn here
            pass
        finally:
            if watchdog is not None:
                watchdog.cancel()
                watchdog.join()  # a kill under way ends before the process is reaped
        if not self._finish() or not line:
            return False, None, boxes
        return True, (None if line == _OK else line), boxes

    @staticmethod
    def _kill(pid, proc):
        """Kill the process (not yet reaped: :meth:`_finish` reaps it after the watchdog stops)."""
        try:
            if pid is not None:
                os.kill(pid, signal.SIGKILL)
            else:
                proc.kill()
        except OSError:  # it has just ended
            pass

    def _payload_stream(self):
        if self._pid is None:
            return self._proc.stdin
        fd, self._payload_w = self._payload_w, None
        return os.fdopen(fd, "wb")

    def _answer_stream(self):
        if self._pid is None:
            return self._proc.stdout
        fd, self._answer_r = self._answer_r, None
        return os.fdopen(fd, "rb")

    def _finish(self):
        """Wait for the process to end (it has answered, or failed); True if it ended well."""
        if self._pid is not None:
            pid, self._pid = self._pid, None
            self._close_pipes()
            return os.waitpid(pid, 0)[1] == 0
        proc, self._proc = self._proc, None
        for f in (proc.stdin, proc.stdout):
            f.close()
        return proc.wait() == 0

    def _close_pipes(self):
        for fd in (self._payload_w, self._answer_r):
            if fd is not None:
                os.close(fd)
        self._payload_w = self._answer_r = None

    def close(self):
        """End the process (if it still runs) and close its pipes."""
        if self._pid is not None:
            self._close_pipes()
            if os.waitpid(self._pid, os.WNOHANG) == (0, 0):  # still importing or drawing
                os.kill(self._pid, signal.SIGKILL)
                os.waitpid(self._pid, 0)
            self._pid = None
        if self._proc is not None:
            if self._proc.poll() is None:
                self._proc.kill()
            self._proc.communicate()  # waits, and closes the pipes
            self._proc = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _serve():
    """The spawned process's side: import the figure's modules, then draw the one result sent."""
    _prepare()
    line = _answer(sys.stdin.fileno())
    if line is not None:
        sys.stdout.write(line)
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    _serve()
