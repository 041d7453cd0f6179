"""The IEEE 1788 ITF1788 test vectors, run against the compiled primitives (fuzzloc.engine)
and, for the operations they have, the numpy IntervalArray backends (fuzzloc.intervals,
fuzzloc.reverse).

Each vector's expected result is the tightest double interval; the result must contain it
(an enclosure: no violation is tolerated) and must be canonical. The exact operations
(``pos``, ``neg``, ``intersection``, ``convexHull``, ``isEmpty``) must give it exactly, and
every other result must be within a few doubles of it except where the design gives a
wider answer on purpose (``sin``/``cos``/``tan`` beyond ``TRIG_SAFE_MAX``, the whole line
around a pole of ``tan``, ``atan2`` of a box holding the origin, the reverse projections'
period slack): those vectors are counted apart. Decorated vectors (``_com`` ...,
``[nai]``) are skipped: fuzzloc has bare intervals only.

The vectors live outside the repository (``../shared/data/itf1788``, or the folder named by
``FUZZLOC_ITF1788``); without them the module is skipped.
"""

from __future__ import annotations

import math
import os
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from _exact import MP, mpf, ulps  # noqa: E402  (tests/ is on sys.path)
from _itl import Interval, parse_dir, parse_text  # noqa: E402


def _itf_dir() -> Path:
    env = os.environ.get("FUZZLOC_ITF1788", "").strip()
    if env:
        return Path(env)
    return Path(__file__).resolve().parents[1].parent / "shared" / "data" / "itf1788"


ITF_DIR = _itf_dir()
if not ITF_DIR.is_dir() or not any(ITF_DIR.glob("*.itl")):
    pytest.skip(
        f"the ITF1788 test vectors are not at {ITF_DIR} (set FUZZLOC_ITF1788 to their folder)",
        allow_module_level=True,
    )

from fuzzloc import intervals as I  # noqa: E402
from fuzzloc import reverse as R  # noqa: E402
from fuzzloc.engine import arith as EA  # noqa: E402
from fuzzloc.engine import reverse as ER  # noqa: E402
from fuzzloc.engine import rounding as RO  # noqa: E402
from fuzzloc.jit_internal import python_entries  # noqa: E402

# the compiled primitives have no Python entry of their own (fuzzloc.jit_internal)
EA = python_entries(EA)
ER = python_entries(ER)
RO = python_entries(RO)

INF, NAN = math.inf, math.nan
ALL = parse_dir(ITF_DIR)
BARE = [v for v in ALL if not v.error and not v.decorated]


def _f(iv):
    return float(iv[0]), float(iv[1])


def _e(*ivs):
    """Float bounds of the interval arguments, flattened, for a compiled call."""
    out = []
    for iv in ivs:
        out += [float(iv.lo), float(iv.hi)]
    return out


ENTIRE = Interval(-INF, INF)

