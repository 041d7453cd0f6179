"""The groups of a campaign dealt into Dask tasks (fuzzloc.campaign.chunks)."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzzloc.campaign import chunks


def _tasks(robots, levels=2):
    return [{"task": f"t{i}", "robots": n, "levels": [0.5] * levels} for i, n in enumerate(robots)]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.integers(2, 60), max_size=300), st.one_of(st.none(), st.integers(1, 40)), st.integers(1, 64))
def test_every_task_once_in_order_within_the_bounds(robots, per_task, workers):
    todo = _tasks(robots)
    dealt = chunks.deal(todo, per_task, workers)
    assert [p for part in dealt for p in part] == todo  # each once, in order
    assert all(part for part in dealt)
    most = per_task or chunks.MAX_GROUPS_PER_TASK
    assert all(len(part) <= most for part in dealt)
    if per_task is None:  # a part over the work budget is one group alone
        assert all(len(part) == 1 or sum(map(chunks.work, part)) <= chunks.MAX_GROUPS_PER_TASK for part in dealt)
        if len(todo) >= chunks.TASKS_PER_WORKER * workers and max(robots) <= 10:
            assert len(dealt) >= chunks.TASKS_PER_WORKER * workers  # the workers finish together


@pytest.mark.parametrize("groups, workers, robots, expected", [
    (1000, 2, 10, 16),  # the bench's campaign: 63 Dask tasks of up to 16 groups
    (1000, 2, 20, 2),  # 8 groups of 10 robots' work each
    (1000, 2, 30, 1),  # a group of 30 robots is a Dask task of its own
    (40, 2, 10, 2),  # few groups: 8 Dask tasks per worker first
    (5, 4, 4, 1),
])
def test_the_default_size(groups, workers, robots, expected):
    dealt = chunks.deal(_tasks([robots] * groups), None, workers)
    assert max(len(part) for part in dealt) == expected


def test_more_levels_are_more_work():
    assert max(map(len, chunks.deal(_tasks([10] * 1000, levels=10), None, 1))) == 3
