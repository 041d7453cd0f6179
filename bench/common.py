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

        kernels = I.BACKEND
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