# The compiled engine: ITL operation -> f(interval arguments) -> result (lo, hi), or a bool.
ENGINE = {
    "pos": lambda a: EA.canon(*_e(a)),
    "neg": lambda a: EA.neg(*_e(a)),
    "add": lambda a, b: EA.add(*_e(a, b)),
    "sub": lambda a, b: EA.sub(*_e(a, b)),
    "mul": lambda a, b: EA.mul(*_e(a, b)),
    "div": lambda a, b: EA.div(*_e(a, b)),
    "recip": lambda a: EA.div(1.0, 1.0, *_e(a)),
    "sqr": lambda a: EA.sqr(*_e(a)),
    "sqrt": lambda a: EA.sqrt(*_e(a)),
    "sin": lambda a: EA.sin(*_e(a)),
    "cos": lambda a: EA.cos(*_e(a)),
    "tan": lambda a: EA.tan(*_e(a)),
    "asin": lambda a: EA.asin(*_e(a)),
    "acos": lambda a: EA.acos(*_e(a)),
    "atan2": lambda y, x: EA.atan2(*_e(y, x)),
    "intersection": lambda a, b: EA.meet(*_e(a, b)),
    "convexHull": lambda a, b: EA.join(*_e(a, b)),
    "isEmpty": lambda a: bool(EA.is_empty(*_e(a))),
    # Reverse operations: IEEE 1788 mulRev(b, c, x) = hull {x in X : b x = c, b in B, c in C}.
    "mulRev": lambda b, c: ER.mul_rev(*_e(b, c, ENTIRE)),
    "mulRevTen": lambda b, c, x: ER.mul_rev(*_e(b, c, x)),
    "mulRevToPair": lambda b, c: ER.mul_rev(*_e(b, c, ENTIRE)),  # encloses the hull of the pair
    "sqrRev": lambda c: ER.bwd_sqr(*_e(c, ENTIRE)),
    "sqrRevBin": lambda c, x: ER.bwd_sqr(*_e(c, x)),
    "sinRev": lambda c: ER.bwd_sin(*_e(c, ENTIRE)),
    "sinRevBin": lambda c, x: ER.bwd_sin(*_e(c, x)),
    "cosRev": lambda c: ER.bwd_cos(*_e(c, ENTIRE)),
    "cosRevBin": lambda c, x: ER.bwd_cos(*_e(c, x)),
}
EXACT_OPS = {"pos", "neg", "intersection", "convexHull", "isEmpty"}

# At least this many bare vectors per operation in the ITF1788 files (they hold more: a
# smaller count means the files or the reader lost some, and the test could pass vacuously).
MIN_VECTORS = {
    "pos": 10, "neg": 18, "add": 100, "sub": 130, "mul": 270, "div": 490, "recip": 25, "sqr": 50, "sqrt": 50,
    "sin": 200, "cos": 120, "tan": 180, "asin": 50, "acos": 50, "atan2": 220, "intersection": 35,
    "convexHull": 45, "isEmpty": 14, "mulRev": 170, "mulRevTen": 5, "mulRevToPair": 170, "sqrRev": 10,
    "sqrRevBin": 11, "sinRev": 6, "sinRevBin": 20, "cosRev": 6, "cosRevBin": 21,
    "absRev": 9, "absRevBin": 30, "abs": 20, "min": 15, "max": 15, "exp": 50, "log": 50,
    "wid": 15, "mag": 15, "rad": 8, "mid": 20, "isMember": 30, "subset": 50, "pown": 150,
}
assert set(ENGINE) <= set(MIN_VECTORS)

# Doubles a result may exceed the tightest bound by (outward steps of Rump et al.: 1 or 2
# doubles each; libm faithful, stepped LIBM_ULPS / ATAN2_ULPS times).
_ARITH = 2
_LIBM = 2 * RO.LIBM_ULPS + 2
_ATAN2 = 2 * RO.ATAN2_ULPS + 2
SLACK = {
    "add": _ARITH, "sub": _ARITH, "mul": _ARITH, "div": _ARITH, "recip": _ARITH, "sqr": _ARITH, "sqrt": _ARITH,
    "sin": _LIBM, "cos": _LIBM, "tan": _LIBM, "asin": _LIBM, "acos": _LIBM, "atan2": _ATAN2,
    "mulRev": 2 * _ARITH, "mulRevTen": 2 * _ARITH, "mulRevToPair": 2 * _ARITH, "sqrRev": 2 * _ARITH,
    "sqrRevBin": 2 * _ARITH, "exp": _LIBM, "log": _LIBM,
}
# The periodic reverse projections: a relative slack (see _periodic_tight).
PERIODIC_OPS = {"sinRev", "sinRevBin", "cosRev", "cosRevBin"}


def vectors(op):
    return [v for v in BARE if v.op == op]


def _result_interval(res):
    lo, hi = (float(t) for t in res)
    return lo, hi


def _canonical(lo, hi):
    if math.isnan(lo) or math.isnan(hi):
        return math.isnan(lo) and math.isnan(hi)
    return lo <= hi and lo != INF and hi != -INF


