"""The SHAVE relation (3B shaving of a pose node by its measurements) keeps the truth and breaks the
heading/position deadlock of one-relation-at-a-time propagation; the tracker builds it right.

Random configurations: a true pose (headings on far branches too), true landmarks and robots,
exact measurements (mpmath at 350 bits) inside cuts rounded outward, domains holding the truth
(heading domains up to wider than a turn, unbounded ones too). The kernel must keep the truth in
every variable: exactly for positions and measurements, and modulo 2π for a heading wider than a
turn (every relation sees headings modulo 2π, so the kernel may move it to one branch).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from _exact import MP, rd, ru  # noqa: E402  (tests/ is on sys.path)
from fuzzloc.engine import kernels as K
from fuzzloc.engine import shaving as SH
from fuzzloc.engine.rounding import PI_HI
from fuzzloc.io.motion import motion_to_dict
from fuzzloc.io.motion_read import parse_motion
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.track import prepare, track
from fuzzloc.jit_internal import python_entries  # noqa: E402

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
K = python_entries(K)
SH = python_entries(SH)

INF = math.inf
TOLERANCE = 0.1  # the share a pose must narrow by to be shaved again


class _Case:
    """Flat bounds of one SHAVE instance: node x, y, θ, their copies, the tolerance, then per row
    the other end's x, y and the row's azimuth, bearing and distance (absent: -1)."""

    def __init__(self):
        self.lo, self.hi, self.truth = [], [], []  # truth: exact reals (mpf) per variable

    def var(self, lo, hi, truth=None):
        self.lo.append(float(lo))
        self.hi.append(float(hi))
        self.truth.append(truth)
        return len(self.lo) - 1

    def cut(self, value, below, above):
        """A measurement variable: the exact ``value`` in an outward-rounded cut."""
        return self.var(rd(value - below), ru(value + above), value)

    def arrays(self):
        return np.array(self.lo), np.array(self.hi)


def _box(rng, t, unbounded=0.1):
    """A domain holding ``t``: random sides, sometimes unbounded."""
    if rng.random() < unbounded:
        return -INF, INF
    return t - rng.choice([1e-9, 0.1, 1.0, 5.0]) * rng.random(), t + rng.choice([1e-9, 0.1, 1.0, 5.0]) * rng.random()


def _heading_domain(rng, th):
    kind = rng.integers(5)
    if kind == 0:
        return -INF, INF
    if kind == 1:
        return -PI_HI, PI_HI  # an unknown heading on the first branch
    width = float(rng.choice([0.01, 0.5, 2.0, 6.0, 7.0, 20.0]))
    f = rng.random()
    return th - f * width, th + (1 - f) * width


def _random_case(rng):
    """A node with 2-6 measurements (one a bearing at least): ``(case, args, lifted)``, ``lifted``
    False when the heading domain is a turn wide or wider (then kept modulo 2π only)."""
    c = _Case()
    x, y = rng.uniform(-10, 10, 2)
    th = float(rng.uniform(-np.pi, np.pi) + 2 * np.pi * rng.choice([0, 0, 1, -1, 7, -40, 1000]))
    xi = c.var(*_box(rng, x), MP.mpf(x))
    yi = c.var(*_box(rng, y), MP.mpf(y))
    tl, th_hi = _heading_domain(rng, th)
    ti = c.var(tl, th_hi, MP.mpf(th))
    head = [xi, yi, ti] + [c.var(-INF, INF) for _ in range(3)] + [c.var(TOLERANCE, TOLERANCE)]
    rows = []
    for p in range(int(rng.integers(2, SH.SHAVE_ROWS + 1))):
        ox, oy = rng.uniform(-12, 12, 2)
        if rng.random() < 0.5:  # a landmark (crisp or a small box) or another robot (a box)
            xj = c.var(ox, ox, MP.mpf(ox)) if rng.random() < 0.5 else c.var(ox - 0.1, ox + 0.2, MP.mpf(ox))
            yj = c.var(oy, oy, MP.mpf(oy)) if rng.random() < 0.5 else c.var(oy - 0.2, oy + 0.1, MP.mpf(oy))
        else:
            xj, yj = c.var(*_box(rng, ox), MP.mpf(ox)), c.var(*_box(rng, oy), MP.mpf(oy))
        dx, dy = MP.mpf(ox) - MP.mpf(x), MP.mpf(oy) - MP.mpf(y)
        spread = float(rng.choice([0.0, 0.01, 0.1, 0.3]))
        va = vb = vd = -1
        if rng.random() < 0.2:
            alpha = MP.atan2(dx, dy) + 2 * MP.pi * int(rng.integers(-1, 2))
            va = c.cut(alpha, spread * rng.random(), spread * rng.random())
        if p == 0 or rng.random() < 0.7:
            beta = MP.atan2(dy, dx) - MP.mpf(th) + 2 * MP.pi * int(rng.integers(-3, 4))  # any representative
            vb = c.cut(beta, spread * rng.random(), spread * rng.random())
        if rng.random() < 0.8 or va < 0 and vb < 0:
            vd = c.cut(MP.sqrt(dx * dx + dy * dy), spread * rng.random(), spread * rng.random())
        rows.append([xi, xj, yi, yj, ti, va, vb, vd])
    P = int(rng.integers(len(rows), SH.SHAVE_ROWS + 1))  # padded with -1 rows
    args = head + sum(rows, []) + [-1] * 8 * (P - len(rows))
    return c, np.array(args, dtype=np.int32), tl > -INF and th_hi - tl < 2 * math.pi


def _keeps(c, lo, hi, lifted):
    """Whether every variable's truth is in its domain (the heading modulo 2π unless ``lifted``)."""
    for v, t in enumerate(c.truth):
        if t is None:
            continue
        if v == 2 and not lifted and math.isfinite(hi[v] - lo[v]):
            k = MP.floor((MP.mpf(lo[v]) - t) / (2 * MP.pi)) + 1  # the representative at or above lo
            if not t + 2 * MP.pi * k <= MP.mpf(hi[v]):
                return False
        elif not MP.mpf(lo[v]) <= t <= MP.mpf(hi[v]):
            return False
    return True


