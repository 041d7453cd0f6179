"""Matplotlib figures from results and fuzzy numbers (no solving here)."""

from __future__ import annotations

import numpy as np

__all__ = ["membership_axes", "membership_figure", "save_figure"]


def _use_agg():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "svg", "pdf", "ps", "cairo"):
        matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _cut_outline(levels, lo, hi):
    """The membership curve drawn through the cut bounds: left side up, right side down."""
    keep = ~np.isnan(lo)
    lv, lo, hi = np.asarray(levels)[keep], lo[keep], hi[keep]
    xs = np.concatenate([lo, hi[::-1]])
    ys = np.concatenate([lv, lv[::-1]])
    return xs, ys


def membership_axes(ax, curves, xlabel="x", title=None):
    """Draw membership functions given by their cuts.

    ``curves`` is a list of ``(label, levels, lo, hi, style)``; ``style`` is a dict of
    matplotlib keyword arguments.
    """
    for label, levels, lo, hi, style in curves:
        xs, ys = _cut_outline(levels, np.asarray(lo, float), np.asarray(hi, float))
        ax.plot(xs, ys, label=label, **style)
    ax.set_xlabel(xlabel)
    ax.set_ylabel("membership r")
    ax.set_ylim(0, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right")
    if title:
        ax.set_title(title)
    return ax


def membership_figure(curves, xlabel="x", title=None, truth=None):
    """A figure of membership functions before / after contraction (the paper's Figs. 9, 11)."""
    plt = _use_agg()
    fig, ax = plt.subplots(figsize=(6, 3.6), constrained_layout=True)
    membership_axes(ax, curves, xlabel=xlabel, title=title)
    if truth is not None:
        ax.axvline(truth, color="k", ls=":", lw=1, label="true value")
        ax.legend(loc="upper right")
    return fig


def save_figure(fig, path_stem):
    """Save as ``path_stem.png`` and ``path_stem.svg``; returns the two paths."""
    plt = _use_agg()
    paths = [f"{path_stem}.png", f"{path_stem}.svg"]
    for p in paths:
        fig.savefig(p, dpi=130)
    plt.close(fig)
    return paths
