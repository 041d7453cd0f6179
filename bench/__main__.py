"""`make bench`: run every benchmark and write docs/benchmarks.md (and bench/results/*.csv)."""

from __future__ import annotations

import csv
import datetime
import json
import pathlib
import subprocess
import sys

from . import fixpoint_scaling, intervals_throughput, pose_widths
from .common import git_rev, machine

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _write_rows(path, rows):
    """A CSV of dict rows (the keys of the first row as the header)."""
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def main(argv=None):
    results = ROOT / "bench" / "results"
    results.mkdir(exist_ok=True)
    sections = []
    print("interval throughput ...", flush=True)
    rows = intervals_throughput.run()
    with open(results / "intervals_throughput.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["operation", "float_ns_per_elt", "backend", "interval_ns_per_elt"])
        for name, tf, per in rows:
            for be, t in per.items():
                w.writerow([name, f"{tf:.3f}", be, f"{t:.3f}"])
    sections.append(
        "## Elementwise interval throughput\n\n"
        "Command: `make bench` (section `bench/intervals_throughput.py`). Best of 5 runs, 10^6 elements, "
        "intervals of width up to 0.1; the slowdown column compares the fastest interval backend with plain "
        "float numpy doing the same operation once.\n\n" + intervals_throughput.markdown(rows)
    )
    print("pose widths ...", flush=True)
    prows = pose_widths.run()
    sections.append(
        "## Position boxes of Examples 4 and 5, before and after the joint fixed point\n\n"
        "Command: `make bench` (section `bench/pose_widths.py`). Mean side of the robots' position boxes "
        "(half of width + height, the reference robot excluded), per level, for the shipped scenarios "
        "`examples/paper-example-4.json` and `paper-example-5.json`: after one pass of the pose relations on the "
        "raw measurement cuts, after the pose relations alone iterated to their fixed point, and after the joint "
        "fixed point with the paper's matrix contractors.\n\n" + pose_widths.markdown(prows)
    )
    srows = pose_widths.stronger()
    sections.append(
        "## Stronger relations than the paper's\n\n"
        "Command: `make bench` (section `bench/pose_widths.py`). `azloop` (every triangle closes: "
        "`d_ij u(α_ij) + d_jk u(α_jk) + d_ki u(α_ki) = 0`) and `brcos` (law of cosines at each robot) are "
        "triple relations the geometry implies but the paper lacks; the pose relations of `fuzzloc.localize` "
        "(`p_j - p_i = d_ij (sin α_ij, cos α_ij)`, or with `β_ij + θ_i` for bearings; `|p_j - p_i| = d_ij`) are "
        "implied by the planar geometry but are not in the paper. Mean cut width of the off-diagonal matrix "
        "entries per level: as measured, after the paper's contractors to their fixed point "
        "(`contract`), with the stronger triple relation added, and with the pose relations too (`localize`); "
        "gains relative to the paper's contractors.\n\n"
        + pose_widths.stronger_markdown(srows)
    )
    print("fixed point scaling ...", flush=True)
    frows = fixpoint_scaling.run()
    _write_rows(results / "fixpoint_scaling.csv", frows)
    sections.append(
        "## Fixed point of the matrix contractors\n\n"
        "Command: `make bench` (section `bench/fixpoint_scaling.py`; one case: "
        "`python -m bench.fixpoint_case N az,dist,azdist 10`). Simulated groups (`simulate(n, seed=n)`, "
        "cuts holding the truth up to r = 0.5), 10 levels r = 0.1, ..., 1, tolerance rtol = 1e-4 per bound (the default of `contract`), "
        "at most 200 sweeps; each case in its own process (peak RSS of that process). Width is the sum of "
        "the finite cut widths over all entries and levels.\n\n" + fixpoint_scaling.markdown(frows)
    )
    try:
        import gtsam  # noqa: F401  (optional: pip install gtsam)

        from . import gtsam_compare
    except ImportError:
        gtsam_compare = None
    if gtsam_compare is not None:
        print("GTSAM comparison ...", flush=True)
        grows = gtsam_compare.run()
        _write_rows(results / "gtsam_compare.csv", grows)
        sections.append(
            "## fuzzloc and GTSAM on the same groups\n\n"
            "Command: `make bench` (section `bench/gtsam_compare.py`, GTSAM from `pip install gtsam`). "
            + gtsam_compare.__doc__.split("\n\n", 1)[1].replace("\n", " ").strip()
            + f" {gtsam_compare.GROUPS} groups of {gtsam_compare.N} robots per case.\n\n" + gtsam_compare.markdown(grows)
        )
    else:
        sections.append("## fuzzloc and GTSAM\n\nSkipped: GTSAM is not installed (`pip install gtsam`).")
    print("large groups ...", flush=True)
    big = json.loads(subprocess.run([sys.executable, "-m", "bench.fixpoint_case", "200", "az,dist,azdist", "10", "2"],
                                    capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1])
    sparse = json.loads(subprocess.run([sys.executable, "-m", "bench.large_sparse", "1000", "2"],
                                       capture_output=True, text=True, check=True).stdout.strip().splitlines()[-1])
    sections.append(
        "## Large groups\n\n"
        "Dense n = 200, 10 levels, az,dist,azdist, limited to 2 sweeps (`python -m bench.fixpoint_case 200 "
        "az,dist,azdist 10 2`): "
        f"{big['seconds_per_sweep']:.1f} s per sweep, peak RSS {big['peak_rss_mb']:.0f} MB, truth kept: {big['truth_kept']}. "
        "The triples are processed in chunks of bounded size, so the memory stays far below the machine's 24 GB; the "
        "time per sweep (n³ triples) is the open problem of the benchmarks issue.\n\n"
        f"Sparse n = {sparse['n']} (sensing range, mean degree {sparse['mean_degree']:.1f}), {sparse['levels']} levels, "
        "az,dist,azdist with the poses (`python -m bench.large_sparse 1000 2`): scenario file "
        f"{sparse['file_mb']:.1f} MB loaded in {sparse['load_s']:.1f} s, localized in {sparse['localize_s']:.1f} s "
        f"({sparse['sweeps']} sweeps), peak RSS {sparse['peak_rss_mb']:.0f} MB, {sparse['robots_bounded']} robots bounded, "
        f"truth kept: {sparse['truth_kept']}."
    )
    today = datetime.date.today().isoformat()
    text = (
        "# Benchmarks\n\n"
        f"Generated by `make bench` on {today}, commit {git_rev()}.\n\n"
        f"Machine: {machine()}.\n\n" + "\n\n".join(sections) + "\n"
    )
    (ROOT / "docs" / "benchmarks.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
