"""The compiled law of sines skips the inverse sine where it cannot narrow an azimuth: the
result must be bit for bit that of the full forward-backward projection."""

import numpy as np
import pytest
from numba import njit

from fuzzloc.engine import arith as A
from fuzzloc.engine import kernels as K
from fuzzloc.engine import reverse as R
from fuzzloc.jit_internal import python_entry


@njit(cache=False)
def _full_side(lo, hi, ql, qh, fl, fh, sl, sh, va, vb, vd):
    tl, th, dl, dh = R.bwd_mul(ql, qh, fl, fh, lo[vd], hi[vd])
    if not K.put(lo, hi, vd, dl, dh):
        return False
    sl, sh = R.bwd_sin(tl, th, sl, sh)
    xl, xh, yl, yh = R.bwd_sub(sl, sh, lo[va], hi[va], lo[vb], hi[vb])
    return K.put(lo, hi, va, xl, xh) and K.put(lo, hi, vb, yl, yh)


@njit(cache=False)
def _full_law_of_sines(lo, hi, a):
    """``law_of_sines`` with every side projected back through the inverse sine."""
    aik, aij, akj, aki, dij, dkj = a[0], a[1], a[2], a[3], a[4], a[5]
    s1l, s1h = A.sub(lo[aik], hi[aik], lo[aij], hi[aij])
    s2l, s2h = A.sub(lo[akj], hi[akj], lo[aki], hi[aki])
    f1l, f1h = A.sin(s1l, s1h)
    f2l, f2h = A.sin(s2l, s2h)
    p1l, p1h = A.mul(f1l, f1h, lo[dij], hi[dij])
    p2l, p2h = A.mul(f2l, f2h, lo[dkj], hi[dkj])
    ql, qh = A.meet(p1l, p1h, p2l, p2h)
    if ql != ql:
        return False
    if not _full_side(lo, hi, ql, qh, f1l, f1h, s1l, s1h, aik, aij, dij):
        return False
    return _full_side(lo, hi, ql, qh, f2l, f2h, s2l, s2h, akj, aki, dkj)


def _instances(rng, m):
    """Random law-of-sines instances around true triangles, from wide to nearly degenerate
    angle widths, some inconsistent."""
    lo, hi = np.empty((m, 6)), np.empty((m, 6))
    for r in range(m):
        ai, aj = rng.uniform(0.05, np.pi - 0.1), rng.uniform(0.05, np.pi - 0.1)
        ai, aj = (ai, aj) if ai + aj < np.pi - 0.01 else (ai / 2, aj / 2)
        d1 = rng.uniform(0.5, 50.0)
        d2 = d1 * np.sin(ai) / np.sin(aj) * (1.0 if rng.random() < 0.9 else rng.uniform(0.5, 2.0))
        base_i, base_k = rng.uniform(-7, 7), rng.uniform(-7, 7)
        mid = np.array([base_i + aj, base_i, base_k + ai, base_k, d2, d1])  # aik, aij, akj, aki, dij, dkj
        scale = 10.0 ** rng.uniform(-9, 0, 6)
        lo[r] = mid - scale * rng.uniform(0, 1, 6) * np.array([1, 1, 1, 1, d1, d1])
        hi[r] = mid + scale * rng.uniform(0, 1, 6) * np.array([1, 1, 1, 1, d1, d1])
    return lo, hi


@pytest.mark.parametrize("seed", range(4))
def test_law_of_sines_skips_only_what_changes_nothing(seed):
    rng = np.random.default_rng(seed)
    lo, hi = _instances(rng, 3000)
    a = np.arange(6, dtype=np.int32)
    for r in range(lo.shape[0]):
        l1, h1, l2, h2 = lo[r].copy(), hi[r].copy(), lo[r].copy(), hi[r].copy()
        for _ in range(4):  # from the initial bounds to near the instance's own fixed point
            ok1, ok2 = python_entry(K.law_of_sines)(l1, h1, a), _full_law_of_sines(l2, h2, a)
            assert ok1 == ok2
            if not ok1:
                break
            np.testing.assert_array_equal(l1, l2)
            np.testing.assert_array_equal(h1, h2)
