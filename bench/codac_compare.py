"""fuzzloc and Codac 2 on the same fixed point: az, dist, azdist, simulated groups, 10 levels.

Both start from the same initial cuts (``simulate(n, seed=n)``, levels r = 0.1, ..., 1) and
stop each level on a test of the same kind: Codac at the first sweep that moves no bound by
more than 1e-4 of its width; fuzzloc's compiled engine when its queue is empty (no variable
moved by more than 1e-6 of its width since it last woke its relations), its reference engine
after two sweeps in a row that move no bound by more than 1e-4. fuzzloc contracts all levels
(the compiled engine: the levels shared by its threads); Codac (``bench/codac_case.py``: one ``CtcInverse`` per constraint type, all its
instances stacked in one ``CtcCartProd`` over local copies) solves each level separately. Each side runs in its own process: ``import codac`` switches its
process to upward rounding for good, so this module never imports it.

Each side's time is the best of ``REPEATS[n]`` runs in its process (3 for n = 4 and 14, 1 for
n = 50, where Codac takes minutes): for fuzzloc, ``contract`` calls after a first one (timed
too: it loads the compiled engine from numba's cache and sets up its thread pool); for Codac,
its whole solve (building its contractors, then every level) again from the same initial
cuts. The numpy reference engine (``engine="reference"``) is timed as fuzzloc is, as the
"before". Other jobs on a shared machine only ever slow a run down, so the best run is the
one they disturbed least.

Usage: ``python -m bench.codac_compare`` prints the markdown table;
``python -m bench.codac_compare fuzzloc N MAX_SWEEPS PATH [ENGINE [REPEAT]]`` is the fuzzloc side of one case.
"""

from __future__ import annotations

import importlib.util
import json
import pathlib
import sys
import tempfile
import time

import numpy as np

from .common import markdown_table, run_case, total_width

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASES = (4, 14, 50)
LEVELS = 10
#: runs of each side per case, the best kept (one for cases not named)
REPEATS = {4: 3, 14: 3, 50: 1}


def available() -> bool:
    """Whether codac is installed (found without importing it, which would change the rounding)."""
    return importlib.util.find_spec("codac") is not None


def fuzzloc_case(n, max_sweeps, save, engine="compiled", repeat=1):
    """The fuzzloc side of one case (in its own process): timing (the first call, and the best
    of ``repeat`` calls after it), widths, truth; cuts saved to ``save``."""
    import fuzzloc
    from fuzzloc.simulate import simulate, truth_contained

    from .common import EngineStats

    sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
    levels = np.linspace(0.1, 1.0, LEVELS)
    call = lambda: fuzzloc.contract(sc, constraints=("az", "dist", "azdist"), levels=levels, max_sweeps=max_sweeps,  # noqa: E731
                                    engine=engine)
    t0 = time.perf_counter()
    call()
    first = time.perf_counter() - t0
    seconds = float("inf")
    for _ in range(int(repeat)):
        with EngineStats() as es:
            t0 = time.perf_counter()
            res = call()
            seconds = min(seconds, time.perf_counter() - t0)
    lo = np.stack([res.matrices[m].cuts.lo for m in ("azimuth", "distance")], axis=1)
    hi = np.stack([res.matrices[m].cuts.hi for m in ("azimuth", "distance")], axis=1)
    np.savez(save, lo=lo, hi=hi, levels=levels)
    inside = truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()})
    return {"n": n, "engine": engine, "seconds": seconds, "first_call_s": first, "sweeps": res.sweeps, "converged": res.converged,
            "width": total_width(lo, hi), "truth_kept": bool(inside[levels <= 0.5].all()), "any_empty": "empty" in res.status,
            **es.summary()}


