"""Simulated robot groups: exact measurements and fuzzy measurement scenarios of random poses
(:mod:`fuzzloc.random_poses`).

The simulated fuzzy measurements are built so that the ground truth is **guaranteed** to
lie in every cut up to a chosen level: each off-diagonal entry is a fuzzy number whose
peak is the exact value plus noise, and the noise is drawn so that the membership of the
exact value is at least ``truth_level`` (by construction, not by rejection). Hence every
``r``-cut with ``r <= truth_level`` contains the truth, and a guaranteed contractor must
keep it there. :func:`truth_contained` is the check the guarantee tests use.

Conventions (``docs/conventions.md``):

* azimuth ``alpha_ij = atan2(x_j - x_i, y_j - y_i)`` (clockwise from north);
* heading ``theta_i`` counterclockwise from the x axis;
* bearing ``beta_ij = atan2(y_j - y_i, x_j - x_i) - theta_i``, reported in ``[-pi, pi)``;
* distance ``d_ij = ||p_j - p_i||``;
* the diagonal is 0 (``None`` in a scenario's object arrays).

Examples
--------
>>> from fuzzloc.simulate import simulate
>>> sc = simulate(4, seed=1)
>>> sc.name
'simulated-n4-seed1'
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .angles import wrap_once as _wrap_once
from .arguments import check_flag, check_names, check_seed
from .entries import GFN, TFN, FuzzyEntries
from .names import MEASUREMENT_KEYS
from .random_poses import block_rows as _block_rows
from .random_poses import check_n as _check_n
from .random_poses import pairs_near as _pairs_near
from .random_poses import random_poses
from .random_poses import row_blocks as _row_blocks
from .scenario import MATRIX_KEYS, Scenario
# The truth checks live in fuzzloc.truth; they stay importable from here, where they were first.
from .truth import ANGLE_TOLERANCE, exact_at, exact_measurements, truth_contained, truth_inside

__all__ = [
    "MEASUREMENTS",
    "ANGLE_TOLERANCE",
    "TFN_SUPPORT_FACTOR",
    "random_poses",
    "exact_measurements",
    "exact_at",
    "simulate",
    "scenario_for",
    "measurement_cuts",
    "truth_inside",
    "truth_contained",
]

MEASUREMENTS = MEASUREMENT_KEYS
"""The measurement matrices :func:`simulate` can produce."""

TFN_SUPPORT_FACTOR = 3.0
"""For ``family="tfn"``, the half-supports are this many times the spreads.

