"""The motion relation of eq. 1 over one step keeps every true trajectory, both ways.

True trajectories: inputs that vary inside their cuts during the step (piecewise constant on
random sub-pieces), integrated exactly (circular arcs), from a pose inside the box of ``a``.
The compiled contractor must keep the true end pose (prediction) and, from a box around the
true end pose, the true start pose (smoothing). Exact ends are recomputed with mpmath at 60
digits, so the float integration cannot hide a miss.
"""

from __future__ import annotations

import mpmath
import numpy as np
import pytest

from fuzzloc import intervals as I
from fuzzloc.engine import motion_kernels as M
from fuzzloc.engine.tracking import durations
from fuzzloc.motion import predict
from fuzzloc.jit_internal import python_entries

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
M = python_entries(M)

mpmath.mp.dps = 60
ARGS = np.arange(9, dtype=np.int32)  # xa ya θa xb yb θb v ω h


def _exact_end(x, y, th, pieces):
    """End pose after constant-input ``pieces`` (v, ω, duration), in mpmath."""
    x, y, th = mpmath.mpf(x), mpmath.mpf(y), mpmath.mpf(th)
    for v, w, d in pieces:
        v, w, d = mpmath.mpf(v), mpmath.mpf(w), mpmath.mpf(d)
        if w == 0:
            x, y = x + v * d * mpmath.cos(th), y + v * d * mpmath.sin(th)
        else:
            x += v / w * (mpmath.sin(th + w * d) - mpmath.sin(th))
            y -= v / w * (mpmath.cos(th + w * d) - mpmath.cos(th))
        th += w * d
    return x, y, th


def _case(rng):
    """A step: input cuts, a true trajectory inside them, and its exact end."""
    h = float(rng.choice([0.01, 0.1, 0.5, 2.0])) * rng.uniform(0.5, 1.5)
    vc, wc = rng.uniform(-1.0, 2.0), rng.uniform(-2.0, 2.0)
    dv, dw = rng.uniform(0, 0.3), rng.uniform(0, 0.5)
    V, W = (vc - dv, vc + dv), (wc - dw, wc + dw)
    if rng.random() < 0.2:
        W = (0.0, 0.0)  # a straight line, exactly
    cuts = np.sort(rng.uniform(0, h, rng.integers(0, 4)))
    durs = np.diff(np.concatenate([[0.0], cuts, [h]]))
    pieces = [(rng.uniform(*V), rng.uniform(*W), d) for d in durs]
    start = (rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(-7, 7))
    return h, V, W, start, pieces


def _bounds(h, V, W, a_box, b_box):
    hl, hh = durations(np.array([0.0]), np.array([h]))
    lo = np.array([a_box[0][0], a_box[1][0], a_box[2][0], b_box[0][0], b_box[1][0], b_box[2][0], V[0], W[0], hl[0]])
    hi = np.array([a_box[0][1], a_box[1][1], a_box[2][1], b_box[0][1], b_box[1][1], b_box[2][1], V[1], W[1], hh[0]])
    return lo, hi


def _inside(lo, hi, idx, values):
    return all(mpmath.mpf(lo[i]) <= v <= mpmath.mpf(hi[i]) for i, v in zip(idx, values))


@pytest.mark.parametrize("seed", range(6))
def test_prediction_and_smoothing_keep_the_true_poses(seed):
    rng = np.random.default_rng(seed)
    free = (-np.inf, np.inf)
    for _ in range(150):
        h, V, W, start, pieces = _case(rng)
        end = _exact_end(*start, pieces)
        end_f = [float(e) for e in end]
        r = rng.uniform(0, 0.3, 3)
        a_box = [(s - ri, s + ri) for s, ri in zip(start, r)]
        # forward: b unknown
        lo, hi = _bounds(h, V, W, a_box, [free, free, free])
        assert M.motion_step(lo, hi, ARGS)
        assert _inside(lo, hi, (3, 4, 5), end), (h, V, W, start, pieces, lo, hi)
        assert _inside(lo, hi, (0, 1, 2), start)
        # backward: a unknown, b a box around the exact end
        rb = rng.uniform(0, 0.3, 3)
        b_box = [(e - ri, e + ri) for e, ri in zip(end_f, rb)]
        b_box = [(np.nextafter(l, -np.inf), np.nextafter(u, np.inf)) for l, u in b_box]  # holds the exact end
        lo, hi = _bounds(h, V, W, [free, free, free], b_box)
        assert M.motion_step(lo, hi, ARGS)
        assert _inside(lo, hi, (0, 1, 2), [mpmath.mpf(s) for s in start]), (h, V, W, start, pieces, lo, hi)