def _expected(vec):
    """The expected result as bounds (mulRevToPair: the hull of its two intervals)."""
    if vec.op == "mulRevToPair":
        a, b = vec.expected
        if a.empty:
            return b.bounds
        if b.empty:
            return a.bounds
        return min(a.lo, b.lo), max(a.hi, b.hi)
    (want,) = vec.expected
    return want if isinstance(want, bool) else want.bounds


def _magnitude(vec):
    return max([abs(b) for iv in vec.args for b in (iv.lo, iv.hi) if math.isfinite(b)] + [0.0])


def _near_tan_pole(a, b):
    """Whether [a, b] (finite) comes within the slack of arith's period test of a pole of tan."""
    mag = max(abs(a), abs(b), 1.0)
    slack = 2 * math.pi * (2.0**-40 + 2.0**-50 * mag) * 1.01
    with MP.workprec(350 + int(math.log2(mag))):
        k = MP.floor(mpf(a) / MP.pi - mpf(0.5))  # the pole (k + 1/2) pi just below a
        poles = [(k + j + mpf(0.5)) * MP.pi for j in (0, 1)]
        return any(mpf(a) - slack <= p <= mpf(b) + slack for p in poles)


def _loose_by_design(op, vec, got, want):
    """Whether a result is wider than a few doubles by design (still an enclosure)."""
    mag = _magnitude(vec)
    if op in ("sin", "cos") and mag > RO.TRIG_SAFE_MAX:
        return got == (-1.0, 1.0)  # far out: [-1, 1], by design
    if op == "tan" and got == (-INF, INF):
        (a,) = vec.args
        return mag > RO.TRIG_SAFE_MAX or _near_tan_pole(a.lo, a.hi)  # far out, or a pole within the slack
    if op == "atan2":
        (y, x) = vec.args
        if x.lo <= 0 <= x.hi and y.lo <= 0 <= y.hi:
            return got == (-RO.PI_HI, RO.PI_HI)  # a box holding the origin: every angle
    return False


def _periodic_tight(vec, got, want):
    """The periodic projections: within the relative slack (2^-50, a little more for the
    asin / acos steps) of the period index of a bound."""
    tol = 2.0**-44 * max(_magnitude(vec), 8.0)
    return all((math.isinf(w) and g == w) or abs(g - w) <= tol for g, w in zip(got, want))


def check_vector(op, vec, got):
    """Problems of one result (an empty list when it is right)."""
    want = _expected(vec)
    if isinstance(want, bool):
        return [] if got == want else [f"{vec.where()}: got {got}"]
    lo, hi = got
    if not _canonical(lo, hi):
        return [f"{vec.where()}: not canonical: [{lo!r}, {hi!r}]"]
    wl, wh = want
    if math.isnan(wl):
        return []  # the empty set is in every result (see check_tightness for emptiness)
    if math.isnan(lo) or not (lo <= wl and wh <= hi):
        return [f"{vec.where()}: got [{lo!r}, {hi!r}], does not contain [{wl!r}, {wh!r}]"]
    return []


def tightness(op, vec, got):
    """'exact', 'tight' (within SLACK doubles), 'by design' (loose on purpose) or 'loose'."""
    want = _expected(vec)
    if isinstance(want, bool) or (got[0] == want[0] and got[1] == want[1]):
        return "exact"
    if math.isnan(want[0]) and math.isnan(got[0]):
        return "exact"
    if math.isnan(want[0]) or math.isnan(got[0]):
        return "by design" if _loose_by_design(op, vec, got, want) else "loose"
    slack = SLACK.get(op, 0)
    if ulps(got[0], want[0]) <= slack and ulps(got[1], want[1]) <= slack:
        return "tight"
    if op in PERIODIC_OPS and _periodic_tight(vec, got, want):
        return "tight"
    return "by design" if _loose_by_design(op, vec, got, want) else "loose"


def _run_engine(op):
    out = []
    for vec in vectors(op):
        res = ENGINE[op](*vec.args)
        out.append((vec, res if isinstance(res, bool) else _result_interval(res)))
    return out


