"""Matplotlib figures from results and fuzzy numbers (no solving here)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arguments import check_indices
from .names import POSE_KEYS
from .poses import gauge_robots
from .regions import pavings

__all__ = ["localization_figure", "membership_axes", "membership_figure", "save_figure", "save_options", "write_figure", "DPI",
           "LABELS_MAX"]

#: what the figures of this module import from matplotlib (never pyplot; ``figure_process`` imports them first)
_MODULES = ("matplotlib.figure", "matplotlib.backends.backend_agg", "matplotlib.collections", "matplotlib.patches",
            "matplotlib.colors", "matplotlib.cm")


#: the resolution of the figure files (PNG)
DPI = 130

#: zlib level of the PNG files of :func:`save_options`: level 1 encodes the localization figure
#: (910 x 806 pixels) in 0.04 s against 0.065 s at PIL's default 6, for a file 20 % larger
_PNG_LEVEL = 1


def save_options(path):
    """Keyword arguments of ``savefig`` for ``path``: a faster zlib level for a PNG file."""
    return {"pil_kwargs": {"compress_level": _PNG_LEVEL}} if str(path).lower().endswith(".png") else {}


def write_figure(fig, path):
    """Save ``fig`` to ``path`` (at :data:`DPI`, :func:`save_options`); ``None``, or the reason the
    file could not be written."""
    try:
        fig.savefig(path, dpi=DPI, **save_options(path))
    except (OSError, ValueError) as exc:
        return f"cannot write the figure ({exc})"
    return None


def _figure(figsize, **kw):
    """A figure on its own Agg canvas: no pyplot (its import and its figure manager), no
    backend switched for the caller; ``savefig`` writes any format matplotlib knows."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, **kw)
    FigureCanvasAgg(fig)
    return fig


#: the localization figure: its size (inches), and the places (figure fractions: left,
#: bottom, width, height) of its axes (room left for the tick labels, the axis labels and
#: the title) and of the colour bar (and its label)
_FIGSIZE = (7, 6.2)
#: robots named on a figure of a still group at most: more names overlap into a blot, and take
#: seconds to draw (1000 robots: 2.7 s of the 6.5 s of writing the figure, hunt J)
LABELS_MAX = 200
_AXES_RECT = (0.11, 0.08, 0.735, 0.87)
_COLORBAR_RECT = (0.865, 0.08, 0.03, 0.87)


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
    fig = _figure((6, 3.6), layout="constrained")
    ax = fig.add_subplot()
    membership_axes(ax, curves, xlabel=xlabel, title=title)
    if truth is not None:
        ax.axvline(truth, color="k", ls=":", lw=1, label="true value")
        ax.legend(loc="upper right")
    return fig


def save_figure(fig, path_stem):
    """Save as ``path_stem.png`` and ``path_stem.svg``; returns the two paths."""
    paths = [f"{path_stem}.png", f"{path_stem}.svg"]
    for p in paths:
        fig.savefig(p, dpi=DPI)
    if fig.canvas.manager is not None:  # a pyplot figure: let pyplot forget it
        import matplotlib.pyplot as plt

        plt.close(fig)
    return paths


def _boxes(bx, by, color, outlined):
    """One collection of axis-aligned boxes ``bx × by`` (IntervalArrays of shape ``(m,)``).

    ``outlined``: position boxes, with a thin black edge. Otherwise paving boxes, filled
    without edge, but a box of zero width or height (a degenerate region, e.g. a robot on
    an axis) is drawn as a thick line of its colour.
    """
    from matplotlib.collections import PolyCollection

    x0, x1, y0, y1 = bx.lo, bx.hi, by.lo, by.hi
    verts = np.stack([np.stack([x0, y0], axis=-1), np.stack([x1, y0], axis=-1),
                      np.stack([x1, y1], axis=-1), np.stack([x0, y1], axis=-1)], axis=1)
    if outlined:
        return PolyCollection(verts, facecolors=[color], edgecolors="k", linewidths=0.3, alpha=0.85)
    thin = (x1 - x0 == 0) | (y1 - y0 == 0)
    edges = np.zeros((len(x0), 4))
    edges[thin] = color
    return PolyCollection(verts, facecolors=[color], edgecolors=edges, linewidths=np.where(thin, 2.5, 0.0), alpha=0.9)