@pytest.mark.parametrize("seed", range(8))
def test_the_shave_keeps_the_truth(seed):
    """400 random nodes per seed: the kernel keeps the true pose, ends and measurements."""
    rng = np.random.default_rng(seed)
    contracted = 0
    for _ in range(400):
        c, args, lifted = _random_case(rng)
        lo, hi = c.arrays()
        before = hi - lo
        assert SH.shave(lo, hi, args), "a consistent node was found empty"
        assert _keeps(c, lo, hi, lifted), (seed, c.lo, c.hi, lo.tolist(), hi.tolist())
        assert np.all(lo[3:6] == c.lo[:3]) and np.all(hi[3:6] == c.hi[:3])  # the pose as this shave found it
        contracted += bool(np.any(hi[:3] - lo[:3] < before[:3]))
    assert contracted > 200  # the test is not won by a kernel that does nothing


def _two_landmarks(box=5.0):
    """A node at (1, 2) heading 2.5 rad, unknown heading, bearing and range to two landmarks
    seen in nearby directions: the rings' boxes cover the position box (the deadlock)."""
    c = _Case()
    x, y, th = 1.0, 2.0, 2.5
    xi, yi = c.var(x - box, x + box, MP.mpf(x)), c.var(y - box, y + box, MP.mpf(y))
    ti = c.var(-PI_HI, PI_HI, MP.mpf(th))
    head = [xi, yi, ti] + [c.var(-INF, INF) for _ in range(3)] + [c.var(TOLERANCE, TOLERANCE)]
    rows = []
    for lx, ly in ((4.0, 3.0), (5.0, 1.0)):
        dx, dy = MP.mpf(lx) - x, MP.mpf(ly) - y
        xj, yj = c.var(lx, lx, MP.mpf(lx)), c.var(ly, ly, MP.mpf(ly))
        vb = c.cut(MP.atan2(dy, dx) - th, 0.05, 0.05)
        vd = c.cut(MP.sqrt(dx * dx + dy * dy), 0.1, 0.1)
        rows.append([xi, xj, yi, yj, ti, -1, vb, vd])
    return c, np.array(head + sum(rows, []), dtype=np.int32), [np.array(r, dtype=np.int32) for r in rows]


def _hc4(lo, hi, rows):
    """The pose_pair relations one at a time, to their fixed point."""
    for _ in range(500):
        before = (lo.copy(), hi.copy())
        for r in rows:
            assert K.pose_pair(lo, hi, r)
        if np.array_equal(before[0], lo) and np.array_equal(before[1], hi):
            return


