"""`make bench`: run every benchmark and write docs/benchmarks.md (and bench/results/*.csv)."""

from __future__ import annotations

import csv
import datetime
import pathlib
import sys

from . import bandwidth, codac_compare, fixpoint_scaling, intervals_throughput, pose_widths
from .common import git_rev, machine, run_case

ROOT = pathlib.Path(__file__).resolve().parents[1]
DENSE_200_SWEEPS = 400  # to the fixed point (about 25 minutes here)
SPARSE_CASES = [(250, 2), (500, 2), (1000, 2), (250, 10), (500, 10), (1000, 10)]


def _doc_paragraphs(doc: str, skip: int) -> str:
    """A module docstring as markdown, without its first ``skip`` paragraphs (title, usage):
    indented continuation lines joined to their bullet or paragraph."""
    out = []
    for para in doc.strip().split("\n\n")[skip:]:
        lines = []
        for line in para.splitlines():
            if lines and not line.startswith("* "):
                lines[-1] += " " + line.strip()
            else:
                lines.append(line.strip())
        out.append("\n".join(lines))
    return "\n\n".join(out)


def _sparse_markdown(rows) -> str:
    out = ["| n | levels | mean degree | file MB | load s | localize s | sweeps | s / sweep | peak RSS MB | robots bounded | truth kept |",
           "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|"]
    for r in rows:
        out.append(f"| {r['n']} | {r['levels']} | {r['mean_degree']:.1f} | {r['file_mb']:.1f} | {r['load_s']:.2f} | "
                   f"{r['localize_s']:.2f} | {r['sweeps']} | {r['localize_s'] / max(r['sweeps'], 1):.3f} | "
                   f"{r['peak_rss_mb']:.0f} | {r['robots_bounded']} | {r['truth_kept']} |")
    return "\n".join(out)


def _sparse_growth(rows) -> str:
    parts = []
    for L in sorted({r["levels"] for r in rows}):
        pick = [r for r in rows if r["levels"] == L]
        if len(pick) >= 2:
            ns = [r["n"] for r in pick]
            parts.append(f"{L} levels: localize time ~ n^{fixpoint_scaling.exponent(ns, [r['localize_s'] for r in pick]):.2f}, "
                         f"per sweep ~ n^{fixpoint_scaling.exponent(ns, [r['localize_s'] / r['sweeps'] for r in pick]):.2f}")
    return "Growth with n (least-squares fit of log time on log n): " + "; ".join(parts) + "." if parts else ""


