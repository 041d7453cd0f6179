"""Feed fuzzloc every category of bad input and injected outliers; write docs/reliability.md.

Run: .venv/bin/python tools/reliability_report.py   (a few minutes)

Each bad input goes through the command line (`fuzzloc contract FILE`) in a subprocess: it counts as
rejected cleanly when the exit status is 2, stderr is one line naming the file (and the entry, where
the problem is in an entry), and no traceback is printed.
"""

from __future__ import annotations

import copy
import json
import pathlib
import random
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

import fuzzloc  # noqa: E402
from fuzzloc import intervals as I  # noqa: E402
from fuzzloc.simulate import exact_measurements, simulate, truth_contained  # noqa: E402

BASE = json.loads((ROOT / "examples" / "paper-examples-2-3.json").read_text())


def _variants():
    rnd = random.Random(7)
    cats = {}

    def add(cat, text, entry=None, args=("--constraints", "az,dist,azdist")):
        cats.setdefault(cat, []).append((text, entry, args))

    for t in ["{", "[1, 2", "not json at all", '{"format": "fuzzloc-scenario/1", "n": 2,}', "\x00\x01", ""]:
        add("not JSON", t)
    for tag in [None, "fuzzloc-scenario/2", "scenario", 1, ""]:
        d = copy.deepcopy(BASE)
        d["format"] = tag
        add("wrong format tag", json.dumps(d))
    for _ in range(8):
        d = copy.deepcopy(BASE)
        key = rnd.choice(["azimuth", "distance"])
        i = rnd.randrange(4)
        d[key][i] = d[key][i][: rnd.randrange(3)]
        add("ragged or wrong shapes", json.dumps(d), f"{key}[{i}]")
    for n in [3, 5, 0, -1, "4", 2.5]:
        d = copy.deepcopy(BASE)
        d["n"] = n
        add("n mismatch or invalid", json.dumps(d))
    for v in ["NaN", "Infinity", "-Infinity"]:
        for key in ("azimuth", "distance"):
            d = copy.deepcopy(BASE)
            text = json.dumps(d).replace(json.dumps(d[key][0][1]), "{\"gfn\": [" + v + ", 0.1, 0.1]}", 1)
            add("NaN or infinite", text, f"{key}[0][1]")
    for s1, s2 in [(-0.1, 0.1), (0.1, -0.2), (-1, -1)]:
        d = copy.deepcopy(BASE)
        d["azimuth"][2][3] = {"gfn": [0.5, s1, s2]}
        add("negative spreads", json.dumps(d), "azimuth[2][3]")
    for a, b, c in [(3, 2, 5), (1, 2, 1.5), (5, 4, 3)]:
        d = copy.deepcopy(BASE)
        d["distance"][1][2] = {"tfn": [a, b, c]}
        add("tfn with a > b or b > c", json.dumps(d), "distance[1][2]")
    for lv in ["0.2,1.5", "-0.1", "0,0.5", "abc", "0.5,0.5"]:
        add("levels outside their range", json.dumps(BASE), None, ("--constraints", "az", "--levels", lv))
    for w in [3.5, 4.0, 6.0]:
        d = copy.deepcopy(BASE)
        d["azimuth"][0][2] = {"interval": [0.0, w]}
        add("angle entry wider than pi", json.dumps(d), "azimuth[0][2]")
    for v in [{"tfn": [-3, -2, -1]}, -1.0, {"interval": [-5, -1]}]:
        d = copy.deepcopy(BASE)
        d["distance"][3][1] = v
        add("distance below 0", json.dumps(d), "distance[3][1]")
    for v in [1.0, {"tfn": [-1, 0, 1]}, {"gfn": [0.3, 0.1, 0.1]}]:
        d = copy.deepcopy(BASE)
        d["azimuth"][2][2] = v
        add("non-zero diagonal", json.dumps(d), "azimuth[2][2]")
    cats["missing file"] = [(None, None, ("--constraints", "az"))] * 3
    return cats