def test_the_step_contracts_what_it_can():
    """Both ways narrow: a known start bounds the end; a narrow end narrows a wide start."""
    lo, hi = _bounds(1.0, (1.0, 1.0), (0.0, 0.0), [(0, 0), (0, 0), (0, 0)], [(-9, 9)] * 3)
    assert M.motion_step(lo, hi, ARGS)
    assert lo[3] <= 1.0 <= hi[3] and hi[3] - lo[3] < 1e-12  # one metre straight along x
    assert abs(lo[4]) < 1e-12 and abs(hi[4]) < 1e-12 and lo[5] == 0.0 == hi[5]
    lo, hi = _bounds(1.0, (0.9, 1.1), (-0.1, 0.1), [(-5, 5), (-5, 5), (-0.2, 0.2)], [(1, 1), (0, 0), (0, 0)])
    assert M.motion_step(lo, hi, ARGS)
    # x_a in 1 - [0.9, 1.1] cos([-0.2, 0.2]) = [-0.1, 0.12], θ_a in [-0.1, 0.1]
    assert -0.11 < lo[0] and hi[0] < 0.13 and hi[2] - lo[2] < 0.2 + 1e-9 and abs(hi[1]) < 0.23


def test_an_impossible_step_is_empty():
    """Ten metres in one second at at most 1 m/s: no trajectory, the level has no solution."""
    lo, hi = _bounds(1.0, (0.0, 1.0), (0.0, 0.0), [(0, 0), (0, 0), (0, 0)], [(10, 10), (0, 0), (0, 0)])
    assert not M.motion_step(lo, hi, ARGS)


def test_unknown_inputs_leave_the_end_free():
    lo, hi = _bounds(0.5, (-np.inf, np.inf), (-np.inf, np.inf), [(0, 0), (0, 0), (0, 0)], [(-np.inf, np.inf)] * 3)
    assert M.motion_step(lo, hi, ARGS)
    assert np.all(np.isinf(lo[3:6])) and np.all(np.isinf(hi[3:6]))


def test_numpy_prediction_matches_the_kernel():
    rng = np.random.default_rng(11)
    for _ in range(200):
        h, V, W, start, pieces = _case(rng)
        a_box = [(s - 0.1, s + 0.1) for s in start]
        lo, hi = _bounds(h, V, W, a_box, [(-np.inf, np.inf)] * 3)
        M.motion_step(lo, hi, ARGS)
        hb = I.interval(lo[8], hi[8])
        px, py, pt = predict(*(I.interval(*b) for b in a_box), I.interval(*V), I.interval(*W), hb)
        end = _exact_end(*start, pieces)
        for p, k, e in zip((px, py, pt), (3, 4, 5), end):
            assert p.lo <= e <= p.hi
            scale = 1e-12 * (1 + abs(float(e)))
            assert abs(float(p.lo) - lo[k]) <= scale + 1e-9 * (hi[k] - lo[k]) and abs(float(p.hi) - hi[k]) <= scale + 1e-9 * (hi[k] - lo[k])


def _inside_mod(lo, hi, k, value):
    """Whether some ``value + 2mπ`` lies in ``[lo[k], hi[k]]``."""
    lo_k, hi_k = mpmath.mpf(lo[k]), mpmath.mpf(hi[k])
    if not (np.isfinite(lo[k]) and np.isfinite(hi[k])):
        return True if lo[k] == -np.inf and hi[k] == np.inf else None  # (a half-bounded heading: not drawn)
    m = mpmath.floor((lo_k - value) / (2 * mpmath.pi)) + 1
    return value + 2 * mpmath.pi * m <= hi_k


