"""Shared fixtures of the test suite."""

import pytest

import fuzzloc.intervals as _intervals
from _exact import KERNEL_BACKEND_PARAMS

@pytest.fixture(scope="module", params=KERNEL_BACKEND_PARAMS)
def interval_backend(request):
    """Run the requesting tests once per kernel backend: ``fuzzloc.intervals._K`` is swapped
    (module scope, so that hypothesis tests may use it) and restored afterwards."""
    saved = _intervals._K
    _intervals._K = request.param
    try:
        yield request.param
    finally:
        _intervals._K = saved
