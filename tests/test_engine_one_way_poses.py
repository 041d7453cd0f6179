"""One pose relation per unordered pair (``problem._pose_rows``): as tight as both.

With ``az`` and ``dist`` among the constraints, the pose relation of ``(j, i)`` states what that of
``(i, j)`` does, provided the antipodal relation carries each azimuth to the other direction. It
cannot when one azimuth is not measured (``[-π, π]``) and the other, plus π, crosses ±π: so the
kept direction is the one whose azimuth is measured, and both are kept where neither is (found by
two hunts: a robot due south of another, the 10 times wider box below).
"""

import json

import numpy as np
import pytest

import fuzzloc
from fuzzloc.engine import problem as P
from fuzzloc.simulate import simulate

CONSTRAINTS = ("az", "dist", "azdist")
LEVELS = (0.2, 0.5)  # the cuts hold the truth up to 0.5


def _pose_width(r):
    return sum(float(np.nansum(r.poses[k].cuts.hi - r.poses[k].cuts.lo)) for k in ("x", "y"))


def _both_ways(monkeypatch):
    monkeypatch.setattr(P, "_one_way_poses", lambda constraints, pose_matrices: False)
    P._CACHE.clear()


def test_a_robot_due_south_measured_one_way_is_boxed_as_tightly_as_by_the_reference(tmp_path):
    """Robot 1, 1 m south of robot 0, measures the azimuth to it (north, 0 rad); robot 0 the distance."""
    path = tmp_path / "south.json"
    path.write_text(json.dumps({
        "format": "fuzzloc-scenario/1", "n": 2,
        "azimuth": [[None, None], [{"interval": [-0.1, 0.1]}, None]],
        "distance": [[None, {"interval": [0.9, 1.1]}], [None, None]],
        "truth": {"x": [0.0, 0.0], "y": [0.0, -1.0]}}))
    sc = fuzzloc.load_scenario(path)
    kw = dict(constraints=("az", "dist"), levels=(0.5,), reference=0, pose_matrices=("azimuth", "distance"))
    new, ref = (fuzzloc.localize(sc, engine=e, **kw) for e in ("compiled", "reference"))
    assert new.truth_kept().all() and ref.truth_kept().all()
    for k in ("x", "y"):
        np.testing.assert_allclose(new.poses[k].cuts.lo, ref.poses[k].cuts.lo, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(new.poses[k].cuts.hi, ref.poses[k].cuts.hi, rtol=1e-9, atol=1e-12)
    assert new.poses["y"].cuts.hi[0, 1] < -0.85  # south of robot 0, not the whole disc


def _groups(block):
    for seed in range(block * 10, block * 10 + 10):
        rng = np.random.default_rng(seed)
        drop = float(rng.choice([0.1, 0.3, 0.5]))
        if seed % 5 == 0:  # sparse: stored on the measured pairs, some measured one way only
            yield seed, simulate(int(rng.integers(30, 36)), seed=seed, measure=["azimuth", "distance"], truth_level=0.5,
                                 sensing_range=45.0, drop=drop)
        else:
            yield seed, simulate(int(rng.integers(3, 12)), seed=seed, measure=["azimuth", "distance"], truth_level=0.5,
                                 drop=drop)


@pytest.mark.parametrize("block", range(3))
def test_one_way_poses_are_as_tight_as_both_ways_with_missing_entries(block, monkeypatch):
    kw = dict(constraints=CONSTRAINTS, levels=LEVELS, threads=1, rtol=1e-9, max_sweeps=2000)  # both at their fixed point
    one = {}
    for seed, sc in _groups(block):
        r = fuzzloc.localize(sc, **kw)
        assert r.truth_kept().all(), f"seed {seed}: the truth lost"
        one[seed] = _pose_width(r)
    _both_ways(monkeypatch)
    try:
        for seed, sc in _groups(block):
            both = _pose_width(fuzzloc.localize(sc, **kw))
            assert one[seed] <= both * (1 + 1e-9) + 1e-12, f"seed {seed}: one way {one[seed]!r} wider than both {both!r}"
    finally:
        P._CACHE.clear()


def test_the_kept_direction_is_the_measured_one_and_both_where_neither_is():
    sc = simulate(4, seed=3, measure=["azimuth", "distance"], truth_level=0.5)
    r = fuzzloc.localize(sc, constraints=CONSTRAINTS, levels=(0.5,))
    pairs = r.pairs if getattr(r, "pairs", None) is not None else None
    from fuzzloc.pairs import all_pairs
    from fuzzloc.intervals import IntervalArray

    pairs = all_pairs(4) if pairs is None else pairs
    E = len(pairs)
    lo, hi = np.full((1, E), -0.1), np.full((1, E), 0.1)
    whole = lambda e: (lo.__setitem__((0, e), -np.pi), hi.__setitem__((0, e), np.pi))  # noqa: E731
    half = np.flatnonzero(np.arange(E) < pairs.rev)
    a, b, c = half[:3]
    whole(a)  # (i, j) unmeasured: (j, i) kept
    whole(c), whole(pairs.rev[c])  # neither measured: both kept
    box = {"azimuth": IntervalArray.wrap(lo, hi, check=False), "distance": IntervalArray.wrap(lo + 1, hi + 1, check=False)}
    rows = set(P._pose_rows(CONSTRAINTS, pairs, box, ("azimuth", "distance")).tolist())
    assert pairs.rev[a] in rows and a not in rows
    assert b in rows and pairs.rev[b] not in rows
    assert c in rows and pairs.rev[c] in rows
    assert len(rows) == len(half) + 1
