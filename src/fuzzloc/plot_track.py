"""Figures and animations of tracked groups (from a ``TrackResult``; no tracking here).

Boxes are drawn as one ``PolyCollection`` per level, built from whole arrays of bounds:
the only Python loops run over levels, robots and frames.
"""

from __future__ import annotations

import re

import numpy as np

from .arguments import check_indices, is_real
from .plot import _figure

__all__ = ["track_figure", "track_animation"]

#: boxes per robot and level in :func:`track_figure` (every k-th step), frames in :func:`track_animation`
MAX_BOXES = 60
MAX_FRAMES = 150
_ROBOT_FRAME = re.compile(r"robot\s+(\d+)\s+at\s+t\s*=\s*(\S+)")


# ---------------------------------------------------------------- what is drawn, in which frame

def _selection(result, levels, robots):
    """Level indices (increasing r), robot indices and the lowest level drawn."""
    L, _, n = result.poses["x"].lo.shape
    status = np.asarray(result.status, bool)
    if levels is None:
        levels = [l for l in range(L) if status[l].any()] or list(range(L))
    levels = sorted(check_indices(levels, L, "level index"), key=lambda l: result.levels[l])
    if not levels:
        raise ValueError("levels: no level index to draw")
    robots = np.arange(n) if robots is None else np.asarray(check_indices(robots, n, "robot"), dtype=int)
    return levels, robots, levels[0]


def _frame_map(result):
    """A map of world ``(x, y)`` arrays into the result's frame, or None where it is unknown.

    ``"robot r at t=T"`` with a world truth (a ``MotionTruth``): robot r's true pose at T is
    the origin and x axis.
    """
    frame = str(result.frame).strip()
    if frame == "world":
        return lambda x, y: (x, y)
    m = _ROBOT_FRAME.fullmatch(frame)
    if m is None or not hasattr(result.truth, "at"):
        return None
    p = result.truth.at(np.array([float(m[2])]))
    r = int(m[1])
    xr, yr, th = p["x"][0, r], p["y"][0, r], p["heading"][0, r]
    if not np.isfinite([xr, yr, th]).all():
        return None
    c, s = np.cos(th), np.sin(th)
    return lambda x, y: (c * (x - xr) + s * (y - yr), -s * (x - xr) + c * (y - yr))


def _truth_track(result, fmap):
    """The true trajectories in the result's frame: ``(tt, x, y, at_step)``, ``x, y`` of shape
    ``(T, n)`` at the times ``tt``, ``at_step`` the row of each step time; None without truth.

    A ``TrackTruth`` (no ``at``) holds the truth at the step times, already in the result's
    frame. A ``MotionTruth`` (world frame) is read at its own times over the steps' span and
    at every step time, and moved by ``fmap``.
    """
    tr = result.truth
    times = np.asarray(result.times, float)
    if tr is None or len(times) == 0:
        return None
    tt = np.asarray(tr.t, float)
    if not hasattr(tr, "at"):
        at = np.clip(np.searchsorted(tt, times), 0, len(tt) - 1)
        x, y = np.asarray(tr.x, float), np.asarray(tr.y, float)
        miss = tt[at] != times  # a step time without its truth sample: nothing drawn there
        if miss.any():
            return None
        return tt, x, y, at
    if fmap is None:
        return None
    tt = np.union1d(tt[(tt >= times[0]) & (tt <= times[-1])], times)
    p = tr.at(tt)
    x, y = fmap(np.asarray(p["x"], float), np.asarray(p["y"], float))
    return tt, x, y, np.searchsorted(tt, times)


def _landmarks(result, fmap):
    lm = getattr(result, "landmarks", None)
    if lm is None or fmap is None or len(lm) == 0:
        return None
    lm = np.asarray(lm, float).reshape(-1, 2)
    return np.stack(fmap(lm[:, 0], lm[:, 1]), axis=-1)


def _bounds(result, levels, steps, robots):
    """``x0, x1, y0, y1`` of shape ``(len(levels), len(steps), len(robots))``."""
    ix = np.ix_(np.asarray(levels), np.asarray(steps), robots)
    X, Y = result.poses["x"], result.poses["y"]
    return X.lo[ix], X.hi[ix], Y.lo[ix], Y.hi[ix]


