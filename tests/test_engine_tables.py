"""The compiled engine's tables, remembered by structure (``fuzzloc.engine.problem``).

A structure met again gets its tables back, never those of another structure: every
table handed out equals the one built afresh for that structure, whatever came before.
"""

import numpy as np
import pytest

import fuzzloc.engine.problem as P
from fuzzloc.intervals import IntervalArray
from fuzzloc.pairs import Pairs, all_pairs

TABLES = ("block_kind", "block_start", "block_arity", "block_argbase", "args", "inc_ptr", "inc_inst")


def _box(pairs, names=("azimuth", "distance"), poses=False, L=3):
    box = {k: IntervalArray(np.zeros((L, len(pairs))), np.ones((L, len(pairs)))) for k in names}
    if poses:
        box |= {k: IntervalArray(np.zeros((L, pairs.n)), np.ones((L, pairs.n))) for k in ("x", "y", "heading")}
    return box


def _same(a, b):
    return a.names == b.names and a.offsets == b.offsets and all(np.array_equal(getattr(a, t), getattr(b, t)) for t in TABLES)


def _structures():
    sparse = Pairs(6, [0, 1, 2, 3], [1, 2, 3, 4])
    other = Pairs(6, [0, 1, 2, 4], [1, 2, 3, 5])  # as many pairs, other ones
    return [
        (("az", "dist", "azdist"), all_pairs(4), _box(all_pairs(4)), ()),
        (("az", "dist", "azdist"), all_pairs(5), _box(all_pairs(5)), ()),
        (("dist", "az", "azdist"), all_pairs(4), _box(all_pairs(4)), ()),  # another block order
        (("az", "dist", "azdist"), all_pairs(4), _box(all_pairs(4), ("distance", "azimuth")), ()),  # another variable order
        (("az", "dist", "azdist"), all_pairs(4), _box(all_pairs(4), poses=True), ("azimuth", "distance")),
        (("az", "dist", "azdist"), all_pairs(4), _box(all_pairs(4), poses=True), ("distance",)),
        (("az", "dist", "azdist"), sparse, _box(sparse), ()),
        (("az", "dist", "azdist"), other, _box(other), ()),
        (("br", "dist", "brdist", "brcos"), all_pairs(4), _box(all_pairs(4), ("bearing", "distance"), poses=True),
         ("bearing", "distance")),
    ]


def test_a_structure_gets_its_own_tables_back_and_never_another_s():
    P._CACHE.clear()
    fresh = [P._build_problem(*s) for s in _structures()]
    first = [P.build_problem(*s) for s in _structures()]
    again = [P.build_problem(*s) for s in reversed(_structures())][::-1]
    for k, (f, a, b) in enumerate(zip(fresh, first, again)):
        assert _same(f, a) and _same(f, b), f"structure {k}: tables unlike those built afresh"
        assert a is b, f"structure {k}: built again instead of remembered"
    assert len({id(p) for p in first}) == len(first)


def test_the_bounds_and_the_pairs_object_are_not_the_structure():
    P._CACHE.clear()
    c = ("az", "dist", "azdist")
    a = P.build_problem(c, all_pairs(4), _box(all_pairs(4), L=2))
    b = P.build_problem(c, Pairs(4), _box(Pairs(4), L=7))  # an equal set of pairs, other levels and bounds
    assert a is b


def test_the_cache_is_bounded_in_entries_and_bytes(monkeypatch):
    P._CACHE.clear()
    monkeypatch.setattr(P, "CACHE_ENTRIES", 3)
    for n in range(3, 9):
        P.build_problem(("dist",), all_pairs(n), _box(all_pairs(n), ("distance",)))
    assert len(P._CACHE) == 3
    assert [k[1] for k in P._CACHE] == [6, 7, 8]  # the most recent kept
    monkeypatch.setattr(P, "CACHE_BYTES", 0)
    P.build_problem(("dist",), all_pairs(9), _box(all_pairs(9), ("distance",)))
    assert 9 not in [k[1] for k in P._CACHE]


def test_an_unknown_relation_is_refused_and_not_remembered():
    P._CACHE.clear()
    with pytest.raises(ValueError, match="unknown constraint 'nope'"):
        P.build_problem(("nope",), all_pairs(3), _box(all_pairs(3)))
    assert not P._CACHE