def _targets(throughput, crows, dense, frows, srows, brows) -> str:
    """The speed targets of the benchmarks issue, each with what was measured, and the causes of the gaps."""
    out = ["## Speed targets\n", "| target | measured | met |", "|---|---|---|"]
    for r in crows:
        if r["n"] in (14, 50):
            out.append(f"| at least 100x faster than Codac, n = {r['n']}, az+dist+azdist, 10 levels | "
                       f"{r['time_ratio']:.1f}x ({r['fuzzloc_s']:.2f} s against {r['codac_s']:.2f} s) | {'yes' if r['time_ratio'] >= 100 else 'no'} |")
            out.append(f"| ... at equal or smaller total width, n = {r['n']} | fuzzloc / Codac = {r['width_ratio']:.10f} | "
                       f"{'yes' if r['width_ratio'] <= 1 else 'no'} |")
    if dense is not None:
        out.append(f"| dense n = 100, 10 levels, matrices and poses, in no more time than GTSAM | "
                   f"{dense['fuzzloc_s']:.1f} s against {dense['gtsam_s']:.2f} s ({dense['fuzzloc_s'] / dense['gtsam_s']:.0f}x slower) | "
                   f"{'yes' if dense['fuzzloc_s'] <= dense['gtsam_s'] else 'no'} |")
    for r in srows:
        if r["n"] == 1000:
            out.append(f"| sparse n = 1000 under 10 s ({r['levels']} levels, matrices and poses) | {r['localize_s']:.1f} s | "
                       f"{'yes' if r['localize_s'] < 10 else 'no'} |")
    sin_ns = next((per.get("crival") for name, _, per in throughput if name.startswith("sin")), None)
    x_moved = " and ".join(f"{b['x_moved']:.0f} times (n = {b['n']})" for b in brows) or "?"
    n100 = next((r for r in frows if r["n"] == 100 and r["constraints"] == "az,dist,azdist"), None)
    sp10 = next((r for r in srows if r["n"] == 1000 and r["levels"] == 10), None)
    sp2 = next((r for r in srows if r["n"] == 1000 and r["levels"] == 2), None)
    out.append(
        "\nWhere the gaps come from (measured on this machine; see the sections below):\n\n"
        "- **Codac.** Both evaluate the same forward-backward tree per instance and level. fuzzloc gains "
        "from evaluating it array-at-a-time over all levels (no per-instance calls), from stating each symmetric "
        "relation once, from re-contracting only what changed and from setting aside the levels that are empty or "
        "at their fixed point. It still makes about 60 array passes per law-of-sines instance (gathers, two sines, "
        "products and their inverses, the periodic sine projection, the intersections of the copies)"
        + (f", and the correctly rounded sine of crival costs {sin_ns:.0f} ns per element" if sin_ns else "")
        + f". A first sweep runs {x_moved} slower than the memory-bandwidth bound of the bytes it moves: "
        "the time goes to numpy's per-pass overhead and to the libm-grade functions, not to memory traffic. "
        "100x needs one fused pass per instance (a compiled kernel), which the numpy core does not have.\n"
        "- **GTSAM, dense n = 100.** GTSAM solves one least-squares problem over the 9900 pair factors; fuzzloc "
        "contracts the n(n-1)(n-2)/2 = 485100 law-of-sines and triangle instances of every level, sweep after sweep"
        + (f" ({n100['sweeps']} sweeps for the matrices alone)" if n100 else "")
        + ". The enclosure costs the triples: O(n³) per sweep against GTSAM's sparse O(n²) factorization.\n"
        + (f"- **Sparse n = 1000, 10 levels.** {sp10['sweeps']} sweeps of {sp10['localize_s'] / sp10['sweeps']:.2f} s: the "
           "bounds spread from the reference robot one neighbourhood per sweep, so the sweeps grow with the group's "
           "diameter in hops, and every sweep runs the law of sines on the graph's triangles and the pose relations "
           "on its pairs (atan2 cones, sines and their projections) at every level, where the correctly rounded "
           "kernels dominate. With 2 levels the same group takes "
           f"{sp2['localize_s']:.1f} s. The result also keeps full (L, n, n) matrices (10^7 entries per matrix at 10 "
           "levels) to build and make nested, a fixed cost of a few seconds." if sp10 and sp2 else "")
    )
    return "\n".join(out)


