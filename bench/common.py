"""Timing helpers and the machine description shared by the benchmarks."""

from __future__ import annotations

import os
import platform
import subprocess
import time

import numpy as np


def best_time(fn, repeat=7, number=1):
    """The best wall time of ``number`` calls over ``repeat`` runs, in seconds per call."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        for _ in range(number):
            fn()
        best = min(best, (time.perf_counter() - t0) / number)
    return best


def warm_tracking():
    """Load the compiled engine and the tracking kernels (from numba's cache) before a timed
    ``track``: one tiny track, as ``make``'s warm-up runs (the motion, shaving and outlier
    kernels; about 0.3 s of CPU warm, a minute cold), so that no timing holds that load."""
    import fuzzloc
    from fuzzloc.engine.warm import warm

    warm(verbose=False)
    fuzzloc.track(fuzzloc.simulate_motion(3, 4, 0.5, landmarks=2, seed=1, family="gfn"), levels=[0.1, 0.5], window=2, outliers=1)


def run_case(module_args, cwd=None) -> dict:
    """Run ``python -m module_args...`` in its own process (its own memory and rounding mode)
    and read the JSON line it prints last."""
    import json
    import sys

    p = subprocess.run([sys.executable, "-m", *module_args], capture_output=True, text=True, cwd=cwd)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(module_args)} failed:\n{p.stderr}")
    return json.loads(p.stdout.strip().splitlines()[-1])


def total_width(lo, hi, cap: float = 1e6) -> float:
    """Sum of the finite cut widths over all entries and levels, each capped at ``cap``
    (an unbounded cut counts ``cap``; an empty one 0)."""
    with np.errstate(invalid="ignore"):
        return float(np.nansum(np.minimum(np.asarray(hi) - np.asarray(lo), cap)))


def peak_rss_mb() -> float:
    """This process's peak resident memory, in MB.

    ``VmHWM`` of ``/proc/self/status``, which starts afresh with the program: the
    ``ru_maxrss`` of ``getrusage`` keeps the parent's peak across fork and exec, so a small
    case run from a large benchmark process would report the parent's memory.
    """
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    mem = ""
    try:
        with open("/proc/meminfo") as fh:
            kb = int(fh.readline().split()[1])
            mem = f", {kb / 2**20:.0f} GiB RAM"
    except (OSError, ValueError, IndexError):
        pass
    try:
        import fuzzloc.intervals as I

        kernels = I.backend_name()
    except ImportError:
        kernels = "?"
    return (
        f"{cpu}, {os.cpu_count()} cores{mem}; Python {platform.python_version()}, numpy {np.__version__}; "
        f"fuzzloc kernels: {kernels}"
    )


def git_rev() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def run_case_timed(module_args, timeout=None, cwd=None, env=None) -> dict:
    """:func:`run_case` with the process's wall time (``process_s``, start to exit, measured
    here) and an optional ``timeout`` in seconds.

    On a timeout the case is stopped (its own process only) and the result is
    ``{"timed_out": True, "process_s": ..., "progress": [...]}``: the JSON lines it had
    printed on stderr (a case reports its progress there).
    """
    import json
    import sys

    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", *module_args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, cwd=cwd, env=env)
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        progress = []
        for line in err.splitlines():
            try:
                progress.append(json.loads(line))
            except ValueError:
                pass
        return {"timed_out": True, "process_s": time.perf_counter() - t0, "progress": progress}
    seconds = time.perf_counter() - t0
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(module_args)} failed:\n{err}")
    row = json.loads(out.strip().splitlines()[-1])
    row["process_s"] = seconds
    return row


def load_average() -> float:
    """The machine's 1-minute load average (what ``uptime`` shows first)."""
    try:
        return float(os.getloadavg()[0])
    except OSError:
        return float("nan")


_NUMBER = None


def _numeric(cell: str) -> bool:
    global _NUMBER
    if _NUMBER is None:
        import re

        _NUMBER = re.compile(r"^[-+]?(\d[\d,]*\.?\d*|\.\d+)([eE][-+]?\d+)?\s*(x|%|s|ms|MB|GB)?$")
    return bool(_NUMBER.match(cell.strip()))


def markdown_table(header, rows, align=None) -> str:
    """One markdown table: ``header`` (column titles) and ``rows`` (sequences of cells).

    Cells are written as given (``str()`` of non-strings, ``""`` for None). ``align`` is one
    character per column, ``l`` or ``r``; by default a column is right-aligned when every
    non-empty cell of it reads as a number (optionally followed by x, %, s, ms, MB or GB).
    """
    rows = [["" if c is None else str(c) for c in r] for r in rows]
    for r in rows:
        if len(r) != len(header):
            raise ValueError(f"row of {len(r)} cells under a header of {len(header)}: {r}")
    if align is None:
        align = "".join(
            "r" if any(r[k] for r in rows) and all(_numeric(r[k]) for r in rows if r[k]) else "l" for k in range(len(header)))
    rule = "|" + "|".join("---:" if a == "r" else "---" for a in align) + "|"
    lines = ["| " + " | ".join(header) + " |", rule]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


