"""The guarantee on the configurations the random groups of ``test_guarantee`` never draw.

Degenerate and extreme geometry: collinear robots (on an axis: azimuths exactly 0 and pi),
robots 1e-9 .. 1e-3 apart and exactly coincident, coordinates of 1e-6 .. 1e9 and a 1e9
offset, azimuths at 0, ±pi/2, ±pi and an ulp around them, headings at ±pi, 0, ±pi/2 and the
smallest subnormal; measurements of every kind alone and together, with missing entries,
one way only, a robot measured by nobody, two disconnected subgroups, n = 2 and 3, dense
and sparse (n >= ``SPARSE_MIN_ROBOTS``); crisp, interval, triangular, trapezoidal and
two-spread gaussian numbers, spreads from 1e-10 rad to cuts of almost pi, peaks written
several turns away; levels 0 and 1; both engines, one and two threads, ``contract`` and
``localize`` (any reference robot). Every cut holds the exact value, with a margin of a few
ulps where it is not a double (``atan2``, ``hypot``, ``v + 2 pi k``), up to the truth level;
the contracted matrices and poses must keep it at every level up to there.
"""

import itertools
import math
from fractions import Fraction

import numpy as np
import pytest

import fuzzloc
from fuzzloc.angles import wrap_once
from fuzzloc.pairs import SPARSE_MIN_ROBOTS
from fuzzloc.scenario import ScenarioError, Truth
from fuzzloc.scenario_read import parse_scenario
from fuzzloc.solve import CONSTRAINTS
from fuzzloc.truth import exact_measurements, truth_contained

# The entries' peaks are written up to three turns away on purpose (``_entry``): radians, not degrees.
pytestmark = pytest.mark.filterwarnings("ignore::fuzzloc.errors.AngleUnitWarning")

GEOMETRIES = ("scaled", "offset", "collinear", "near", "coincident", "axis")
GROUPS = 30  # dense groups per geometry
KINDS = [("azimuth",), ("bearing",), ("distance",), ("azimuth", "distance"), ("bearing", "distance"),
         ("azimuth", "bearing", "distance"), ("azimuth", "bearing")]
PATTERNS = ("full", "drop", "oneway", "nobody", "split")
FAMILIES = ("tfn", "gfn", "trap", "interval", "crisp", "mix")
ANGLE_SPREADS = (1e-10, 1e-5, 0.01, 0.1, 0.4, 0.9)  # 0.9: cuts near pi wide at low levels
HEADINGS = (math.pi, -math.pi, math.nextafter(math.pi, 0), -math.nextafter(math.pi, 0), 0.0, 5e-324, -5e-324,
            math.pi / 2, -math.pi / 2, math.nextafter(math.pi / 2, 4))


def _grid(v, size):
    """Coordinates on a grid of 2^-40 of their scale: differences (the frames' offsets) are exact."""
    q = 2.0 ** (math.ceil(math.log2(size)) - 40)
    return np.round(np.asarray(v, dtype=float) / q) * q


def _points(kind, n, rng):
    """Positions of ``n`` robots, and the coincident pairs' directions ``{(i, j): angle}``."""
    if kind == "scaled":
        s = float(rng.choice([1e-6, 1.0, 1e6, 1e9]))
        return _grid(rng.uniform(-s, s, n), s), _grid(rng.uniform(-s, s, n), s), {}
    if kind == "offset":  # differences of ~10 on coordinates of 1e6 or 1e9
        off = float(rng.choice([1e6, 1e9]))
        return _grid(off + rng.uniform(0, 10, n), off), _grid(rng.uniform(0, 10, n) - off, off), {}
    if kind == "collinear":
        t = rng.uniform(-10, 10, n)
        c = int(rng.integers(3))
        if c < 2:  # on a vertical or a horizontal line: azimuths 0, pi or ±pi/2
            return (np.full(n, 3.0), _grid(t, 16), {}) if c == 0 else (_grid(t, 16), np.full(n, -2.0), {})
        a = rng.uniform(-math.pi, math.pi)  # on an oblique line, up to the rounding
        return t * math.cos(a), t * math.sin(a), {}
    x, y = _grid(rng.uniform(0, 10, n), 16), _grid(rng.uniform(0, 10, n), 16)
    i, j = (int(v) for v in rng.choice(n, 2, replace=False))
    if kind == "near":
        eps, a = 10.0 ** -rng.uniform(3, 9), rng.uniform(-math.pi, math.pi)
        x[j], y[j] = x[i] + eps * math.cos(a), y[i] + eps * math.sin(a)
        return x, y, {}
    if kind == "coincident":  # the direction between them is any: one is drawn, both ways agree
        x[j], y[j] = x[i], y[i]
        return x, y, {(i, j): rng.uniform(-math.pi, math.pi)}
    eps = float(rng.choice([0.0, 2.0**-60, 2.0**-53, -2.0**-53, 2.0**-52, 1e-300, -1e-300]))
    base = np.array([(0, 0), (eps, 1), (eps, -1), (1, eps), (-1, eps), (-eps, 2), (2, -eps), (-3, -eps), (-eps, -3)])
    pts = base[rng.choice(len(base), min(n, len(base)), replace=False)]
    return pts[:, 0].copy(), pts[:, 1].copy(), {}