def test_the_shave_contracts_more_than_hc4():
    """Two landmark measurements, an unknown heading: HC4 stops at a fixed point that shaving
    leaves (then HC4 again): the position box and the heading come out strictly narrower."""
    c, args, rows = _two_landmarks()
    hc4 = c.arrays()
    _hc4(*hc4, rows)
    sh = c.arrays()
    for _ in range(10):  # the propagation: the shave wakes again while its node narrows
        assert SH.shave(*sh, args)
        _hc4(*sh, rows)
    for lo, hi in (hc4, sh):
        assert _keeps(c, lo, hi, lifted=True)
    w_hc4, w_sh = hc4[1] - hc4[0], sh[1] - sh[0]
    assert w_sh[0] * w_sh[1] < 0.5 * w_hc4[0] * w_hc4[1], (w_hc4[:3], w_sh[:3])  # the position box's area
    assert w_sh[2] < 0.5 * w_hc4[2]  # the heading


def test_a_heading_wider_than_a_turn_is_narrowed_to_one_branch():
    c, args, rows = _two_landmarks(box=1.0)
    lo, hi = c.arrays()
    lo[2], hi[2] = -20.0, 15.0  # a heading unwrapped over many turns: every angle, several times
    assert SH.shave(lo, hi, args)
    assert hi[2] - lo[2] < 1.0 and -20.0 <= lo[2] and hi[2] <= 15.0
    assert _keeps(c, lo, hi, lifted=False)


def test_a_node_is_shaved_again_only_once_it_narrowed():
    """Shaved again while a shave narrows its own node by more than the tolerance; then left alone
    until something else narrows it by that much."""
    c, args, rows = _two_landmarks()
    lo, hi = c.arrays()
    calls = 0
    while True:
        before = (lo.copy(), hi.copy())
        assert SH.shave(lo, hi, args)
        calls += 1
        if np.array_equal(before[0], lo) and np.array_equal(before[1], hi):
            break
        assert np.array_equal(lo[3:6], before[0][:3]) and np.array_equal(hi[3:6], before[1][:3])
    assert calls > 2 and hi[2] - lo[2] < 0.75 * math.pi / 8  # the first shave cuts a turn in π/8 cells: refined since
    for share, again in ((0.05, False), (0.2, True)):
        lo[0], hi[0] = lo[0] + share / 2 * (hi[0] - lo[0]), hi[0] - share / 2 * (hi[0] - lo[0])  # stays around x = 1
        before = (lo.copy(), hi.copy())
        assert SH.shave(lo, hi, args)
        assert np.array_equal(lo[3:6], before[0][:3]) == again  # the copies move only with a shave
        assert _keeps(c, lo, hi, lifted=True)


def test_inconsistent_measurements_leave_no_slice():
    """Ranges 1 m to two landmarks 10 m apart: every heading slice is empty, no solution."""
    c = _Case()
    head = [c.var(-20, 20), c.var(-20, 20), c.var(-PI_HI, PI_HI)] + [c.var(-INF, INF) for _ in range(3)]
    head.append(c.var(TOLERANCE, TOLERANCE))
    rows = []
    for lx in (0.0, 10.0):
        xj, yj = c.var(lx, lx), c.var(0.0, 0.0)
        rows += [head[0], xj, head[1], yj, head[2], -1, c.var(-PI_HI, PI_HI), c.var(0.9, 1.1)]
    lo, hi = c.arrays()
    assert not SH.shave(lo, hi, np.array(head + rows, dtype=np.int32))


