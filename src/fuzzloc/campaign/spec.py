"""The campaign spec: a TOML grid of simulated groups, validated into a :class:`Spec`.

A spec names the groups per grid point, the levels, the methods and the grid::

    name = "coverage"
    groups = 20                      # per grid point, seeds 0..groups-1
    levels = [0.2, 0.5]
    methods = ["fuzzloc", "gtsam"]
    [grid]
    robots = [5, 10]
    measure = ["azimuth,distance", "bearing,distance"]
    noise = ["bounded", "biased", "outlier"]
    drop = [0.0, 0.3]

Every problem is one :class:`SpecError` naming the spec, the key and the reason. The keys and
their defaults are in ``docs/campaigns.md`` (and :data:`TOP_KEYS`, :data:`GRID_KEYS`).
"""

from __future__ import annotations

import itertools
import math
import os
import sys
from dataclasses import dataclass, field

from ..errors import one_line
from . import noise as noise_models

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["Spec", "SpecError", "load_spec", "parse_spec", "task_id", "METHODS", "TOP_KEYS", "GRID_KEYS"]

METHODS = ("fuzzloc", "gtsam")
MEASUREMENTS = ("azimuth", "bearing", "distance")  # the canonical order of a measure
#: the most tasks (groups times grid points) of one campaign: the client lists them all first
MAX_TASKS = 10**6
TOP_KEYS = ("name", "groups", "levels", "methods", "truth_level", "angle_spread", "distance_spread", "gtsam_sigmas",
            "grid", "debug")
#: grid key -> default values
GRID_KEYS = {"robots": (10,), "measure": ("azimuth,distance",), "noise": ("bounded",), "drop": (0.0,)}
DEBUG_KEYS = ("fail_seeds", "sleep")
#: the settings a resumed campaign must share with the one it resumes (the grid may grow)
SETTINGS = ("levels", "methods", "truth_level", "angle_spread", "distance_spread", "gtsam_sigmas")


class SpecError(ValueError):
    """A bad campaign spec: ``source: key: reason`` on one line."""

    def __init__(self, source: str, key: str | None, reason: str):
        self.source, self.key, self.reason = source, key, reason
        super().__init__(f"{source}: {key}: {reason}" if key else f"{source}: {reason}")


@dataclass(frozen=True)
class Spec:
    """A validated campaign: ``groups`` seeds at every point of the grid ``robots x measure x noise x drop``.

    ``measure`` entries are comma-separated matrix names in the order azimuth, bearing, distance;
    ``noise`` entries canonical model names (:func:`fuzzloc.campaign.noise.canonical`).
    ``debug`` holds the hooks meant for tests: ``fail_seeds`` (the tasks of these seeds raise)
    and ``sleep`` (seconds each task waits first).
    """

    name: str
    groups: int
    levels: tuple
    methods: tuple = ("fuzzloc",)
    robots: tuple = GRID_KEYS["robots"]
    measure: tuple = GRID_KEYS["measure"]
    noise: tuple = GRID_KEYS["noise"]
    drop: tuple = GRID_KEYS["drop"]
    truth_level: float = 0.5
    angle_spread: float = 0.03
    distance_spread: float = 0.04
    gtsam_sigmas: float | None = None
    debug: dict = field(default_factory=dict)
    source: str = "<spec>"

    def settings(self) -> dict:
        """What a resumed campaign must share with the one in its directory."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in ((k, getattr(self, k)) for k in SETTINGS)}

    def points(self) -> list[dict]:
        """The grid points, in the order of the spec's lists (robots slowest)."""
        return [dict(robots=r, measure=m, noise=z, drop=d)
                for r, m, z, d in itertools.product(self.robots, self.measure, self.noise, self.drop)]

    def tasks(self, threads: int = 1) -> list[dict]:
        """One task per grid point and seed: the parameters a worker needs, nothing else.

        ``threads`` is the compiled engine's threads per task (1: one task per core).
        """
        common = {"levels": list(self.levels), "methods": list(self.methods), "truth_level": self.truth_level,
                  "angle_spread": self.angle_spread, "distance_spread": self.distance_spread,
                  "gtsam_sigmas": self.gtsam_sigmas, "threads": int(threads), "debug": dict(self.debug)}
        return [{"task": task_id(p, s), **p, "seed": s, **common} for p in self.points() for s in range(self.groups)]


def task_id(point: dict, seed: int) -> str:
    """A stable id of a grid point and seed, e.g. ``n10-azimuth+distance-biased:0.5-drop0.3-s7``."""
    return f"n{point['robots']}-{point['measure'].replace(',', '+')}-{point['noise']}-drop{float(point['drop'])!r}-s{seed}"


#: the largest spec file read (a spec is a few lines; a device or a huge file is no spec)
MAX_SPEC_BYTES = 1 << 20


