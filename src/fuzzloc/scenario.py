"""Scenario files (JSON ``fuzzloc-scenario/1``): parse, validate with clear errors, write.

A scenario holds up to four ``n x n`` matrices of fuzzy numbers (``azimuth``,
``distance``, ``bearing`` and a generic ``matrix``) and an optional ground truth. Each
entry is ``null`` (missing, or the diagonal), a number (crisp), ``{"tfn": [a, b, c]}``,
``{"gfn": [a, s1, s2]}``, ``{"trap": [a, b, c, d]}``, ``{"interval": [lo, hi]}`` or
``{"cuts": {"levels": [...], "lo": [...], "hi": [...]}}``.

Every problem is reported as a :class:`ScenarioError` naming the file, the entry
(``distance[2][3]``) and the reason.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import fuzzy

__all__ = ["ScenarioError", "Scenario", "Truth", "load_scenario", "parse_scenario", "save_scenario", "entry_to_json"]

FORMAT = "fuzzloc-scenario/1"
MATRIX_KEYS = ("azimuth", "distance", "bearing", "matrix")
ANGLE_KEYS = ("azimuth", "bearing")
KNOWN_KEYS = {"format", "name", "source", "n", "truth", "meta", "description", *MATRIX_KEYS}


class ScenarioError(ValueError):
    """A scenario that cannot be used: names the file, the entry and the reason."""

    def __init__(self, source: str, entry: str | None, reason: str):
        self.source, self.entry, self.reason = source, entry, reason
        where = f"{source}: {entry}" if entry else source
        super().__init__(f"{where}: {reason}")


@dataclass
class Truth:
    """Ground-truth poses: positions ``x``, ``y`` and headings ``theta`` (radians, CCW from x)."""

    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray | None = None


@dataclass
class Scenario:
    """A validated scenario: ``n`` robots and object arrays of fuzzy numbers (``None`` = missing)."""

    n: int
    name: str = ""
    azimuth: np.ndarray | None = None
    distance: np.ndarray | None = None
    bearing: np.ndarray | None = None
    matrix: np.ndarray | None = None
    truth: Truth | None = None
    source: str = "<scenario>"
    meta: dict = field(default_factory=dict)

    def matrices(self) -> dict[str, np.ndarray]:
        """The matrices present, by name."""
        return {k: getattr(self, k) for k in MATRIX_KEYS if getattr(self, k) is not None}


def load_scenario(path) -> Scenario:
    """Read and validate a scenario file; raises :class:`ScenarioError` on any problem."""
    source = os.fspath(path)
    try:
        with open(source, encoding="utf-8") as fh:
            text = fh.read()
    except FileNotFoundError:
        raise ScenarioError(source, None, "no such file") from None
    except IsADirectoryError:
        raise ScenarioError(source, None, "is a directory, not a scenario file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, None, f"cannot be read ({exc.__class__.__name__}: {exc})") from None
    try:
        # NaN / Infinity (not JSON, but common) are read as floats, so that the validation
        # below can reject them naming their entry.
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ScenarioError(source, None, f"not valid JSON (line {exc.lineno}, column {exc.colno}: {exc.msg})") from None
    return parse_scenario(data, source)


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate a decoded scenario (a dict) and build a :class:`Scenario`."""
    if not isinstance(data, dict):
        raise ScenarioError(source, None, f"the top level must be a JSON object, got {_kind(data)}")
    fmt = data.get("format")
    if fmt != FORMAT:
        raise ScenarioError(source, "format", f"expected {FORMAT!r}, got {fmt!r}")
    unknown = sorted(set(data) - KNOWN_KEYS)
    if unknown:
        raise ScenarioError(source, unknown[0], f"unknown key (known: {', '.join(sorted(KNOWN_KEYS))})")
    n = data.get("n")
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ScenarioError(source, "n", f"must be a positive integer, got {n!r}")
    name = data.get("name", "")
    if not isinstance(name, str):
        raise ScenarioError(source, "name", f"must be a string, got {_kind(name)}")
    sc = Scenario(n=n, name=name, source=source)
    for key in MATRIX_KEYS:
        if data.get(key) is not None:
            setattr(sc, key, _parse_matrix(data[key], key, n, source))
    if data.get("truth") is not None:
        sc.truth = _parse_truth(data["truth"], n, source)
    sc.meta = {k: data[k] for k in ("source", "description", "meta") if k in data}
    return sc


