"""The fixed point of the matrix contractors on dense groups, n = 4 to 200, 10 levels, and its growth with n."""

from __future__ import annotations

import numpy as np

from .common import markdown_table, run_case

CASES = [(4, "az,dist,azdist"), (14, "az,dist,azdist"), (50, "az,dist,azdist"), (100, "az,dist,azdist"),
         (200, "az,dist,azdist"), (4, "br,dist,brdist"), (14, "br,dist,brdist"), (50, "br,dist,brdist")]
#: the numpy engine's cases ("before"; n >= 100 took 34 s and 298 s: not rerun)
REFERENCE_CASES = [(4, "az,dist,azdist"), (14, "az,dist,azdist"), (50, "az,dist,azdist")]


def run(levels=10, max_sweeps=200, cases=CASES, engine="compiled"):
    rows = []
    for n, cs in cases:
        print(f"  fixed point n={n} {cs} ({engine}) ...", flush=True)
        rows.append(run_case(["bench.fixpoint_case", str(n), cs, str(levels), str(max_sweeps), engine]))
    return rows


def exponent(ns, ts) -> float:
    """The least-squares slope of log t against log n: t grows as n to this power."""
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def growth(rows, constraints="az,dist,azdist", n_min=14, engine="compiled") -> str:
    """A sentence with the fitted exponents of the total time, the contractions and the time per contraction."""
    pick = [r for r in rows if r["constraints"] == constraints and r["n"] >= n_min and r.get("engine", "compiled") == engine]
    if len(pick) < 2:
        return ""
    ns = [r["n"] for r in pick]
    text = (f"Growth with n ({engine} engine, {constraints}, n = {', '.join(map(str, ns))}; least-squares fit of log y on "
            f"log n): total time ~ n^{exponent(ns, [r['seconds'] for r in pick]):.2f}")
    if all("contractions" in r for r in pick):
        text += (f", instances ~ n^{exponent(ns, [r['instances'] for r in pick]):.2f}, "
                 f"contractions ~ n^{exponent(ns, [r['contractions'] for r in pick]):.2f}, "
                 f"passes of the busiest level ~ n^{exponent(ns, [max(r['passes_per_level']) for r in pick]):.2f}, "
                 f"ns per contraction ~ n^{exponent(ns, [r['thread_ns_per_contraction'] for r in pick]):.2f}")
    return text + " (the triples are n³/2: a fixed number of passes over all of them at every level would grow as n³)."


def markdown(rows) -> str:
    header = ["n", "constraints", "engine", "passes (busiest level)", "contractions", "busiest thread's share",
              "ns / contraction (busiest thread)", "converged", "total s", "peak RSS MB", "width after / before", "truth kept"]
    out = []
    for r in rows:
        c = "contractions" in r
        out.append([r["n"], r["constraints"], r.get("engine", "compiled"), r["sweeps"],
                    f"{r['contractions']:.3g}" if c else "", f"{100 * r['busiest_thread_share']:.0f} %" if c else "",
                    f"{r['thread_ns_per_contraction']:.0f}" if c else "", r["converged"], f"{r['seconds']:.3f}",
                    f"{r['peak_rss_mb']:.0f}", f"{r['width_ratio']:.3f}", r["truth_kept"]])
    return markdown_table(header, out)
