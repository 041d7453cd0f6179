"""The figures of a campaign's report: coverage against bias and outliers, box side and time against n.

``coverage.png``: per method and level, the fraction of groups whose every true position is in
its region, against the bias of the ``biased`` noise (0 for ``bounded``) and against the number
of outliers of the ``outlier`` noise (0 for ``bounded``). ``size_time.png``: the median mean box
side and the mean seconds per group against the number of robots. Drawn on matplotlib's
``Figure`` (no pyplot state), from the columns of :func:`fuzzloc.campaign.report.columns`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..names import STATUS_EMPTY, STATUS_OK
from . import noise as noise_models
from .aggregate import group, mean, median

__all__ = ["draw"]

_STYLES = ("-", "--", ":", "-.")


def _amounts(noise_names, kind):
    """Per row, the amount of ``kind`` in its noise model (0 for bounded, NaN for another kind)."""
    names, inv = np.unique(noise_names.astype(str), return_inverse=True)
    per = np.full(len(names), np.nan)
    for k, z in enumerate(names):  # once per distinct noise model, not per row
        m, amount = noise_models.parse(z)
        per[k] = 0.0 if m == "bounded" else (float(amount) if m == kind else np.nan)
    return per[inv]


def _lines(ax, cols, x, y, mask, agg, label_level=True):
    """One line per (method, level) of ``agg(y)`` against ``x`` over the rows of ``mask``."""
    values, index = group({**cols, "_x": x}, ("method", "level", "_x"), mask)
    if not values:
        return
    v = agg(y[mask], index, len(values))
    keys = sorted({(m, r) for m, r, _ in values})
    levels = sorted({r for _, r in keys})
    methods = sorted({m for m, _ in keys})
    for m, r in keys:
        sel = [k for k, (mm, rr, _) in enumerate(values) if mm == m and rr == r]
        xs = np.array([float(values[k][2]) for k in sel])
        order = np.argsort(xs)
        ax.plot(xs[order], v[sel][order], marker="o", color=f"C{methods.index(m)}",
                linestyle=_STYLES[levels.index(r) % len(_STYLES)],
                label=f"{m}, r = {float(r):g}" if label_level else m)


def _coverage(fig, cols, ran):
    for k, (kind, title) in enumerate((("biased", "bias (x the cut's half-width at the truth level)"),
                                       ("outlier", "outliers (wrong distances)"))):
        ax = fig.add_subplot(1, 2, k + 1)
        x = _amounts(cols["noise"], kind)
        _lines(ax, cols, x, cols["truth_kept"], ran & np.isfinite(x), mean)
        ax.set_xlabel(title)
        ax.set_ylabel("groups with every robot inside")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)


def _size_time(fig, cols, ok):
    from matplotlib.ticker import MaxNLocator

    first = cols["level"] == np.nanmin(cols["level"])  # seconds are per group, the same at every level
    for k, (y, mask, agg, label, log) in enumerate(((cols["mean_box_side"], ok, median, "median mean box side", False),
                                                     (cols["seconds"], ok & first, mean, "mean seconds per group", True))):
        ax = fig.add_subplot(1, 2, k + 1)
        _lines(ax, cols, cols["robots"], y, mask, agg, label_level=k == 0)
        ax.set_xlabel("robots")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_ylabel(label)
        if log:
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)


def draw(out, cols) -> list[tuple[str, str]]:
    """Write the figures into ``out``; returns ``(file name, caption)`` pairs."""
    from matplotlib.figure import Figure

    out = Path(out)
    ran = np.isin(cols["status"], (STATUS_OK, STATUS_EMPTY))
    drawn = []
    for name, caption, fn, mask in (("coverage.png", "coverage against bias and outliers per method", _coverage, ran),
                                    ("size_time.png", "box side and time against robots", _size_time,
                                     cols["status"] == STATUS_OK)):
        fig = Figure(figsize=(10, 4), dpi=80)
        fn(fig, cols, mask)
        fig.tight_layout()
        fig.savefig(out / name)
        drawn.append((name, caption))
    return drawn
