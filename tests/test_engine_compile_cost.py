"""What the engine's code does in place of numba features that cost seconds to compile
(``docs/engine.md``, Compile cost): each replacement gives what the feature gave."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fuzzloc.engine import tracking
from fuzzloc.jit_internal import python_entry

_stable_order, _units = python_entry(tracking._stable_order), python_entry(tracking._units)


@settings(max_examples=200, deadline=None)
@given(arrays(np.int64, st.integers(0, 70), elements=st.integers(-4, 6)))
def test_stable_order_is_numpys_stable_argsort(g):
    # few distinct keys: ties everywhere, so a sort that is not stable differs
    assert np.array_equal(_stable_order(g), np.argsort(g, kind="stable"))


def test_units_group_the_instances_of_each_id():
    group = np.array([5, -1, 3, 5, 0, 3, 3, -1, 9], np.int64)
    meas = np.array([0, 2, 3, 4, 5, 6, 8], np.int32)  # the instances with a group id
    order, ptr = _units(meas, group)
    units = [sorted(meas[order[ptr[u]:ptr[u + 1]]].tolist()) for u in range(len(ptr) - 1)]
    assert units == [[4], [2, 5, 6], [0, 3], [8]]  # by id 0, 3, 5, 9; each unit in instance order
    assert [meas[order[ptr[u]:ptr[u + 1]]].tolist() for u in range(len(ptr) - 1)] == units


def test_find_sorted_is_searchsorted_membership():
    from fuzzloc.engine import search

    find_sorted = python_entry(search.find_sorted)

    rng = np.random.default_rng(3)
    for size in (0, 1, 2, 7, 40):
        flat = np.unique(rng.integers(0, 60, size)).astype(np.int64)
        for start, end in ((0, len(flat)), (len(flat) // 3, len(flat) - len(flat) // 4)):
            part = flat[start:end]
            for key in range(-2, 64):
                e = int(np.searchsorted(part, key))
                want = start + e if e < len(part) and part[e] == key else -1
                assert find_sorted(flat, start, end, np.int64(key)) == want
