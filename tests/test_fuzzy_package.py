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


def _bits(a):
    """The doubles' bit patterns (nan made one pattern), to tell -0.0 from 0.0."""
    a = np.asarray(a, dtype=np.float64)
    return np.where(np.isnan(a), np.nan, a).view(np.int64)


def _plain_cut(cls, params, r):
    """A family's cut as the plain interval expression of its formula (eqs. 11, 12), one
    operation at a time, the reference of the stacked evaluation."""
    from fuzzloc.intervals import IntervalArray, log, sqrt

    def point(v):
        v = np.ascontiguousarray(np.broadcast_to(v, np.broadcast(*params, r).shape), dtype=np.float64)
        return IntervalArray.wrap(v, v.copy())

    rr = np.broadcast_to(r, np.broadcast(*params, r).shape)
    if cls is F.GaussianFN:
        a, s1, s2 = params
        t = sqrt(-2.0 * log(point(np.where(rr > 0, rr, 1.0))))
        lo = np.minimum((point(a) - point(s1) * t).lo, point(a).lo)
        hi = np.maximum((point(a) + point(s2) * t).hi, point(a).lo)
        lo = np.where((s1 == 0) | (rr == 1), a, np.where(rr > 0, lo, -np.inf))
        hi = np.where((s2 == 0) | (rr == 1), a, np.where(rr > 0, hi, np.inf))
        return lo, hi
    a, b, c, d = params if cls is F.TrapezoidalFN else (params[0], params[1], params[1], params[2])
    lo = np.maximum((point(a) + (point(b) - point(a)) * point(rr)).lo, a)
    hi = np.minimum((point(d) - (point(d) - point(c)) * point(rr)).hi, d)
    return (np.where(rr == 0, a, np.where(rr == 1, b, lo)), np.where(rr == 0, d, np.where(rr == 1, c, hi)))


@pytest.mark.parametrize("cls", [F.GaussianFN, F.TriangularFN, F.TrapezoidalFN])
def test_the_stacked_family_cut_gives_the_doubles_of_the_plain_interval_expression(cls, interval_backend):
    rng = np.random.default_rng(5)
    M = 3000
    scale = 10.0 ** rng.integers(-300, 300, M)
    levels = np.array([0.0, 1e-300, 0.1, 0.3, 0.5, 0.9, 1.0])[:, None]
    if cls is F.GaussianFN:
        a = np.where(rng.random(M) < 0.1, 0.0, rng.standard_normal(M) * scale)
        s = [np.where(rng.random(M) < 0.2, 0.0, np.abs(rng.standard_normal(M)) * scale) for _ in range(2)]
        params = (a, *s)
    else:
        x = np.sort(rng.standard_normal((4 if cls is F.TrapezoidalFN else 3, M)) * scale, axis=0)
        x[1:] = np.where(rng.random(x[1:].shape) < 0.2, x[:-1], x[1:])  # vertical sides
        x = np.where(rng.random(M) < 0.05, 0.0, x)  # all-zero numbers
        params = tuple(np.sort(x, axis=0))
    got = cls.family_cut(*params, levels)
    lo, hi = _plain_cut(cls, params, levels)
    assert np.array_equal(_bits(got.lo), _bits(lo)) and np.array_equal(_bits(got.hi), _bits(hi))


def test_entries_of_several_matrices_cut_in_one_computation_bit_for_bit():
    numbers = [cls(*p) for cls, ps in FAMILIES.items() for p in ps] + [F.from_cuts([0.5, 1], [0, 1], [3, 2])]
    mixed = FuzzyEntries.from_numbers(len(numbers), np.arange(len(numbers)), np.zeros(len(numbers), int), numbers)
    gauss = FuzzyEntries.from_numbers(3, [0, 1, 2], [1, 2, 0], [F.gfn(0.1, 0.2, 0.0), F.gfn(-3, 1, 2), F.gfn(0, 0, 0)])
    empty = FuzzyEntries.empty(4)
    parts = [gauss, mixed, empty, gauss]
    together = FuzzyEntries.cuts_of(parts, LEVELS)
    assert [c.shape for c in together] == [(len(LEVELS), len(p)) for p in parts]
    for p, c in zip(parts, together):
        alone = p.cuts(LEVELS)
        assert np.array_equal(_bits(c.lo), _bits(alone.lo)) and np.array_equal(_bits(c.hi), _bits(alone.hi))
    assert FuzzyEntries.cuts_of([], LEVELS) == []
    with pytest.raises(F.FuzzyNumberError, match=r"entry \(0, 1\) is gfn\(0.1, 0.2, 0\), whose support is unbounded"):
        FuzzyEntries.cuts_of([empty, gauss], np.array([0.0, 1.0]))