def _truth(kind, n, rng):
    """A configuration and its exact measurements (the coincident pairs' directions set)."""
    x, y, coincident = _points(kind, n, rng)
    n = len(x)
    if rng.random() < 0.5:
        theta = rng.uniform(-math.pi, math.pi, n)
    else:
        theta = np.array([HEADINGS[k] for k in rng.integers(0, len(HEADINGS), n)])
    truth = Truth(np.asarray(x, float), np.asarray(y, float), theta)
    exact = exact_measurements(truth)
    for (i, j), a in coincident.items():
        for p, q, b in ((i, j, a), (j, i, a + math.pi)):
            exact["azimuth"][p, q] = wrap_once(b)
            exact["bearing"][p, q] = wrap_once(math.pi / 2 - b - theta[p])
    return truth, exact


def _masks(n, kinds, rng, pattern, truth):
    """The measured entries of each kind (``n x n`` booleans)."""
    base = ~np.eye(n, dtype=bool)
    if pattern == "nobody":
        r = rng.integers(n)
        base[r, :] = base[:, r] = False
    elif pattern == "split":
        g = rng.permutation(n) < n // 2
        base &= g[:, None] == g[None, :]
    elif pattern == "range":  # sparse: the nearest pairs only
        d = np.hypot(truth.x[:, None] - truth.x[None, :], truth.y[:, None] - truth.y[None, :])
        base &= d <= np.quantile(d[base], rng.uniform(0.1, 0.35))
    out = {}
    for k in kinds:
        m = base.copy()
        if pattern == "drop":
            m &= rng.random((n, n)) > 0.3
        elif pattern in ("oneway", "range") and (pattern == "oneway" or rng.random() < 0.5):
            up = rng.random((n, n)) < 0.5
            m &= np.where(np.triu(np.ones((n, n), bool)), up, ~up.T)
        out[k] = m
    return out


def _reach(family, rt, left, right, core):
    """How far the cut at ``rt`` reaches left and right of the peak."""
    if family == "tfn":
        return (1 - rt) * left, (1 - rt) * right
    if family == "gfn":
        w = math.sqrt(-2.0 * math.log(rt))
        return w * left, w * right
    if family == "trap":
        return (1 - rt) * left + core / 2, (1 - rt) * right + core / 2
    return left, right


