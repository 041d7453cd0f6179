"""The kernels reached at their addresses (``engine/kernel_calls.py``) are the kernels.

Each instance of a still group (every relation) and of a tracking run (motion, its modular
form, shaving, poses) is contracted twice from the same bounds, once by the kernel called
directly and once through the entry's address (numba's C wrapper, called here by ctypes as
the propagation loops call it): the same answer and the same doubles, instance after instance.
"""

from __future__ import annotations

import ctypes
import importlib

import numpy as np
import pytest
from numba import njit
from numba.core.errors import TypingError

from fuzzloc.engine import kernels as K
from fuzzloc.engine.motion_kernels import motion_step, motion_step_mod
from fuzzloc.engine.shaving import shave
from fuzzloc.engine.kernel_calls import addresses, call
from fuzzloc.engine.problem import build_problem
from fuzzloc.jit_internal import python_entry
from fuzzloc.simulate import simulate
from fuzzloc.simulate_motion import simulate_motion
from fuzzloc.solve import initial_box

_DOUBLES = ctypes.POINTER(ctypes.c_double)
_ENTRY = ctypes.CFUNCTYPE(ctypes.c_int64, ctypes.c_int64, _DOUBLES, _DOUBLES, ctypes.POINTER(ctypes.c_int32),
                          ctypes.c_int64, ctypes.c_int64)
_MOVING = {K.MOTION: python_entry(motion_step), K.MOTION_MOD: python_entry(motion_step_mod), K.SHAVE: python_entry(shave)}


def _through(entry, kind, lo, hi, a) -> bool:
    return entry(int(kind), lo.ctypes.data_as(_DOUBLES), hi.ctypes.data_as(_DOUBLES),
                 a.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)), lo.shape[0], a.shape[0]) != 0


def _direct(kind, lo, hi, a) -> bool:
    return bool(_MOVING[kind](lo, hi, a) if kind in _MOVING else K.contract_still(kind, lo, hi, a))


def _each_instance(problem):
    for b, kind in enumerate(problem.block_kind):
        ar = int(problem.block_arity[b])
        for t in range(int(problem.block_start[b + 1] - problem.block_start[b])):
            base = int(problem.block_argbase[b]) + t * ar
            yield int(kind), problem.args[base:base + ar]


def _compare(problem, lo, hi, moving) -> set:
    """Every instance of every level contracted both ways, in order; the kinds met."""
    kernels = addresses(moving)
    still, motion = _ENTRY(int(kernels[0])), _ENTRY(int(kernels[-1]))
    kinds = set()
    for level in range(lo.shape[0]):
        l1, h1 = lo[level].copy(), hi[level].copy()
        l2, h2 = l1.copy(), h1.copy()
        for kind, a in _each_instance(problem):
            kinds.add(kind)
            ok = _direct(kind, l1, h1, a)
            assert _through(motion if kind in _MOVING else still, kind, l2, h2, a) == ok, (level, kind, a)
            assert np.array_equal(l1, l2, equal_nan=True) and np.array_equal(h1, h2, equal_nan=True), (level, kind, a)
            if not ok:
                break
    return kinds


@pytest.mark.parametrize("measure, constraints, poses", [
    (("azimuth", "distance"), ("az", "dist", "azdist", "azloop"), ("azimuth", "distance")),
    (("bearing", "distance"), ("br", "dist", "brdist", "brcos"), ("bearing", "distance")),
])
def test_still_relations_through_their_address(measure, constraints, poses):
    sc = simulate(7, seed=3, measure=list(measure), truth_level=0.5)
    box, pairs = initial_box(sc, constraints, levels=np.linspace(0.1, 0.9, 4), poses=True)
    problem = build_problem(constraints, pairs, box, poses)
    lo, hi = problem.flatten(box)
    kinds = _compare(problem, lo, hi, moving=False)
    assert K.POSE in kinds and K.LOS in kinds and K.TRI in kinds and len(kinds) >= 6


def test_symmetry_through_its_address():
    rng = np.random.default_rng(5)
    lo = rng.uniform(-2, 0, (30, 2))
    hi = lo + rng.uniform(0, 3, (30, 2))
    problem = type("P", (), dict(block_kind=np.array([K.SYM]), block_arity=np.array([2]), block_start=np.array([0, 1]),
                                 block_argbase=np.array([0]), args=np.array([0, 1], np.int32)))
    assert _compare(problem, lo, hi, moving=False) == {K.SYM}


@pytest.mark.parametrize("shave", [True, False])
def test_moving_relations_through_their_address(monkeypatch, shave):
    track_module = importlib.import_module("fuzzloc.track")
    made = []

    class Recorded(track_module.TrackPropagation):
        def __init__(self, problem, lo, hi, *rest):
            made.append((problem, lo.copy(), hi.copy()))
            super().__init__(problem, lo, hi, *rest)

    monkeypatch.setattr(track_module, "TrackPropagation", Recorded)
    track_module.track(simulate_motion(3, 5, 0.5, landmarks=2, seed=2), levels=[0.1, 0.5], window=2, shave=shave)
    problem, lo, hi = made[0]
    kinds = _compare(problem, lo, hi, moving=True)
    assert kinds == ({K.POSE, K.SHAVE, K.MOTION_MOD} if shave else {K.POSE, K.MOTION})


def test_motion_through_its_address():
    """Random steps, some headings a turn apart: both forms of the motion relation (which then
    differ: the lift finds such a step empty, the modular form does not) through the address."""
    rng = np.random.default_rng(11)
    entry, a = _ENTRY(int(addresses(True)[1])), np.arange(9, dtype=np.int32)  # xa ya θa xb yb θb v ω h
    differ = 0
    for _ in range(200):
        mid = np.concatenate([rng.uniform(-5, 5, 6), [rng.uniform(0, 2), rng.uniform(-1, 1), rng.uniform(0.1, 1)]])
        mid[5] = mid[2] + mid[7] * mid[8] + 2 * np.pi * rng.integers(-1, 2)
        lo = mid - rng.uniform(0, 0.5, 9) * np.array([1, 1, 1, 1, 1, 1, 1, 1, 0])
        hi = mid + rng.uniform(0, 0.5, 9) * np.array([1, 1, 1, 1, 1, 1, 1, 1, 0])
        outcome = []
        for kind in (K.MOTION, K.MOTION_MOD):
            l1, h1, l2, h2 = lo.copy(), hi.copy(), lo.copy(), hi.copy()
            ok = _direct(kind, l1, h1, a)
            assert _through(entry, kind, l2, h2, a) == ok
            assert np.array_equal(l1, l2, equal_nan=True) and np.array_equal(h1, h2, equal_nan=True), (l1, l2, h1, h2)
            outcome.append((ok, l1.tobytes(), h1.tobytes()))
        differ += outcome[0] != outcome[1]
    assert differ > 0


def test_the_moving_entry_leaves_still_relations_alone():
    lo, hi = np.array([0.0, 1.0]), np.array([2.0, 3.0])
    assert _through(_ENTRY(int(addresses(True)[1])), K.SYM, lo, hi, np.array([0, 1], np.int32))
    assert lo.tolist() == [0.0, 1.0] and hi.tolist() == [2.0, 3.0]


def test_only_contiguous_vectors_are_passed():
    @njit
    def strided(kernels, lo, hi, a):
        return call(kernels[0], K.SYM, lo[::2], hi[::2], a)

    lo, hi = np.zeros(4), np.ones(4)
    with pytest.raises(TypingError):
        strided(addresses(), lo, hi, np.array([0, 1], np.int32))