def _heading_box(rng, value):
    """A heading domain holding a representative of ``value``: on another branch, wide, or free."""
    kind = rng.integers(4)
    if kind == 0:
        return (-np.inf, np.inf)
    shifted = float(value) + 2 * np.pi * int(rng.choice([0, 1, -3, 50]))
    r = float(rng.choice([0.05, 0.5, 4.0, 12.0])) * (0.5 + rng.random())  # 4 and 12: a turn or wider
    f = rng.random()
    return (np.nextafter(shifted - f * r, -np.inf) - 1e-9, np.nextafter(shifted + (1 - f) * r, np.inf) + 1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_the_modular_step_keeps_the_true_poses_modulo_a_turn(seed):
    """motion_step_mod (headings modulo 2π): from headings on any branch, wider than a turn or free,
    prediction keeps the exact end pose and smoothing the exact start pose, headings modulo 2π."""
    rng = np.random.default_rng(100 + seed)
    free = (-np.inf, np.inf)
    narrowed = 0
    for _ in range(150):
        h, V, W, start, pieces = _case(rng)
        end = _exact_end(*start, pieces)
        r = rng.uniform(0, 0.3, 2)
        a_box = [(s - ri, s + ri) for s, ri in zip(start[:2], r)] + [_heading_box(rng, start[2])]
        b_box = [free, free, _heading_box(rng, end[2])]
        lo, hi = _bounds(h, V, W, a_box, b_box)
        assert M.motion_step_mod(lo, hi, ARGS)
        assert _inside(lo, hi, (3, 4), end[:2]) and _inside(lo, hi, (0, 1), start[:2]), (h, V, W, start, lo, hi)
        assert _inside_mod(lo, hi, 2, mpmath.mpf(start[2])) is not False and _inside_mod(lo, hi, 5, end[2]) is not False
        narrowed += bool(b_box[2][1] - b_box[2][0] >= 2 * np.pi and hi[5] - lo[5] < 2 * np.pi)
        rb = rng.uniform(0, 0.3, 2)
        b_box = [(float(e) - ri, float(e) + ri) for e, ri in zip(end[:2], rb)] + [_heading_box(rng, end[2])]
        b_box = [(np.nextafter(l, -np.inf), np.nextafter(u, np.inf)) for l, u in b_box]
        lo, hi = _bounds(h, V, W, [free, free, _heading_box(rng, start[2])], b_box)
        assert M.motion_step_mod(lo, hi, ARGS)
        assert _inside(lo, hi, (0, 1), [mpmath.mpf(s) for s in start[:2]])
        assert _inside_mod(lo, hi, 2, mpmath.mpf(start[2])) is not False and _inside_mod(lo, hi, 5, end[2]) is not False
    assert narrowed > 10  # a heading a turn wide is narrowed to one branch, not only kept


def test_the_modular_step_is_the_lifted_one_on_one_branch():
    """Headings on one branch and narrower than half a turn: both kernels contract alike."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        h, V, W, start, pieces = _case(rng)
        end = [float(e) for e in _exact_end(*start, pieces)]
        a_box = [(s - 0.2, s + 0.2) for s in start]
        b_box = [(e - 0.5, e + 0.3) for e in end[:2]] + [(end[2] - 0.3, end[2] + 0.4)]
        lifted = _bounds(h, V, W, a_box, b_box)
        modular = _bounds(h, V, W, a_box, b_box)
        assert M.motion_step(*lifted, ARGS) and M.motion_step_mod(*modular, ARGS)
        np.testing.assert_allclose(modular[0], lifted[0], rtol=0, atol=1e-12)
        np.testing.assert_allclose(modular[1], lifted[1], rtol=0, atol=1e-12)