def _entry(v, kind, rng, rt, family, spread, exact):
    """A scenario entry whose cut at ``rt`` holds ``v`` with a margin (none if ``v`` is exact);
    ``kind``: ``"angle"`` (peaks may be written turns away), ``"distance"`` (peaks >= 0) or ``"real"``."""
    angle = kind == "angle"
    shift = 2 * math.pi * float(rng.choice([-3, -1, 1, 2])) if angle and not exact and rng.random() < 0.2 else 0.0
    margin = 0.0 if exact else 4 * np.spacing(abs(v)) + (4e-15 + 8 * np.spacing(abs(shift)) if angle else 0.0)
    if family == "crisp" and exact:
        return float(v)
    if family == "crisp" or (rt >= 1 and family in ("tfn", "gfn")):
        family = "interval" if family == "crisp" else "trap"
    left, right, core = spread * rng.uniform(0.3, 1.7), spread * rng.uniform(0.3, 1.7), spread * rng.uniform(0, 1)
    gap = margin + 8 * np.spacing(max(abs(v) + abs(shift), left, right, 1e-300))
    if family == "interval":
        left, right = left + 2 * gap, right + 2 * gap
    if family == "trap" and rt >= 1:
        core = max(core, 4 * gap)
    reach_l, reach_r = _reach(family, rt, left, right, core)
    if min(reach_l, reach_r) <= 2 * gap:  # too narrow for any noise: the peak on v, spreads to hold the margin
        left = right = 4 * gap / (1 - rt) if family == "tfn" else 4 * gap
        core, delta = 4 * gap, 0.0
    else:
        delta = rng.uniform(-(reach_r - gap), reach_l - gap) * 0.999 if rng.random() < 0.8 else 0.0
    p = v + delta
    if kind == "distance":
        p = max(p, 0.0)  # a distance's peak is not below 0; moving it towards v keeps v inside
    p += shift
    if family == "tfn":
        return {"tfn": [p - left, p, p + right]}
    if family == "gfn":
        return {"gfn": [p, left, right]}
    if family == "trap":
        return {"trap": [p - core / 2 - left, p - core / 2, p + core / 2, p + core / 2 + right]}
    lo = p - left
    if kind == "distance" and lo < 0:  # the file wants the interval's midpoint >= 0
        lo = max(lo, -(p + right))
    return {"interval": [lo, p + right]}


def _exact_entries(truth, exact):
    """The entries whose double is the real value: azimuth 0 (due north) and the distance along
    a vertical or horizontal line, checked in rationals (hypot(1e-300, 1) = 1.0 is not exact,
    nor atan2(1e-320, 1e10) = 0.0)."""
    n = len(truth.x)
    ok = {"azimuth": np.zeros((n, n), bool), "bearing": np.zeros((n, n), bool), "distance": np.zeros((n, n), bool)}
    for i, j in itertools.permutations(range(n), 2):
        dx = Fraction(float(truth.x[j])) - Fraction(float(truth.x[i]))
        dy = Fraction(float(truth.y[j])) - Fraction(float(truth.y[i]))
        d = Fraction(float(exact["distance"][i, j]))
        # A crisp 0 too: coincident robots keep every direction (docs/conventions.md).
        ok["distance"][i, j] = dx * dx + dy * dy == d * d
        ok["azimuth"][i, j] = dx == 0 and dy > 0 and exact["azimuth"][i, j] == 0.0
    return ok


def _group(kind, n, rng, pattern=None):
    """A scenario (as its JSON object), its exact measurements, the truth level and the levels."""
    truth, exact = _truth(kind, n, rng)
    n = len(truth.x)
    kinds = KINDS[rng.integers(len(KINDS))]
    pattern = pattern or PATTERNS[rng.integers(len(PATTERNS))]
    masks = _masks(n, kinds, rng, pattern, truth)
    family = FAMILIES[rng.integers(len(FAMILIES))]
    rt = float(rng.choice([0.0, 0.3, 0.5, 0.8, 1.0]))
    rt = 0.3 if rt == 0 and family in ("gfn", "mix") else rt
    scale = float(np.max(np.hypot(truth.x - truth.x.mean(), truth.y - truth.y.mean()))) or 1.0
    spread = {"azimuth": float(rng.choice(ANGLE_SPREADS)), "distance": float(rng.choice([1e-12, 1e-6, 0.01, 0.1])) * scale}
    spread["bearing"] = spread["azimuth"]
    exact_ok = _exact_entries(truth, exact)
    items = []
    for i, j in itertools.permutations(range(n), 2):
        item = {}
        for k in kinds:
            if masks[k][i, j]:
                f = FAMILIES[rng.integers(5)] if family == "mix" else family
                f = "tfn" if f == "gfn" and rt == 0 else f
                item[k] = _entry(float(exact[k][i, j]), "distance" if k == "distance" else "angle", rng, rt, f, spread[k], bool(exact_ok[k][i, j]))
        if item:
            items.append({"from": i, "to": j, **item})
    d = {"format": "fuzzloc-scenario/1", "n": n, "measurements": items,
         "truth": {"x": truth.x.tolist(), "y": truth.y.tolist(), "heading": truth.heading.tolist()}}
    levels = {rt, *rng.choice([0.05, 0.2, 0.5, 0.9, 1.0], int(rng.integers(1, 4))).tolist()}
    if family not in ("gfn", "mix") and rng.random() < 0.5:
        levels.add(0.0)
    levels = sorted(lv for lv in levels if lv > 0 or family not in ("gfn", "mix"))
    return d, exact, rt, levels, kinds