def _legend_corner(xlim, ylim, x0, x1, y0, y1, entries):
    """The corner of the axes whose legend-sized area meets the fewest of the boxes
    ``[x0, x1] × [y0, y1]`` (data coordinates; points are boxes of zero size)."""
    fx0, fx1 = ((np.asarray(v, float) - xlim[0]) / (xlim[1] - xlim[0]) for v in (x0, x1))
    fy0, fy1 = ((np.asarray(v, float) - ylim[0]) / (ylim[1] - ylim[0]) for v in (y0, y1))
    w, h = 0.35, 0.04 + 0.05 * entries
    corners = {"upper right": (1 - w, 1 - h), "upper left": (0.0, 1 - h), "lower left": (0.0, 0.0), "lower right": (1 - w, 0.0)}
    counts = {loc: np.count_nonzero((fx1 >= cx) & (fx0 <= cx + w) & (fy1 >= cy) & (fy0 <= cy + h))
              for loc, (cx, cy) in corners.items()}
    return min(counts, key=counts.get)  # the first of the emptiest, in matplotlib's order of "best"


def localization_figure(result, levels=None, paving_depth: int = 0, title=None, heading_radius=None):
    """The group localized: each robot's nested regions shaded by r (the paper's Figs. 12-21).

    The regions nest; their pavings, each level bisected from its own box, do up to the depth's
    resolution (a cell of a higher level may reach past the lower level's cells, over positions
    that neither rules out at that depth). A robot whose region is unbounded at a drawn level (a
    box with an infinite bound, e.g. azimuths alone) has no shape to draw: a note under the title
    names it.

    Parameters
    ----------
    result : Result
        From :func:`fuzzloc.localize` (with poses).
    levels : list of int, optional
        Level indices to draw (default: every consistent level).
    paving_depth : int
        0 draws the position boxes; more draws the guaranteed pavings (finer shapes), one
        pass of the pair relations per test (:data:`_PAVING_PASSES`).
    title : str, optional
    heading_radius : float, optional
        Radius of the heading arcs (default: 4 % of the plot's extent).
    """
    frame = localization_frame(result, levels, title=title, heading_radius=heading_radius)
    return add_regions(frame, region_boxes(result, levels, paving_depth))


@dataclass
class Frame:
    """A localization figure without its regions (:func:`localization_frame`): what
    :func:`add_regions` completes."""

    fig: object
    ax: object
    result: object
    levels: list
    truth: object
    outlined: bool = True
    cmap: object = None
    norm: object = None


def localization_frame(result, levels=None, title=None, heading_radius=None) -> Frame:
    """Everything of :func:`localization_figure` that the result alone decides: the axes and
    their limits, the reference and the true positions, the headings, the robots' names (in a
    group of at most :data:`LABELS_MAX` robots), the labels, the colour bar and the title (the regions and the legend come with
    :func:`add_regions`; ``fuzzloc.figure_process`` builds this while the pavings are computed)."""
    import matplotlib
    from matplotlib import cm, colors

    if not result.poses:
        raise ValueError("localization_figure: the result has no poses (make it with fuzzloc.localize)")
    if levels is None:
        levels = np.flatnonzero(result.ok_levels).tolist()
    levels = check_indices(levels, len(result.levels), "level index")
    norm = colors.Normalize(vmin=0.0, vmax=1.0)
    cmap = matplotlib.colormaps["viridis"]
    # A fixed layout: matplotlib's constrained layout measures every tick label and text
    # again at each draw (half the drawing time of this figure).
    fig = _figure(_FIGSIZE)
    ax, cax = fig.add_axes(_AXES_RECT), fig.add_axes(_COLORBAR_RECT)
    X, Y = result.poses["x"].cuts, result.poses["y"].cuts
    truth = result.truth_in_frame()
    ax.plot([0.0], [0.0], "o", color="black", ms=5, label=f"reference R{result.reference + 1}", zorder=6)
    if truth is not None:
        ax.plot(truth["x"], truth["y"], "x", color="red", ms=7, mew=1.8, label="true position", zorder=5)
    lo_x, hi_x, lo_y, hi_y = _extent(X, Y, levels, truth)
    span = max(hi_x - lo_x, hi_y - lo_y, 1e-9)
    if "heading" in result.poses:
        _heading_wedges(ax, result, levels, heading_radius or 0.04 * span)
    l0 = levels[0] if levels else 0
    labelled = np.flatnonzero(np.isfinite(X.hi[l0]) & np.isfinite(Y.hi[l0])) if X.shape[1] <= LABELS_MAX else ()
    for i in labelled:
        ax.annotate(f"R{i + 1}", (X.hi[l0, i], Y.hi[l0, i]), fontsize=8, xytext=(2, 2), textcoords="offset points")
    pad = 0.06 * span
    ax.set_xlim(lo_x - pad, hi_x + pad)
    ax.set_ylim(lo_y - pad, hi_y + pad)
    ax.set_aspect("equal")
    _frame_labels(ax, result, X.shape[1])
    ax.grid(True, alpha=0.3)
    ax.apply_aspect()  # the axes' box as drawn (equal aspect): the colour bar beside it, as tall
    pos = ax.get_position()
    cax.set_position((pos.x1 + _COLORBAR_RECT[0] - _AXES_RECT[0] - _AXES_RECT[2], pos.y0, _COLORBAR_RECT[2], pos.height))
    fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax, label="level r")
    note = _unbounded_note(X, Y, levels)
    if note:  # said, not left to be guessed from a true position drawn without its region
        ax.text(0.5, 1.01, note, transform=ax.transAxes, ha="center", va="bottom", fontsize=7, color="dimgray")
    ax.set_title(title or f"Localization ({', '.join(result.constraints)})", fontsize=11, pad=14 if note else 6)
    return Frame(fig, ax, result, levels, truth, cmap=cmap, norm=norm)


