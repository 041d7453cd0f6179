"""Contractor laws: contraction, completeness, idempotence at the fixed point, nestedness."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzzloc import intervals as I
from fuzzloc.constraints import Symmetric
from fuzzloc.contractors import (
    Contractor,
    Composition,
    FunctionContractor,
    fixpoint,
    lift,
    widths_changed,
)
from fuzzloc.fuzzy import FuzzyArray
from fuzzloc.reverse import bwd_add, bwd_mul


def sum_contractor():
    """x + y = z and x * y = w, forward-backward, on boxes of arrays (any shape)."""

    def fb(box):
        x, y, z, w = box["x"], box["y"], box["z"], box["w"]
        z = I.intersect(z, x + y)
        x, y = bwd_add(z, x, y)
        w = I.intersect(w, x * y)
        x, y = bwd_mul(w, x, y)
        return {"x": x, "y": y, "z": z, "w": w}

    return FunctionContractor(fb, ("x", "y", "z", "w"), name="sum_and_product")


def random_box(rng, shape):
    """A random box around small integers x, y, x + y, x * y (exact in floats): (box, point)."""
    x = rng.integers(-20, 20, shape).astype(float)
    y = rng.integers(-20, 20, shape).astype(float)
    point = {"x": x, "y": y, "z": x + y, "w": x * y}
    box = {k: I.IntervalArray(v - rng.uniform(0, 10, shape), v + rng.uniform(0, 10, shape)) for k, v in point.items()}
    return box, point


@settings(max_examples=150, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_fixpoint_contracts_and_keeps_solutions(seed):
    box, point = random_box(np.random.default_rng(seed), (4, 3))
    ctc = sum_contractor()
    # (x + y = z with x y = w can converge geometrically slowly: a practical tolerance.)
    out, info = fixpoint(ctc, box, rtol=1e-3, max_sweeps=10_000)
    for k in box:
        assert I.is_subset(out[k], box[k]).all(), k  # contraction
        assert I.contains(out[k], point[k]).all(), k  # completeness
    assert info.converged and info.sweeps >= 1
    # Idempotence at the fixed point: one more application changes nothing beyond the tolerance.
    again = ctc(out)
    assert not widths_changed(out, again, rtol=1e-3, atol=0.0)


def test_fixpoint_stops_on_widths_not_volume():
    """A degenerate component (volume 0) must not stop the iteration before the others converge."""
    box = {
        "x": I.IntervalArray(0.0, 10.0),
        "y": I.IntervalArray(2.0, 2.0),  # degenerate
        "z": I.IntervalArray(3.0, 4.0),
        "w": I.IntervalArray(-100.0, 100.0),
    }
    out, info = fixpoint(sum_contractor(), box)
    assert float(out["x"].lo) == pytest.approx(1.0) and float(out["x"].hi) == pytest.approx(2.0)
    assert float(out["w"].lo) == pytest.approx(2.0) and float(out["w"].hi) == pytest.approx(4.0)
    assert info.sweeps >= 2


def test_fixpoint_reports_empty_per_level():
    # level 0 consistent, level 1 inconsistent (x + y = z impossible)
    box = {
        "x": I.IntervalArray([0.0, 0.0], [1.0, 1.0]),
        "y": I.IntervalArray([0.0, 0.0], [1.0, 1.0]),
        "z": I.IntervalArray([0.5, 5.0], [1.5, 6.0]),
        "w": I.IntervalArray([-9.0, -9.0], [9.0, 9.0]),
    }
    out, info = fixpoint(sum_contractor(), box)
    assert not I.is_empty(out["x"])[0]
    for k in out:
        assert I.is_empty(out[k])[1], k  # the whole level is emptied


def test_fixpoint_sweep_limit():
    out, info = fixpoint(sum_contractor(), random_box(np.random.default_rng(1), (3,))[0], max_sweeps=1)
    assert info.sweeps == 1


def test_composition_contracts_in_the_order_written():
    calls = []

    class Tag(Contractor):
        def __init__(self, name):
            self.name = name

        def contract(self, box):
            calls.append(self.name)
            return dict(box)

    a, b, c = Tag("a"), Tag("b"), Tag("c")
    (a & b & c)({"x": I.IntervalArray(0.0, 1.0)})
    assert calls == ["a", "b", "c"]
    assert isinstance(a & b, Composition) and len((a & b & c).contractors) == 3
    calls.clear()
    (b & a)({"x": I.IntervalArray(0.0, 1.0)})  # a ∘ b (eq. 24): b first
    assert calls == ["b", "a"]


def test_function_contractor_cannot_enlarge():
    c = FunctionContractor(lambda box: {"x": I.IntervalArray(-100.0, 100.0)}, ("x",))
    out = c({"x": I.IntervalArray(0.0, 1.0)})
    assert float(out["x"].lo) == 0.0 and float(out["x"].hi) == 1.0


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_lifted_contractor_keeps_nestedness_and_truth(seed):
    """Lifting to all levels at once: nested output cuts, the truth kept where the input held it."""
    rng = np.random.default_rng(seed)
    L, n = 6, 4
    levels = np.linspace(0.0, 1.0, L)
    truth = rng.uniform(-3, 3, (n, n))
    truth = (truth + truth.T) / 2  # a symmetric matrix: a solution of C_sym
    # Nested cuts around the truth that hold it at every level: widths shrinking with r.
    w_lo = rng.uniform(0.1, 2, (n, n)) * (1.2 - levels)[:, None, None]
    w_hi = rng.uniform(0.1, 2, (n, n)) * (1.2 - levels)[:, None, None]
    cuts = I.IntervalArray(truth - w_lo, truth + w_hi)
    f = FuzzyArray(levels, cuts)
    assert f.is_nested().all()
    out = lift(Symmetric("matrix"), rtol=0.0)({"matrix": f})["matrix"]
    assert out.is_nested().all()
    assert I.contains(out.cuts, truth).all()
    assert I.is_subset(out.cuts, cuts).all()
    # Exactly the intersection with the transpose: C_sym is minimal.
    exact = I.intersect(cuts, cuts.swapaxes(-1, -2))
    assert np.array_equal(out.cuts.lo, exact.lo) and np.array_equal(out.cuts.hi, exact.hi)


def test_lift_requires_common_levels():
    a = FuzzyArray(np.array([0.5, 1.0]), I.IntervalArray(np.zeros((2, 2, 2)), np.ones((2, 2, 2))))
    b = FuzzyArray(np.array([0.4, 1.0]), I.IntervalArray(np.zeros((2, 2, 2)), np.ones((2, 2, 2))))
    with pytest.raises(ValueError, match="same levels"):
        lift(Symmetric("a"))({"a": a, "b": b})


def test_example2_table2_against_the_printed_table():
    """The paper's Table 2 (alpha_13 by C_az), from the printed 2-decimal matrix: every bound within
    0.0031 of the printed one (docs/paper-notes.md, D6: the paper computed from unrounded
    parameters), the left bound raised by the contraction as printed, the right one kept, and r = 1
    empty (the printed crisp azimuths are inconsistent: alpha_13 = 1.5, alpha_31 + pi = 1.5016)."""
    import fuzzloc
    from fuzzloc.demo import TABLE2_LEVELS, TABLE2_PRINTED, find_data

    sc = fuzzloc.load_scenario(find_data("paper-examples-2-3.json"))
    res = fuzzloc.contract(sc, constraints=("az",), levels=TABLE2_LEVELS)
    before, after = res.initial["azimuth"].cuts[:, 0, 2], res.matrices["azimuth"].cuts[:, 0, 2]
    bounds = lambda text: [float(x) for x in text.strip("[]").split(",")]  # noqa: E731
    for l, (r, printed_before, printed_after) in enumerate(TABLE2_PRINTED[:-1]):
        assert r == TABLE2_LEVELS[l]
        for got, printed in ((before, printed_before), (after, printed_after)):
            assert np.allclose([got.lo[l], got.hi[l]], bounds(printed), rtol=0, atol=0.0031), (r, got[l], printed)
        assert after.lo[l] > before.lo[l] + 0.02 and after.hi[l] == before.hi[l]
    assert res.status[:-1] == ["ok"] * 4 and res.status[-1] == "empty"


def test_example1_table1_exact():
    """The paper's Table 1: S21 = tfn(-1,3,5) ∩ S12 = tfn(1,3,4), at r = 0, 0.2, ..., 1."""
    import fuzzloc
    from fuzzloc.demo import find_data

    sc = fuzzloc.load_scenario(find_data("paper-example-1.json"))
    levels = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    res = fuzzloc.contract(sc, constraints=("sym",), levels=levels)
    s21 = res.matrices["matrix"].cuts[:, 1, 0]
    printed = [(1, 4), (1.4, 3.8), (1.8, 3.6), (2.2, 3.4), (2.6, 3.2), (3, 3)]
    for l, (lo, hi) in enumerate(printed):
        r = levels[l]
        # The exact cut of tfn(1,3,4) at the float level r, enclosed, within a few ulps of print.
        exact_lo, exact_hi = 1 + 2 * r, 4 - r
        assert s21.lo[l] <= exact_lo <= s21.hi[l] and s21.lo[l] <= exact_hi <= s21.hi[l]
        assert s21.lo[l] == pytest.approx(lo, abs=1e-14) and s21.hi[l] == pytest.approx(hi, abs=1e-14)
    assert res.status == ["ok"] * 6
    # The other entries are unchanged where they were already symmetric-consistent.
    s12 = res.matrices["matrix"].cuts[:, 0, 1]
    assert np.array_equal(s12.lo, s21.lo) and np.array_equal(s12.hi, s21.hi)