def _drawable(x0, x1, y0, y1):
    """Boxes with four finite bounds (an empty box has nan bounds, an unbounded one ±inf)."""
    return np.isfinite(x0) & np.isfinite(x1) & np.isfinite(y0) & np.isfinite(y1)


def _unbounded(x0, x1, y0, y1):
    """Non-empty boxes with an infinite bound (they cannot be drawn)."""
    with np.errstate(invalid="ignore"):
        empty = np.isnan(x0) | np.isnan(x1) | np.isnan(y0) | np.isnan(y1)
    return ~empty & ~_drawable(x0, x1, y0, y1)


def _verts(x0, x1, y0, y1):
    """``(m, 4, 2)`` rectangle corners from 1-D bound arrays."""
    return np.stack([np.stack([x0, y0], -1), np.stack([x1, y0], -1),
                     np.stack([x1, y1], -1), np.stack([x0, y1], -1)], axis=1)


def _colors(n_robots, n_levels):
    """Per robot its colour (tab10), and per level the face colours: lighter for lower levels."""
    import matplotlib

    base = np.asarray(matplotlib.colormaps["tab10"](np.arange(n_robots) % 10))
    w = 0.3 + 0.7 * (np.arange(n_levels) + 1) / max(n_levels, 1)
    faces = base[None] * w[:, None, None] + (1 - w[:, None, None])
    faces[..., 3] = 1.0
    return base, faces


def _axis_limits(lo, hi, pts):
    """Limits along one axis holding the finite data.

    ``pts`` must show (truth and landmarks, or box centres without them). The finite box
    bounds ``lo``, ``hi`` are shown up to one span of the points beyond them, so that one huge
    but finite box does not shrink the others to dots; infinite bounds are ignored.
    """
    pts = pts[np.isfinite(pts)]
    lo, hi = lo[np.isfinite(lo)], hi[np.isfinite(hi)]
    if pts.size == 0:
        return (-1.0, 1.0)
    a, b = pts.min(), pts.max()
    span = max(b - a, 1e-6 * max(1.0, abs(a), abs(b)))
    a = max(min(a, lo.min(initial=a)), a - span)
    b = min(max(b, hi.max(initial=b)), b + span)
    pad = 0.04 * (b - a)
    return (a - pad, b + pad)


def _limits(x0, x1, y0, y1, truth, landmarks):
    """``(xlim, ylim)`` from the drawable boxes, the truth and the landmarks."""
    ok = _drawable(x0, x1, y0, y1)
    x0, x1, y0, y1 = x0[ok], x1[ok], y0[ok], y1[ok]
    px, py = [], []
    if truth is not None:
        px.append(truth[1].ravel())
        py.append(truth[2].ravel())
    if landmarks is not None:
        px.append(landmarks[:, 0])
        py.append(landmarks[:, 1])
    if not px:
        px, py = [0.5 * (x0 + x1)], [0.5 * (y0 + y1)]
    return _axis_limits(x0, x1, np.concatenate(px)), _axis_limits(y0, y1, np.concatenate(py))


def _axis_labels(ax, result):
    """Axis names of the frame; robot r is named R{r+1}, as in every figure."""
    frame = str(result.frame).strip()
    m = _ROBOT_FRAME.fullmatch(frame)
    if frame == "world":
        ax.set_xlabel("x (east) [m]")
        ax.set_ylabel("y (north) [m]")
    elif m is not None:
        ax.set_xlabel(f"x [m], R{int(m[1]) + 1} at the origin at t = {float(m[2]):.3f}")
        ax.set_ylabel("y [m]")
    else:
        ax.set_xlabel(f"x [m] ({frame})")
        ax.set_ylabel("y [m]")


def _xy_axes(ax, result, bounds, truth, landmarks):
    """Limits (the finite data), equal aspect, frame labels and grid of an x-y view."""
    xlim, ylim = _limits(*bounds, truth, landmarks)
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal")
    _axis_labels(ax, result)
    ax.grid(True, alpha=0.3)


