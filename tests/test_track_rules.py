"""The tracker's bookkeeping rules (``fuzzloc.engine.tracking``): the slow-convergence rule only
stops a step early (the truth kept, the rule off gives the engine's plain fixed point), and the
tables a restart reads are those of their definitions."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from fuzzloc.engine.tracking import _crossings, _step_tables
from fuzzloc.simulate_motion import simulate_motion

T = importlib.import_module("fuzzloc.track")  # the module (the package's name ``track`` is the function)


def _group(seed):
    rng = np.random.default_rng(seed)
    motion = simulate_motion(int(rng.integers(2, 6)), int(rng.integers(20, 60)), 0.5, seed=seed,
                             landmarks=int(rng.choice([0, 3])), rate=float(rng.uniform(0.5, 2.0)), family="tfn",
                             truth_level=0.6)
    return motion, (0.0, 0.3, 0.6), [0, 3, None][seed % 3]


@pytest.mark.parametrize("seed", range(12))
def test_stopping_slow_steps_early_keeps_the_truth(monkeypatch, seed):
    """With the rule at its harshest (after no pass at all, only moves of a million times the
    tolerance wake) every step still holds the truth at every level up to the truth level, with
    fewer contractions. With a factor of 1 the rule only splits a step's budget in two calls of
    the engine, which go on from the same queue: the boxes are those of the rule out of reach
    (after as many passes as the budget), bit for bit."""
    motion, levels, window = _group(seed)
    base = T.track(motion, levels=levels, window=window)
    monkeypatch.setattr(T, "TRACK_SLOW_PASSES", 0)
    monkeypatch.setattr(T, "TRACK_SLOW_FACTOR", 1e6)
    harsh = T.track(motion, levels=levels, window=window)
    assert harsh.status.all() and harsh.truth_inside().all(), seed
    assert harsh.info["contractions"] <= base.info["contractions"]
    monkeypatch.setattr(T, "TRACK_SLOW_PASSES", 3)
    monkeypatch.setattr(T, "TRACK_SLOW_FACTOR", 1.0)
    split = T.track(motion, levels=levels, window=window, passes=20)
    monkeypatch.setattr(T, "TRACK_SLOW_PASSES", 20)
    monkeypatch.setattr(T, "TRACK_SLOW_FACTOR", 1e6)
    plain = T.track(motion, levels=levels, window=window, passes=20)
    assert split.info["contractions"] == plain.info["contractions"]
    for key in ("x", "y", "heading"):
        np.testing.assert_array_equal(split.poses[key].lo, plain.poses[key].lo)
        np.testing.assert_array_equal(split.poses[key].hi, plain.poses[key].hi)


def test_the_step_tables_are_their_definition():
    """First and last step of each variable, its instances counting at their own steps for the
    first and at their ``held_last`` steps for the last (a span's: the step after its start
    node's), and each step's variables once in increasing order, from a random incidence
    (variables held by no instance, or by several of a step)."""
    rng = np.random.default_rng(0)
    V, N, S = 60, 40, 9
    inst_step = rng.integers(0, S, N).astype(np.int32)
    held_last = np.where(rng.random(N) < 0.2, rng.integers(0, S, N), inst_step).astype(np.int32)
    held = [np.sort(rng.choice(N, int(rng.integers(0, 6)), replace=False)) for _ in range(V)]
    inc_ptr = np.r_[0, np.cumsum([len(h) for h in held])].astype(np.int64)
    inc_inst = np.concatenate(held).astype(np.int32)
    first, last, ptr, sv = _step_tables(inc_ptr, inc_inst, inst_step, S, held_last)
    for v in range(V):
        own, at_last = inst_step[held[v]], held_last[held[v]]
        assert (first[v], last[v]) == ((own.min(), at_last.max()) if len(own) else (np.iinfo(np.int64).max, -1))
    for k in range(S):
        assert sv[ptr[k]:ptr[k + 1]].tolist() == [v for v in range(V) if k in inst_step[held[v]]]


def test_each_boundary_lists_the_variables_it_cuts():
    rng = np.random.default_rng(1)
    S = 30
    first = rng.integers(0, S, 200)
    last = np.minimum(first + rng.integers(0, 9, 200), S - 1)
    vs = np.flatnonzero(first < last)
    ptr, cross = _crossings(vs, first, last, S)
    assert len(ptr) == S + 2
    for r in range(S + 1):
        assert sorted(cross[ptr[r]:ptr[r + 1]].tolist()) == [v for v in vs if first[v] < r <= last[v]]
