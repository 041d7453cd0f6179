"""fuzzloc and Codac 2 on the same fixed point: az, dist, azdist, simulated groups, 10 levels.

Both start from the same initial cuts (``simulate(n, seed=n)``, levels r = 0.1, ..., 1) and
stop each level on the same test (no bound moving by more than 1e-4 of its width in a sweep):
Codac at the first such sweep, fuzzloc after two in a row. fuzzloc contracts all levels at
once; Codac (``bench/codac_case.py``: one ``CtcInverse`` per constraint type, all its
instances stacked in one ``CtcCartProd`` over local copies) solves each level separately. Each side runs in its own process: ``import codac`` switches its
process to upward rounding for good, so this module never imports it.

Usage: ``python -m bench.codac_compare`` prints the markdown table;
``python -m bench.codac_compare fuzzloc N MAX_SWEEPS PATH`` is the fuzzloc side of one case.
"""

from __future__ import annotations

import importlib.util
import json
import pathlib
import sys
import tempfile
import time

import numpy as np

from .common import run_case, total_width

ROOT = pathlib.Path(__file__).resolve().parents[1]
CASES = (4, 14, 50)
LEVELS = 10


def available() -> bool:
    """Whether codac is installed (found without importing it, which would change the rounding)."""
    return importlib.util.find_spec("codac") is not None


def fuzzloc_case(n, max_sweeps, save):
    """The fuzzloc side of one case (in its own process): timing, widths, truth; cuts saved to ``save``."""
    import fuzzloc
    from fuzzloc.simulate import simulate, truth_contained


    sc = simulate(n, seed=n, measure=["azimuth", "distance"], truth_level=0.5)
    levels = np.linspace(0.1, 1.0, LEVELS)
    t0 = time.perf_counter()
    res = fuzzloc.contract(sc, constraints=("az", "dist", "azdist"), levels=levels, max_sweeps=max_sweeps)
    seconds = time.perf_counter() - t0
    lo = np.stack([res.matrices[m].cuts.lo for m in ("azimuth", "distance")], axis=1)
    hi = np.stack([res.matrices[m].cuts.hi for m in ("azimuth", "distance")], axis=1)
    np.savez(save, lo=lo, hi=hi, levels=levels)
    inside = truth_contained(sc.truth, {k: f.cuts for k, f in res.matrices.items()})
    return {"n": n, "seconds": seconds, "sweeps": res.sweeps, "converged": res.converged, "width": total_width(lo, hi),
            "truth_kept": bool(inside[levels <= 0.5].all()), "any_empty": "empty" in res.status}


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
            fz = run_case(["bench.codac_compare", "fuzzloc", str(n), str(max_sweeps), fz_path], cwd=ROOT)
            cd = run_case(["bench.codac_case", str(n), str(max_sweeps), "--save", cd_path] + (["--centered"] if centered else []), cwd=ROOT)
            rows.append({
                "n": n,
                "fuzzloc_s": fz["seconds"], "codac_s": cd["seconds"], "codac_build_s": cd["build_seconds"],
                "time_ratio": cd["seconds"] / fz["seconds"],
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
    out = [
        "| n | fuzzloc s | Codac s (build) | Codac / fuzzloc time | fuzzloc width | Codac width | fuzzloc / Codac width | "
        "truth kept (fuzzloc / Codac) | sweeps fuzzloc | sweeps Codac per level | max entry difference | Codac tighter by at most |",
        "|---:|---:|---:|---:|---:|---:|---:|---|---:|---|---:|---:|",
    ]
    for r in rows:
        out.append(
            f"| {r['n']} | {r['fuzzloc_s']:.2f} | {r['codac_s']:.2f} ({r['codac_build_s']:.2f}) | {r['time_ratio']:.1f} | "
            f"{r['fuzzloc_width']:.6g} | {r['codac_width']:.6g} | {r['width_ratio']:.10f} | "
            f"{r['fuzzloc_truth_kept']} / {r['codac_truth_kept']} | {r['fuzzloc_sweeps']} | {r['codac_sweeps']} | "
            f"{r['max_diff']:.2g} | {r['codac_tighter']:.2g} ({r['codac_tighter_rel']:.1g} of the width) |"
        )
    return "\n".join(out)


if __name__ == "__main__":
    if sys.argv[1:2] == ["fuzzloc"]:
        n, max_sweeps, save = int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
        print(json.dumps(fuzzloc_case(n, max_sweeps, save)))
    else:
        print(markdown(run()))