def _robot_handles(robots, faces, base, names):
    """Legend patches: each robot's colour at the highest level drawn."""
    from matplotlib.patches import Patch

    return [Patch(facecolor=faces[-1, i], edgecolor=base[i], label=name) for i, name in zip(robots, names)]


def _robot_names(robots, counts):
    """Legend names; a robot with unbounded boxes says at how many of the steps."""
    return [f"R{i + 1}" + (f" (unbounded at {c} steps)" if c else "") for i, c in zip(robots, counts)]


# ---------------------------------------------------------------- the figure

def _draw_boxes(ax, bounds, faces, base, robots):
    """One PolyCollection per level (lower levels first, lighter), the boxes of every robot."""
    from matplotlib.collections import PolyCollection

    x0, x1, y0, y1 = bounds
    nr = len(robots)
    for j in range(x0.shape[0]):
        ok = _drawable(x0[j], x1[j], y0[j], y1[j])
        who = np.broadcast_to(np.arange(nr), ok.shape)[ok]
        if who.size:
            ax.add_collection(PolyCollection(
                _verts(x0[j][ok], x1[j][ok], y0[j][ok], y1[j][ok]), facecolors=faces[j, robots][who],
                edgecolors=base[robots][who], linewidths=0.3, alpha=0.55, zorder=2 + j))


def _draw_truth(ax, truth, landmarks, robots, base):
    """True trajectories (solid, robot colours) with their start, and the landmarks."""
    from matplotlib.lines import Line2D

    handles = []
    if truth is not None:
        _, tx, ty, _ = truth
        for i in robots:
            ax.plot(tx[:, i], ty[:, i], "-", color=0.6 * base[i, :3], lw=1.0, zorder=20)
        first = truth[3][0]
        ax.scatter(tx[first, robots], ty[first, robots], marker="o", s=18, c=0.6 * base[robots, :3], zorder=21)
        handles.append(Line2D([], [], color="0.3", lw=1.0, marker="o", ms=4, label="truth (o: first step)"))
    if landmarks is not None:
        ax.scatter(landmarks[:, 0], landmarks[:, 1], marker="^", s=30, c="k", zorder=22)
        handles.append(Line2D([], [], color="k", ls="", marker="^", label="landmarks"))
    return handles


def _truth_outside(result, l0, robots, truth):
    """``(S, len(robots))`` bool: the truth is known at the step and lies outside its box at
    level ``l0``; None without truth."""
    if truth is None:
        return None
    inside = result.truth_inside()
    if inside is None:
        return None
    _, tx, ty, at = truth
    known = np.isfinite(tx[at][:, robots]) & np.isfinite(ty[at][:, robots])
    return known & ~np.asarray(inside, bool)[l0][:, robots]


