"""The public switch of the interval kernels: ``fuzzloc.intervals.backend``."""

import numpy as np
import pytest

from fuzzloc import _kernels
from fuzzloc import intervals as I


def test_backend_switches_the_kernels_and_restores_them():
    before = I.backend_name()
    assert before == I.BACKEND and before in I.BACKENDS
    x = I.IntervalArray([0.1, -2.0], [0.3, 5.0])
    for name in I.BACKENDS:
        kernels = {"numpy": _kernels.numpy_backend, "crival": _kernels.crival_backend}[name]
        with I.backend(name) as used:
            assert used == name == I.backend_name()
            got = I.sin(x * x + 1.0)
            lo, hi = kernels.mul(x.lo, x.hi, x.lo, x.hi)
            lo, hi = kernels.add(lo, hi, 1.0, 1.0)
            lo, hi = kernels.sin(lo, hi)
            # Every operation went through this backend's kernels, bit for bit.
            assert np.array_equal(got.lo, lo) and np.array_equal(got.hi, hi)
        assert I.backend_name() == before


def test_backend_nests_and_restores_after_an_error():
    before = I.backend_name()
    with pytest.raises(RuntimeError):
        with I.backend("numpy"):
            with I.backend(I.BACKENDS[0]):
                assert I.backend_name() == I.BACKENDS[0]
            assert I.backend_name() == "numpy"
            raise RuntimeError("inside")
    assert I.backend_name() == before


def test_unknown_backend_is_refused_by_name():
    with pytest.raises(ValueError, match="'mpfr'.*available: "):
        with I.backend("mpfr"):
            pass
