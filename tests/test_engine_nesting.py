"""The compiled canonical and nested forms of a box's levels (``fuzzloc.engine.nesting``) give the
doubles of the numpy operations they replace, on bounds with signed zeros, infinities, nans and
crossed bounds."""

import numpy as np
import pytest

from fuzzloc.engine.nesting import nest, settle
from fuzzloc.fuzzy import FuzzyArray
from fuzzloc.intervals import IntervalArray

SPECIAL = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 1.0, -1.0, 2.5])


def _bounds(rng, L, V, special):
    """Random bounds, mostly canonical intervals, with a share of special values on either side."""
    a, b = np.sort(rng.normal(size=(2, L, V)), axis=0)
    for x in (a, b):
        hit = rng.random((L, V)) < special
        x[hit] = rng.choice(SPECIAL, size=int(hit.sum()))
    return a, b


def _bits(x):
    return np.ascontiguousarray(x).view(np.int64)


def _numpy_nested(lo, hi):
    """What ``solve`` computed before: numpy's repair of the nesting, the canonical form, then a
    level with an empty entry emptied everywhere."""
    c = FuzzyArray.wrap(np.linspace(0.1, 1, lo.shape[0]), IntervalArray.wrap(lo.copy(), hi.copy())).repair_nested().cuts
    empty = np.isnan(c.lo).any(axis=1)
    return np.where(empty[:, None], np.nan, c.lo), np.where(empty[:, None], np.nan, c.hi), empty


@pytest.mark.parametrize("L, V, special", [(1, 1, 0.5), (3, 7, 0.3), (10, 72, 0.02), (10, 72, 0.0), (5, 1000, 0.001), (4, 0, 0.0)])
def test_nest_gives_numpys_doubles(L, V, special):
    rng = np.random.default_rng(L * 1000 + V)
    for _ in range(20):
        lo, hi = _bounds(rng, L, V, special)
        want_lo, want_hi, want_empty = _numpy_nested(lo, hi)
        got_lo, got_hi = lo.copy(), hi.copy()
        got_empty = nest(got_lo, got_hi)
        assert np.array_equal(got_empty, want_empty)
        # bit for bit, the sign of a zero included (the level's own bound on a tie, as numpy)
        assert np.array_equal(_bits(got_lo), _bits(want_lo)) and np.array_equal(_bits(got_hi), _bits(want_hi))


def test_nest_keeps_the_bounds_of_a_nested_box_and_empties_a_level_above_an_empty_one():
    lo = np.array([[0.0, 1.0], [0.5, 1.5], [0.2, 1.2]])
    hi = np.array([[4.0, 3.0], [3.0, 2.0], [3.5, 2.5]])
    got_lo, got_hi = lo.copy(), hi.copy()
    assert not nest(got_lo, got_hi).any()
    assert np.array_equal(got_lo, [[0.0, 1.0], [0.5, 1.5], [0.5, 1.5]])
    assert np.array_equal(got_hi, [[4.0, 3.0], [3.0, 2.0], [3.0, 2.0]])
    lo[1, 0] = np.nan
    assert nest(lo, hi).tolist() == [False, True, True]
    assert np.isnan(lo[1:]).all() and np.isnan(hi[1:]).all() and np.array_equal(lo[0], [0.0, 1.0])


@pytest.mark.parametrize("special", [0.0, 0.05, 0.5])
def test_settle_gives_the_canonical_form_of_intervalarray(special):
    rng = np.random.default_rng(int(special * 100))
    lo, hi = _bounds(rng, 6, 50, special)
    empty = rng.random(6) < 0.3
    want_lo, want_hi = lo.copy(), hi.copy()
    want_lo[empty] = want_hi[empty] = np.nan
    want = IntervalArray.wrap(want_lo, want_hi)
    settle(lo, hi, empty)
    assert np.array_equal(_bits(lo), _bits(want.lo)) and np.array_equal(_bits(hi), _bits(want.hi))


def _dense_by_entries(lo, hi, pairs, d_lo, d_hi, m_lo, m_hi, empty):
    """The full matrices ``(K, L, n, n)`` written entry by entry: missing, then the stored pairs,
    then the diagonal; every entry nan on the ``empty`` levels ``(K, L)``."""
    K, L, n = lo.shape[0], lo.shape[1], pairs.n
    out = np.empty((2, K, L, n, n))
    for k in range(K):
        for l in range(L):
            for b, (src, d, m) in enumerate(((lo, d_lo, m_lo), (hi, d_hi, m_hi))):
                out[b, k, l] = m[k]
                for e, (i, j) in enumerate(zip(pairs.ei, pairs.ej)):
                    out[b, k, l, i, j] = src[k, l, e]
                for i in range(n):
                    out[b, k, l, i, i] = d[k, l if d.shape[1] > 1 else 0, i if d.shape[2] > 1 else 0]
                if empty[k, l]:
                    out[b, k, l] = np.nan
    return out[0], out[1]