def _draw_sides(ax, result, l0, robots, base, outside):
    """Box side (max of the x and y widths) over time at level ``l0``, steps where the level
    is empty shaded and its restarts dotted, red crosses where the truth lies outside a non-empty
    box (at the top of the axes where that box is unbounded). Returns ``(robot-steps outside,
    empty steps)``."""
    times = np.asarray(result.times, float)
    t = times - times[0]
    x0, x1, y0, y1 = (b[0] for b in _bounds(result, [l0], np.arange(len(times)), robots))
    side = np.fmax(x1 - x0, y1 - y0)
    side = np.where(np.isfinite(side), side, np.nan)
    for k, i in enumerate(robots):
        ax.plot(t, side[:, k], "-", color=base[i], lw=1.0, label=f"R{i + 1}")
    empty = ~np.asarray(result.status, bool)[l0]
    _draw_empty(ax, t, empty, _restarts(result, l0))
    pos = side[np.isfinite(side) & (side > 0)]
    if pos.size and pos.max() > 100 * pos.min():
        ax.set_yscale("log")
    n_out = 0
    if outside is not None and (outside & ~empty[:, None]).any():
        s, k = np.nonzero(outside & ~empty[:, None])
        on = np.isfinite(side[s, k])
        ax.scatter(t[s[on]], side[s[on], k[on]], marker="x", c="red", s=40, zorder=30, label="truth outside its box")
        ax.scatter(t[s[~on]], np.full((~on).sum(), 0.97), marker="x", c="red", s=40, zorder=30,
                   transform=ax.get_xaxis_transform())
        n_out = len(s)
    ax.set_xlabel(f"time since the first step (t = {times[0]:.3f}) [s]")
    ax.set_ylabel("box side, max(x width, y width) [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8).set_zorder(40)
    return n_out, int(empty.sum())


def _restarts(result, l0):
    """The steps level ``l0`` restarted at (``info["restarts"]``), or none."""
    r = (getattr(result, "info", None) or {}).get("restarts") or []
    return np.asarray(r[l0] if l0 < len(r) else [], dtype=int)


def _empty_spans(t, empty):
    """``(start, width)`` of each run of empty steps, step ``k`` drawn from the midpoints to its
    neighbours (half a step beyond the ends), so that one empty step shows too."""
    if not empty.any():
        return np.zeros((0, 2))
    h = np.diff(t) / 2 if len(t) > 1 else np.ones(1)
    edges = np.concatenate([[t[0] - h[0]], t[:-1] + h, [t[-1] + h[-1]]])
    e = np.r_[False, empty, False].astype(np.int8)
    first, stop = np.flatnonzero(np.diff(e) == 1), np.flatnonzero(np.diff(e) == -1)
    return np.stack([edges[first], edges[stop] - edges[first]], axis=1)


def _draw_empty(ax, t, empty, restarts):
    """Steps where the level is empty shaded grey, and a dotted line at each restart (the level
    tracked again from what is known without its past)."""
    spans = _empty_spans(t, empty)
    if len(spans):
        ax.broken_barh(spans, (0, 1), transform=ax.get_xaxis_transform(), facecolors="0.8", label="level empty",
                       zorder=0)
    restarts = restarts[restarts < len(t)]
    if restarts.size:
        ax.vlines(t[restarts], 0, 1, transform=ax.get_xaxis_transform(), colors="0.35", linestyles=":", lw=0.8,
                  label="restart", zorder=1)


def _verdict(has_truth, n_out, n_empty, n_restarts=0):
    """What the side panel's title says of the truth and the empty steps."""
    parts = [f"TRUTH OUTSIDE at {n_out} robot-steps"] if n_out else []
    if n_empty:
        parts.append(f"EMPTY at {n_empty} steps" + (f", {n_restarts} restarts" if n_restarts else ""))
    if has_truth and not parts:
        parts.append("truth inside its box at every step")
    return "; ".join(parts)


def track_figure(result, path=None, levels=None, robots=None, every=None):
    """Trajectories with their boxes per level, and the box sides over time.

    Parameters
    ----------
    result : TrackResult
        From :func:`fuzzloc.track`.
    path : str or path-like, optional
        Where to save the figure (format from the suffix); the figure is then closed.
    levels : list of int, optional
        Level indices to draw (default: every level with a consistent step).
    robots : list of int, optional
        Robot indices to draw (default: all).
    every : int, optional
        Draw the boxes of every ``every``-th step (default: the smallest giving at most
        :data:`MAX_BOXES` steps); the last step is always drawn too.

    Returns
    -------
    matplotlib.figure.Figure
        Left: x-y view, boxes lighter for lower levels, truth and landmarks. Right: box sides
        at the lowest level drawn, red crosses where the truth lies outside its box.
    """
    levels, robots, l0 = _selection(result, levels, robots)
    S = len(result.times)
    every = max(1, int(every or -(-S // MAX_BOXES)))
    steps = np.union1d(np.arange(0, S, every), [S - 1]) if S else np.arange(0)
    base, faces = _colors(result.poses["x"].lo.shape[2], len(levels))
    fmap = _frame_map(result)
    truth, landmarks = _truth_track(result, fmap), _landmarks(result, fmap)
    fig = _figure((13, 6.2), layout="constrained")
    ax, ax2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.1, 1]})
    bounds = _bounds(result, levels, steps, robots)
    _draw_boxes(ax, bounds, faces, base, robots)
    handles = _draw_truth(ax, truth, landmarks, robots, base)
    _xy_axes(ax, result, bounds, truth, landmarks)
    # steps where a robot's box is unbounded at the lowest level, over all steps
    counts = _unbounded(*(b[0] for b in _bounds(result, [l0], np.arange(S), robots))).sum(axis=0)
    handles = _robot_handles(robots, faces, base, _robot_names(robots, counts)) + handles
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.09), ncol=min(len(handles), 4), fontsize=8)
    r = ", ".join(f"{result.levels[l]:.3g}" for l in levels)
    ax.set_title(f"boxes at r = {r} (lighter: lower), every {every} steps", fontsize=10)
    n_out, n_empty = _draw_sides(ax2, result, l0, robots, base, _truth_outside(result, l0, robots, truth))
    verdict = _verdict(truth is not None, n_out, n_empty, len(_restarts(result, l0)))
    ax2.set_title(f"box sides at r = {result.levels[l0]:.3g}" + (f"; {verdict}" if verdict else ""), fontsize=10)
    unb = [f"R{i + 1}" for i, c in zip(robots, counts) if c]
    fig.suptitle(f"{result.name}: {S} steps" + (f"; unbounded at some steps: {', '.join(unb)}" if unb else ""),
                 fontsize=11)
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