def test_a_narrower_domain_is_shaved_inside_a_wider_one():
    """Monotone in the positions (the cells of a narrower heading lie inside those of a wider
    one, a fixed number of passes): X ⊂ Y gives shave(X) ⊂ shave(Y), up to rounding."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        c, args, lifted = _random_case(rng)
        wide = c.arrays()
        narrow = (wide[0].copy(), wide[1].copy())
        for v in (0, 1, 2):  # a sub-box of the node's pose, still holding the truth
            lo, hi = narrow[0][v], narrow[1][v]
            t = c.truth[v]
            if v == 2 and np.isfinite(lo) and not lifted:  # the heading's representative in the domain
                t = t + 2 * MP.pi * (MP.floor((MP.mpf(lo) - t) / (2 * MP.pi)) + 1)
            narrow[0][v] = rd(t - (t - lo) * rng.random()) if np.isfinite(lo) else rd(t - 50 * rng.random())
            narrow[1][v] = ru(t + (hi - t) * rng.random()) if np.isfinite(hi) else ru(t + 50 * rng.random())
        ok_w, ok_n = SH.shave(*wide, args), SH.shave(*narrow, args)
        assert ok_w and ok_n
        for v in (0, 1):
            tol = 1e-9 * (1 + abs(narrow[0][v]) + abs(narrow[1][v]))
            assert wide[0][v] <= narrow[0][v] + tol and narrow[1][v] <= wide[1][v] + tol


def _block(p, b):
    """The argument rows of block ``b`` of problem ``p``."""
    n = p.block_start[b + 1] - p.block_start[b]
    return p.args[p.block_argbase[b]:p.block_argbase[b] + n * p.block_arity[b]].reshape(n, p.block_arity[b])


def test_the_tracker_shaves_nodes_with_two_measurements_or_more():
    motion = simulate_motion(3, 30, 0.5, seed=2, landmarks=3, rate=1.0, family="tfn", truth_level=1.0)
    run, plan = prepare(motion, (0.0,), 3, None, None, 1e-3, 50, None)
    p = run.problem
    b = int(np.flatnonzero(p.block_kind == K.SHAVE)[0])
    pb = int(np.flatnonzero(p.block_kind == K.POSE)[0])
    table, pose = _block(p, b), _block(p, pb)
    heading, count = np.unique(pose[:, 4], return_counts=True)
    with_bearing = np.unique(pose[pose[:, 6] >= 0, 4])
    expected = np.intersect1d(heading[count >= 2], with_bearing)
    assert sorted(table[:, 2]) == sorted(expected) and len(expected)
    for row in table:  # each instance holds its node's rows (up to SHAVE_ROWS), the copies and tolerance
        rows = row[SH.SHAVE_HEAD:].reshape(-1, 8)
        rows = rows[rows[:, 0] >= 0]
        mine = pose[pose[:, 4] == row[2]]
        assert len(rows) == min(len(mine), SH.SHAVE_ROWS)
        assert all((mine == r).all(axis=1).any() for r in rows)
        assert (rows[:, [0, 2, 4]] == row[:3]).all()
    companion = run.companion[p.block_start[pb]:p.block_start[pb + 1]]
    for k, comp in enumerate(companion):  # a measurement left out takes its SHAVE instance with it
        if comp >= 0:
            rows = table[comp - p.block_start[b], SH.SHAVE_HEAD:].reshape(-1, 8)
            assert (rows == pose[k]).all(axis=1).any()
    assert (p.block_kind == K.MOTION_MOD).any() and not (p.block_kind == K.MOTION).any()
    run, plan = prepare(motion, (0.0,), 3, None, None, 1e-3, 50, None, shave=False)
    assert not (run.problem.block_kind == K.SHAVE).any() and (run.problem.block_kind == K.MOTION).any()


def test_shaving_narrows_a_moving_group_and_keeps_its_truth():
    motion = simulate_motion(4, 60, 0.5, seed=3, landmarks=3, rate=1.0, family="tfn", truth_level=1.0)
    plain = track(motion, levels=(0.0, 0.5), window=5, shave=False)
    shaved = track(motion, levels=(0.0, 0.5), window=5)
    assert shaved.truth_inside().all() and plain.truth_inside().all()
    s, p = shaved.box_sides(), plain.box_sides()
    fin = np.isfinite(p)
    assert np.median(s[fin]) < 0.9 * np.median(p[fin])


def test_a_misread_in_a_shaved_frame_is_left_out_with_its_shave():
    """A gross bearing misread in a frame of several measurements: with one outlier per window
    every variant leaving it out also leaves out the SHAVE instance holding it."""
    motion = simulate_motion(3, 30, 0.5, seed=8, landmarks=3, rate=2.0, family="tfn", truth_level=1.0)
    frames = {}
    for k, (f, t) in enumerate(zip(motion.meas_from.tolist(), motion.meas_t.tolist())):
        frames.setdefault((f, t), []).append(k)
    rows, last = [], -INF
    for (f, t), v in sorted(frames.items(), key=lambda kv: kv[0][1]):
        if len(v) >= 2 and t > last + 5.0 and len(rows) < 3:  # far apart: at most one per window
            rows.append(min(v))
            last = t
    d = json.loads(json.dumps(motion_to_dict(motion)))
    for r in rows:
        b = d["measurements"][r]["bearing"]
        key = next(iter(b))
        b[key] = [q + 2.5 for q in b[key]]
    bad = parse_motion(d)
    assert len(rows) == 3
    plain = track(bad, levels=(0.0,), window=3)
    assert not (plain.status.all() and plain.truth_inside().all())
    relaxed = track(bad, levels=(0.0,), window=3, outliers=1)
    assert relaxed.status.all() and relaxed.truth_inside().all()
