"""The fixed point of the matrix contractors on dense groups, n = 4 to 200, 10 levels, and its growth with n."""

from __future__ import annotations

import numpy as np

from .common import run_case

CASES = [(4, "az,dist,azdist"), (14, "az,dist,azdist"), (50, "az,dist,azdist"), (100, "az,dist,azdist"),
         (200, "az,dist,azdist"), (4, "br,dist,brdist"), (14, "br,dist,brdist"), (50, "br,dist,brdist")]


def run(levels=10, max_sweeps=200, cases=CASES):
    rows = []
    for n, cs in cases:
        print(f"  fixed point n={n} {cs} ...", flush=True)
        rows.append(run_case(["bench.fixpoint_case", str(n), cs, str(levels), str(max_sweeps)]))
    return rows


def exponent(ns, ts) -> float:
    """The least-squares slope of log t against log n: t grows as n to this power."""
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def growth(rows, constraints="az,dist,azdist", n_min=14) -> str:
    """A sentence with the fitted exponents of the total time and of the time per sweep."""
    pick = [r for r in rows if r["constraints"] == constraints and r["n"] >= n_min]
    if len(pick) < 2:
        return ""
    ns = [r["n"] for r in pick]
    return (
        f"Growth with n ({constraints}, n = {', '.join(map(str, ns))}; least-squares fit of log time on log n): "
        f"total time ~ n^{exponent(ns, [r['seconds'] for r in pick]):.2f}, time per sweep ~ "
        f"n^{exponent(ns, [r['seconds_per_sweep'] for r in pick]):.2f}, sweeps ~ n^{exponent(ns, [r['sweeps'] for r in pick]):.2f} "
        "(the triples are n³/2: a sweep that contracted all of them at every level would grow as n³)."
    )


def markdown(rows) -> str:
    out = [
        "| n | constraints | levels | sweeps | converged | total s | s / sweep | peak RSS MB | width after / before | truth kept |",
        "|---:|---|---:|---:|---|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['n']} | {r['constraints']} | {r['levels']} | {r['sweeps']} | {r['converged']} | {r['seconds']:.2f} | "
            f"{r['seconds_per_sweep']:.3f} | {r['peak_rss_mb']:.0f} | {r['width_ratio']:.3f} | {r['truth_kept']} |"
        )
    return "\n".join(out)