# ---------------------------------------------------------------- the animation

def _anim_artists(ax, levels, robots, faces, base):
    """The artists updated per frame: one PolyCollection per level, a trail line per robot,
    the current true positions and a text of the time."""
    from matplotlib.collections import PolyCollection

    polys = [ax.add_collection(PolyCollection(np.zeros((0, 4, 2)), linewidths=0.4, alpha=0.6, zorder=2 + j))
             for j in range(len(levels))]
    trails = [ax.plot([], [], "-", color=0.6 * base[i, :3], lw=1.0, zorder=20)[0] for i in robots]
    now = ax.scatter(np.zeros(len(robots)), np.zeros(len(robots)), marker="x", s=36,
                     c=0.6 * base[robots, :3], zorder=21)
    # no bbox behind the text: it would double the text's share of a frame (about half)
    text = ax.text(0.01, 0.99, "", transform=ax.transAxes, va="top", fontsize=9, zorder=30)
    return polys, trails, now, text


def _anim_frame(k, steps, bounds, artists, faces, base, robots, truth, trail, result, levels):
    """Draw frame ``k`` (step ``steps[k]``): boxes of that step per level, truth and its trail."""
    polys, trails, now, text = artists
    x0, x1, y0, y1 = (b[:, k] for b in bounds)
    for j, pc in enumerate(polys):
        ok = _drawable(x0[j], x1[j], y0[j], y1[j])
        pc.set_verts(_verts(x0[j][ok], x1[j][ok], y0[j][ok], y1[j][ok]))
        pc.set_facecolor(faces[j, robots][ok])
        pc.set_edgecolor(base[robots][ok])
    t = float(result.times[steps[k]])
    if truth is not None:
        tt, tx, ty, at = truth
        stop = at[steps[k]] + 1
        start = 0 if trail is None else np.searchsorted(tt, t - trail)
        for line, i in zip(trails, robots):
            line.set_data(tx[start:stop, i], ty[start:stop, i])
        now.set_offsets(np.c_[tx[stop - 1, robots], ty[stop - 1, robots]])
    unb = np.nonzero(_unbounded(x0[0], x1[0], y0[0], y1[0]))[0]
    empty = [f"{result.levels[l]:.3g}" for l in levels if not result.status[l][steps[k]]]
    text.set_text(f"t = {t - float(result.times[0]):.2f} s"  # short: a frame's text costs per glyph
                  + (f"\nunbounded: {', '.join(f'R{robots[u] + 1}' for u in unb)}" if unb.size else "")
                  + (f"\nempty at r = {', '.join(empty)}" if empty else ""))
    return [*polys, *trails, now, text]