def _in_range_gauss_table(rng, M, levels, backend):
    """gfn parameters inside the compiled kernel's range, with its hard cases: zero spreads,
    peaks of either sign and of every size, exact products and exact cancellations ``a = s t``."""
    from fuzzloc.fuzzy.numbers import _gauss_factor
    from fuzzloc.intervals import IntervalArray

    a = rng.standard_normal(M) * 2.0 ** rng.integers(-400, 900, M)
    s = [np.abs(rng.standard_normal(M)) * 2.0 ** rng.integers(-470, 470, M) for _ in range(2)]
    for k in range(2):
        s[k][rng.random(M) < 0.1] = 0.0
        exact = rng.random(M) < 0.2  # a power of two: its products are exact
        s[k][exact] = 2.0 ** rng.integers(-400, 400, exact.sum())
    level = rng.integers(0, len(levels), M)
    with I_backend(backend):
        t_hi = _gauss_factor(levels, levels.shape).hi[0, :, 0]
        st = (IntervalArray(s[0]) * IntervalArray(t_hi[level])).hi  # the backend's upper bound of s1 t
    cancel = rng.random(M) < 0.2  # a - s1 t = 0 or a + s1 t = 0 at one level (exactly, with s1 t rounded up)
    a[cancel] = np.where(rng.random(cancel.sum()) < 0.5, 1.0, -1.0) * st[cancel]
    a[rng.random(M) < 0.05] = 0.0
    return a, s[0], s[1], t_hi


def I_backend(name):
    from fuzzloc.intervals import backend

    return backend(name)


def test_the_compiled_gauss_cut_gives_the_doubles_of_the_interval_expression(interval_backend):
    from fuzzloc.fuzzy import gauss_kernel
    from fuzzloc.fuzzy.numbers import _gauss_cut, _gauss_expression

    rng = np.random.default_rng(11)
    levels = np.array([0.0, 2.0**-1000, 1e-300, 0.01, 0.3, 0.5, 0.7, 0.9, 1 - 2.0**-53, 1.0])[:, None]
    for trial in range(4):
        a, s1, s2, t_hi = _in_range_gauss_table(rng, 5000, levels, interval_backend.name)
        t = _gauss_cut(a, s1, s2, levels)  # the compiled call, which must not decline here
        assert gauss_kernel.gauss_cuts(a, s1, s2, levels[:, 0], np.ones(len(levels)), interval_backend.name) is not None
        e = _gauss_expression(a, s1, s2, levels)
        assert np.array_equal(_bits(t.lo), _bits(e.lo)), f"trial {trial}: lower bounds differ"
        assert np.array_equal(_bits(t.hi), _bits(e.hi)), f"trial {trial}: upper bounds differ"
    # a - s1 t exactly 0 (an exact product): rounded down, 0 in crival and one step below 0 in numpy
    inner = (s1 > 0) & (levels > 0) & (levels < 1)
    assert (inner & (t.lo == (0.0 if interval_backend.name == "crival" else -5e-324))).any(), "no exact cancellation tried"


@pytest.mark.parametrize("bad", ["nan peak", "huge peak", "negative spread", "tiny spread", "level above 1"])
def test_the_compiled_gauss_cut_declines_out_of_its_range_and_the_expression_answers(bad):
    from fuzzloc.fuzzy import gauss_kernel
    from fuzzloc.fuzzy.numbers import _gauss_cut, _gauss_expression

    a, s1, s2 = np.array([1.0, 2.0, -3.0]), np.array([0.1, 0.0, 0.2]), np.array([0.3, 0.4, 0.0])
    levels = np.array([0.2, 0.6, 1.0])
    if bad == "nan peak":
        a[1] = np.nan
    elif bad == "huge peak":
        a[0] = 2.0**1001
    elif bad == "negative spread":
        s1[0] = -0.1
    elif bad == "tiny spread":
        s2[0] = 2.0**-500
    else:
        levels[-1] = 1.5
    assert gauss_kernel.gauss_cuts(a, s1, s2, levels, np.ones(3), "crival") is None
    with np.errstate(all="ignore"):
        got, want = _gauss_cut(a, s1, s2, levels[:, None]), _gauss_expression(a, s1, s2, levels[:, None])
    assert np.array_equal(_bits(got.lo), _bits(want.lo)) and np.array_equal(_bits(got.hi), _bits(want.hi))


def test_the_gauss_kernels_steps_are_numpys_nextafter_on_every_kind_of_double():
    from fuzzloc.fuzzy import gauss_kernel
    from fuzzloc.jit_internal import python_entry

    rng = np.random.default_rng(5)
    edges = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, -2.2250738585072014e-308, 1.0, -1.0,
             np.nextafter(1.0, 0.0), -np.nextafter(1.0, 0.0), 1.7976931348623157e308, -1.7976931348623157e308]
    spread = rng.standard_normal(4000) * 10.0 ** rng.integers(-320, 308, 4000)
    for x in np.concatenate([edges[:-2], spread[np.isfinite(spread)]]):
        assert _bits(np.float64(python_entry(gauss_kernel._next_up)(x))) == _bits(np.nextafter(x, np.inf)), x
        assert _bits(np.float64(python_entry(gauss_kernel._next_down)(x))) == _bits(np.nextafter(x, -np.inf)), x
    # the largest finite doubles step outward to the infinities, inward to their neighbours
    assert python_entry(gauss_kernel._next_up)(edges[-2]) == np.inf and python_entry(gauss_kernel._next_down)(edges[-1]) == -np.inf
    assert python_entry(gauss_kernel._next_down)(edges[-2]) == np.nextafter(edges[-2], 0.0)