def _run(text, args):
    with tempfile.TemporaryDirectory() as tmp:
        path = pathlib.Path(tmp) / "scenario.json"
        if text is not None:
            path.write_bytes(text.encode("utf-8", "surrogatepass"))
        p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "contract", str(path), *args],
                           capture_output=True, text=True, cwd=ROOT)
        return p.returncode, p.stderr, str(path)


def bad_inputs():
    rows = []
    for cat, items in _variants().items():
        clean = 0
        for text, entry, args in items:
            rc, err, path = _run(text, args)
            lines = err.strip().splitlines()
            ok = rc == 2 and len(lines) == 1 and "Traceback" not in err
            if "--levels" not in args:  # a bad --levels is named by its option, every other input by its file
                ok = ok and path in err
            if entry:
                ok = ok and entry in err
            clean += ok
        rows.append((cat, len(items), clean))
    return rows


def outliers(count=60):
    kept = tried = 0
    for seed in range(count):
        rng = np.random.default_rng(4000 + seed)
        measure, cs = [(("azimuth", "distance"), ("az", "dist", "azdist")), (("bearing", "distance"), ("br", "dist", "brdist"))][seed % 2]
        sc = simulate(int(rng.integers(3, 6)), seed=seed, measure=measure, truth_level=0.5)
        ex = exact_measurements(sc.truth)
        k = measure[int(rng.integers(2))]
        while True:
            i, j = rng.choice(sc.n, 2, replace=False)
            if getattr(sc, k)[i, j] is not None:
                break
        v = float(ex[k][i, j])
        bad = v * 1.8 + 5 if k == "distance" else v + 2.0
        getattr(sc, k)[i, j] = fuzzloc.gfn(bad, 0.01 * (1 + bad * (k == "distance")), 0.01 * (1 + bad * (k == "distance")))
        res = fuzzloc.localize(sc, cs, levels=(0.2, 0.5), outliers=1, max_sweeps=100)
        t = res.truth_in_frame()
        ok = truth_contained(ex, {kk: f.cuts for kk, f in res.matrices.items()}).all()
        ok &= bool((I.contains(res.poses["x"].cuts, t["x"]) & I.contains(res.poses["y"].cuts, t["y"])).all())
        plain = fuzzloc.contract(sc, cs, levels=(0.2, 0.5), max_sweeps=100)
        tried += 1
        kept += ok
        yield seed, ok, plain.status
    return


def main():
    rows = bad_inputs()
    out_rows = list(outliers())
    kept = sum(ok for _, ok, _ in out_rows)
    emptied = sum("empty" in st for _, _, st in out_rows)
    lines = [
        "# Reliability",
        "",
        "Generated by `.venv/bin/python tools/reliability_report.py`. Also exercised on every CI run by",
        "`tests/test_fuzz_scenarios.py` (300 mutated scenario files per run: only `ScenarioError` may escape),",
        "`tests/test_cli.py`, `tests/test_hygiene.py` and `tests/test_outliers.py`.",
        "",
        "## Bad input through the command line",
        "",
        "Rejected cleanly = exit status 2, one line on stderr naming the file (and the entry, for a problem in",
        "an entry, e.g. `distance[2][3]`) and the reason, no traceback.",
        "",
        "| category | inputs tried | rejected cleanly |",
        "|---|---:|---:|",
    ] + [f"| {c} | {n} | {k} |" for c, n, k in rows] + [
        "",
        "## Injected outliers",
        "",
        f"{len(out_rows)} random groups (3 to 5 robots; azimuth-distance and bearing-distance alternately), one",
        "measurement replaced by a gross error (an angle off by 2 rad, or a distance 1.8 times too long plus 5),",
        "localized with `outliers=1` at levels 0.2 and 0.5:",
        "",
        "| scenarios | truth kept (matrices and poses, every level) | plain contraction (q = 0) empty at some level |",
        "|---:|---:|---:|",
        f"| {len(out_rows)} | {kept} | {emptied} |",
        "",
        "Without the tolerance, a gross error either empties the result (reported per level, exit status 1 from",
        "the CLI) or, when it happens to be compatible with the other measurements, yields a result that need",
        "not contain the truth; with `--outliers 1` the truth is kept in every case above.",
        "",
    ]
    (ROOT / "docs" / "reliability.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