def _kind(v) -> str:
    return {dict: "an object", list: "a list", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(v), type(v).__name__
    )


def _parse_matrix(rows, key, n, source):
    if not isinstance(rows, list):
        raise ScenarioError(source, key, f"must be a list of {n} rows, got {_kind(rows)}")
    if len(rows) != n:
        raise ScenarioError(source, key, f"has {len(rows)} rows, but n = {n}")
    out = np.empty((n, n), dtype=object)
    for i, row in enumerate(rows):
        if not isinstance(row, list):
            raise ScenarioError(source, f"{key}[{i}]", f"must be a list of {n} entries, got {_kind(row)}")
        if len(row) != n:
            raise ScenarioError(source, f"{key}[{i}]", f"has {len(row)} entries, but n = {n}")
        for j, value in enumerate(row):
            where = f"{key}[{i}][{j}]"
            number = parse_entry(value, where, source)
            if key != "matrix":
                _check_measurement(number, key, i, j, where, source)
            out[i, j] = number
    return out


def parse_entry(value, where: str, source: str):
    """One matrix entry as a :class:`~fuzzloc.fuzzy.FuzzyNumber`, or ``None`` for ``null``."""
    if value is None:
        return None
    try:
        if isinstance(value, bool):
            raise ScenarioError(source, where, "a boolean is not a measurement")
        if isinstance(value, (int, float)):
            return fuzzy.crisp(_finite(value, where, source))
        if not isinstance(value, dict) or len(value) != 1:
            raise ScenarioError(
                source, where, "must be null, a number, or an object with one key of tfn, gfn, trap, interval, cuts"
            )
        (family, params), = value.items()
        if family == "cuts":
            return _parse_cuts(params, where, source)
        arity = {"tfn": 3, "gfn": 3, "trap": 4, "interval": 2}.get(family)
        if arity is None:
            raise ScenarioError(source, where, f"unknown fuzzy number {family!r} (known: tfn, gfn, trap, interval, cuts)")
        if not isinstance(params, list) or len(params) != arity:
            raise ScenarioError(source, where, f"{family} needs a list of {arity} numbers, got {json.dumps(params)}")
        nums = [_number(p, where, source, allow_inf=(family == "interval")) for p in params]
        maker = {"tfn": fuzzy.tfn, "gfn": fuzzy.gfn, "trap": fuzzy.trap, "interval": fuzzy.interval_fn}[family]
        return maker(*nums)
    except fuzzy.FuzzyNumberError as exc:
        raise ScenarioError(source, where, str(exc)) from None


def _number(p, where, source, allow_inf=False):
    if isinstance(p, bool) or not isinstance(p, (int, float)):
        raise ScenarioError(source, where, f"expected a number, got {json.dumps(p)}")
    if allow_inf and p in (math.inf, -math.inf):
        return float(p)
    return _finite(p, where, source)


def _finite(p, where, source):
    p = float(p)
    if not math.isfinite(p):
        raise ScenarioError(source, where, f"{p} is not a finite number")
    return p


def _parse_cuts(params, where, source):
    if not isinstance(params, dict) or set(params) != {"levels", "lo", "hi"}:
        raise ScenarioError(source, where, 'cuts needs an object {"levels": [...], "lo": [...], "hi": [...]}')
    arrays = {}
    for k in ("levels", "lo", "hi"):
        v = params[k]
        if not isinstance(v, list) or not v:
            raise ScenarioError(source, f"{where}.cuts.{k}", "must be a non-empty list of numbers")
        arrays[k] = [_number(p, f"{where}.cuts.{k}", source, allow_inf=(k != "levels")) for p in v]
    if not (len(arrays["levels"]) == len(arrays["lo"]) == len(arrays["hi"])):
        raise ScenarioError(source, f"{where}.cuts", "levels, lo and hi must have the same length")
    return fuzzy.from_cuts(arrays["levels"], arrays["lo"], arrays["hi"])