KIND_NAMES = ("sym", "antipodal", "distance pair", "triangle", "law of sines", "angle sum", "loop closure",
              "law of cosines", "pose pair")


class EngineStats:
    """Records what the compiled engine did while active (a context manager).

    Every :class:`fuzzloc.engine.propagate.Propagation` that ``fuzzloc.engine.contract_box``
    creates is kept; :meth:`summary` reads its counters: instances (by relation), the
    contractions of each level, the passes they make (contractions over instances), the
    engine's seconds, the wall nanoseconds per contraction, and those of the busiest thread
    (the engine's seconds over the contractions of the thread that did the most).
    """

    def __enter__(self):
        import fuzzloc.engine as E

        self._module, self._orig, self.runs = E, E.Propagation, []
        runs = self.runs

        class Recording(E.Propagation):
            def __init__(self, *args, **kw):
                super().__init__(*args, **kw)
                runs.append(self)

        E.Propagation = Recording
        return self

    def __exit__(self, *exc):
        self._module.Propagation = self._orig
        return False

    def summary(self) -> dict:
        """Counters of the last propagation (``{}`` if the compiled engine did not run)."""
        if not self.runs:
            return {}
        from fuzzloc.engine import propagate

        run = self.runs[-1]
        p = run.problem
        N = p.instances
        L = run.lo.shape[0]
        per_level = [int(c) for c in run.contractions]
        total = sum(per_level)
        by_kind = {}
        for b, kind in enumerate(p.block_kind):
            by_kind[KIND_NAMES[int(kind)]] = by_kind.get(KIND_NAMES[int(kind)], 0) + int(p.block_start[b + 1] - p.block_start[b])
        threads = min(run.threads, L) if N * L >= propagate._PARALLEL_MIN_WORK else 1
        # The threads take the levels one by one (Propagation.run): the busiest one sets the wall time.
        busiest = int(run.thread_contractions.max(initial=0))
        return {
            "instances": N, "instances_by_kind": by_kind, "levels": L,
            "contractions_per_level": per_level,
            "passes_per_level": [round(c / max(N, 1), 2) for c in per_level],
            "contractions": total, "engine_s": run.seconds, "threads": threads,
            "ns_per_contraction": 1e9 * run.seconds / max(total, 1),
            "busiest_thread_contractions": busiest,
            "busiest_thread_share": busiest / max(total, 1),
            "thread_ns_per_contraction": 1e9 * run.seconds / max(busiest, 1),
        }


class PhaseTimer:
    """Wall seconds spent in some functions while active: ``PhaseTimer({"name": (module, attr)})``.

    Each function is replaced by a timing wrapper (calls add up); the originals come back
    on exit. ``seconds`` maps each name to its total.
    """

    def __init__(self, targets: dict):
        self.targets = targets
        self.seconds = {k: 0.0 for k in targets}

    def __enter__(self):
        self._saved = []
        for name, (module, attr) in self.targets.items():
            fn = getattr(module, attr)
            self._saved.append((module, attr, fn))

            def wrapped(*args, _fn=fn, _name=name, **kw):
                t0 = time.perf_counter()
                try:
                    return _fn(*args, **kw)
                finally:
                    self.seconds[_name] += time.perf_counter() - t0

            setattr(module, attr, wrapped)
        return self

    def __exit__(self, *exc):
        for module, attr, fn in reversed(self._saved):
            setattr(module, attr, fn)
        return False


def best_level_split(counts, threads: int = 2) -> int:
    """The fewest contractions the busiest of ``threads`` threads can be left with when whole levels
    (``counts``: contractions per level) are shared among them: the bound any order of handing out
    levels meets at best (exact, by trying every assignment of the costly levels; the rest, under
    1 % of the total, go to the least loaded thread)."""
    import itertools

    counts = sorted((int(c) for c in counts), reverse=True)
    small = sum(c for c in counts if c < 0.01 * max(sum(counts), 1))
    big = [c for c in counts if c >= 0.01 * max(sum(counts), 1)][:12]  # levels beyond 12 are cheap tails
    best = sum(counts)
    for owners in itertools.product(range(threads), repeat=len(big)):
        loads = [0] * threads
        for c, t in zip(big, owners):
            loads[t] += c
        loads[loads.index(min(loads))] += small
        best = min(best, max(loads))
    return best
