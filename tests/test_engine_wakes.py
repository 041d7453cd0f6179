"""One-sided wake-ups (``problem._incidence_by_side``, ``propagate._run_level``'s ``sides``).

The triangle reads the lower bound of its first entry and the upper bounds of the other two: a
change of any other bound cannot narrow it. The incidence keeps every instance of every variable,
in three runs by side, and a triangle woken by a bound it reads is queued unless its contraction
would change no bound (``propagate._triangle_idle``).
"""

import numpy as np

import fuzzloc.engine.kernels as K
import fuzzloc.engine.problem as P
from fuzzloc.engine.propagate import Propagation
from fuzzloc.simulate import simulate
from fuzzloc.solve import initial_box
from fuzzloc.jit_internal import python_entries

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
K = python_entries(K)

CONSTRAINTS = ("az", "dist", "azdist")


def _problem(n=12, seed=2, poses=True):
    sc = simulate(n, seed=seed, measure=("azimuth", "distance"), truth_level=0.5)
    box, pairs = initial_box(sc, CONSTRAINTS, levels=(0.3,), poses=poses)
    return P._build_problem(CONSTRAINTS, pairs, box, ("azimuth", "distance") if poses else ()), box


def _role(p, t, v):
    b = int(np.searchsorted(p.block_start, t, side="right") - 1)
    ar = p.block_arity[b]
    row = p.args[p.block_argbase[b] + (t - p.block_start[b]) * ar:][:ar]
    return int(p.block_kind[b]), int(np.flatnonzero(row == v)[0])


def _holders(p):
    """variable -> the sorted instances holding it, from the argument rows (numpy, no CSR)."""
    held = {}
    for b in range(len(p.block_kind)):
        count, ar = p.block_start[b + 1] - p.block_start[b], p.block_arity[b]
        rows = p.args[p.block_argbase[b]:p.block_argbase[b] + count * ar].reshape(count, ar)
        for t, v in zip(np.repeat(np.arange(p.block_start[b], p.block_start[b + 1]), ar), rows.ravel()):
            if v >= 0:
                held.setdefault(int(v), []).append(int(t))
    return held


def _fixed_point(q, box):
    """Total finite width and contractions of ``q`` propagated to rtol 1e-9 on one thread."""
    lo, hi = q.flatten(box)
    run = Propagation(q, lo, hi, 1e-9, threads=1)
    run.run(10**7)
    assert run.finished and (run.status == 1).all()
    return (hi - lo)[np.isfinite(hi - lo)].sum(), int(run.contractions.sum())


def test_every_instance_of_every_variable_in_the_run_of_its_side():
    p, _ = _problem()
    held = _holders(p)
    plain_ptr, plain_inst = P._incidence(p.size, p.block_start, p.block_arity, p.block_argbase, p.args)
    assert np.array_equal(p.inc_ptr, plain_ptr)
    tri_first = tri_rest = 0
    for v in range(p.size):
        mine = p.inc_inst[p.inc_ptr[v]:p.inc_ptr[v + 1]]
        assert sorted(mine.tolist()) == held.get(v, []), v
        assert plain_inst[plain_ptr[v]:plain_ptr[v + 1]].tolist() == held.get(v, []), v  # in instance order
        a, b = p.inc_sides[v] - p.inc_ptr[v]
        for pos, t in enumerate(mine.tolist()):
            kind, role = _role(p, t, v)
            side = 0 if pos < a else (1 if pos < b else 2)
            expect = (0 if role == 0 else 2) if kind == K.TRI else 1
            assert side == expect, (v, t, kind, role)
            tri_first += kind == K.TRI and role == 0
            tri_rest += kind == K.TRI and role > 0
    assert tri_first and tri_rest


def test_one_sided_wakes_reach_the_same_fixed_point_with_no_more_contractions():
    # A triangle woken by a bound it does not read is idle (the test below), so it is not queued
    # either way: one-sided wakes now save the idle tests, not contractions.
    p, box = _problem(n=14, seed=5, poses=False)
    both = P.Problem(p.names, p.offsets, p.block_kind, p.block_start, p.block_arity, p.block_argbase, p.args,
                     p.inc_ptr, p.inc_inst, p.order, None)  # every instance woken by either bound
    (w1, c1), (w2, c2) = _fixed_point(p, box), _fixed_point(both, box)
    assert c1 <= c2
    assert abs(w1 - w2) <= 1e-9 * w2


def test_a_triangle_is_idle_exactly_when_its_contraction_changes_no_bound():
    from fuzzloc.engine.propagate import _triangle_idle

    rng = np.random.default_rng(8)
    idle = busy = 0
    for _ in range(3000):
        lo = rng.uniform(0, 10, 3)
        hi = lo + rng.choice([0.0, 1e-12, 0.5, 3.0, np.inf], 3)
        if rng.random() < 0.3:  # near the equality d_ij = d_ik + d_kj, where rounding decides
            lo[0] = hi[1] + hi[2] - rng.choice([0.0, 1e-15, 1e-9])
            hi[0] = max(hi[0], lo[0])
        if rng.random() < 0.02:
            lo[rng.integers(3)] = np.nan
        nl, nh = lo.copy(), hi.copy()
        K.triangle(nl, nh, np.arange(3, dtype=np.int32))
        same = np.array_equal(nl, lo, equal_nan=True) and np.array_equal(nh, hi, equal_nan=True)
        got = _triangle_idle(lo, hi, np.arange(3, dtype=np.int32), 0)
        assert got == (same and not np.isnan(lo).any()), (lo, hi, nl, nh)
        idle += got
        busy += not got
    assert idle > 300 and busy > 300