def _applicable(kinds):
    return tuple(c for c, (needs, _) in CONSTRAINTS.items() if c != "sym" and set(needs) <= set(kinds))


def _kept(d, exact, rt, levels, constraints, engine, threads, poses, reference=None):
    """Contract; assert every cut and pose up to ``rt`` keeps the truth. Whether anything contracted,
    or None when the measurements are refused (an angle cut wider than pi: named, a clean error)."""
    sc = parse_scenario(d, source="edge.json")
    kw = dict(constraints=constraints, levels=levels, engine=engine, threads=threads)
    try:
        res = fuzzloc.localize(sc, reference=reference, **kw) if poses else fuzzloc.contract(sc, **kw)
    except ScenarioError as e:
        assert "wider than pi" in str(e) and str(e).startswith("edge.json"), str(e)
        return None
    lv = np.asarray(res.levels)
    upto = lv <= rt
    what = f"{constraints} {engine} threads={threads} poses={poses} reference={res.reference} levels={levels} rt={rt}: {d}"
    start = truth_contained(exact, {k: f.cuts for k, f in res.initial.items()}, by_name=True, pairs=res.pairs)
    assert all(v[upto].all() for v in start.values()), f"the test's own cuts miss the truth: {what}"
    inside = truth_contained(exact, {k: f.cuts for k, f in res.matrices.items()}, by_name=True, pairs=res.pairs)
    for k, ok in inside.items():
        assert ok[upto].all(), f"truth lost in {k} at levels {lv[upto & ~ok]}: {what}"
    assert all(s == "ok" for s, u in zip(res.status, upto) if u), f"consistent level reported empty {res.status}: {what}"
    if poses:
        kept = res.truth_kept()
        assert kept[upto].all(), f"true poses lost at levels {lv[upto & ~kept]} (frame {res.frame}): {what}"
    with np.errstate(invalid="ignore"):  # empty levels: nan bounds
        return any(((f.cuts.lo > res.initial[k].cuts.lo) | (f.cuts.hi < res.initial[k].cuts.hi))[upto].any()
                   for k, f in res.matrices.items())


def _run_groups(kind, count, seed, n_range, pattern=None):
    """``count`` groups, each under its applicable constraints and a random subset of them, on
    alternating engines, threads, ``contract`` / ``localize``: (runs, refused, contracted)."""
    rng = np.random.default_rng(seed)
    runs = refused = contracted = 0
    for g in range(count):
        d, exact, rt, levels, kinds = _group(kind, int(rng.integers(*n_range)), rng, pattern)
        if not d["measurements"] or not all(any(k in m for m in d["measurements"]) for k in kinds):
            continue  # a kind with no entry at all is a matrix the scenario lacks
        full = _applicable(kinds)
        subset = tuple(c for c in full if rng.random() < 0.5) or full[:1]
        for c, constraints in enumerate((full, subset)):
            engine = ("compiled", "reference")[(g + c) % 2]
            poses = bool(rng.random() < 0.5)
            reference = int(rng.integers(d["n"])) if poses and rng.random() < 0.5 else None
            out = _kept(d, exact, rt, levels, constraints, engine, 1 + (g % 2), poses, reference)
            runs += 1
            refused += out is None
            contracted += bool(out)
    return runs, refused, contracted


@pytest.mark.parametrize("kind", GEOMETRIES)
def test_edge_geometries_keep_the_truth(kind):
    runs, refused, contracted = _run_groups(kind, GROUPS, 31_000 + GEOMETRIES.index(kind), (2, 9))
    assert runs >= GROUPS, f"{kind}: only {runs} runs"
    assert refused < runs // 3, f"{kind}: {refused}/{runs} refused (angle cuts wider than pi): the generator is off"
    assert contracted > runs // 4, f"{kind}: only {contracted}/{runs} runs contracted anything"


