"""The groups of a campaign dealt into Dask tasks (fuzzloc.campaign.chunks)."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzzloc.campaign import chunks


def _tasks(robots, levels=2):
    return [{"task": f"t{i}", "robots": n, "levels": [0.5] * levels} for i, n in enumerate(robots)]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(2, 60), max_size=300), st.one_of(st.none(), st.integers(1, 40)), st.integers(1, 64))
def test_every_task_once_in_order_within_the_bounds(robots, per_task, slots):
    todo = _tasks(robots)
    dealt = chunks.deal(todo, per_task, slots)
    assert [p for part in dealt for p in part] == todo  # each once, in order
    assert all(part for part in dealt)
    most = per_task or chunks.MAX_GROUPS_PER_TASK
    assert all(len(part) <= most for part in dealt)
    if per_task is None:  # a part over the work budget is one group alone
        assert all(len(part) == 1 or sum(map(chunks.work, part)) <= chunks.MAX_GROUPS_PER_TASK for part in dealt)
        if len(todo) >= chunks.TASKS_PER_WORKER * slots and max(robots) <= 10:
            assert len(dealt) >= chunks.TASKS_PER_WORKER * slots  # the workers finish together


@pytest.mark.parametrize("groups, slots, robots, expected", [
    (1000, 2, 10, 16),  # the bench's campaign: 63 Dask tasks of up to 16 groups
    (1000, 2, 20, 2),  # 8 groups of 10 robots' work each
    (1000, 2, 30, 1),  # a group of 30 robots is a Dask task of its own
    (40, 2, 10, 2),  # few groups: 8 Dask tasks per worker first
    (5, 4, 4, 1),
])
def test_the_default_size(groups, slots, robots, expected):
    dealt = chunks.deal(_tasks([robots] * groups), None, slots)
    assert max(len(part) for part in dealt) == expected


def test_more_levels_are_more_work():
    assert max(map(len, chunks.deal(_tasks([10] * 1000, levels=10), None, 1))) == 3


def test_each_method_is_work():
    todo = [dict(p, methods=["fuzzloc", "gtsam"]) for p in _tasks([10] * 1000)]
    assert max(map(len, chunks.deal(todo, None, 1))) == 8


def test_the_variants_of_outliers_are_work():
    """A group of 10 robots tolerating one wrong distance runs 180 variants (14-19 times the time
    of one without: bench/outlier_work.py): a Dask task of its own, beside groups without outliers."""
    plain = _tasks([10] * 40)
    todo = [dict(p, measure="azimuth,distance", drop=0.0, noise="outlier" if i % 2 else "bounded")
            for i, p in enumerate(plain)]
    assert chunks.outlier_factor(todo[1]) == 19.0 and chunks.outlier_factor(todo[0]) == 1.0
    assert all(len(part) == 1 for part in chunks.deal(todo, None, 1) if any(p["noise"] == "outlier" for p in part))
    # past the limit of localize the variants are refused at once: no work
    assert chunks.outlier_factor(dict(todo[1], noise="outlier:2")) == 1.0
    assert chunks.outlier_factor(dict(todo[1], robots=6, noise="outlier:2")) == 178.0


class _Client:
    def __init__(self, threads=None, error=None):
        self.threads, self.error = threads, error

    def nthreads(self):
        if self.error:
            raise self.error
        return self.threads


def test_the_slots_of_a_cluster():
    """Threads, not processes; a scheduler that knows no worker yet (they may join) or does not
    answer is dealt as :data:`UNKNOWN_SLOTS` threads, so that later workers find tasks."""
    from fuzzloc.campaign.run import _slots

    assert _slots(_Client({"a": 2, "b": 2})) == 4
    assert _slots(_Client({"a": 8})) == 8
    assert _slots(_Client({})) == chunks.UNKNOWN_SLOTS
    assert _slots(_Client(error=OSError("gone"))) == chunks.UNKNOWN_SLOTS
    dealt = chunks.deal(_tasks([10] * 128), None, _slots(_Client({})))
    assert len(dealt) == 128  # one group each: 64 workers may come