def _bandwidth_markdown(rows) -> str:
    out = ["| n (dense, 10 levels) | copy bandwidth GB/s | first sweep s | bytes moved GB | bound s | x slower | compulsory GB | bound s | x slower |",
           "|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        out.append(f"| {r['n']} | {r['bandwidth_gb_s']:.1f} | {r['sweep_s']:.3f} | {r['moved_gb']:.2f} | {r['bound_moved_s']:.3f} | "
                   f"{r['x_moved']:.1f} | {r['compulsory_gb']:.3f} | {r['bound_compulsory_s']:.4f} | {r['x_compulsory']:.0f} |")
    return "\n".join(out)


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
    print("Codac comparison ...", flush=True)
    crows = codac_compare.run()
    if crows:
        _write_rows(results / "codac_compare.csv", crows)
    sections.append(
        "## fuzzloc and Codac 2 on the same fixed point\n\n"
        "Command: `make bench` (section `bench/codac_compare.py`, Codac from `pip install codac`; one case: "
        "`python -m bench.codac_case N`). " + codac_compare.__doc__.split("\n\n")[1].replace("\n", " ").strip()
        + " The encoding is described in `bench/codac_case.py`. Time ratio: Codac's seconds over fuzzloc's; width: "
        "the sum of the finite cut widths over all entries and levels (fuzzloc / Codac below 1 means fuzzloc is tighter); "
        "'Codac tighter by at most': the largest amount by which a Codac bound lies inside fuzzloc's.\n\n"
        + codac_compare.markdown(crows)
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
        print("GTSAM dense n=100 ...", flush=True)
        d = gtsam_compare.dense_case(100)
        _write_rows(results / "gtsam_dense.csv", [d])
        sections.append(
            "## fuzzloc and GTSAM on the same groups\n\n"
            "Command: `make bench` (section `bench/gtsam_compare.py`, GTSAM from `pip install gtsam`). "
            + gtsam_compare.__doc__.split("\n\n", 1)[1].replace("\n", " ").strip()
            + f" {gtsam_compare.GROUPS} groups of {gtsam_compare.N} robots per case.\n\n" + gtsam_compare.markdown(grows)
            + "\n\nOne dense group of 100 robots (azimuths and distances between all pairs, "
            f"{d['factors']} GTSAM factors; `gtsam_compare.dense_case`): fuzzloc `localize` with {d['levels']} levels, "
            f"matrices and poses to the fixed point, {d['fuzzloc_s']:.1f} s ({d['fuzzloc_sweeps']} sweeps, converged: "
            f"{d['fuzzloc_converged']}), truth inside the r = 0.5 box for {d['fuzzloc_robots_in']} of {d['robots']} robots; "
            f"GTSAM optimisation plus marginals {d['gtsam_s']:.2f} s, truth inside the 3-sigma ellipse for "
            f"{d['gtsam_robots_in']} of {d['robots']} robots. Time ratio fuzzloc / GTSAM: {d['fuzzloc_s'] / d['gtsam_s']:.0f}."
        )
    else:
        sections.append("## fuzzloc and GTSAM\n\nSkipped: GTSAM is not installed (`pip install gtsam`).")
    print("fixed point scaling ...", flush=True)
    frows = fixpoint_scaling.run(cases=[c for c in fixpoint_scaling.CASES if c[0] < 200])
    big = fixpoint_scaling.run(cases=[(200, "az,dist,azdist")], max_sweeps=DENSE_200_SWEEPS)
    frows += big
    _write_rows(results / "fixpoint_scaling.csv", frows)
    sections.append(
        "## Fixed point of the matrix contractors on dense groups\n\n"
        "Command: `make bench` (section `bench/fixpoint_scaling.py`; one case: "
        "`python -m bench.fixpoint_case N az,dist,azdist 10`). Simulated groups (`simulate(n, seed=n)`, "
        "cuts holding the truth up to r = 0.5), 10 levels r = 0.1, ..., 1, tolerance rtol = 1e-4 per bound (the default of `contract`), "
        f"at most 200 sweeps (n = 200: at most {DENSE_200_SWEEPS}); each case in its own process (peak RSS of that process). "
        "Width is the sum of the finite cut widths over all entries and levels.\n\n" + fixpoint_scaling.markdown(frows)
        + "\n\n" + fixpoint_scaling.growth([r for r in frows if r["converged"]])
        + ("" if all(r["converged"] for r in big) else
           f"\n\nn = 200 is stopped after {DENSE_200_SWEEPS} sweeps: its time per sweep is measured, its number of "
           "sweeps to the fixed point is not.")
    )
    print("sparse groups ...", flush=True)
    srows = [run_case(["bench.large_sparse", str(n), str(L)]) for n, L in SPARSE_CASES]
    _write_rows(results / "large_sparse.csv", srows)
    sections.append(
        "## Sparse groups\n\n"
        "Command: `make bench` (section `bench/large_sparse.py`; one case: `python -m bench.large_sparse N LEVELS`). "
        "Sensing range 14 at constant density (about 12 neighbours each), azimuths and distances between neighbours only, "
        "az,dist,azdist with the poses (`localize`), levels evenly spaced in [0.2, 0.5] (all hold the truth); the "
        "scenario is written to a file and loaded back first. Matrices are stored on the measured pairs only, "
        "and the triple relations act on the triangles of the measurement graph.\n\n" + _sparse_markdown(srows)
        + "\n\n" + _sparse_growth(srows)
    )
    print("bandwidth ...", flush=True)
    brows = [run_case(["bench.bandwidth", str(n)]) for n in (50, 100)]
    _write_rows(results / "bandwidth.csv", brows)
    sections.append(
        "## Distance from the memory-bandwidth bound\n\n"
        "Command: `make bench` (section `bench/bandwidth.py`; one case: `python -m bench.bandwidth N`).\n\n"
        + _doc_paragraphs(bandwidth.__doc__, skip=2) + "\n\n" + _bandwidth_markdown(brows)
    )
    targets = _targets(rows, crows, d if gtsam_compare is not None else None, frows, srows, brows)
    sections.insert(0, targets)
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
