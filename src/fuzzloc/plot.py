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


def localization_figure(result, levels=None, paving_depth: int = 0, title=None, heading_radius=None):
    """The group localized: each robot's nested regions shaded by r (the paper's Figs. 12-21).

    Parameters
    ----------
    result : Result
        From :func:`fuzzloc.localize` (with poses).
    levels : list of int, optional
        Level indices to draw (default: every consistent level).
    paving_depth : int
        0 draws the position boxes; more draws the guaranteed pavings (finer shapes).
    title : str, optional
    heading_radius : float, optional
        Radius of the heading arcs (default: 4 % of the plot's extent).
    """
    plt = _use_agg()
    from matplotlib import cm, colors
    from matplotlib.patches import Rectangle, Wedge

    from .regions import paving

    L = len(result.levels)
    if levels is None:
        levels = [l for l in range(L) if result.status[l] == "ok"]
    norm = colors.Normalize(vmin=0.0, vmax=1.0)
    cmap = cm.get_cmap("viridis") if hasattr(cm, "get_cmap") else plt.colormaps["viridis"]
    fig, ax = plt.subplots(figsize=(7, 6.2), constrained_layout=True)
    X, Y = result.poses["x"].cuts, result.poses["y"].cuts
    n = X.shape[1]
    finite = np.isfinite(X.lo[levels]) & np.isfinite(X.hi[levels]) & np.isfinite(Y.lo[levels]) & np.isfinite(Y.hi[levels])
    for l in sorted(levels, key=lambda l: result.levels[l]):
        color = cmap(norm(result.levels[l]))
        for i in range(n):
            if not (np.isfinite(X.lo[l, i]) and np.isfinite(X.hi[l, i]) and np.isfinite(Y.lo[l, i]) and np.isfinite(Y.hi[l, i])):
                continue
            if paving_depth > 0:
                bx, by = paving(result, i, l, depth=paving_depth)
                for k in range(bx.shape[0]):
                    w, h = bx.hi[k] - bx.lo[k], by.hi[k] - by.lo[k]
                    thin = w == 0 or h == 0  # a degenerate region (a robot on an axis): drawn as a line
                    ax.add_patch(Rectangle((bx.lo[k], by.lo[k]), w, h, facecolor=color,
                                           edgecolor=color if thin else "none", lw=2.5 if thin else 0, alpha=0.9))
            else:
                ax.add_patch(Rectangle((X.lo[l, i], Y.lo[l, i]), X.hi[l, i] - X.lo[l, i], Y.hi[l, i] - Y.lo[l, i],
                                       facecolor=color, edgecolor="k", lw=0.3, alpha=0.85))
    truth = result.truth_in_frame()
    lo_x = np.nanmin(np.where(finite, X.lo[levels], np.nan)) if finite.any() else -1
    hi_x = np.nanmax(np.where(finite, X.hi[levels], np.nan)) if finite.any() else 1
    lo_y = np.nanmin(np.where(finite, Y.lo[levels], np.nan)) if finite.any() else -1
    hi_y = np.nanmax(np.where(finite, Y.hi[levels], np.nan)) if finite.any() else 1
    ax.plot([0.0], [0.0], "o", color="black", ms=5, label=f"reference R{result.reference + 1}", zorder=6)
    if truth is not None:
        ax.plot(truth["x"], truth["y"], "x", color="red", ms=7, mew=1.8, label="true position", zorder=5)
        lo_x, hi_x = min(lo_x, truth["x"].min()), max(hi_x, truth["x"].max())
        lo_y, hi_y = min(lo_y, truth["y"].min()), max(hi_y, truth["y"].max())
    span = max(hi_x - lo_x, hi_y - lo_y, 1e-9)
    rad = heading_radius or 0.04 * span
    if "heading" in result.poses:
        H = result.poses["heading"].cuts
        l0 = min(levels, key=lambda l: result.levels[l]) if levels else 0
        for i in range(n):
            cx, cy = 0.5 * (X.lo[l0, i] + X.hi[l0, i]), 0.5 * (Y.lo[l0, i] + Y.hi[l0, i])
            if not (np.isfinite(cx) and np.isfinite(cy)) or np.isnan(H.lo[l0, i]):
                continue
            t1, t2 = np.degrees(H.lo[l0, i]), np.degrees(H.hi[l0, i])
            if t2 - t1 >= 360:
                continue
            ax.add_patch(Wedge((cx, cy), rad, t1, t2, facecolor="orange", edgecolor="darkorange", alpha=0.8,
                               label="heading (lowest level)" if i == 0 else None))
    for i in range(n):
        l0 = levels[0] if levels else 0
        if np.isfinite(X.hi[l0, i]) and np.isfinite(Y.hi[l0, i]):
            ax.annotate(f"R{i + 1}", (X.hi[l0, i], Y.hi[l0, i]), fontsize=8, xytext=(2, 2), textcoords="offset points")
    pad = 0.06 * span
    ax.set_xlim(lo_x - pad, hi_x + pad)
    ax.set_ylim(lo_y - pad, hi_y + pad)
    ax.set_aspect("equal")
    if result.frame == "world":
        frame = "east"
    elif result.frame == "distances":
        from .poses import gauge_robots

        frame = f"towards R{gauge_robots(n, result.reference)[0] + 1}"
    else:
        frame = f"along R{result.reference + 1}'s heading"
    ax.set_xlabel(f"x ({frame}), relative to R{result.reference + 1}")
    ax.set_ylabel("y (north)" if result.frame == "world" else "y")
    ax.grid(True, alpha=0.3)
    sm = cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.colorbar(sm, ax=ax, label="level r")
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(loc="best", fontsize=8)
    ax.set_title(title or f"Localization ({', '.join(result.constraints)})", fontsize=11)
    return fig
