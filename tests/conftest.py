"""Shared fixtures of the test suite."""

import pytest

import fuzzloc.intervals as _intervals
from _exact import KERNEL_BACKEND_PARAMS

@pytest.fixture(scope="module", params=KERNEL_BACKEND_PARAMS)
def interval_backend(request):
    """Run the requesting tests once per kernel backend, switched by ``fuzzloc.intervals.backend``
    (module scope, so that hypothesis tests may use it) and restored afterwards."""
    with _intervals.backend(request.param.name):
        yield request.param