#: the robots a figure names at most in its note of unbounded regions
_UNBOUNDED_NAMED = 8


def _unbounded_note(X, Y, levels):
    """The figure's note of the robots whose region is unbounded at a drawn level (a box with an
    infinite bound: no shape to draw), or ``""``."""
    lv = list(levels)
    if not lv:
        return ""
    box = X.lo[lv], X.hi[lv], Y.lo[lv], Y.hi[lv]
    unbounded = ~np.logical_and.reduce([np.isfinite(b) for b in box]) & ~np.isnan(box[0])
    robots = np.flatnonzero(unbounded.any(axis=0))
    if not len(robots):
        return ""
    names = ", ".join(f"R{i + 1}" for i in robots[:_UNBOUNDED_NAMED])
    more = f" and {len(robots) - _UNBOUNDED_NAMED} more" if len(robots) > _UNBOUNDED_NAMED else ""
    return f"unbounded region{'s' if len(robots) > 1 else ''}, not drawn: {names}{more}"


def lay_out(frame: Frame, dpi):
    """Lay out the frame's tick labels, labels and title at ``dpi`` (what drawing it computes
    first): matplotlib keeps the ticks and caches the texts' extents, which the drawing of the
    finished figure at that resolution then reuses. ``fuzzloc.figure_process`` does this
    while the pavings are computed (0.15 s there, 0.07 s less for drawing after)."""
    fig, saved = frame.fig, frame.fig.dpi
    fig.set_dpi(dpi)
    try:
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            ax.get_tightbbox(renderer)
    finally:
        fig.set_dpi(saved)


def add_regions(frame: Frame, boxes):
    """Complete ``frame`` with the regions ``boxes`` (:func:`region_boxes`) and the legend;
    returns the figure."""
    result, ax = frame.result, frame.ax
    bl, bx, by, outlined = boxes
    drawn = np.isfinite(bx.lo) & np.isfinite(bx.hi) & np.isfinite(by.lo) & np.isfinite(by.hi)
    for l in sorted(frame.levels, key=lambda l: result.levels[l]):  # higher levels drawn on top
        sel = drawn & (bl == l)
        if sel.any():
            ax.add_collection(_boxes(bx[sel], by[sel], frame.cmap(frame.norm(result.levels[l])), outlined=outlined))
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        # Matplotlib's loc="best" tests every path of every collection (seconds for a
        # paving): the corner that meets the fewest boxes and true positions instead.
        x0, x1, y0, y1 = bx.lo[drawn], bx.hi[drawn], by.lo[drawn], by.hi[drawn]
        if frame.truth is not None:
            tx, ty = np.asarray(frame.truth["x"], float), np.asarray(frame.truth["y"], float)
            x0, x1, y0, y1 = np.r_[x0, tx], np.r_[x1, tx], np.r_[y0, ty], np.r_[y1, ty]
        ax.legend(loc=_legend_corner(ax.get_xlim(), ax.get_ylim(), x0, x1, y0, y1, len(handles)), fontsize=8)
    return frame.fig


#: passes of the pair relations per paving test in the figure: one pass (each candidate box
#: against its robot's pairs) draws 3 % more area than two at depth 6 on the paper's example 4
#: (2545 boxes against 2495) in a third of the time (0.27 s against 0.93 s of CPU); the
#: regions stay guaranteed either way, and ``pavings`` itself keeps two by default
_PAVING_PASSES = 1