@pytest.mark.parametrize("kind", ("scaled", "collinear", "near", "coincident"))
def test_sparse_edge_groups_keep_the_truth(kind):
    runs, refused, contracted = _run_groups(kind, 3, 32_000 + len(kind), (SPARSE_MIN_ROBOTS, SPARSE_MIN_ROBOTS + 8), "range")
    assert runs - refused >= 1 and contracted >= 1, f"{kind}: {runs} runs, {refused} refused, {contracted} contracted"


def _collinear_crisp_distances():
    """Four robots on the line x = 1 at whole y, every distance crisp (exact): a unique shape."""
    y = [14.0, -5.0, 18.0, -3.0]
    items = [{"from": i, "to": j, "distance": abs(y[j] - y[i])} for i, j in itertools.permutations(range(4), 2)]
    return {"format": "fuzzloc-scenario/1", "n": 4, "measurements": items, "truth": {"x": [1.0] * 4, "y": y}}


@pytest.mark.parametrize("engine", ("compiled", "reference"))
def test_truth_kept_by_a_box_contracted_exactly_onto_it(engine):
    """Regression: the reference engine contracts robot 3 to ``y = [0, 0]``, its exact place in the
    distances frame, where the rotated truth computes to -1.04e-15: ``truth_kept`` said lost."""
    res = fuzzloc.localize(parse_scenario(_collinear_crisp_distances()), constraints=("dist",), levels=[0.5],
                           engine=engine, reference=0)
    assert res.frame == "distances"
    assert res.truth_kept().tolist() == [True] and len(res.robots_outside(0)) == 0
    y = res.poses["y"].cuts
    if engine == "reference":  # the case of the regression: a zero-width box on the truth
        assert y.lo[0, 3] == y.hi[0, 3] == 0.0 and res.truth_in_frame()["y"][3] != 0.0
    # the slack is ulps, not a tolerance: a box one part in 1e9 away from the truth is still lost
    moved = res.poses["x"].cuts.lo.copy(), res.poses["x"].cuts.hi.copy()
    res.poses["x"].cuts.lo[0, 3] = res.poses["x"].cuts.hi[0, 3] = 17.0 * (1 + 1e-9)
    assert res.truth_kept().tolist() == [False] and res.robots_outside(0).tolist() == [3]
    res.poses["x"].cuts.lo[:], res.poses["x"].cuts.hi[:] = moved


def test_sym_keeps_a_symmetric_truth():
    """``sym`` on the generic matrix: every family, zero-width and wide cuts, entries missing one
    way; the contracted cuts hold the symmetric truth at every level up to the truth level."""
    rng = np.random.default_rng(33_000)
    contracted = 0
    for g in range(12):
        n, rt = int(rng.integers(2, 7)), float(rng.choice([0.3, 0.5, 1.0]))
        m = rng.normal(0, 10.0 ** rng.uniform(-6, 9), (n, n))
        zero = rng.random((n, n)) < 0.3
        m = np.where(zero | zero.T, 0.0, m + m.T)  # exact zeros: crisp entries
        rows = [[None if i == j or rng.random() < 0.15 else
                 _entry(float(m[i, j]), "real", rng, rt, FAMILIES[rng.integers(5)], 10.0 ** rng.uniform(-12, 1), m[i, j] == 0)
                 for j in range(n)] for i in range(n)]
        sc = parse_scenario({"format": "fuzzloc-scenario/1", "n": n, "matrix": rows}, source="sym.json")
        levels = [0.2, rt, 1.0] if rt < 1 else [0.2, 1.0]
        for engine in ("compiled", "reference"):
            res = fuzzloc.contract(sc, constraints=("sym",), levels=levels, engine=engine, threads=1 + g % 2)
            c = res.dense("matrix").cuts
            upto = np.asarray(res.levels) <= rt
            off = ~np.eye(n, dtype=bool)
            ok = ((c.lo <= m) & (m <= c.hi))[:, off]
            assert ok[upto].all(), f"{engine}: the symmetric truth lost: {rows}"
            start = res.dense("matrix", initial=True).cuts
            contracted += bool(((c.lo > start.lo) | (c.hi < start.hi)).any())
    assert contracted > 6, f"sym contracted only {contracted} of 24 runs"