def _check_measurement(number, key, i, j, where, source):
    if number is None:
        return
    if i == j:
        if not (isinstance(number, fuzzy.CrispFN) and number.params[0] == 0.0):
            raise ScenarioError(source, where, "a diagonal entry must be null or 0")
        return
    if key == "distance":
        peak, top = _peak_and_top(number)
        if peak < 0:
            raise ScenarioError(source, where, f"a distance must not be below 0 (peak at {peak:g})")
        if top < 0:
            raise ScenarioError(source, where, "a distance must not be below 0")
    elif not isinstance(number, (fuzzy.GaussianFN, fuzzy.TriangularFN, fuzzy.CrispFN)):  # those have a point core
        core = number.cut(1.0)
        if float(core.hi) - float(core.lo) > math.pi:
            raise ScenarioError(source, where, f"an angle entry wider than pi (core of width {float(core.hi - core.lo):.3g})")


def _peak_and_top(number):
    """The peak and the upper end of the support, from the parameters where it is cheap."""
    p = number.params
    if isinstance(number, fuzzy.GaussianFN):
        return p[0], (np.inf if p[2] > 0 else p[0])
    if isinstance(number, fuzzy.TriangularFN):
        return p[1], p[2]
    if isinstance(number, fuzzy.TrapezoidalFN):
        return 0.5 * (p[1] + p[2]), p[3]
    if isinstance(number, fuzzy.CrispFN):
        return p[0], p[0]
    if isinstance(number, fuzzy.IntervalFN):
        return 0.5 * (p[0] + p[1]) if np.isfinite(p[0] + p[1]) else p[1], p[1]
    return number.peak, (float(number.support.hi) if number.bounded else np.inf)


def _parse_truth(t, n, source):
    if not isinstance(t, dict):
        raise ScenarioError(source, "truth", f"must be an object with x, y (and heading), got {_kind(t)}")
    unknown = sorted(set(t) - {"x", "y", "heading"})
    if unknown:
        raise ScenarioError(source, f"truth.{unknown[0]}", "unknown key (known: x, y, heading)")
    vals = {}
    for k in ("x", "y", "heading"):
        if k not in t or t[k] is None:
            if k == "heading":
                continue
            raise ScenarioError(source, f"truth.{k}", "is required")
        v = t[k]
        if not isinstance(v, list) or len(v) != n:
            raise ScenarioError(source, f"truth.{k}", f"must be a list of n = {n} numbers")
        vals[k] = np.array([_finite(_number(p, f"truth.{k}[{i}]", source), f"truth.{k}[{i}]", source) for i, p in enumerate(v)])
    return Truth(vals["x"], vals["y"], vals.get("heading"))


# ---------------------------------------------------------------- writing


def entry_to_json(number):
    """The JSON form of one fuzzy number (or ``None``)."""
    if number is None:
        return None
    if isinstance(number, fuzzy.CrispFN):
        return float(number.params[0])
    if isinstance(number, fuzzy.CutsFN):
        return {"cuts": {"levels": number.levels.tolist(), "lo": _json_bounds(number.lo), "hi": _json_bounds(number.hi)}}
    family = {fuzzy.TriangularFN: "tfn", fuzzy.GaussianFN: "gfn", fuzzy.TrapezoidalFN: "trap", fuzzy.IntervalFN: "interval"}
    for cls, key in family.items():
        if isinstance(number, cls):
            return {key: [float(p) for p in number.params]}
    raise TypeError(f"cannot write {number!r} to a scenario file")


def _json_bounds(a):
    # JSON has no infinity: unbounded cut bounds are written as +-1e308 (read back as the same).
    return [float(np.clip(v, -1e308, 1e308)) for v in np.asarray(a, float)]


def scenario_to_dict(sc: Scenario) -> dict:
    out: dict = {"format": FORMAT, "name": sc.name, "n": sc.n}
    out.update({k: v for k, v in sc.meta.items() if k in ("source", "description")})
    for key, m in sc.matrices().items():
        out[key] = [[entry_to_json(m[i, j]) for j in range(sc.n)] for i in range(sc.n)]
    if sc.truth is not None:
        out["truth"] = {"x": sc.truth.x.tolist(), "y": sc.truth.y.tolist()}
        if sc.truth.heading is not None:
            out["truth"]["heading"] = sc.truth.heading.tolist()
    return out


def save_scenario(sc: Scenario, path) -> None:
    """Write a scenario as a ``fuzzloc-scenario/1`` JSON file (readable by :func:`load_scenario`)."""
    with open(path, "w", encoding="utf-8") as fh:
        json.dump(scenario_to_dict(sc), fh, indent=1)
        fh.write("\n")
