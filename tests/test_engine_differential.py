"""The compiled engine against the numpy reference engine, on random groups.

Any order of contraction reaches the same greatest fixed point of the same relations: the
compiled engine (queue propagation, in place) must keep the truth wherever the reference
does, and be at least as tight, within 1e-9 of the total width, when both run to
``rtol = 1e-9``, and no tighter than the reference by more than 1e-8 of it (the same fixed
point). Dense and sparse groups, every constraint set, missing entries, with and without the
pose relations (whose true poses are checked too). The compiled engine runs both ways: by its
queue alone (what it chooses for groups this small), and by sweeps first, then its queue (what it
chooses where variables are in many instances: ``propagate.SWEEP_MIN_INCIDENCE``).
"""

import contextlib
import json

import numpy as np
import pytest

import fuzzloc
from fuzzloc.engine import propagate
from fuzzloc.simulate import simulate, truth_contained
from test_guarantee import CONSTRAINT_SETS as GUARANTEE_SETS  # tests/ is on sys.path

CONSTRAINT_SETS = GUARANTEE_SETS  # every constraint set the guarantee test covers
SCENARIOS = 216  # 24 per constraint set: 16 dense, 4 dense with poses, 4 sparse with poses
LEVELS = (0.1, 0.3, 0.5)  # the measurements hold the truth up to r = 0.5
RTOL = 1e-9
SAME_FIXED_POINT = 1e-8  # how much tighter than the reference the compiled engine may end


def _scenario(seed, kind):
    rng = np.random.default_rng(20_000 + seed)
    family = "gfn" if seed % 3 else "tfn"
    spread = float(rng.choice([0.01, 0.05, 0.15]))
    if kind == "sparse":  # >= 30 robots, under half the pairs: stored on the measured pairs only
        n = int(rng.integers(30, 40))
        return simulate(n, seed=seed, family=family, angle_spread=spread, distance_spread=spread, truth_level=0.5,
                        sensing_range=float(rng.uniform(35.0, 50.0)))
    n = int(rng.integers(3, 10))
    drop = float(rng.choice([0.0, 0.1, 0.3]))
    return simulate(n, seed=seed, family=family, angle_spread=spread, distance_spread=spread, truth_level=0.5, drop=drop)


@contextlib.contextmanager
def sweeps_first():
    """Every level of the compiled engine contracted by sweeps before its queue, whatever its size."""
    saved = propagate.SWEEP_MIN_INCIDENCE
    propagate.SWEEP_MIN_INCIDENCE = 0
    try:
        yield
    finally:
        propagate.SWEEP_MIN_INCIDENCE = saved


def _total_width(cuts):
    return float(np.nansum(np.minimum(cuts.hi - cuts.lo, 1e6)))


def _compare(sc, constraints, poses, label):
    kw = dict(constraints=constraints, levels=LEVELS, rtol=RTOL, max_sweeps=2000)
    run = fuzzloc.localize if poses else fuzzloc.contract
    ref = run(sc, engine="reference", **kw)
    new = run(sc, engine="compiled", **kw)
    with sweeps_first():
        swept = run(sc, engine="compiled", **kw)
    for res, how in ((new, "queue"), (swept, "sweeps first")):
        _check(sc, ref, res, poses, f"{label}, {how}")
    return sum(_total_width(f.cuts) for f in new.matrices.values()) < sum(_total_width(f.cuts) for f in new.initial.values())


def _check(sc, ref, new, poses, label):
    assert new.status == ref.status, f"{label}: status {new.status} against the reference's {ref.status}"
    for res, name in ((ref, "reference"), (new, "compiled")):
        inside = truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()}, by_name=True,
                                 pairs=getattr(res, "pairs", None))
        for m, ok in inside.items():
            assert ok.all(), f"{label}: the {name} engine lost the truth in {m} at levels {np.array(LEVELS)[~ok]}"
        if poses:
            kept = res.truth_kept()
            assert kept.all(), f"{label}: the {name} engine lost the true poses at levels {np.array(LEVELS)[~kept]}"
    for group in ("matrices", "poses"):
        for k, f in getattr(ref, group).items():
            w_ref, w_new = _total_width(f.cuts), _total_width(getattr(new, group)[k].cuts)
            assert w_new <= w_ref * (1 + 1e-9) + 1e-12, f"{label}: {k} total width {w_new!r} > the reference's {w_ref!r}"
            # Two-sided: the same fixed point, so not much tighter either (an engine far tighter
            # than the other contracts by a relation the other lacks, or beyond its relations).
            # The widest gap seen on these groups: 2.7e-10 of the width.
            assert w_new >= w_ref * (1 - SAME_FIXED_POINT) - 1e-12, \
                f"{label}: {k} total width {w_new!r} < the reference's {w_ref!r} by over {SAME_FIXED_POINT} of it"


@pytest.mark.parametrize("block", range(len(CONSTRAINT_SETS)))
def test_compiled_engine_reaches_the_reference_fixed_point(block):
    constraints = CONSTRAINT_SETS[block]
    per_set = SCENARIOS // len(CONSTRAINT_SETS)
    contracted = 0
    for s in range(per_set):
        seed = block * per_set + s
        kind = "sparse" if s >= per_set - 4 else "dense"
        poses = s >= per_set - 8
        sc = _scenario(seed, kind)
        contracted += _compare(sc, constraints, poses, f"seed {seed}, {kind} n={sc.n}, {constraints}, poses={poses}")
    # Not vacuous: the relations do contract most groups.
    assert contracted > per_set // 2, f"{constraints}: only {contracted}/{per_set} groups contracted at all"


def test_compiled_engine_reports_an_empty_level(tmp_path):
    """Inconsistent data (d_12 > d_10 + d_02 at every level): reported per level, not a crash."""
    t = lambda a, b, c: {"tfn": [a, b, c]}  # noqa: E731
    far, near = t(9, 10, 11), t(0.9, 1, 1.1)
    D = [[None, near, near], [near, None, far], [near, far, None]]
    path = tmp_path / "bad.json"
    path.write_text(json.dumps({"format": "fuzzloc-scenario/1", "name": "bad", "n": 3, "distance": D}))
    sc = fuzzloc.load_scenario(path)
    ref = fuzzloc.contract(sc, ("dist",), LEVELS, engine="reference")
    new = fuzzloc.contract(sc, ("dist",), LEVELS, engine="compiled")
    with sweeps_first():
        swept = fuzzloc.contract(sc, ("dist",), LEVELS, engine="compiled")
    for res in (new, swept):
        assert res.status == ref.status == ["empty"] * len(LEVELS)
        for f in res.matrices.values():
            assert np.isnan(f.cuts.lo).all()