# ---------------------------------------------------------------- the reader


def test_itl_files_read_without_error():
    """Every statement of every file is read (a statement the reader fails on would be lost)."""
    bad = [f"{v.where()}: {v.error}" for v in ALL if v.error]
    assert not bad, "\n".join(bad[:20])
    assert len(ALL) > 9000, len(ALL)
    assert len(BARE) > 5000, len(BARE)


def test_reader_on_a_sample():
    text = """/* a header */
    testcase t1 {
        add [1.0, 0x1.8p1] [-infinity,+2] = [-infinity, 0X1.4P+2]; // a comment
        sqrRevBin [empty] [0.1] = [empty]_trv signal Possibly;
        atan2 [entire]/* inline */[-0.0, 0.0] = [nai];
        overlap [1.0, 2.0] [3.0, 4.0] = before;
        dot_nearest {1.0, 2.0} {3.0, NaN} = NaN;
    }"""
    vs = parse_text(text, "sample.itl")
    assert [v.op for v in vs] == ["add", "sqrRevBin", "atan2", "overlap", "dot_nearest"]
    assert [v.line for v in vs] == [3, 4, 5, 6, 7] and not any(v.error for v in vs)
    add, rev, at2, ov, dot = vs
    assert [a.bounds for a in add.args] == [(1.0, 3.0), (-INF, 2.0)] and add.expected[0].bounds == (-INF, 5.0)
    assert not add.decorated and rev.decorated and rev.signal == "Possibly" and at2.decorated
    assert rev.args[0].empty and rev.args[1].bounds == (0.1, 0.1)
    assert at2.args[0].bounds == (-INF, INF) and math.copysign(1.0, at2.args[1].lo) == -1.0
    assert ov.expected == ["before"] and dot.args[0] == [1.0, 2.0] and math.isnan(dot.expected[0])
    assert parse_text("testcase t { add [2.0, 1.0] [1.0, 1.0] = [1.0, 1.0]; }")[0].error  # crossed bounds


def test_vector_counts():
    counts = Counter(v.op for v in BARE)
    short = {op: (counts[op], n) for op, n in MIN_VECTORS.items() if counts[op] < n}
    assert not short, f"operations with fewer bare vectors than expected (found, expected): {short}"


# ---------------------------------------------------------------- the compiled engine


