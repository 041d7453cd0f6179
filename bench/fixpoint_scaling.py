"""The fixed point of the matrix contractors for n = 4, 14, 50, 100 robots, 10 levels."""

from __future__ import annotations

import json
import subprocess
import sys

CASES = [(4, "az,dist,azdist"), (14, "az,dist,azdist"), (50, "az,dist,azdist"), (100, "az,dist,azdist"),
         (4, "br,dist,brdist"), (14, "br,dist,brdist"), (50, "br,dist,brdist")]


def run(levels=10, max_sweeps=200, cases=CASES):
    rows = []
    for n, cs in cases:
        print(f"  fixed point n={n} {cs} ...", flush=True)
        p = subprocess.run(
            [sys.executable, "-m", "bench.fixpoint_case", str(n), cs, str(levels), str(max_sweeps)],
            capture_output=True, text=True,
        )
        if p.returncode != 0:
            raise RuntimeError(f"bench case n={n} {cs} failed:\n{p.stderr}")
        rows.append(json.loads(p.stdout.strip().splitlines()[-1]))
    return rows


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