def _coincident_group(kinds, measured_between, robots_together=2):
    """Robots 0 .. robots_together - 1 at (1, 2), the last one at (4, 6): exact distances (0 and 5),
    directions within 1e-6 of the truth; between the coincident robots a crisp distance 0 and, if
    ``measured_between``, a direction (any: there is none)."""
    n = robots_together + 1
    x, y, th = [1.0] * robots_together + [4.0], [2.0] * robots_together + [6.0], [0.3, -1.0, 2.0, 0.7][:n]
    items = []
    for i, j in itertools.permutations(range(n), 2):
        dx, dy = x[j] - x[i], y[j] - y[i]
        together = i < robots_together and j < robots_together
        item = {"from": i, "to": j, "distance": 0.0 if together else 5.0}
        if measured_between or not together:
            az = math.atan2(dx, dy) if not together else 0.4 + (math.pi if i > j else 0.0)
            if "azimuth" in kinds:
                item["azimuth"] = {"interval": [az - 1e-6, az + 1e-6]}
            if "bearing" in kinds:
                b = math.pi / 2 - az - th[i]
                item["bearing"] = {"interval": [b - 1e-6, b + 1e-6]}
        items.append(item)
    return parse_scenario({"format": "fuzzloc-scenario/1", "n": n, "measurements": items,
                           "truth": {"x": x, "y": y, "heading": th}}, source="coincident.json")


@pytest.mark.parametrize("engine", ["compiled", "reference"])
@pytest.mark.parametrize("kinds, measured_between, together", [
    (("azimuth",), False, 2), (("bearing",), False, 2), (("azimuth",), True, 2), (("bearing",), True, 2),
    (("azimuth", "bearing"), True, 2), (("azimuth",), False, 3),
])
def test_coincident_robots_at_a_crisp_distance_0_keep_the_truth(engine, kinds, measured_between, together):
    """The second audit: two robots at one place, their distance a crisp 0 and no direction measured
    between them, made localize report every level empty (the pose relation took the direction of
    the point (0, 0)), on both engines; with a direction measured too, it was empty by convention.
    The direction is now left free wherever the box holds the origin (and the distance may be 0):
    see the next test for why the point alone was not enough."""
    sc = _coincident_group(kinds, measured_between, together)
    res = fuzzloc.localize(sc, levels=[0.5, 1.0], engine=engine, reference=0)
    assert res.status == ["ok", "ok"] and res.truth_kept().tolist() == [True, True], (res.status, res.truth_kept())


@pytest.mark.parametrize("engine", ["compiled", "reference"])
def test_robots_at_one_place_with_the_origin_on_an_edge_of_their_box(engine):
    """Two guarantee hunts: the origin kept only when the box of (dx, dy) was the point (0, 0) lost
    coincident robots whose box held it on an edge while every other point's direction missed the
    angle (robots 1 and 2 at one place, their azimuth measured; three robots at the origin), on both
    engines: the level was found empty."""
    from fuzzloc.scenario import Scenario, Truth

    A = np.empty((3, 3), object)
    A[:] = None
    A[0, 1] = A[0, 2] = fuzzloc.crisp(0.0)  # (dx, dy) = (0, 5) exactly
    A[1, 0] = A[2, 0] = fuzzloc.interval_fn(3.1, 3.2)
    A[1, 2], A[2, 1] = fuzzloc.interval_fn(0.99, 1.01), fuzzloc.interval_fn(0.99 + math.pi, 1.01 + math.pi)
    together = Scenario(3, azimuth=A, truth=Truth(np.zeros(3), np.array([0.0, 5.0, 5.0])))
    B = np.empty((3, 3), object)
    B[:] = None
    for (i, j), a in {(0, 1): 0.3, (0, 2): -1.2, (1, 2): 1.0}.items():
        B[i, j], B[j, i] = fuzzloc.interval_fn(a - 0.01, a + 0.01), fuzzloc.interval_fn(a + math.pi - 0.01, a + math.pi + 0.01)
    origin = Scenario(3, azimuth=B, truth=Truth(np.zeros(3), np.zeros(3)))
    for sc in (together, origin):
        res = fuzzloc.localize(sc, constraints=("az",), levels=[0.2, 0.5, 1.0], reference=0, engine=engine)
        assert res.status == ["ok"] * 3 and res.truth_kept().all(), (res.status, res.truth_kept())