With a spread ``s``, ``gfn(a, s, s)`` has its cut at ``r = 0.011`` of half-width about
``3 s``; ``tfn(a - 3 s, a, a + 3 s)`` has the same support, so the two families have
comparable widths.
"""

# Relative shrink of the largest admissible noise, so that rounding in the peak (a = exact
# + noise, a wrap by 2 pi) can never push the exact value out of the cut at truth_level.
_NOISE_SHRINK = 1.0 - 1e-6
# Angle cuts at min_level are clipped to at most pi times this (outward rounding of the
# cut then still leaves it at most pi wide).
_ANGLE_WIDTH_CAP = math.pi * (1.0 - 1e-9)
# Child streams of the seed, by purpose: changing `measure`, `drop` or `sensing_range`
# does not change the poses or the other matrices' peaks.
_STREAMS = {"poses": 0, "azimuth": 1, "distance": 2, "bearing": 3,
            "drop-azimuth": 4, "drop-distance": 5, "drop-bearing": 6}


def _cut_half_width(family, level):
    """Half-width factor of a cut at ``level``: cut = [a - s1 f, a + s2 f]."""
    if family == "gfn":
        return math.sqrt(-2.0 * math.log(level))
    return TFN_SUPPORT_FACTOR * (1.0 - level)


def _draws(rng, count, low, high, r0, r1, n, at=None, buf=None):
    """Rows ``r0:r1`` of the ``count``-th ``n x n`` draw ``rng.uniform(low, high, (n, n))`` from
    ``rng`` in its current state (which is left as it is): the same numbers as the whole draw,
    without it (the generator is advanced to the block's first number). With ``at = (bi, bj)``,
    only the block's entries ``[bi, bj]``; ``buf`` (at least the block's size) is then reused.
    """
    bits = type(rng.bit_generator)(0)
    bits.state = rng.bit_generator.state
    bits.advance(count * n * n + r0 * n)
    g = np.random.Generator(bits)
    shape = (r1 - r0, n)
    unit = low == 0.0 and high == 1.0
    if at is None or buf is None or not (unit or _affine_uniform(low, high)):
        block = g.uniform(low, high, shape)
        return block if at is None else block[at]
    block = buf[: shape[0] * n].reshape(shape)
    g.random(out=block)  # uniform(0, 1) is next_double itself; (low, high) checked to be low + (high - low) d
    d = block[at]
    return d if unit else low + (high - low) * d


@functools.lru_cache(maxsize=16)
def _affine_uniform(low, high):
    """Whether ``Generator.uniform(low, high)`` is, bit for bit, ``low + (high - low) * random()``
    here (it is unless numpy's C code fuses the multiply-add): then only the entries needed
    are computed from a reused buffer."""
    a = np.random.Generator(np.random.PCG64(20260101)).uniform(low, high, 4096)
    b = low + (high - low) * np.random.Generator(np.random.PCG64(20260101)).random(4096)
    return bool(np.array_equal(a, b))


def _noisy_peak(exact, s1, s2, u, up, family, truth_level, noise):
    """The peaks of numbers of spreads ``s1``, ``s2`` that hold ``exact`` with membership uniform
    in ``[truth_level, 1]`` (1 without ``noise``), from two uniform numbers ``u``, ``up`` in
    ``[0, 1)``: any real quantity (no wrap, no clamp; those are the caller's)."""
    upper = up < 0.5  # peak above the exact value
    mu = truth_level + (1.0 - truth_level) * u if noise else np.ones(np.shape(exact))
    side = np.where(upper, s1, s2)  # exact below the peak: the left spread applies
    if family == "gfn":
        magnitude = side * np.sqrt(-2.0 * np.log(mu))
    else:
        magnitude = TFN_SUPPORT_FACTOR * side * (1.0 - mu)
    magnitude = magnitude * _NOISE_SHRINK
    return exact + np.where(upper, magnitude, -magnitude)


def _family_params(family, peak, s1, s2):
    """The ``(M, 4)`` parameters of :class:`~fuzzloc.entries.FuzzyEntries` for ``gfn(peak, s1, s2)``
    or ``tfn(peak - 3 s1, peak, peak + 3 s2)`` (see :data:`TFN_SUPPORT_FACTOR`)."""
    if family == "gfn":
        return np.stack([peak, s1, s2, np.full_like(peak, np.nan)], axis=1)
    return np.stack([peak - TFN_SUPPORT_FACTOR * s1, peak, peak + TFN_SUPPORT_FACTOR * s2,
                     np.full_like(peak, np.nan)], axis=1)


def finite_params(family, peak, s1, s2, spreads: str, what: str):
    """:func:`_family_params`, refusing (``ValueError``) parameters that passed the largest
    double, by the options that set them (``spreads``) and what was simulated (``what``)."""
    params = _family_params(family, peak, s1, s2)
    if not np.isfinite(params[:, :3]).all():  # the fourth column is nan: three parameters per number
        raise ValueError(f"{spreads} must be smaller: the simulated {what} pass the largest double")
    return params


def entry_params(family, peak, s1, s2, name, angle):
    """:func:`finite_params` of the simulated entries of matrix ``name`` (``angle``: an angle, whose
    spread is ``angle_spread``; else a distance, whose spread grows with the group's distances)."""
    if angle:
        return finite_params(family, peak, s1, s2, "angle_spread", f"{name} entries")
    return finite_params(family, peak, s1, s2, "distance_spread and distance_floor",
                         f"{name} entries (the spread times the group's distances; or give a smaller size)")


def _fuzzy_entries(exact, scale, draws, family, truth_level, noise, angle, min_level):
    """Peaks and spreads of simulated entries, elementwise on the arrays given.

    ``draws``: the entries' numbers from their matrix's stream, ``(f1, f2, u, up)``: the spread
    factors in ``[1 - asymmetry, 1 + asymmetry]``, then two uniform numbers in ``[0, 1)``.
    """
    f1, f2, u, up = draws
    s1 = scale * f1
    s2 = scale * f2
    if angle:
        # Clip so that the cut at min_level is at most pi wide.
        half = _cut_half_width(family, min_level)
        width = (s1 + s2) * half
        shrink = np.minimum(1.0, _ANGLE_WIDTH_CAP / width)
        # A width past the largest double would shrink the spreads to 0 (crisp angles, the truth
        # lost): there the clip is that of the spread factors alone, which it comes to anyway.
        clip = np.isinf(width)
        s1 = np.where(clip, f1 * (_ANGLE_WIDTH_CAP / ((f1 + f2) * half)), s1 * shrink)
        s2 = np.where(clip, f2 * (_ANGLE_WIDTH_CAP / ((f1 + f2) * half)), s2 * shrink)
    peak = _noisy_peak(exact, s1, s2, u, up, family, truth_level, noise)
    if angle:
        peak = _wrap_once(peak)
    else:
        # A distance peak must not be negative; raising it towards the exact value keeps it inside.
        peak = np.maximum(peak, 0.0)
    return peak, s1, s2


def _check_fuzzy(family, truth_level, min_level, angle_spread, distance_spread, distance_floor, asymmetry):
    """Validate the parameters of the simulated measurements' fuzzy numbers (``ValueError``)."""
    if family not in ("gfn", "tfn"):
        raise ValueError(f"family must be 'gfn' or 'tfn', got {family!r}")
    if not (0.0 <= truth_level <= 1.0) or (family == "gfn" and truth_level == 0.0):
        raise ValueError(f"truth_level must be in {'[0, 1]' if family == 'tfn' else '(0, 1]'}, got {truth_level!r}")
    if not ((0.0 <= min_level if family == "tfn" else 0.0 < min_level) and min_level < 1.0):  # a gfn's 0-cut: the line
        raise ValueError(f"min_level must be in {'[0' if family == 'tfn' else '(0'}, 1), got {min_level!r}")
    if not (angle_spread > 0 and math.isfinite(angle_spread)):
        raise ValueError(f"angle_spread must be a positive finite number, got {angle_spread!r}")
    if not (distance_spread >= 0 and distance_floor >= 0 and distance_spread + distance_floor > 0):
        raise ValueError("distance_spread and distance_floor must be >= 0, and not both 0")
    if not math.isfinite(distance_spread) or not math.isfinite(distance_floor):
        raise ValueError("distance_spread and distance_floor must be finite")
    if not (0.0 <= asymmetry < 1.0):
        raise ValueError(f"asymmetry must be in [0, 1), got {asymmetry!r}")


def simulate(
    n,
    seed=0,
    measure=MEASUREMENTS,
    family="gfn",
    angle_spread=0.05,
    distance_spread=0.05,
    distance_floor=0.1,
    truth_level=0.5,
    asymmetry=0.5,
    sensing_range=None,
    drop=0.0,
    size=100.0,
    noise=True,
    min_level=0.01,
    min_separation=None,
    heading_separation=None,
):
    """A simulated scenario with fuzzy measurements that contain the truth up to ``truth_level``.

    Every off-diagonal measured entry ``[i, j]`` is ``gfn(a, s1, s2)`` (cut
    ``[a - s1 w, a + s2 w]``, ``w = sqrt(-2 ln r)``) or ``tfn(a - l, a, a + u)`` with
    ``l = 3 s1``, ``u = 3 s2`` (see :data:`TFN_SUPPORT_FACTOR`). The spreads are random:
    ``s1``, ``s2`` are independently uniform in ``[(1 - asymmetry) s, (1 + asymmetry) s]``
    around the spread scale ``s`` (``angle_spread`` for angles,
    ``distance_spread * d_ij + distance_floor`` for distances), so entries are asymmetric.
    The peak ``a`` is the exact value plus noise drawn so that the membership of the exact
    value is uniform in ``[truth_level, 1]``: **every cut at a level** ``r <= truth_level``
    **contains the exact value**, by construction. Angle peaks are wrapped into
    ``[-pi, pi)``; the exact angle then lies in the cut up to a multiple of 2 pi (see
    :func:`truth_contained`). Distance peaks are at least 0.

    The exact value is a double: ``atan2`` and ``hypot`` of the true poses, rounded. Below
    membership 1 the noise's margin (:data:`_NOISE_SHRINK`) covers that rounding, so the real
    value lies in every cut up to ``truth_level < 1``. At membership 1 (``truth_level = 1``, or
    ``noise=False``) the one-point core of a tfn or a gfn is that double alone, which misses the
    real value by its rounding: a contraction at ``r = 1`` may then find the level empty (the
    second audit's finding; no cut below 1 is concerned).

    Parameters
    ----------
    n : int
        Number of robots.
    seed : int
        Seed of everything random. Poses, each matrix's noise and each matrix's drops come
        from separate streams, so e.g. changing ``measure`` or ``drop`` leaves the poses and
        the surviving entries unchanged.
    measure : iterable of str
        Matrices to produce, among ``"azimuth"``, ``"distance"``, ``"bearing"``.
    family : {"gfn", "tfn"}
        Fuzzy number family.
    angle_spread : float
        Spread scale of the angles (radians), > 0. Angle spreads must be small enough for
        the contractors (an angle cut at most pi wide): each entry's spreads are clipped
        so that its cut at ``min_level`` is at most pi wide (for ``gfn``, ``s1 + s2 <=
        pi / sqrt(-2 ln min_level)``, about 1.035 at ``min_level = 0.01``).
    distance_spread : float
        Distance spread scale relative to the distance, >= 0.
    distance_floor : float
        Absolute part of the distance spread scale; ``distance_spread * d + distance_floor``
        must be > 0.
    truth_level : float
        The exact value has membership at least this, in ``(0, 1]`` (``[0, 1]`` for tfn).
        ``1`` puts every peak on the exact value (the double: see above).
    asymmetry : float
        Relative spread randomness, in ``[0, 1)``; 0 gives symmetric numbers.
    sensing_range : float, optional
        Pairs farther apart than this are missing (``None``) in every matrix.
    drop : float
        Probability, in ``[0, 1]``, that a remaining ordered pair is missing; drawn
        independently per entry and per matrix.
    size : float
        Side of the square the robots are placed in (see :func:`random_poses`).
    noise : bool
        If false, peaks are the exact values (membership 1; the doubles, see above).
    min_level : float
        Lowest level the cuts will be used at, for the angle-width clipping, in ``(0, 1)``
        (``[0, 1)`` for ``tfn``, whose cut at 0 is its support).
    min_separation, heading_separation : float, optional
        Passed to :func:`random_poses`.

    Returns
    -------
    Scenario
        Named ``"simulated-n{n}-seed{seed}"``, with ``truth`` set, the requested matrices
        as their measured entries (:meth:`~fuzzloc.scenario.Scenario.entries`; ``sc.azimuth``
        etc. give ``n x n`` object arrays, ``None`` on the diagonal and where missing), and
        the parameters in ``meta["meta"]``. Memory and time are O(n²) only in blocks of
        rows: a sparse group of thousands of robots is never held as ``n x n`` arrays.

    Raises
    ------
    ValueError
        On an invalid argument.
    """
    n = _check_n(n)
    check_flag(noise, "noise")
    check_seed(seed)
    measure = check_names(measure, MEASUREMENTS, "measure")
    _check_fuzzy(family, truth_level, min_level, angle_spread, distance_spread, distance_floor, asymmetry)
    if not (0.0 <= drop <= 1.0):
        raise ValueError(f"drop must be in [0, 1], got {drop!r}")
    if sensing_range is not None and not sensing_range >= 0:
        raise ValueError(f"sensing_range must be >= 0, got {sensing_range!r}")

    streams = [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(len(_STREAMS))]
    truth = random_poses(n, streams[_STREAMS["poses"]], size=size, min_separation=min_separation,
                         heading_separation=heading_separation)
    fuzzy = dict(family=family, angle_spread=angle_spread, distance_spread=distance_spread, distance_floor=distance_floor,
                 truth_level=float(truth_level), noise=noise, min_level=float(min_level))
    parts = _measured_parts(truth, streams, measure, sensing_range, drop, asymmetry, fuzzy)
    code = GFN if family == "gfn" else TFN
    entries = {}
    for name, ps in parts.items():
        if ps:
            i, j, p = (np.concatenate([q[k] for q in ps]) for k in range(3))
        else:
            i, j, p = np.zeros(0, np.intp), np.zeros(0, np.intp), np.zeros((0, 4))
        entries[name] = FuzzyEntries(n, i, j, np.full(len(i), code, dtype=np.int8), p)

    params = dict(n=n, seed=seed, measure=list(measure), family=family, angle_spread=angle_spread,
                  distance_spread=distance_spread, distance_floor=distance_floor, truth_level=truth_level,
                  asymmetry=asymmetry, sensing_range=sensing_range, drop=drop, size=size, noise=noise,
                  min_level=min_level)
    description = (f"simulated: {n} robots in a {size:g} x {size:g} square, {family} measurements "
                   f"({', '.join(measure)}) containing the truth up to level {truth_level:g}")
    name = f"simulated-n{n}-seed{seed}"
    return Scenario(n=n, name=name, truth=truth, source=name, meta={"description": description, "meta": params},
                    entries=entries)


def _measured_parts(truth, streams, measure, sensing_range, drop, asymmetry, fuzzy):
    """Per matrix of ``measure``, the ``(i, j, params)`` of its entries, block of rows by block.

    Each matrix's random numbers are drawn as one ``n x n`` array per purpose would be (see
    :func:`_draws`), so the entries are the same for any sensing range, drop and block size;
    only the measured entries are kept. ``fuzzy``: the keyword arguments of the numbers.
    """
    x, y, n = truth.x, truth.y, len(truth.x)
    parts = {name: [] for name in measure}
    cols = np.arange(n)
    # The pairs in range, found without the n x n distances when the range is short.
    near = _pairs_near(x, y, sensing_range, strict=False) if sensing_range is not None else None
    buf = np.empty(min(n, _block_rows(n)) * n)  # one block of rows (see _row_blocks)
    for r0, r1 in _row_blocks(n):
        if near is not None:
            a, b = np.searchsorted(near[0], [r0, r1])
            bi, bj, dist = near[0][a:b] - r0, near[1][a:b], near[2][a:b]
        else:
            block = np.hypot(x[None, :] - x[r0:r1, None], y[None, :] - y[r0:r1, None])
            in_range = cols[None, :] != np.arange(r0, r1)[:, None]
            if sensing_range is not None:
                in_range &= block <= sensing_range
            bi, bj = np.nonzero(in_range)
            dist = block[bi, bj]
        for name in measure:
            ki, kj, kd = bi, bj, dist
            if drop > 0 and len(ki):
                kept = ~(_draws(streams[_STREAMS["drop-" + name]], 0, 0.0, 1.0, r0, r1, n, (ki, kj), buf) < drop)
                ki, kj, kd = ki[kept], kj[kept], kd[kept]
            if len(ki):
                draws = _entry_draws(streams[_STREAMS[name]], asymmetry, r0, r1, n, (ki, kj), buf)
                parts[name].append((ki + r0, kj, _entry_params(truth, name, ki + r0, kj, kd, draws, **fuzzy)))
    return parts


def _entry_draws(rng, asymmetry, r0, r1, n, at, buf):
    """The four numbers of each entry ``at`` of rows ``r0:r1``: two spread factors, two uniform."""
    low, high = 1.0 - float(asymmetry), 1.0 + float(asymmetry)
    return tuple(_draws(rng, c, lo, hi, r0, r1, n, at, buf)
                 for c, (lo, hi) in enumerate(((low, high), (low, high), (0.0, 1.0), (0.0, 1.0))))


def _entry_params(truth, name, i, j, d, draws, family, angle_spread, distance_spread, distance_floor, truth_level,
                  noise, min_level):
    """The ``(M, 4)`` family parameters of the simulated entries ``(i, j)`` of matrix ``name``."""
    angle = name != "distance"
    exact = exact_at(truth, i, j, (name,))[name]
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused by the options' names
        scale = angle_spread if angle else distance_spread * d + distance_floor
        peak, s1, s2 = _fuzzy_entries(exact, scale, draws, family, truth_level, noise, angle, min_level)
        return entry_params(family, peak, s1, s2, name, angle)


def scenario_for(truth, measurements, name="", meta=None):
    """A :class:`~fuzzloc.scenario.Scenario` from a ground truth and fuzzy object arrays.

    Parameters
    ----------
    truth : Truth
        The ground truth (its length gives ``n``).
    measurements : dict of str to numpy.ndarray
        ``n x n`` object arrays of fuzzy numbers or ``None``, by matrix name
        (``"azimuth"``, ``"distance"``, ``"bearing"``, ``"matrix"``).
    name : str
        Scenario name.
    meta : dict, optional
        Scenario metadata.

    Returns
    -------
    Scenario
    """
    n = len(np.asarray(truth.x))
    kwargs = {}
    for key, m in measurements.items():
        if key not in MATRIX_KEYS:
            raise ValueError(f"unknown matrix {key!r} (known: {', '.join(MATRIX_KEYS)})")
        m = np.asarray(m, dtype=object)
        if m.shape != (n, n):
            raise ValueError(f"{key} has shape {m.shape}, but the truth has n = {n} robots")
        kwargs[key] = m
    return Scenario(n=n, name=name, truth=truth, source=name or "<simulated>", meta=dict(meta or {}), **kwargs)


def measurement_cuts(scenario, levels, names=None):
    """The cuts of a scenario's measurement matrices, as the solver sees them.

    Parameters
    ----------
    scenario : Scenario
    levels : array_like
        Increasing levels, shape ``(L,)``.
    names : iterable of str, optional
        Matrices to return; default those present among azimuth, distance, bearing.

    Returns
    -------
    dict of str to IntervalArray
        Shape ``(L, n, n)`` each (see :func:`fuzzloc.measurements.measurement_matrices`).
    """
    from .measurements import measurement_matrices

    if names is None:
        names = [k for k in MEASUREMENTS if getattr(scenario, k) is not None]
    return {k: f.cuts for k, f in measurement_matrices(scenario, levels, list(names)).items()}