def load_spec(path) -> Spec:
    """Read and validate a TOML spec file; raises :class:`SpecError`."""
    source = os.fspath(path)
    try:
        if os.path.exists(source) and not os.path.isdir(source) and not os.path.isfile(source):
            raise SpecError(source, None, "not a regular file (a device or a pipe), not a campaign spec")
        with open(source, "rb") as fh:
            raw = fh.read(MAX_SPEC_BYTES + 1)
        if len(raw) > MAX_SPEC_BYTES:
            raise SpecError(source, None, f"more than {MAX_SPEC_BYTES:,} bytes: not a campaign spec")
        data = tomllib.loads(raw.decode("utf-8"))
    except SpecError:
        raise
    except FileNotFoundError:
        raise SpecError(source, None, "no such file") from None
    except IsADirectoryError:
        raise SpecError(source, None, "is a directory, not a campaign spec") from None
    except OSError as exc:
        raise SpecError(source, None, f"cannot be read ({exc.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise SpecError(source, None, f"not valid TOML ({exc})") from None
    except ValueError as exc:  # an integer of more digits than Python converts
        raise SpecError(source, None, f"not valid TOML: {one_line(str(exc)).split(';')[0]}") from None
    except RecursionError:
        raise SpecError(source, None, "not valid TOML (nested too deeply)") from None
    default = os.path.splitext(os.path.basename(source))[0]
    return parse_spec(data, source, default_name=default)


def parse_spec(data: dict, source: str = "<spec>", default_name: str = "campaign") -> Spec:
    """Validate a decoded spec (a dict as TOML gives it); raises :class:`SpecError`."""
    if not isinstance(data, dict):
        raise SpecError(source, None, "expected a table of keys")
    _unknown(data, TOP_KEYS, source, "")
    for key in ("groups", "levels"):
        if key not in data:
            raise SpecError(source, key, "missing (required)")
    v = _Validator(source)
    grid = v.table(data, "grid")
    _unknown(grid, GRID_KEYS, source, "grid.")
    debug = v.table(data, "debug")
    _unknown(debug, DEBUG_KEYS, source, "debug.")
    name = data.get("name", default_name)
    if not isinstance(name, str) or not name.strip():
        raise SpecError(source, "name", f"expected a non-empty string, got {name!r}")
    if not name.isprintable():  # a newline splits the progress line and the report's heading
        raise SpecError(source, "name", f"{name!r} holds a control character (a newline, a tab, ...)")
    truth_level = v.number(data, "truth_level", 0.5, lambda x: 0 < x <= 1, "in (0, 1]")
    levels = v.numbers(data, "levels", lambda x: 0 < x <= 1, "in (0, 1]")
    measure = v.strings(grid, "measure", _measure, "grid.")
    noise = v.strings(grid, "noise", noise_models.canonical, "grid.")
    needs = [z for z in noise if z != "bounded"]
    lacking = [m for m in measure if "distance" not in m.split(",")]
    if needs and lacking:
        raise SpecError(source, "grid.noise", f"{needs[0]!r} changes distances, and grid.measure {lacking[0]!r} has none")
    sigmas = data.get("gtsam_sigmas")
    groups, robots = v.integer(data, "groups", 1, 10**7), v.integers(grid, "robots", 2, 5000, "grid.")
    drop = v.numbers(grid, "drop", lambda x: 0 <= x < 1, "in [0, 1)", "grid.")
    _outliers_fit(v, grid, noise, robots)
    tasks = groups * len(robots) * len(measure) * len(noise) * len(drop)
    if tasks > MAX_TASKS:  # every task is listed (and its rows kept) before the first one runs
        raise SpecError(source, "groups", f"{groups:,} groups at each of the grid's {tasks // groups:,} points make "
                        f"{tasks:,} tasks, more than the {MAX_TASKS:,} of one campaign (split it into several)")
    return Spec(
        name=name.strip(),
        groups=groups,
        levels=tuple(sorted(levels)),
        methods=v.strings(data, "methods", _method, "", default=("fuzzloc",)),
        robots=robots,
        measure=measure,
        noise=noise,
        drop=drop,
        truth_level=truth_level,
        angle_spread=v.number(data, "angle_spread", 0.03, lambda x: 0 < x <= 1, "in (0, 1] (radians)"),
        distance_spread=v.number(data, "distance_spread", 0.04, lambda x: 0 < x <= 1, "in (0, 1] (relative)"),
        gtsam_sigmas=None if sigmas is None else v.number(data, "gtsam_sigmas", None, lambda x: 0 < x <= 100, "in (0, 100]"),
        debug=_debug(v, debug),
        source=source,
    )


def _unknown(table, known, source, prefix):
    for k in table:
        if k not in known:
            raise SpecError(source, prefix + k, f"unknown key (known: {', '.join(known)})")


def _outliers_fit(v, grid, noise, robots):
    """Refuse ``outlier:K`` where the grid's smallest group measures fewer than ``K`` distances
    (``n (n - 1)``, both ways): every task of that point could only be an error row."""
    n = min(robots)
    for k, z in enumerate(noise):
        kind, count = noise_models.parse(z)
        if kind == "outlier" and count > n * (n - 1):
            where = f"grid.noise[{k}]" if isinstance(grid.get("noise"), list) else "grid.noise"
            v.fail(where, f"{z!r}: {count} outliers asked for, but a group of {n} robots (grid.robots) "
                          f"measures at most {n * (n - 1)} distances")


def _method(m):
    if m not in METHODS:
        raise ValueError(f"unknown method {m!r} (known: {', '.join(METHODS)})")
    return m


def _measure(m):
    names = [t.strip() for t in m.split(",") if t.strip()]
    bad = [t for t in names if t not in MEASUREMENTS]
    if bad or not names:
        raise ValueError(f"{m!r}: expected comma-separated names among {', '.join(MEASUREMENTS)}")
    if len(set(names)) != len(names):
        raise ValueError(f"{m!r}: a name is repeated")
    return ",".join(t for t in MEASUREMENTS if t in names)


def _debug(v, debug):
    out = {}
    if "fail_seeds" in debug:
        out["fail_seeds"] = list(v.integers(debug, "fail_seeds", 0, 10**7, "debug."))
    if "sleep" in debug:
        out["sleep"] = v.number(debug, "sleep", 0.0, lambda x: 0 <= x <= 60, "in [0, 60] (seconds)", "debug.")
    return out


class _Validator:
    """Typed reads of spec keys, each failure a :class:`SpecError` naming the key (and the item)."""

    def __init__(self, source):
        self.source = source

    def fail(self, key, reason):
        raise SpecError(self.source, key, reason)

    def table(self, data, key):
        t = data.get(key, {})
        if not isinstance(t, dict):
            self.fail(key, f"expected a table ([{key}]), got {t!r}")
        return t

    def _items(self, table, key, prefix, default=None):
        if key not in table:
            return list(default if default is not None else GRID_KEYS[key]), None
        value = table[key]
        items = value if isinstance(value, list) else [value]
        if not items and prefix != "debug.":  # an empty list of test hooks is no hook
            self.fail(prefix + key, "the list is empty")
        return items, value

    def _distinct(self, out, key):
        seen = set()
        for k, x in enumerate(out):
            if x in seen:
                self.fail(f"{key}[{k}]", f"{x!r} is repeated")
            seen.add(x)
        return tuple(out)

    def _real(self, x, key, check, what):
        if isinstance(x, bool) or not isinstance(x, (int, float)):
            self.fail(key, f"expected a number {what}, got {x!r}")
        if isinstance(x, int) and abs(x) > sys.float_info.max:  # float(x) would overflow
            self.fail(key, f"an integer beyond the largest float (1.8e308) is not {what}")
        if not (math.isfinite(x) and check(float(x))):
            self.fail(key, f"{x!r} is not {what}")
        return float(x)

    def number(self, table, key, default, check, what, prefix=""):
        return default if key not in table else self._real(table[key], prefix + key, check, what)

    def numbers(self, table, key, check, what, prefix=""):
        items, given = self._items(table, key, prefix)
        name = prefix + key
        return self._distinct([self._real(x, f"{name}[{k}]" if isinstance(given, list) else name, check, what)
                               for k, x in enumerate(items)], name)

    def integer(self, table, key, lo, hi, prefix="", name=None):
        x, name = table[key], name or prefix + key
        if isinstance(x, bool) or not isinstance(x, int):
            self.fail(name, f"expected an integer, got {x!r}")
        if not lo <= x <= hi:
            self.fail(name, f"{x} is not in [{lo}, {hi}]")
        return x

    def integers(self, table, key, lo, hi, prefix=""):
        items, given = self._items(table, key, prefix, default=() if prefix == "debug." else None)
        name = prefix + key
        return self._distinct([self.integer({key: x}, key, lo, hi, name=f"{name}[{k}]" if isinstance(given, list) else name)
                               for k, x in enumerate(items)], name)

    def strings(self, table, key, parse, prefix, default=None):
        items, given = self._items(table, key, prefix, default)
        name, out = prefix + key, []
        for k, x in enumerate(items):
            where = f"{name}[{k}]" if isinstance(given, list) else name
            if not isinstance(x, str):
                self.fail(where, f"expected a string, got {x!r}")
            try:
                out.append(parse(x))
            except ValueError as exc:
                self.fail(where, str(exc))
        return self._distinct(out, name)
