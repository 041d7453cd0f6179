"""The shape of ``fuzzloc.fuzzy``: a package by concept, frozen number families, one cut each."""

import dataclasses

import numpy as np
import pytest

import fuzzloc.fuzzy as F
from fuzzloc.entries import FuzzyEntries

FAMILIES = {
    F.TriangularFN: [(-1.0, 3.0, 5.0), (0.0, 0.0, 2.5)],
    F.TrapezoidalFN: [(0.0, 1.0, 2.0, 3.0), (1.0, 1.0, 1.0, 4.0)],
    F.GaussianFN: [(0.5, 0.1, 0.3), (2.0, 0.0, 1.0)],
    F.CrispFN: [(2.0,), (-7.25,)],
    F.IntervalFN: [(-np.inf, 1.0), (0.0, 4.0)],
}
LEVELS = np.array([0.05, 0.2, 0.5, 0.9, 1.0])


def test_every_public_name_is_importable_from_the_package():
    names = ["FuzzyNumberError", "LevelError", "FuzzySet", "FuzzyNumber", "TriangularFN", "TrapezoidalFN",
             "GaussianFN", "CrispFN", "IntervalFN", "CutsFN", "FuzzyIntersection", "FuzzyUnion", "FuzzyArray",
             "tfn", "trap", "gfn", "crisp", "interval_fn", "from_cuts", "intersection", "union", "is_included",
             "is_subset", "includes", "hypograph", "hypograph_polygon", "INCLUSION_LEVELS", "check_levels"]
    assert sorted(F.__all__) == sorted(names)
    assert all(hasattr(F, n) for n in names)
    assert {F.tfn.__module__, F.is_included.__module__, F.FuzzyArray.__module__} == {
        "fuzzloc.fuzzy.numbers", "fuzzloc.fuzzy.ops", "fuzzloc.fuzzy.array"}


@pytest.mark.parametrize("cls", [*FAMILIES, F.CutsFN, F.FuzzyIntersection, F.FuzzyUnion])
def test_families_and_operations_are_frozen_dataclasses(cls):
    assert dataclasses.is_dataclass(cls) and cls.__dataclass_params__.frozen


@pytest.mark.parametrize("cls", list(FAMILIES))
def test_one_cut_method_per_family_gives_each_numbers_cut(cls):
    own = set(vars(cls))
    assert "family_cut" in own and "_cut" not in own and "_family_cut" not in own
    numbers = [cls(*p) for p in FAMILIES[cls]]
    with pytest.raises(dataclasses.FrozenInstanceError):
        numbers[0].__setattr__(dataclasses.fields(cls)[0].name, 0.0)
    columns = np.array([n.params for n in numbers]).T
    together = cls.family_cut(*columns, LEVELS[:, None])  # (L, numbers) in one call
    for k, n in enumerate(numbers):
        alone = n.cut(LEVELS)
        assert np.array_equal(together.lo[:, k], alone.lo) and np.array_equal(together.hi[:, k], alone.hi)


def test_entries_cut_through_the_family_cut_bit_for_bit():
    numbers = [cls(*p) for cls, ps in FAMILIES.items() for p in ps] + [F.from_cuts([0.5, 1], [0, 1], [3, 2])]
    e = FuzzyEntries.from_numbers(len(numbers), np.arange(len(numbers)), np.zeros(len(numbers), int), numbers)
    c = e.cuts(LEVELS)
    for k in range(len(e)):
        alone = e.number(k).cut(LEVELS)
        assert np.array_equal(c.lo[:, k], alone.lo, equal_nan=True) and np.array_equal(c.hi[:, k], alone.hi, equal_nan=True)