def compare(fuzzloc_npz, codac_npz):
    """Entrywise comparison of the contracted cuts where both sides are non-empty.

    Returns ``max_diff`` (largest bound difference), ``codac_tighter`` (largest amount by
    which a Codac bound is inside fuzzloc's; 0 if never), the same relative to the entry's
    width, and whether both sides emptied the same levels.
    """
    f, c = np.load(fuzzloc_npz), np.load(codac_npz)
    both = ~np.isnan(f["lo"]) & ~np.isnan(c["lo"])
    inside_lo = np.where(both, c["lo"] - f["lo"], 0.0)  # > 0: Codac's lower bound is higher
    inside_hi = np.where(both, f["hi"] - c["hi"], 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        diffs = np.concatenate([np.abs(inside_lo[np.isfinite(inside_lo)]), np.abs(inside_hi[np.isfinite(inside_hi)])])
        tighter = np.fmax(inside_lo, inside_hi)
        rel = np.where(np.isfinite(tighter) & (tighter > 0), tighter / (f["hi"] - f["lo"]), 0.0)
    same_empty = np.array_equal(np.isnan(f["lo"]).reshape(len(f["lo"]), -1).any(1), np.isnan(c["lo"]).reshape(len(c["lo"]), -1).any(1))
    return {"max_diff": float(diffs.max(initial=0.0)), "codac_tighter": float(np.nanmax(np.fmax(tighter, 0.0))),
            "codac_tighter_rel": float(np.nanmax(rel)), "same_empty_levels": bool(same_empty)}


def run(cases=CASES, max_sweeps=200, centered=False):
    """One row per n: both sides' seconds, widths, truth kept, sweeps, and their entrywise comparison.

    Returns [] when codac is not installed. ``centered`` adds Codac's centered form to its
    ``CtcInverse`` (slower; it narrowed nothing more on these cases).
    """
    if not available():
        return []
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in cases:
            print(f"  fuzzloc vs codac n={n} ...", flush=True)
            fz_path, cd_path = f"{tmp}/fuzzloc-{n}.npz", f"{tmp}/codac-{n}.npz"
            k = str(REPEATS.get(n, 1))
            fz = run_case(["bench.codac_compare", "fuzzloc", str(n), str(max_sweeps), fz_path, "compiled", k], cwd=ROOT)
            ref = run_case(["bench.codac_compare", "fuzzloc", str(n), str(max_sweeps), f"{tmp}/ref-{n}.npz", "reference", k], cwd=ROOT)
            cd = run_case(["bench.codac_case", str(n), str(max_sweeps), "--save", cd_path, "--repeat", k]
                          + (["--centered"] if centered else []), cwd=ROOT)
            rows.append({
                "n": n, "repeat": int(k),
                "fuzzloc_s": fz["seconds"], "fuzzloc_first_s": fz["first_call_s"], "reference_s": ref["seconds"],
                "codac_s": cd["seconds"], "codac_build_s": cd["build_seconds"],
                "time_ratio": cd["seconds"] / fz["seconds"], "time_ratio_first": cd["seconds"] / fz["first_call_s"],
                "reference_ratio": cd["seconds"] / ref["seconds"], "reference_width": ref["width"],
                "fuzzloc_contractions": fz.get("contractions"), "fuzzloc_instances": fz.get("instances"),
                "fuzzloc_passes": " ".join(f"{p:g}" for p in fz.get("passes_per_level", [])),
                "fuzzloc_ns_per_contraction": fz.get("thread_ns_per_contraction"),
                "fuzzloc_busiest_share": fz.get("busiest_thread_share"),
                "fuzzloc_width": fz["width"], "codac_width": cd["width"], "width_ratio": fz["width"] / cd["width"],
                "fuzzloc_truth_kept": fz["truth_kept"], "codac_truth_kept": cd["truth_kept"],
                "fuzzloc_sweeps": fz["sweeps"], "codac_sweeps": " ".join(map(str, cd["sweeps"])),
                "fuzzloc_converged": fz["converged"], "codac_converged": cd["converged"],
                "any_empty": f"{fz['any_empty']}/{cd['any_empty']}",
                **compare(fz_path, cd_path),
            })
    return rows


def markdown(rows) -> str:
    """The comparison table (or a line saying it was skipped)."""
    if not rows:
        return "Skipped: Codac is not installed (`pip install codac`)."
    header = ["n", "fuzzloc s (first call)", "reference engine s", "Codac s (build)", "Codac / fuzzloc time",
              "Codac / reference time", "fuzzloc width", "Codac width", "fuzzloc / Codac width", "truth kept (fuzzloc / Codac)",
              "fuzzloc passes per level", "sweeps Codac per level", "max entry difference", "Codac tighter by at most"]
    out = [[r["n"], f"{r['fuzzloc_s']:.4f} ({r['fuzzloc_first_s']:.3f})", f"{r['reference_s']:.3f}",
            f"{r['codac_s']:.3f} ({r['codac_build_s']:.3f})", f"{r['time_ratio']:.1f}", f"{r['reference_ratio']:.1f}",
            f"{r['fuzzloc_width']:.6g}", f"{r['codac_width']:.6g}", f"{r['width_ratio']:.10f}",
            f"{r['fuzzloc_truth_kept']} / {r['codac_truth_kept']}", r["fuzzloc_passes"], r["codac_sweeps"],
            f"{r['max_diff']:.2g}", f"{r['codac_tighter']:.2g} ({r['codac_tighter_rel']:.1g} of the width)"] for r in rows]
    return markdown_table(header, out)


if __name__ == "__main__":
    if sys.argv[1:2] == ["fuzzloc"]:
        n, max_sweeps, save = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
        print(json.dumps(fuzzloc_case(n, max_sweeps, save, *sys.argv[5:7])))
    else:
        print(markdown(run()))