@pytest.mark.parametrize("op", sorted(ENGINE))
def test_engine_encloses_itf1788(op):
    results = _run_engine(op)
    assert len(results) >= MIN_VECTORS[op], (op, len(results))
    problems = [p for vec, got in results for p in check_vector(op, vec, got)]
    assert not problems, f"{len(problems)} of {len(results)} {op} vectors violated:\n" + "\n".join(problems[:30])
    nonempty = [vec for vec, _ in results if not isinstance(_expected(vec), bool) and not math.isnan(_expected(vec)[0])]
    if op != "isEmpty":
        assert len(nonempty) >= max(1, MIN_VECTORS[op] // 3), (op, len(nonempty))


@pytest.mark.parametrize("op", sorted(ENGINE))
def test_engine_tightness_itf1788(op):
    """Exact operations are exact; the others within their slack of the tightest result,
    but for the vectors where the design is wider on purpose."""
    kinds = Counter()
    loose = []
    for vec, got in _run_engine(op):
        kind = tightness(op, vec, got)
        kinds[kind] += 1
        if kind == "loose" or (op in EXACT_OPS and kind != "exact"):
            loose.append(f"{vec.where()}: got {got}")
    assert not loose, f"{op}: {len(loose)} results wider than expected ({dict(kinds)}):\n" + "\n".join(loose[:30])
    # The exemptions stay exemptions: most vectors are tight.
    assert kinds["exact"] + kinds["tight"] >= 0.7 * sum(kinds.values()), (op, dict(kinds))


# ---------------------------------------------------------------- the numpy backends


def _ia(ivs):
    return I.IntervalArray(np.array([iv.lo for iv in ivs], dtype=float), np.array([iv.hi for iv in ivs], dtype=float))


def _cols(vecs, n):
    return [_ia([v.args[i] for v in vecs]) for i in range(n)]


NUMPY = {  # ITL operation -> (number of interval arguments, f(IntervalArray columns) -> IntervalArray)
    "pos": (1, lambda a: +a),
    "neg": (1, lambda a: -a),
    "add": (2, lambda a, b: a + b),
    "sub": (2, lambda a, b: a - b),
    "mul": (2, lambda a, b: a * b),
    "div": (2, lambda a, b: a / b),
    "recip": (1, lambda a: 1.0 / a),
    "sqr": (1, I.sqr),
    "sqrt": (1, I.sqrt),
    "exp": (1, I.exp),
    "log": (1, I.log),
    "sin": (1, I.sin),
    "cos": (1, I.cos),
    "tan": (1, I.tan),
    "asin": (1, I.asin),
    "acos": (1, I.acos),
    "atan2": (2, I.atan2),
    "abs": (1, I.abs),
    "min": (2, I.minimum),
    "max": (2, I.maximum),
    "intersection": (2, I.intersect),
    "convexHull": (2, I.hull),
    "mulRev": (2, lambda b, c: R.mul_rev(b, c, I.entire(b.shape))),
    "mulRevTen": (3, R.mul_rev),
    "mulRevToPair": (2, lambda b, c: R.mul_rev(b, c, I.entire(b.shape))),
    "sqrRev": (1, lambda c: R.bwd_sqr(c, I.entire(c.shape))),
    "sqrRevBin": (2, R.bwd_sqr),
    "absRev": (1, lambda c: R.bwd_abs(c, I.entire(c.shape))),
    "absRevBin": (2, R.bwd_abs),
    "sinRev": (1, lambda c: R.bwd_sin(c, I.entire(c.shape))),
    "sinRevBin": (2, R.bwd_sin),
    "cosRev": (1, lambda c: R.bwd_cos(c, I.entire(c.shape))),
    "cosRevBin": (2, R.bwd_cos),
}
assert set(NUMPY) <= set(MIN_VECTORS)


@pytest.mark.parametrize("op", sorted(NUMPY))
def test_numpy_backends_enclose_itf1788(interval_backend, op):
    """The same vectors through IntervalArray, once per kernel backend (numpy, crival)."""
    n, fn = NUMPY[op]
    vecs = vectors(op)
    assert len(vecs) >= MIN_VECTORS[op], (op, len(vecs))
    res = fn(*_cols(vecs, n))
    lo, hi = np.broadcast_to(res.lo, (len(vecs),)), np.broadcast_to(res.hi, (len(vecs),))
    problems = []
    for i, vec in enumerate(vecs):
        problems += check_vector(op, vec, (float(lo[i]), float(hi[i])))
    assert not problems, (
        f"{interval_backend.name}: {len(problems)} of {len(vecs)} {op} vectors violated:\n" + "\n".join(problems[:30])
    )


def test_numpy_is_empty_itf1788():
    vecs = vectors("isEmpty")
    assert len(vecs) >= MIN_VECTORS["isEmpty"]
    got = I.is_empty(_ia([v.args[0] for v in vecs]))
    assert [bool(g) for g in got] == [v.expected[0] for v in vecs]


# ---------------------------------------------------------------- numbers of an interval, sets, pown 2


def _exact_half_width(iv):
    from fractions import Fraction

    return (Fraction(iv.hi) - Fraction(iv.lo)) / 2


@pytest.mark.parametrize("op, fn", [("wid", I.width), ("mag", I.magnitude), ("mid", I.midpoint)])
def test_numbers_of_an_interval_itf1788(op, fn):
    """``width`` (hi - lo rounded up), ``magnitude`` and ``midpoint`` (rounded to nearest) give
    the IEEE 1788 numbers exactly, nan for the empty set."""
    vecs = vectors(op)
    assert len(vecs) >= MIN_VECTORS[op]
    got = fn(_ia([v.args[0] for v in vecs]))
    wrong = [f"{v.where()}: got {g!r}, expected {v.expected[0]!r}" for v, g in zip(vecs, got)
             if not (g == v.expected[0] or (math.isnan(g) and math.isnan(v.expected[0])))]
    assert not wrong, "\n".join(wrong)


def test_radius_itf1788_and_subnormal_widths():
    """``radius`` is at least half the width, exactly (IEEE 1788 ``rad`` is relative to its
    midpoint: not compared), and at most one double above it; subnormal widths too (the
    vectors hold none)."""
    vecs = [v for v in vectors("rad") if not v.args[0].empty and math.isfinite(v.args[0].hi - v.args[0].lo)]
    assert len(vecs) >= MIN_VECTORS["rad"] // 2
    tiny = 5e-324
    big = np.finfo(float).max  # a width past the largest double, whose half is one
    ivs = [v.args[0] for v in vecs] + [Interval(0.0, k * tiny) for k in range(1, 12)] + [Interval(-3 * tiny, 0.0)] \
        + [Interval(-big, big), Interval(-big, big / 3), Interval(-big / 2, big)]
    got = I.radius(_ia(ivs))
    for iv, r in zip(ivs, got):
        half = _exact_half_width(iv)
        assert r >= half and math.nextafter(float(r), -math.inf) < half, (iv, r)


@pytest.mark.parametrize("op", ["isMember", "subset"])
def test_set_relations_itf1788(op):
    vecs = vectors(op)
    assert len(vecs) >= MIN_VECTORS[op]
    if op == "isMember":
        got = [bool(I.contains(_ia([v.args[1]]), v.args[0])[0]) for v in vecs]
    else:
        got = [bool(b) for b in I.is_subset(_ia([v.args[0] for v in vecs]), _ia([v.args[1] for v in vecs]))]
    wrong = [f"{v.where()}: got {g}" for v, g in zip(vecs, got) if g != v.expected[0]]
    assert not wrong, "\n".join(wrong)


def test_pown_2_is_sqr_itf1788(interval_backend):
    """IEEE 1788 ``pown(x, 2)`` through ``sqr``, compiled and numpy: each result encloses the vector's."""
    vecs = [v for v in vectors("pown") if v.args[1] == 2]
    assert len(vecs) >= 10
    res = I.sqr(_ia([v.args[0] for v in vecs]))
    problems = []
    for i, vec in enumerate(vecs):
        problems += check_vector("sqr", vec, (float(res.lo[i]), float(res.hi[i])))
        problems += check_vector("sqr", vec, _result_interval(EA.sqr(*_e(vec.args[0]))))
    assert not problems, "\n".join(problems)


def test_engine_sin_point_itf1788():
    """``sin_point`` (the skip test's sine of one double) on the ``sin`` vectors of a point."""
    vecs = [v for v in vectors("sin") if v.args[0].lo == v.args[0].hi]
    assert len(vecs) >= 20
    problems = [p for v in vecs for p in check_vector("sin", v, _result_interval(EA.sin_point(float(v.args[0].lo))))]
    assert not problems, "\n".join(problems)


def test_atan2_keeps_the_origin_only_where_z_meets_the_turn():
    """The origin (any angle) is kept when ``Z`` meets ``[-π, π]``, and with no angle admissible
    nothing is (both implementations alike; a review found the docstrings said otherwise)."""
    for z, kept in (((0.1, 0.2), True), ((3.3, 3.6), False), ((-4.0, -3.5), False)):
        yl, yh, xl, xh = ER.bwd_atan2(*z, 0.0, 0.0, -1.0, 0.0)
        y, x = R.bwd_atan2(I.interval(*z), I.interval(0.0, 0.0), I.interval(-1.0, 0.0))
        for lo, hi in ((yl, yh), (xl, xh), (float(y.lo), float(y.hi)), (float(x.lo), float(x.hi))):
            assert (lo <= 0.0 <= hi) == kept and math.isnan(lo) == (not kept), (z, lo, hi)
