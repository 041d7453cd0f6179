"""Spans in the tracker: a robot's nodes at a span's ends linked by the span's turn, sweep and advance.

A span (:mod:`fuzzloc.io.motion_spans`) bounds, over ``[t0, t1]``, the heading change ``T``, the
heading changes from ``t0`` to any instant and from any instant to ``t1`` (``hull(0, W)``) and the
advance ``D`` along the headings on the way. With ``a``, ``b`` the robot's nodes at ``t0`` and ``t1``
(``docs/tracking.md``, "Spans"):

1. ``θ_b − θ_a ∈ T``;
2. every heading on the way lies in ``Φ = (θ_a + [0, 1] W) ∩ (θ_b − [0, 1] W)``;
3. ``x_b − x_a ∈ D cos Φ``, ``y_b − y_a ∈ D sin Φ`` (for a speed ``v ≥ 0``, ``p_b − p_a = ∫ v u(θ) ds``
   has each coordinate between ``∫ v`` times the least and the greatest of ``cos`` (``sin``) over
   ``Φ``: so ``∫ v ∈ D`` implies it).

These are the motion relation of one step (:func:`fuzzloc.engine.motion_kernels.motion_step`) with a
duration of exactly 1, turn rate ``W`` and speed ``D`` (2 and 3), and the same with turn rate ``T``
and an unknown speed (1: the positions it reads are one unbounded variable, so it only links the
headings). So spans reuse the compiled motion kernel, modulo 2π where the other motion relations
are, and are contracted, woken, windowed and restarted like them (each belongs to the step of its
end node).
"""

from __future__ import annotations

import numpy as np

from .engine import kernels as K

__all__ = ["span_events", "span_sizes", "span_bounds", "span_blocks"]


def span_events(motion):
    """The node events of the spans: ``(robots, times)``, every span's start then every span's end."""
    s = motion.spans
    return np.concatenate([s.robot, s.robot]), np.concatenate([s.t0, s.t1])


def span_sizes(motion) -> dict:
    """The layout's span variables: each kind's numbers, and two constants (1, and an unbounded one)."""
    s = motion.spans
    sizes = {f"span_{k}": len(s.numbers[k]) if k in s.numbers else 0 for k in ("turn", "sweep", "advance")}
    sizes["span_const"] = 2 if len(s) else 0
    return sizes


def span_bounds(lay, lo, hi, motion, lv):
    """The span variables' domains: their cuts at every level, the constants ``[1, 1]`` and ``R``."""
    if not len(motion.spans):
        return
    for kind in ("turn", "sweep", "advance"):
        _, c = motion.span_cuts(kind, lv)
        lay.put(lo, hi, f"span_{kind}", c.lo, c.hi)
    lay.put(lo, hi, "span_const", np.array([1.0, -np.inf]), np.array([1.0, np.inf]))


def span_blocks(lay, motion, node_a, node_b, node_step, kind):
    """The motion instances of the spans (``kind``: ``MOTION`` or ``MOTION_MOD``), their steps (of
    their end nodes) and their reaches (the steps of their start nodes): ``(blocks, steps,
    reaches)``; ``node_a``, ``node_b`` the nodes of each span's ends."""
    s = motion.spans
    if not len(s):
        return [], [], []
    one, free = lay.var("span_const", 0), lay.var("span_const", 1)
    blocks, steps, reaches = [], [], []
    rows = _rows(s, "turn")
    if len(rows):  # 1: the headings only (positions: the unbounded constant)
        a, b = node_a[rows], node_b[rows]
        f = np.full(len(rows), free, np.int32)
        cols = [f, f, lay.var("heading", a), f, f, lay.var("heading", b), f, lay.var("span_turn", np.arange(len(rows))),
                np.full(len(rows), one, np.int32)]
        blocks.append((kind, np.stack(cols, axis=1)))
        steps.append(node_step[b])
        reaches.append(node_step[a])
    rows = _rows(s, "advance")
    if len(rows):  # 2 and 3: the sweep of the row, its advance
        sweep_rows = _rows(s, "sweep")
        a, b = node_a[rows], node_b[rows]
        cols = [lay.var("x", a), lay.var("y", a), lay.var("heading", a), lay.var("x", b), lay.var("y", b),
                lay.var("heading", b), lay.var("span_advance", np.arange(len(rows))),
                lay.var("span_sweep", np.searchsorted(sweep_rows, rows)), np.full(len(rows), one, np.int32)]
        blocks.append((kind, np.stack(cols, axis=1)))
        steps.append(node_step[b])
        reaches.append(node_step[a])
    return blocks, steps, reaches


def _rows(spans, kind):
    """The spans that have ``kind`` (increasing)."""
    e = spans.numbers.get(kind)
    return np.zeros(0, np.int64) if e is None else e.i.astype(np.int64)