def region_boxes(result, levels=None, paving_depth: int = 0):
    """``(level, bx, by, outlined)``: the boxes of the regions of :func:`localization_figure`
    (no matplotlib here): the position boxes (``outlined``), or with ``paving_depth`` the
    pavings of every region of every level in one batch (the unbounded ones are left as boxes)."""
    X, Y = result.poses["x"].cuts, result.poses["y"].cuts
    if levels is None:
        levels = np.flatnonzero(result.ok_levels).tolist()
    order = sorted(levels, key=lambda l: result.levels[l])
    if paving_depth > 0 and order:
        pv = pavings(result, levels=order, depth=paving_depth, passes=_PAVING_PASSES)
        return pv.level, pv.x, pv.y, False
    ll, rr = np.meshgrid(np.asarray(order, dtype=int), np.arange(X.shape[1]), indexing="ij")
    return ll.ravel(), X[ll.ravel(), rr.ravel()], Y[ll.ravel(), rr.ravel()], True


def _extent(X, Y, levels, truth):
    """The data extent ``(lo_x, hi_x, lo_y, hi_y)``: the bounded boxes of ``levels`` and the true positions."""
    finite = np.isfinite(X.lo[levels]) & np.isfinite(X.hi[levels]) & np.isfinite(Y.lo[levels]) & np.isfinite(Y.hi[levels])
    if finite.any():
        lo_x, hi_x = np.nanmin(np.where(finite, X.lo[levels], np.nan)), np.nanmax(np.where(finite, X.hi[levels], np.nan))
        lo_y, hi_y = np.nanmin(np.where(finite, Y.lo[levels], np.nan)), np.nanmax(np.where(finite, Y.hi[levels], np.nan))
    else:
        lo_x, hi_x, lo_y, hi_y = -1.0, 1.0, -1.0, 1.0
    if truth is not None:
        lo_x, hi_x = min(lo_x, truth["x"].min()), max(hi_x, truth["x"].max())
        lo_y, hi_y = min(lo_y, truth["y"].min()), max(hi_y, truth["y"].max())
    # Limits, their span and pad stay doubles (matplotlib refuses infinite ones): beyond
    # ±DRAWN_MAX a box is drawn cut at the axes' edge.
    return tuple(float(np.clip(v, -DRAWN_MAX, DRAWN_MAX)) for v in (lo_x, hi_x, lo_y, hi_y))


#: the largest coordinate an axis limit reaches
DRAWN_MAX = 1e100


#: the heading wedges above the regions (collections, zorder 1; added after the wedges) and
#: below the grid (1.5)
_WEDGE_ZORDER = 1.2


def _heading_wedges(ax, result, levels, radius):
    """Each robot's heading arc at the lowest drawn level, as a wedge at its box's centre."""
    from matplotlib.patches import Wedge

    X, Y, H = (result.poses[k].cuts for k in POSE_KEYS)
    l0 = min(levels, key=lambda l: result.levels[l]) if levels else 0
    with np.errstate(invalid="ignore"):  # an unbounded box has no centre (nan: no wedge)
        cx, cy = 0.5 * (X.lo[l0] + X.hi[l0]), 0.5 * (Y.lo[l0] + Y.hi[l0])
    t1, t2 = np.degrees(H.lo[l0]), np.degrees(H.hi[l0])
    shown = np.isfinite(cx) & np.isfinite(cy) & ~np.isnan(H.lo[l0]) & (t2 - t1 < 360)
    for k, i in enumerate(np.flatnonzero(shown)):
        ax.add_patch(Wedge((cx[i], cy[i]), radius, t1[i], t2[i], facecolor="orange", edgecolor="darkorange", alpha=0.8,
                           label="heading (lowest level)" if k == 0 else None, zorder=_WEDGE_ZORDER))


def _frame_labels(ax, result, n):
    """The axes' labels: the frame's x axis, relative to the reference robot."""
    if result.frame == "world":
        frame = "east"
    elif result.frame == "distances":
        towards = gauge_robots(n, result.reference)[0]
        frame = "any direction" if towards is None else f"towards R{towards + 1}"  # one robot: no axis to fix
    else:
        frame = f"along R{result.reference + 1}'s heading"
    ax.set_xlabel(f"x ({frame}), relative to R{result.reference + 1}")
    ax.set_ylabel("y (north)" if result.frame == "world" else "y")
