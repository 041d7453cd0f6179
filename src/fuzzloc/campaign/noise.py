"""Noise models of a campaign: what is done to a simulated group's distances before it is localized.

``bounded``
    The simulator's own noise: every cut up to the truth level holds the truth.
``biased`` or ``biased:B``
    Every distance peak moved below the truth by ``B`` (0 to 10⁶) times as far as the cut at the truth level
    allows (``B = 1``: the truth on the upper side of that cut, still inside; ``B > 1``: outside it,
    inside the wider cuts of the lower levels while they reach it).
``outlier`` or ``outlier:K``
    ``K`` distances (drawn among the measured ones) replaced by ``1.8 d + 5`` with a spread of 2 %:
    wrong measurements whose cuts miss the truth. fuzzloc is told to tolerate ``K`` outliers.

The same models as ``bench/gtsam_compare.py`` (which imports them from here), on the measured
entries' parameter arrays: one vectorized operation per group, no loop over measurements.
"""

from __future__ import annotations

import math

import numpy as np

from ..entries import GFN, FuzzyEntries
from ..scenario import Scenario
from ..simulate import exact_at

__all__ = ["KINDS", "parse", "canonical", "apply", "biased", "outlier"]

#: noise model -> (kind of amount, default amount)
#: the largest bias, in half-widths of the cut (far beyond, the shift overflowed, and the report's axes)
BIAS_MAX = 1e6
KINDS = {"bounded": (None, None), "biased": (float, 1.0), "outlier": (int, 1)}
#: shrink of the largest admissible shift, as the simulator's: rounding cannot push the truth out
_SHRINK = 0.999
#: how far an outlier lies: ``OUTLIER_SCALE * d + OUTLIER_OFFSET``, spread ``OUTLIER_SPREAD`` of it
OUTLIER_SCALE, OUTLIER_OFFSET, OUTLIER_SPREAD = 1.8, 5.0, 0.02


def parse(name: str) -> tuple[str, float | int | None]:
    """``(kind, amount)`` of a noise model's name, e.g. ``"biased:0.5"`` -> ``("biased", 0.5)``.

    Raises
    ------
    ValueError
        Naming the reason (unknown model, bad amount).
    """
    if not isinstance(name, str):
        raise ValueError(f"expected a string, got {name!r}")
    kind, sep, amount = name.strip().partition(":")
    if kind not in KINDS:
        raise ValueError(f"unknown noise model {name!r} (known: bounded, biased[:B], outlier[:K])")
    typ, default = KINDS[kind]
    if not sep:
        return kind, default
    if typ is None:
        raise ValueError(f"{kind!r} takes no amount, got {name!r}")
    try:
        value = typ(amount)
    except ValueError:
        raise ValueError(f"{name!r}: the amount must be {'a number' if typ is float else 'an integer'}") from None
    if typ is float and not (math.isfinite(value) and 0 <= value <= BIAS_MAX):
        raise ValueError(f"{name!r}: the bias must be a number from 0 to {BIAS_MAX:g}")
    if typ is int and value < 1:
        raise ValueError(f"{name!r}: the number of outliers must be at least 1")
    return kind, value


def canonical(name: str) -> str:
    """The model's name without a default amount (``"biased:1"`` -> ``"biased"``)."""
    kind, amount = parse(name)
    return kind if amount == KINDS[kind][1] else f"{kind}:{_exact(amount)}"


def _exact(amount) -> str:
    """The amount written so that it reads back the same (it names the task and is parsed again):
    an integer in full, a float's shortest round-trip digits (``2.0`` as ``2``)."""
    if isinstance(amount, int):
        return str(amount)
    text = repr(float(amount))
    return text[:-2] if text.endswith(".0") else text


def apply(scenario: Scenario, name: str, truth_level: float, rng) -> tuple[Scenario, int]:
    """The group with the noise model ``name`` applied, and the number of outliers it holds."""
    kind, amount = parse(name)
    if kind == "biased":
        return biased(scenario, truth_level, amount), 0
    if kind == "outlier":
        return outlier(scenario, rng, amount), amount
    return scenario, 0


def _with_distances(sc: Scenario, params) -> Scenario:
    e = sc.entries("distance")
    entries = {k: sc.entries(k) for k in sc.kinds}
    entries["distance"] = FuzzyEntries(sc.n, e.i, e.j, e.family, params, e.others)
    return Scenario(sc.n, name=sc.name, truth=sc.truth, source=sc.source, meta=sc.meta, entries=entries)


def _distances(sc: Scenario):
    e = sc.entries("distance")
    if e is None or len(e) == 0:
        raise ValueError("this noise model needs measured distances")
    if np.any(e.family != GFN):
        raise ValueError("this noise model needs gfn distances (the simulator's default family)")
    return e


def biased(sc: Scenario, truth_level: float, amount: float = 1.0) -> Scenario:
    """Every distance peak below the truth by ``amount`` times the cut's upper half-width at ``truth_level``."""
    e = _distances(sc)
    exact = exact_at(sc.truth, e.i, e.j, ("distance",))["distance"]
    q = math.sqrt(-2.0 * math.log(truth_level)) * _SHRINK * amount
    p = e.params.copy()
    p[:, 0] = np.maximum(exact - p[:, 2] * q, 0.0)  # a gfn's cut at r reaches a + s2 sqrt(-2 ln r)
    return _with_distances(sc, p)


def outlier(sc: Scenario, rng, count: int = 1) -> Scenario:
    """``count`` distinct measured distances replaced by wrong ones (see the module's doc)."""
    e = _distances(sc)
    if count > len(e):
        raise ValueError(f"{count} outliers asked for, but only {len(e)} distances are measured")
    pick = np.random.default_rng(rng).choice(len(e), count, replace=False)
    v = exact_at(sc.truth, e.i[pick], e.j[pick], ("distance",))["distance"] * OUTLIER_SCALE + OUTLIER_OFFSET
    p = e.params.copy()
    p[pick, 0], p[pick, 1], p[pick, 2] = v, OUTLIER_SPREAD * v, OUTLIER_SPREAD * v
    return _with_distances(sc, p)