def _anim_axes(result, levels, robots, steps, dpi):
    """The figure with everything that does not move: limits, labels, legend, landmarks."""
    from matplotlib.lines import Line2D

    base, faces = _colors(result.poses["x"].lo.shape[2], len(levels))
    fmap = _frame_map(result)
    truth, landmarks = _truth_track(result, fmap), _landmarks(result, fmap)
    bounds = _bounds(result, levels, steps, robots)
    fig = _figure((7.2, 5.6), dpi=dpi, layout="constrained")  # the frames are read from its Agg canvas
    ax = fig.add_subplot()
    _xy_axes(ax, result, bounds, truth, landmarks)
    handles = _robot_handles(robots, faces, base, [f"R{i + 1}" for i in robots])
    if truth is not None:
        handles.append(Line2D([], [], color="0.3", marker="x", label="truth and trail"))
    if landmarks is not None:
        ax.scatter(landmarks[:, 0], landmarks[:, 1], marker="^", s=30, c="k", zorder=22)
        handles.append(Line2D([], [], color="k", ls="", marker="^", label="landmarks"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    r = ", ".join(f"{result.levels[l]:.3g}" for l in levels)
    # y given: no title placement from the tick labels' extents at each frame
    ax.set_title(f"{result.name}: boxes at r = {r} (lighter: lower)", fontsize=10, y=1.0)
    return fig, ax, (base, faces, truth, bounds)


def _palette_colors(faces, base):
    """``(k, 3)`` uint8: the colours of the boxes nested level on level over white (each at
    alpha 0.6), the robots' colours and their darker truth colour."""
    layers, c = [], np.ones_like(faces[0, :, :3])
    for j in range(faces.shape[0]):
        c = 0.6 * faces[j, :, :3] + 0.4 * c
        layers.append(c)
    rgb = np.concatenate(layers + [base[:, :3], 0.6 * base[:, :3]])
    return np.round(255 * rgb).astype(np.uint8)


def track_animation(result, path, levels=None, robots=None, every=None, fps=10, trail=None, dpi=80):
    """A GIF of the group over time: the boxes of the current step per level, the truth and
    the trail of past truth.

    Parameters
    ----------
    result : TrackResult
        From :func:`fuzzloc.track`.
    path : str or path-like
        The GIF written (matplotlib ``FuncAnimation`` and a ``PillowWriter``).
    levels, robots : list of int, optional
        As in :func:`track_figure`.
    every : int, optional
        One frame every ``every`` steps (default: at most :data:`MAX_FRAMES` frames).
    fps : float
        Frames per second of the GIF.
    trail : float, optional
        Seconds of past truth drawn behind each robot (default: all of it).
    dpi : float
        Resolution of the frames.

    Returns
    -------
    int
        The number of frames drawn: ``len(range(0, S, every))`` for S steps (Pillow merges
        identical consecutive frames into a longer one: a group that does not move between
        steps closer than 0.01 s).
    """
    from matplotlib.animation import FuncAnimation

    from .gif import CanvasGifWriter, freeze

    for name, v in (("fps", fps), ("dpi", dpi)):
        if not (is_real(v) and 0 < v < np.inf):
            raise ValueError(f"track_animation: {name} must be a positive number, got {v!r}")
    levels, robots, _ = _selection(result, levels, robots)
    S = len(result.times)
    if S == 0:
        raise ValueError("track_animation: the result has no steps")
    every = max(1, int(every or -(-S // MAX_FRAMES)))
    steps = np.arange(0, S, every)
    fig, ax, (base, faces, truth, bounds) = _anim_axes(result, levels, robots, steps, dpi)
    artists = _anim_artists(ax, levels, robots, faces, base)
    args = (steps, bounds, artists, faces, base, robots, truth, trail, result, levels)
    moving = _anim_frame(0, *args)
    image = freeze(fig, [a for a in [*ax.get_children(), *fig.texts] if a is not ax.patch], moving)
    ax.set_axis_off()  # the axes, ticks, legend and title are in the frozen pixels
    colors = _palette_colors(faces[:, robots], base[robots])
    source = np.concatenate([image[..., :3].reshape(-1, 3), np.repeat(colors, 400, axis=0)])
    anim = FuncAnimation(fig, _anim_frame, frames=len(steps), fargs=args, blit=False, repeat=False)
    writer = CanvasGifWriter(fps=fps, palette_source=source)
    anim.save(str(path), writer=writer, dpi=dpi)
    return len(steps)