@pytest.mark.parametrize("complete, per_level", [(True, False), (False, False), (False, True)])
def test_dense_bounds_writes_the_pairs_the_missing_entries_and_the_diagonal(complete, per_level):
    from fuzzloc.engine.dense import dense_bounds
    from fuzzloc.pairs import Pairs

    rng = np.random.default_rng(5)
    pairs = Pairs(5) if complete else Pairs(5, [0, 1, 2, 4], [1, 2, 3, 0])
    K, L, E, n = 3, 4, len(pairs), 5
    lo, hi = _bounds(rng, K, L * E, 0.05)
    lo, hi = lo.reshape(K, L, E), hi.reshape(K, L, E)
    d_lo = rng.normal(size=(K, L, n)) if per_level else np.array([0.0, -1.0, 2.0]).reshape(K, 1, 1)
    m_lo, m_hi = np.array([-3.0, 0.0, -np.inf]), np.array([3.0, 9.0, np.inf])
    empty = rng.random((K, L)) < 0.3
    got_lo, got_hi = dense_bounds(lo, hi, pairs.flat, n, complete, d_lo, d_lo + 1.0, m_lo, m_hi, empty)
    want_lo, want_hi = _dense_by_entries(lo, hi, pairs, d_lo, d_lo + 1.0, m_lo, m_hi, empty)
    assert np.array_equal(_bits(got_lo), _bits(want_lo.reshape(K, L, n * n)))
    assert np.array_equal(_bits(got_hi), _bits(want_hi.reshape(K, L, n * n)))


@pytest.mark.parametrize("complete", [True, False])
def test_nested_dense_is_the_nesting_then_the_full_matrices(complete):
    """The result of a dense group in one pass: the same doubles as nesting the bounds, then writing
    the contracted matrices (empty levels whole) and the initial ones out entry by entry."""
    from fuzzloc.engine.dense import nested_dense
    from fuzzloc.pairs import Pairs

    rng = np.random.default_rng(3)
    pairs = Pairs(4) if complete else Pairs(4, [0, 1, 2], [1, 2, 3])
    K, L, E, n, P = 2, 5, len(pairs), 4, 3  # P: the columns of poses after the matrices
    lo, hi = _bounds(rng, L, K * E + P, 0.02)
    ini_lo, ini_hi = _bounds(rng, K, L * E, 0.0)
    ini_lo, ini_hi = ini_lo.reshape(K, L, E), ini_hi.reshape(K, L, E)
    d = np.array([0.0, 0.0, -1.0, -1.0]).reshape(2 * K, 1, 1)
    m = np.array([-3.0, 0.0, -3.0, 0.0])
    want_lo, want_hi = lo.copy(), hi.copy()
    empty = nest(want_lo, want_hi)
    res = [b[:, :K * E].reshape(L, K, E).transpose(1, 0, 2) for b in (want_lo, want_hi)]
    src = [np.concatenate([r, i]) for r, i in zip(res, (ini_lo, ini_hi))]
    gone = np.zeros((2 * K, L), dtype=bool)
    gone[:K] = empty
    full_lo, full_hi = _dense_by_entries(*src, pairs, d, d, m, m + 9.0, gone)
    got_lo, got_hi, got_empty = nested_dense(lo, hi, ini_lo, ini_hi, pairs.flat, n, complete, d, d, m, m + 9.0)
    assert np.array_equal(got_empty, empty)
    assert np.array_equal(_bits(lo), _bits(want_lo)) and np.array_equal(_bits(hi), _bits(want_hi))
    assert np.array_equal(_bits(got_lo), _bits(full_lo)) and np.array_equal(_bits(got_hi), _bits(full_hi))


def test_settle_run_is_settle_on_the_empty_levels_and_the_counts_of_the_state():
    from fuzzloc.engine.nesting import settle_run
    from fuzzloc.engine.propagate import DONE, EMPTY, RUNNING

    rng = np.random.default_rng(8)
    lo, hi = _bounds(rng, 6, 20, 0.05)
    state = np.zeros((6, 4), dtype=np.int64)
    state[:, 2] = rng.integers(0, 100, 6)
    state[:, 3] = [DONE, EMPTY, RUNNING, DONE, EMPTY, DONE]
    want_lo, want_hi = lo.copy(), hi.copy()
    settle(want_lo, want_hi, state[:, 3] == EMPTY)
    assert settle_run(lo, hi, state, EMPTY, RUNNING) == (state[:, 2].max(), state[:, 2].sum(), 1)
    assert np.array_equal(_bits(lo), _bits(want_lo)) and np.array_equal(_bits(hi), _bits(want_hi))
