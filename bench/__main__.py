"""`make bench`: run every benchmark and write docs/benchmarks.md (and bench/results/*).

    python -m bench                  # every section, then docs/benchmarks.md
    python -m bench SECTION ...      # only these sections, printed (the document is not written)
    python -m bench --render         # docs/benchmarks.md again from bench/results/raw.json

Sections: throughput, poses, small, codac, gtsam, dense, sparse, bandwidth, compile, plot, trackplot, campaign,
tracking, gtsam-tracking.
Every run keeps what it measured in ``bench/results/raw.json`` (one entry per section, with
the machine's load average before it) and one CSV per table in ``bench/results/``.
"""

from __future__ import annotations

import csv
import datetime
import json
import pathlib
import sys

from . import bandwidth, codac_compare, compile_cost, fixpoint_scaling, intervals_throughput, plot_speed, pose_widths, small_groups
from . import gtsam_tracking, track_plot_speed, tracking
from .common import best_level_split, git_rev, load_average, machine, markdown_table, run_case, run_case_timed

ROOT = pathlib.Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"
DENSE_200_SWEEPS = 400
SPARSE_CASES = [(250, 2), (500, 2), (1000, 2), (250, 10), (500, 10), (1000, 10)]
SPARSE_BIG = (10000, 10)
SPARSE_BIG_TIMEOUT = 600  # seconds: stopped past this, its time per pass reported
BANDWIDTH_CASES = [["50"], ["100"], ["sparse", "1000"]]
#: numbers of the numpy engine in docs/benchmarks.md at commit 27f3d5e (make bench of 62f289f), not rerun
PREVIOUS = {"commit": "27f3d5e", "dense100_localize_s": 33.8, "dense200_contract_s": 298.0, "sparse1000_10_s": 18.6,
            # the same run's measures of the machine, to compare with this run's
            "bandwidth_gb_s": 25.5, "codac50_s": 49.6, "reference50_s": 4.43, "gtsam100_s": 0.76}


def _run_cmd(section):
    return f"`.venv/bin/python -m bench {section}`"


def _note_load(data) -> str:
    load = data.get("load")
    if load is None or load <= 1.0:
        return ""
    return (f" Load average before this section: {load:.2f} (above 1 on 2 cores: other jobs shared the machine, "
            "so the times may be longer than on an idle one).")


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


def _write_rows(name, rows):
    """``bench/results/NAME.csv`` from dict rows (the union of their keys; lists and dicts as JSON)."""
    if not rows:
        return
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(RESULTS / f"{name}.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: json.dumps(v) if isinstance(v, (list, dict)) else v for k, v in r.items()})


def _share(part, whole) -> str:
    """``part`` as a percentage of ``whole``; a difference of two timings below 0 reads as within the noise."""
    return f"{100 * part / whole:.0f} %" if part >= 0 else "0 % (within the timing noise)"


def _wake_ns(ns) -> str:
    return f"{ns:.0f}" if ns >= 0 else "0 (noise)"


def _passes(r) -> str:
    return " ".join(f"{p:g}" for p in r.get("passes_per_level", []))


# ---------------------------------------------------------------- sections: run (measure) and render (markdown)

def run_throughput():
    rows = intervals_throughput.run()
    return {"rows": [{"operation": n, "float_ns": tf, "per_backend_ns": per} for n, tf, per in rows]}


def render_throughput(d):
    rows = d["rows"]
    names = sorted({k for r in rows for k in r["per_backend_ns"]})
    table = markdown_table(
        ["operation (10^6 elements)", "float numpy ns/elt"] + [f"{n} ns/elt" for n in names] + ["slowdown"],
        [[r["operation"], f"{r['float_ns']:.2f}"] + [f"{r['per_backend_ns'][n]:.1f}" if n in r["per_backend_ns"] else "" for n in names]
         + [f"{min(r['per_backend_ns'].values()) / r['float_ns']:.1f}x"] for r in rows])
    return ("## Elementwise interval throughput (numpy layer)\n\n"
            f"Command: {_run_cmd('throughput')} (`bench/intervals_throughput.py`). Best of 5 runs, 10^6 elements, intervals of "
            "width up to 0.1; the slowdown column compares the fastest interval backend with plain float numpy doing the same "
            "operation once. These are the array kernels of the numpy layer (initial cuts, reference engine, pavings), not the "
            "compiled engine's scalar arithmetic." + _note_load(d) + "\n\n" + table)


def run_poses():
    return {"widths": pose_widths.run(), "stronger": pose_widths.stronger()}


def render_poses(d):
    t1 = markdown_table(
        ["example", "joint constraints", "r", "one pass of the pose relations", "pose relations to their fixed point",
         "joint fixed point (matrices and poses)", "joint passes", "truth kept"],
        [[t, c, f"{r:g}", f"{a:.3f}", f"{b:.3f}", f"{j:.3f}", s, k] for t, c, r, a, b, j, s, k in d["widths"]])
    t2 = markdown_table(
        ["example", "matrix", "r", "measured", "paper's contractors", "+ stronger triple relation", "gain", "+ pose relations too", "gain"],
        [[t, m, f"{r:g}", f"{a:.4g}", f"{b:.4g}", f"{c:.4g} (`{extra}`)", f"{100 * (1 - c / b):.1f} %", f"{d_:.4g}",
          f"{100 * (1 - d_ / b):.1f} %"] for t, m, r, a, b, extra, c, d_ in d["stronger"]], align="llrrrrrrr")
    return ("## Position boxes of Examples 4 and 5, before and after the joint fixed point\n\n"
            f"Command: {_run_cmd('poses')} (`bench/pose_widths.py`), compiled engine. Mean side of the robots' position boxes "
            "(half of width + height, the reference robot excluded), per level, for the shipped scenarios "
            "`examples/paper-example-4.json` and `paper-example-5.json`: after one pass of the pose relations on the "
            "raw measurement cuts, after the pose relations alone iterated to their fixed point, and after the joint "
            "fixed point with the paper's matrix contractors.\n\n" + t1
            + "\n\n## Stronger relations than the paper's\n\n"
            f"Command: {_run_cmd('poses')} (`bench/pose_widths.py`). `azloop` (every triangle closes: "
            "`d_ij u(α_ij) + d_jk u(α_jk) + d_ki u(α_ki) = 0`) and `brcos` (law of cosines at each robot) are "
            "triple relations the geometry implies but the paper lacks; the pose relations of `fuzzloc.localize` "
            "(`p_j - p_i = d_ij (sin α_ij, cos α_ij)`, or with `β_ij + θ_i` for bearings; `|p_j - p_i| = d_ij`) are "
            "implied by the planar geometry but are not in the paper. Mean cut width of the off-diagonal matrix "
            "entries per level: as measured, after the paper's contractors to their fixed point "
            "(`contract`), with the stronger triple relation added, and with the pose relations too (`localize`); "
            "gains relative to the paper's contractors.\n\n" + t2)


def run_small():
    return {"engines": [run_case(["bench.small_groups", e, "4", "14"]) for e in ("compiled", "reference")]}


def _small_rows(d):
    return [c for e in d["engines"] for c in e["cases"]]


def render_small(d):
    rows = []
    for c in _small_rows(d):
        ph = c["phases_s"]
        comp = c["engine"] == "compiled"
        rows.append([c["n"], c["engine"], f"{1e3 * c['best_s']:.2f}", f"{1e3 * c['first_call_s']:.1f}",
                     f"{1e3 * ph['start']:.2f}", f"{1e3 * ph['tables']:.2f}" if comp else "",
                     f"{1e3 * ph['propagation']:.2f}" if comp else f"{1e3 * ph['fixed_point']:.2f}",
                     f"{1e3 * ph['result']:.2f}", c["sweeps"], f"{c['contractions']}" if comp else "",
                     _passes(c), f"{c['thread_ns_per_contraction']:.0f}" if comp else "",
                     f"{100 * c['busiest_thread_share']:.0f} % of {c['threads']}" if comp else ""])
    table = markdown_table(["n", "engine", "best ms", "first call ms", "initial cuts ms", "engine tables ms",
                            "propagation ms (reference: its sweeps)", "result ms", "sweeps / passes", "contractions",
                            "passes per level", "ns / contraction (busiest thread)", "busiest thread's share"], rows)
    return ("## Small groups in-process\n\n"
            f"Command: {_run_cmd('small')} (one engine: `.venv/bin/python -m bench.small_groups ENGINE 4 14`). "
            + _doc_paragraphs(small_groups.__doc__, 2).replace("\n", " ")
            + " 'first call ms': the first call for that n in its process (for n = 4, the process's first, which loads the "
            "compiled engine from numba's cache). The phases are those of the best call with the wrappers on (which add a few microseconds); 'best ms' is "
            "the best call without them. 'passes': contractions of a level over the instances." + _note_load(d) + "\n\n" + table)


def run_codac():
    return {"rows": codac_compare.run()}


def render_codac(d):
    if not d["rows"]:
        return "## fuzzloc and Codac 2 on the same fixed point\n\nSkipped: Codac is not installed (`pip install 'codac>=2.1,<2.2'`)."
    return ("## fuzzloc and Codac 2 on the same fixed point\n\n"
            f"Command: {_run_cmd('codac')} (`bench/codac_compare.py`, Codac from `pip install 'codac>=2.1,<2.2'`; one case: "
            "`python -m bench.codac_case N`). " + _doc_paragraphs(codac_compare.__doc__, 1).split("\n\nUsage")[0].replace("\n", " ")
            + " The encoding is described in `bench/codac_case.py`. Time ratio: Codac's seconds over fuzzloc's; width: "
            "the sum of the finite cut widths over all entries and levels (fuzzloc / Codac below 1 means fuzzloc is tighter); "
            "'Codac tighter by at most': the largest amount by which a Codac bound lies inside fuzzloc's."
            + _note_load(d) + "\n\n" + codac_compare.markdown(d["rows"]))


def run_gtsam():
    try:
        import gtsam  # noqa: F401  (optional: pip install gtsam)

        from . import gtsam_compare
    except ImportError:
        gtsam_compare = None
    if gtsam_compare is None:
        from . import gtsam_compare as g

        return {"rows": [], "dense": g.dense_case(100, gtsam_too=False)}
    print("  GTSAM groups ...", flush=True)
    rows = gtsam_compare.run()
    print("  GTSAM dense n=100 ...", flush=True)
    return {"rows": rows, "dense": gtsam_compare.dense_case(100)}


def render_gtsam(d):
    from . import gtsam_compare

    x = d["dense"]
    head = "## fuzzloc and GTSAM on the same groups\n\n"
    if not d["rows"]:
        return (head + "GTSAM is not installed (`pip install gtsam`): its side is skipped. Dense n = 100, fuzzloc alone: "
                f"{x['fuzzloc_s']:.1f} s whole process.")
    dense = (f"One dense group of 100 robots (azimuths and distances between all pairs, {x['factors']} GTSAM factors; "
             "`gtsam_compare.dense_case`): " + _doc_paragraphs(gtsam_compare.dense_case.__doc__, 1).replace("\n", " ")
             .replace(" Returns a dict of seconds and containment.", "").replace("``levels`` levels", f"{x['levels']} levels")
             + f" fuzzloc: {x['fuzzloc_s']:.2f} s whole process ({x['fuzzloc_import_s']:.2f} s importing fuzzloc, "
             f"{x['fuzzloc_localize_s']:.2f} s in `localize`, of which {x['fuzzloc_fixed_point_s']:.2f} s in the engine's "
             f"propagation; {x['contractions']:.3g} contractions, passes per level {_passes(x)}, "
             f"{x['thread_ns_per_contraction']:.0f} ns per contraction on the busiest thread; converged: {x['fuzzloc_converged']}; "
             f"peak RSS {x['peak_rss_mb']:.0f} MB), truth inside the r = 0.5 box for {x['fuzzloc_robots_in']} of {x['robots']} "
             f"robots. GTSAM optimisation plus marginals: {x['gtsam_s']:.2f} s, truth inside the 3-sigma ellipse for "
             f"{x['gtsam_robots_in']} of {x['robots']} robots. Time ratio fuzzloc / GTSAM: {x['fuzzloc_s'] / x['gtsam_s']:.1f}. "
             f"The numpy engine took {PREVIOUS['dense100_localize_s']} s for `localize` alone on this group "
             f"(docs/benchmarks.md at {PREVIOUS['commit']}; not rerun).")
    return (head + f"Command: {_run_cmd('gtsam')} (`bench/gtsam_compare.py`, GTSAM from `pip install gtsam`). "
            + gtsam_compare.__doc__.split("\n\n", 1)[1].replace("\n", " ").strip()
            + f" {gtsam_compare.GROUPS} groups of {gtsam_compare.N} robots per case; fuzzloc's seconds are those of `localize` "
            "in-process (the compiled engine loaded first)." + _note_load(d) + "\n\n" + gtsam_compare.markdown(d["rows"])
            + "\n\n" + dense)


def run_dense():
    rows = fixpoint_scaling.run(cases=[c for c in fixpoint_scaling.CASES if c[0] < 200])
    rows += fixpoint_scaling.run(cases=[c for c in fixpoint_scaling.CASES if c[0] >= 200], max_sweeps=DENSE_200_SWEEPS)
    rows += fixpoint_scaling.run(cases=fixpoint_scaling.REFERENCE_CASES, engine="reference")
    return {"rows": rows}


def render_dense(d):
    rows = d["rows"]
    return ("## Fixed point of the matrix contractors on dense groups\n\n"
            f"Command: {_run_cmd('dense')} (`bench/fixpoint_scaling.py`; one case: "
            "`.venv/bin/python -m bench.fixpoint_case N az,dist,azdist 10 200 ENGINE`). Simulated groups (`simulate(n, seed=n)`, "
            "cuts holding the truth up to r = 0.5), 10 levels r = 0.1, ..., 1, `contract` (matrices only) with rtol = 1e-4 "
            "(the compiled engine wakes a relation at 1e-6 of a width), at most 200 sweeps (n = 200: at most "
            f"{DENSE_200_SWEEPS}); each case in its own process (peak RSS of that process), the compiled engine loaded from "
            "numba's cache before the timing; 'total s' is the `contract` call. For the compiled engine 'passes' counts the "
            "contractions of the busiest level over the instances; for the reference engine, its sweeps. The 2 threads "
            "take the levels one by one, highest first; 'busiest thread's share' is the part of all contractions made by "
            "the busier thread. The numpy reference engine is rerun for n <= 50 only: at n = 200 it took "
            f"{PREVIOUS['dense200_contract_s']:.0f} s (docs/benchmarks.md at {PREVIOUS['commit']})." + _note_load(d) + "\n\n"
            + fixpoint_scaling.markdown(rows) + "\n\n" + fixpoint_scaling.growth([r for r in rows if r["converged"]])
            + "\n\n" + fixpoint_scaling.growth([r for r in rows if r["converged"]], engine="reference"))


def run_sparse():
    rows = []
    for n, L in SPARSE_CASES:
        print(f"  sparse n={n} levels={L} ...", flush=True)
        rows.append(run_case_timed(["bench.large_sparse", str(n), str(L)]))
    n, L = SPARSE_BIG
    print(f"  sparse n={n} levels={L} (stopped after {SPARSE_BIG_TIMEOUT} s) ...", flush=True)
    big = run_case_timed(["bench.large_sparse", str(n), str(L), "compiled", "--progress"], timeout=SPARSE_BIG_TIMEOUT)
    big.setdefault("n", n)
    big.setdefault("levels", L)
    rows.append(big)
    return {"rows": rows}


def render_sparse(d):
    rows = [r for r in d["rows"] if not r.get("timed_out")]
    out = [[r["n"], r["levels"], f"{r['mean_degree']:.1f}", f"{r['file_mb']:.1f}", f"{r['load_s']:.2f}", f"{r['localize_s']:.2f}",
            f"{r['fixed_point_s']:.2f}", r["sweeps"], f"{r['contractions']:.3g}", f"{r['thread_ns_per_contraction']:.0f}",
            f"{100 * r['busiest_thread_share']:.0f} %", f"{r['peak_rss_mb']:.0f}", r["robots_bounded"], r["truth_kept"]]
           for r in rows]
    table = markdown_table(["n", "levels", "mean degree", "file MB", "load s", "localize s", "propagation s",
                            "passes (busiest level)", "contractions", "ns / contraction (busiest thread)",
                            "busiest thread's share", "peak RSS MB", "robots bounded", "truth kept"], out)
    text = ("## Sparse groups\n\n"
            f"Command: {_run_cmd('sparse')} (`bench/large_sparse.py`; one case: `.venv/bin/python -m bench.large_sparse N LEVELS`). "
            "Sensing range 14 at constant density (about 12 neighbours each), azimuths and distances between neighbours only, "
            "az,dist,azdist with the poses (`localize`, compiled engine), levels evenly spaced in [0.2, 0.5] (all hold the "
            "truth); the scenario is written to a file and loaded back first. Matrices are stored on the measured pairs only, "
            "and the triple relations act on the triangles of the measurement graph. 'localize s' is the `localize` call "
            "(initial cuts, engine tables, propagation, result); 'propagation s' the engine's part. The numpy engine took "
            f"{PREVIOUS['sparse1000_10_s']} s on n = 1000, 10 levels (docs/benchmarks.md at {PREVIOUS['commit']}; not rerun)."
            + _note_load(d) + "\n\n" + table)
    big = [r for r in d["rows"] if r.get("timed_out")]
    for r in big:
        pr = r["progress"]
        text += (f"\n\nn = {r['n']}, {r['levels']} levels was stopped after {r['process_s']:.0f} s (whole process). "
                 + (f"Its fixed point had made {pr[-1]['passes']} passes of its busiest level in {pr[-1]['seconds']:.0f} s "
                    f"({pr[-1]['seconds'] / pr[-1]['passes']:.1f} s per pass)." if pr else "It had not finished its first round of passes."))
    growth = []
    for L in sorted({r["levels"] for r in rows}):
        pick = [r for r in rows if r["levels"] == L]
        if len(pick) >= 2:
            ns = [r["n"] for r in pick]
            growth.append(f"{L} levels (n = {', '.join(map(str, ns))}): localize time ~ n^"
                          f"{fixpoint_scaling.exponent(ns, [r['localize_s'] for r in pick]):.2f}, contractions ~ n^"
                          f"{fixpoint_scaling.exponent(ns, [r['contractions'] for r in pick]):.2f}")
    if growth:
        text += "\n\nGrowth with n (least-squares fit of log y on log n): " + "; ".join(growth) + "."
    return text


def run_bandwidth():
    return {"rows": [run_case(["bench.bandwidth", *a]) for a in BANDWIDTH_CASES]}


def render_bandwidth(d):
    rows = d["rows"]
    t1 = markdown_table(
        ["group (one level)", "instances", "copy bandwidth GB/s", "one pass s", "ns / contraction", "of which wake-ups",
         "bytes the pass must move MB", "bound s", "x slower", "compulsory MB", "bound s", "x slower"],
        [[f"n = {r['n']}, {r['group']}", r["instances"], f"{r['bandwidth_gb_s']:.1f}", f"{r['pass_s']:.4f}",
          f"{r['ns_per_contraction']:.0f}", _share(r["wake_s"], r["pass_s"]), f"{r['must_gb'] * 1e3:.1f}",
          f"{r['bound_must_s']:.4f}", f"{r['x_must']:.0f}", f"{r['compulsory_gb'] * 1e3:.1f}", f"{r['bound_compulsory_s']:.5f}",
          f"{r['x_compulsory']:.0f}"] for r in rows])
    t2 = markdown_table(
        ["group", "relation", "instances", "arity", "ns / contraction", "kernel alone ns", "wake-ups ns", "bytes it must move",
         "bandwidth bound ns"],
        [[f"n = {r['n']}, {r['group']}", k, v["instances"], v["arity"], f"{v['ns_per_contraction']:.0f}", f"{v['kernel_ns']:.0f}",
          _wake_ns(v["wake_ns"]), 36 * v["arity"] + 5, f"{(36 * v['arity'] + 5) / r['bandwidth_gb_s']:.1f}"]
         for r in rows for k, v in r["per_kind"].items()])
    return ("## Distance from the memory-bandwidth bound\n\n"
            f"Command: {_run_cmd('bandwidth')} (`bench/bandwidth.py`; one case: `.venv/bin/python -m bench.bandwidth [sparse] N`).\n\n"
            + _doc_paragraphs(bandwidth.__doc__, 2) + _note_load(d) + "\n\n" + t1
            + "\n\nThe same pass, one relation at a time (the wake-ups put back in the queue the instances of the variables "
            "that moved, and a pair moves variables that hundreds of triples hold; in a group swept first, the wake-ups are "
            "the stamps its moves write):\n\n" + t2)


def run_compile():
    return compile_cost.run()


def _tops(c) -> str:
    """The functions that cost the most to compile (their own seconds, one process)."""
    own = sorted(((f["own_s"], f["function"]) for step in ("cold", "track") for f in c.get(step, {}).get("functions", ())),
                 reverse=True)[:3]
    return ("; the costliest: " + ", ".join(f"`{name}` {s:.1f} s" for s, name in own)) if own else ""


def render_compile(d):
    rows = [["cold, one process (compile into an empty cache)", f"{d['cold_process_s']:.1f}", f"{d['cold_engine_s']:.1f}",
             f"{d['cold']['cpu_s']:.1f}"]]
    se, sp = d.get("shared_engine"), d.get("shared_package")
    if se:
        rows.append([f"cold, shared among {se['workers']} processes (compile plan)", f"{se['process_s']:.1f}", "",
                     f"{se['cpu_s']:.1f}"])
    rows.append(["warm (load from that cache)", f"{d['warm_process_s']:.2f}", f"{d['warm_engine_s']:.1f}", ""])
    rows.append(["whole package cold, one process (the engine, then `fuzzloc warm`'s calls)",
                 f"{d['cold_process_s'] + d['track']['process_s']:.1f}", "", f"{d['package_cpu_s']:.1f}"])
    if sp:
        rows.append([f"whole package cold, shared among {sp['workers']} processes (`fuzzloc warm`)", f"{sp['process_s']:.1f}",
                     "", f"{sp['cpu_s']:.1f}"])
    return ("## Compile cost of the compiled engine\n\n"
            f"Command: {_run_cmd('compile')} (`bench/compile_cost.py`). " + _doc_paragraphs(compile_cost.__doc__, 2).replace("\n", " ")
            + _note_load(d) + "\n\n"
            + markdown_table(["run", "whole process s", "engine s (printed by warm)", "CPU s (helpers included)"], rows)
            + f"\n\nThe cold run wrote {d['cache_files']} compiled functions (`.nbc` files) to the cache. This host runs "
            "in slow and fast spells (the same compile up to 1.4x apart from one run to the next), so two trees compare only "
            "in runs alternated within the hour (`docs/engine.md`, Compile cost).")


def run_plot():
    return plot_speed.run(repeat=3)


def render_plot(d):
    t1 = markdown_table(["case", "with --plot s (cpu)", "without --plot s (cpu)", "the figure adds s"],
                        [[c["case"], f"{c['plot_s']:.2f} ({c['plot_cpu_s']:.2f})", f"{c['bare_s']:.2f} ({c['bare_cpu_s']:.2f})",
                          f"{c['plot_s'] - c['bare_s']:.2f}"] for c in d["cases"]], align="lrrr")
    t2 = markdown_table(["process", "wall s (cpu)"], [[s["step"], f"{s['wall_s']:.2f} ({s['cpu_s']:.2f})"] for s in d["steps"]],
                        align="lr")
    if "phases" in d:  # the figure's phases inside one process
        t2 += "\n\n" + markdown_table(["the figure's phase (paper-example-4, one process)", "s"],
                                       [[k, f"{v:.0f}" if k == "boxes" else f"{v:.3f}"] for k, v in d["phases"].items()],
                                       align="lr")
    if d.get("timeline"):  # one localize --plot of paper-example-4, stamped in both processes
        t2 += "\n\n" + markdown_table(["s since the start", "cpu s of the process", "process", "event (localize --plot, paper-example-4)"],
                                       [[f"{r['wall_s']:.3f}", f"{r['cpu_s']:.3f}", r["process"], r["event"]] for r in d["timeline"]],
                                       align="rrll")
    return ("## Whole-process time of `fuzzloc localize ... --plot`\n\n"
            f"Command: {_run_cmd('plot')} (`bench/plot_speed.py`, or `.venv/bin/python -m bench.plot_speed` for a printout). "
            + " ".join(p.replace("\n", " ") for p in _doc_paragraphs(plot_speed.__doc__, 1).split("\n\n")
                       if not p.startswith("python -m")) + _note_load(d) + "\n\n" + t1 + "\n\n" + t2)


def run_campaign():
    from . import campaign_speed  # needs dask[distributed] and pyarrow (the dev extra)

    return campaign_speed.run()


def render_campaign(d):
    from . import campaign_speed

    return ("## Campaigns on Dask\n\n"
            f"Command: {_run_cmd('campaign')} (`bench/campaign_speed.py`; `.venv/bin/python -m bench.campaign_speed GROUPS` "
            "prints it). " + _doc_paragraphs(campaign_speed.__doc__, 2).replace("\n", " ") + _note_load(d) + "\n\n"
            + campaign_speed.markdown(d))


SECTIONS = {
    "throughput": (run_throughput, render_throughput),
    "poses": (run_poses, render_poses),
    "small": (run_small, render_small),
    "codac": (run_codac, render_codac),
    "gtsam": (run_gtsam, render_gtsam),
    "dense": (run_dense, render_dense),
    "sparse": (run_sparse, render_sparse),
    "bandwidth": (run_bandwidth, render_bandwidth),
    "compile": (run_compile, render_compile),
    "plot": (run_plot, render_plot),
    "trackplot": (track_plot_speed.run, track_plot_speed.render),
    "campaign": (run_campaign, render_campaign),
    "tracking": (tracking.run, tracking.render),
    "gtsam-tracking": (gtsam_tracking.run, gtsam_tracking.render),
}
#: the order of the document (the targets come first)
ORDER = ["small", "codac", "gtsam", "dense", "sparse", "bandwidth", "compile", "plot", "trackplot", "campaign", "tracking",
         "gtsam-tracking", "throughput", "poses"]


# ---------------------------------------------------------------- the targets

def _yes(ok) -> str:
    return "yes" if ok else "no"


def targets(R) -> str:
    """The speed targets, each with what was measured, whether it is met, and for a miss the gap and its cause."""
    rows = []
    small = {(c["engine"], c["n"]): c for c in _small_rows(R["small"])} if "small" in R else {}
    bw = {(r["group"], r["n"]): r for r in R["bandwidth"]["rows"]} if "bandwidth" in R else {}

    def kind_ns(n, kind, group="dense"):
        r = bw.get((group, n))
        return r["per_kind"][kind] if r and kind in r["per_kind"] else None

    # 1. Codac
    crow = {r["n"]: r for r in R.get("codac", {}).get("rows", [])}
    for n in (14, 50):
        r = crow.get(n)
        if not r:
            continue
        need = r["codac_s"] / 100
        los_n = n if kind_ns(n, "law of sines") else 50
        los = kind_ns(los_n, "law of sines")
        cause = (f"{r['time_ratio'] / 100:.2g} of the target: fuzzloc needs {r['fuzzloc_s']:.3g} s, 100x needs {need:.3g} s "
                 f"({r['fuzzloc_s'] / need:.1f}x less). It makes {r['fuzzloc_contractions']:.3g} contractions "
                 f"({r['fuzzloc_instances']} instances; passes per level {r['fuzzloc_passes']}) at "
                 f"{r['fuzzloc_ns_per_contraction']:.0f} ns each on the busiest thread, which does "
                 + (f"{100 * r['fuzzloc_busiest_share']:.0f} % of them" if r.get("fuzzloc_busiest_share") is not None else "nearly all of them")
                 + (": the levels r >= 0.6 end after a few contractions (found empty) and make the other thread's half, "
                    "so one of the 2 cores idles" if (r.get("fuzzloc_busiest_share") or 1) > 0.9 else
                    ": the shares are uneven, the narrowest consistent level making the most contractions"
                    if r["fuzzloc_busiest_share"] > 0.6 else " (the threads share the work about evenly)")
                 + (f"; a law-of-sines contraction (one pass at n = {los_n}, bench/bandwidth.py) costs {los['kernel_ns']:.0f} ns "
                    f"of kernel (two outward-rounded sines and their inverse projections) plus {_wake_ns(los['wake_ns'])} ns of "
                    "wake-ups" if los else "")
                 + f". Codac's sweeps per level: {r['codac_sweeps']}.") if r["time_ratio"] < 100 else ""
        rows.append([f"1. 100x faster than Codac, n = {n}, az+dist+azdist, 10 levels",
                     f"{r['time_ratio']:.1f}x ({r['fuzzloc_s']:.3g} s against {r['codac_s']:.3g} s; reference engine "
                     f"{r['reference_ratio']:.1f}x)", _yes(r["time_ratio"] >= 100), cause])
        rows.append([f"1. ... at equal or smaller total width, n = {n}", f"fuzzloc / Codac = {r['width_ratio']:.10f}",
                     _yes(r["width_ratio"] <= 1), "" if r["width_ratio"] <= 1 else "fuzzloc's total width is larger"])
    r = crow.get(4)
    if r:
        rows.append(["1. faster than Codac, n = 4",
                     f"{r['time_ratio']:.1f}x ({1e3 * r['fuzzloc_s']:.2f} ms against {1e3 * r['codac_s']:.2f} ms); first call of a "
                     f"process {1e3 * r['fuzzloc_first_s']:.0f} ms ({r['time_ratio_first']:.2f}x)", _yes(r["time_ratio"] > 1),
                     "" if r["time_ratio"] > 1 else "see target 2 (the Python set-up around the fixed point)"])
        if r["time_ratio"] > 1 and r["time_ratio_first"] < 1:
            rows[-1][3] = ("met on a warm call; the first call of a process is slower than Codac: it loads the engine from "
                           "numba's cache (see target 6)")
    # 2. small groups
    for n, limit in ((4, 1e-3), (14, 1e-2)):
        c, ref = small.get(("compiled", n)), small.get(("reference", n))
        if not c:
            continue
        ph = c["phases_s"]
        ok = c["best_s"] <= limit
        rest = c["best_wrapped_s"] - ph["propagation"]
        split = best_level_split(c["contractions_per_level"], c["threads"]) if c.get("contractions_per_level") else None
        cause = "" if ok else (
            f"{c['best_s'] / limit:.1f}x over. Of the best call ({1e3 * c['best_wrapped_s']:.2f} ms with the phase wrappers): "
            f"propagation {1e3 * ph['propagation']:.2f} ms ({c['contractions']} contractions, "
            f"{c['thread_ns_per_contraction']:.0f} ns each on the busiest thread, {100 * c['busiest_thread_share']:.0f} % of them "
            f"on it); the rest, {1e3 * rest:.2f} ms, is Python and numpy around it: initial cuts {1e3 * ph['start']:.2f} ms, "
            f"engine tables {1e3 * ph['tables']:.2f} ms, result {1e3 * ph['result']:.2f} ms"
            + (f". Levels are shared whole: the best split over {c['threads']} threads leaves {split} contractions "
               f"({100 * split / c['contractions']:.0f} %) on one, {1e3 * split * c['thread_ns_per_contraction'] * 1e-9 + 1e3 * rest:.1f} ms "
               f"with the rest at these costs; the narrowest consistent level alone has "
               f"{max(c['contractions_per_level'])}" if split and c["threads"] > 1 else ""))
        rows.append([f"2. n = {n} in at most {limit * 1e3:g} ms (one fixed point, in-process, warm)",
                     f"compiled {1e3 * c['best_s']:.2f} ms" + (f"; reference {1e3 * ref['best_s']:.1f} ms" if ref else ""),
                     _yes(ok), cause])
    # 3. dense
    if "gtsam" in R:
        x = R["gtsam"]["dense"]
        if "gtsam_s" in x:
            ok = x["fuzzloc_s"] <= x["gtsam_s"]
            los = kind_ns(100, "law of sines")
            bw_100 = bw.get(("dense", 100), {})
            cause = "" if ok else (
                f"{x['fuzzloc_s'] / x['gtsam_s']:.0f}x slower. Process: {x['fuzzloc_import_s']:.2f} s importing, "
                f"{x['fuzzloc_localize_s']:.1f} s in `localize`, {x['fuzzloc_fixed_point_s']:.1f} s of it propagating: "
                f"{x['contractions']:.3g} contractions of {x['instances']} instances (passes per level {_passes(x)}) at "
                f"{x['thread_ns_per_contraction']:.0f} ns each on the busiest thread ({100 * x['busiest_thread_share']:.0f} % "
                "of them on it" + (": the other thread's levels, r >= 0.6, are found empty at once, so one core idles"
                                   if x["busiest_thread_share"] > 0.9 else "") + ")"
                + (f"; one law-of-sines contraction (one pass at n = 100): {los['kernel_ns']:.0f} ns kernel + "
                   f"{_wake_ns(los['wake_ns'])} ns " + ("of stamps (the group is swept first: no incidence scans)"
                                                       if bw_100.get("sweep_first") else "wake-ups") if los else "")
                + ". GTSAM solves least squares over the 9900 pair factors; fuzzloc contracts the n(n-1)(n-2) = 970200 "
                "triangle and law-of-sines instances, several passes per level.")
            rows.append(["3. dense n = 100, matrices and poses, whole process, no more time than GTSAM optimisation + marginals",
                         f"{x['fuzzloc_s']:.1f} s against {x['gtsam_s']:.2f} s (numpy engine: {PREVIOUS['dense100_localize_s']} s "
                         "for `localize`, not rerun)", _yes(ok), cause])
    if "dense" in R:
        r = next((r for r in R["dense"]["rows"] if r["n"] == 200 and r.get("engine") == "compiled"), None)
        if r:
            ok = r["seconds"] <= 10 and r["converged"]
            cause = "" if ok else (
                f"{r['seconds'] / 10:.0f}x over. {r['contractions']:.3g} contractions of {r['instances']} instances (passes "
                f"per level {_passes(r)}) at {r['thread_ns_per_contraction']:.0f} ns each on the busiest thread "
                f"({100 * r['busiest_thread_share']:.0f} % of them on it" + (": one core idles, its levels r >= 0.6 being empty"
                                                                            if r["busiest_thread_share"] > 0.9 else "")
                + "). 10 s at that cost allows "
                f"{10e9 / r['thread_ns_per_contraction']:.3g} contractions on one thread, "
                f"{10e9 / r['thread_ns_per_contraction'] / r['instances']:.1f} passes of one level.")
            rows.append(["3. dense n = 200 in at most 10 s (contract, matrices; 10 levels)",
                         f"{r['seconds']:.1f} s, peak RSS {r['peak_rss_mb']:.0f} MB (numpy engine: {PREVIOUS['dense200_contract_s']:.0f} s)",
                         _yes(ok), cause])
    # 4. sparse
    if "sparse" in R:
        srows = R["sparse"]["rows"]
        r = next((r for r in srows if r["n"] == 1000 and r["levels"] == 10 and not r.get("timed_out")), None)
        pose = kind_ns(1000, "pose pair", "sparse, with poses")
        los = kind_ns(1000, "law of sines", "sparse, with poses")
        if r:
            ok = r["localize_s"] <= 2
            cause = "" if ok else (
                f"{r['localize_s'] / 2:.1f}x over. Propagation {r['fixed_point_s']:.2f} s of the {r['localize_s']:.2f} s: "
                f"{r['contractions']:.3g} contractions of {r['instances']} instances (passes per level {_passes(r)}; the "
                f"narrower levels take more) at {r['thread_ns_per_contraction']:.0f} ns each on the busiest thread "
                f"({100 * r['busiest_thread_share']:.0f} % of them on it)"
                + (f"; kernels alone: pose pair {pose['kernel_ns']:.0f} ns, law of sines {los['kernel_ns']:.0f} ns "
                   "per contraction" if pose and los else "") + ".")
            rows.append(["4. sparse n = 1000, 10 levels, at most 2 s (localize, matrices and poses)",
                         f"{r['localize_s']:.2f} s (numpy engine: {PREVIOUS['sparse1000_10_s']} s)", _yes(ok), cause])
        big = next((r for r in srows if r["n"] == SPARSE_BIG[0]), None)
        if big and big.get("timed_out"):
            pr = big["progress"]
            per = pr[-1]["seconds"] / pr[-1]["passes"] if pr else float("nan")
            ref = r["sweeps"] if r else float("nan")
            rows.append([f"4. sparse n = {SPARSE_BIG[0]}, 10 levels, at most 30 s",
                         f"stopped after {big['process_s']:.0f} s; {per:.1f} s per pass, about {per * ref:.0f} s projected at the "
                         f"{ref} passes of n = 1000", "no", "did not finish within the time limit"])
        elif big:
            ok = big["localize_s"] <= 30
            cause = "" if ok else (
                f"{big['localize_s'] / 30:.1f}x over. Propagation {big['fixed_point_s']:.1f} s of the {big['localize_s']:.1f} s: "
                f"{big['contractions']:.3g} contractions of {big['instances']} instances (passes per level {_passes(big)}) at "
                f"{big['thread_ns_per_contraction']:.0f} ns each on the busiest thread "
                f"({100 * big['busiest_thread_share']:.0f} % of them on it); the rest ({big['localize_s'] - big['fixed_point_s']:.1f} s) "
                "is the initial cuts, tables and result in Python and numpy.")
            rows.append([f"4. sparse n = {big['n']} (mean degree {big['mean_degree']:.1f}), 10 levels, at most 30 s",
                         f"{big['localize_s']:.1f} s (localize; whole case process {big['process_s']:.0f} s with simulating, "
                         "writing and reading the file)", _yes(ok), cause])
            okm = big["peak_rss_mb"] <= 4096
            rows.append([f"4. ... and at most 4 GB peak", f"{big['peak_rss_mb']:.0f} MB", _yes(okm), "" if okm else "over"])
    # 5. bandwidth
    for (group, n), r in bw.items():
        if group != "dense":
            continue
        ok = r["x_must"] <= 3
        los = r["per_kind"].get("law of sines")
        cause = "" if ok else (
            f"{r['x_must'] / 3:.0f}x beyond 3x. The pass is bound by computation, not memory: "
            f"{r['ns_per_contraction']:.0f} ns per contraction against {r['must_gb'] * 1e9 / r['instances'] / r['bandwidth_gb_s']:.0f} ns "
            f"to move its bytes; "
            + (f"the engine sweeps this group first, so the pass scans no incidence (the stamps its moves write: "
               f"{_share(r['wake_s'], r['pass_s'])} of it)" if r.get("sweep_first") else
               f"wake-ups (incidence scans) are {_share(r['wake_s'], r['pass_s'])} of the pass")
            + (f"; a law-of-sines kernel takes {los['kernel_ns']:.0f} ns for {36 * los['arity'] + 5} bytes" if los else "") + ".")
        rows.append([f"5. one pass within 3x of the memory-bandwidth bound, dense n = {n}, one level",
                     f"{r['x_must']:.0f}x ({r['pass_s']:.3f} s against {r['bound_must_s']:.4f} s at {r['bandwidth_gb_s']:.1f} GB/s)",
                     _yes(ok), cause])
    if "dense" in R:
        g = fixpoint_scaling.growth([r for r in R["dense"]["rows"] if r["converged"]])
        if g:
            rows.append(["5. growth exponents (no target)", g.split("): ", 1)[1].split(" (the triples")[0], "", ""])
    # 6. compile
    if "compile" in R:
        c = R["compile"]
        se, sp = c.get("shared_engine"), c.get("shared_package")
        cold = se["process_s"] if se else c["cold_process_s"]
        ok = cold < 20
        how = f"shared among {se['workers']} processes" if se else "one process"
        rows.append(["6. compile cost under 20 s cold: the engine of still groups, what `contract` and `localize` compile "
                     "(`python -m fuzzloc.engine.warm`, empty NUMBA_CACHE_DIR)",
                     f"cold {cold:.1f} s ({how}; one process: {c['cold_process_s']:.1f} s); warm {c['warm_process_s']:.2f} s",
                     _yes(ok), "" if ok else f"{cold - 20:.1f} s over: numba compiles the {c['cache_files']} cached functions "
                     "one at a time in a process, and links each callee's module into every caller, where it is "
                     "optimised and emitted again (`docs/engine.md`)"])
        if sp:
            ok = sp["process_s"] < 20
            rows.append(["6. ... the whole package: the engine, the passes around it and the tracking kernels (`fuzzloc warm`)",
                         f"cold {sp['process_s']:.1f} s shared among {sp['workers']} processes ({sp['cpu_s']:.1f} s of CPU; "
                         f"one process: {c['package_cpu_s']:.1f} s of CPU)", _yes(ok),
                         "" if ok else f"{sp['process_s'] - 20:.1f} s over: {sp['cpu_s']:.0f} s of compiling on "
                         f"{sp['workers']} cores is at least {sp['cpu_s'] / sp['workers']:.0f} s" + _tops(c)])
    # 7. plot
    if "plot" in R:
        p = R["plot"]
        c = p["cases"][0]
        st = {s["step"]: s["wall_s"] for s in p["steps"]}
        ok = c["plot_s"] <= 2
        mpl = st.get("import matplotlib.figure and its Agg canvas", float("nan"))
        eng = st.get("load the compiled engine (with its imports)", float("nan"))
        ph = {k: p.get("phases", {}).get(k, float("nan")) for k in ("pavings", "build the figure", "savefig (draw, PNG)")}
        cause = "" if ok else (
            f"{c['plot_s'] - 2:.2f} s over. Without --plot the same command takes {c['bare_s']:.2f} s (a process that only "
            f"loads the engine: {eng:.2f} s); the figure adds {c['plot_s'] - c['bare_s']:.2f} s. It is drawn in a process "
            f"of its own, started first, whose import of matplotlib ({mpl:.2f} s alone) runs beside the engine; after the "
            f"fixed point it paves ({ph['pavings']:.2f} s), builds the figure ({ph['build the figure']:.2f} s), draws and "
            f"saves it ({ph['savefig (draw, PNG)']:.2f} s), one after the other.")
        rows.append(["7. `fuzzloc localize examples/paper-example-4.json --plot g.png`, whole process, at most 2 s",
                     f"{c['plot_s']:.2f} s", _yes(ok), cause])
    # 8. campaigns
    if "campaign" in R:
        d = R["campaign"]
        base, one, two = d["rows"]
        cpu = {k: 1e3 * r["cpu_s"] / r["groups"] for k, r in zip(("base", "one", "two"), d["rows"])}
        ok = d["speedup_2_workers"] >= 1.8
        rows.append([f"8. campaign of {d['groups']} groups of {d['robots']} robots: 2 workers at least 1.8x one",
                     f"{d['speedup_2_workers']:.2f}x ({two['groups_per_s']:.1f} against {one['groups_per_s']:.1f} groups/s)",
                     _yes(ok), "" if ok else (
                         f"localize inside a task: {1e3 * two['localize_in_task_s']:.1f} ms with 2 workers against "
                         f"{1e3 * one['localize_in_task_s']:.1f} ms with 1; CPU per group of every process {cpu['two']:.1f} "
                         f"against {cpu['one']:.1f} ms: the 2 cores also run the client and the scheduler")])
        ok = d["overhead_per_task"] <= 0.10
        rows.append(["8. ... overhead per task against calling `localize` directly at most 10 %",
                     f"{100 * d['overhead_per_task']:.1f} % ({one['ms_per_group']:.2f} against {base['ms_per_group']:.2f} ms "
                     "per group)", _yes(ok), "" if ok else (
                         f"localize inside the worker takes {1e3 * one['localize_in_task_s']:.1f} ms of wall time, the "
                         f"loop's whole group {base['ms_per_group']:.1f} ms; CPU per group {cpu['one']:.1f} ms (worker, "
                         f"client, scheduler) against {cpu['base']:.1f} ms: Dask's hand-off of each Dask task (of up to 16 "
                         "groups), the rows' way back (the worker's event loop, the client writing Parquet) and the "
                         "worker's own threads (heartbeats) beside the task's")])
    # 9. tracking
    if "tracking" in R:
        rows += tracking.target_rows(R["tracking"])
    machine_note = ""
    bwn = next((r["bandwidth_gb_s"] for r in R.get("bandwidth", {}).get("rows", [])), None)
    c50 = crow.get(50)
    gt = R.get("gtsam", {}).get("dense", {}).get("gtsam_s")
    if bwn and c50:
        machine_note = (
            f"\n\nThe numpy engine's times for n >= 100 are cited from docs/benchmarks.md at {PREVIOUS['commit']}, not rerun. "
            "That run and this one saw the host at other speeds (it runs in slow and fast spells, and the sections "
            "here were measured at different times): copy bandwidth "
            f"{PREVIOUS['bandwidth_gb_s']} GB/s then against {bwn:.1f} GB/s now, Codac at n = 50 {PREVIOUS['codac50_s']} s against "
            f"{c50['codac_s']:.1f} s, the numpy engine at n = 50 {PREVIOUS['reference50_s']} s against "
            f"{c50['reference_s']:.1f} s" + (f", GTSAM on dense n = 100 {PREVIOUS['gtsam100_s']} s against {gt:.2f} s" if gt else "")
            + ". The cited times are not of this host's speed now; the ratios against Codac and GTSAM are those of this "
            "run (each side measured in the same section).")
    loads = {k: v.get("load") for k, v in R.items() if isinstance(v, dict)}
    high = {k: l for k, l in loads.items() if l is not None and l > 1}
    note = ""
    if high:
        note = ("\n\nThe 1-minute load average was above 1 before some timed sections ("
                + ", ".join(f"{k} {l:.2f}" for k, l in high.items())
                + "): other jobs shared the 2 cores, so those times may be longer than on an idle machine.")
    return ("## Speed targets\n\n"
            "Each row: the target, what was measured (sections below), whether it is met, and for a miss the measured gap "
            "and where the time goes. Contraction counts and passes are the compiled engine's own counters; nanoseconds "
            "per contraction on the busiest thread are its propagation seconds over the contractions of the thread that "
            "did the most; the kernel and wake-up split is from `bench/bandwidth.py`.\n\n"
            + markdown_table(["target", "measured", "met", "gap and cause"], rows, align="llll") + machine_note + note)


# ---------------------------------------------------------------- driver

def _load_raw():
    path = RESULTS / "raw.json"
    return json.loads(path.read_text()) if path.exists() else {}


def _save(name, data):
    raw = _load_raw()
    raw[name] = data
    raw["_meta"] = {"date": datetime.date.today().isoformat(), "commit": git_rev(), "machine": machine()}
    (RESULTS / "raw.json").write_text(json.dumps(raw, indent=1, default=str))
    csvs = {"small": lambda d: _small_rows(d), "codac": lambda d: d["rows"], "dense": lambda d: d["rows"],
            "sparse": lambda d: d["rows"], "bandwidth": lambda d: d["rows"], "compile": lambda d: [d],
            "gtsam": lambda d: d["rows"], "throughput": lambda d: d["rows"], "plot": lambda d: d["cases"] + d["steps"],
            "campaign": lambda d: d["rows"], "tracking": tracking.csv_rows, "gtsam-tracking": gtsam_tracking.csv_rows}
    names = {"small": "small_groups", "codac": "codac_compare", "dense": "fixpoint_scaling", "sparse": "large_sparse",
             "bandwidth": "bandwidth", "compile": "compile_cost", "gtsam": "gtsam_compare", "throughput": "intervals_throughput",
             "plot": "plot_speed", "campaign": "campaign_speed", "tracking": "tracking_mrclam",
             "gtsam-tracking": "gtsam_tracking"}
    if name in csvs:
        _write_rows(names[name], csvs[name](data))
    if name == "gtsam":
        _write_rows("gtsam_dense", [data["dense"]])


def measure(name):
    load = load_average()
    print(f"{name} ... (load average {load:.2f})", flush=True)
    data = SECTIONS[name][0]()
    data["load"] = load
    data["commit"] = git_rev()
    _save(name, data)
    return data


def render(raw) -> str:
    meta = raw.get("_meta", {})
    sections = [targets(raw)] + [SECTIONS[k][1](raw[k]) for k in ORDER if k in raw]
    return ("# Benchmarks\n\n"
            f"Generated by `make bench` (`.venv/bin/python -m bench`) on {meta.get('date', '?')}, commit {meta.get('commit', '?')}; "
            "`.venv/bin/python -m bench --render` writes this file again from `bench/results/raw.json`, "
            "`.venv/bin/python -m bench SECTION` measures one section again and prints it.\n\n"
            + _section_commits(raw) + f"Machine: {meta.get('machine', '?')}.\n\n" + "\n\n".join(sections) + "\n")


def _section_commits(raw) -> str:
    """Which commit each section was measured at, when sections were measured again one by one."""
    at = {}
    for k in ORDER:
        if k in raw:
            at.setdefault(raw[k].get("commit"), []).append(k)
    if len(at) <= 1:
        return ""
    parts = [f"{', '.join(ks)} at commit {c}" for c, ks in at.items() if c]
    if None in at:
        parts.append(f"{', '.join(at[None])} at an earlier commit (not recorded; the last full run was d20a1ae)")
    return "Sections measured again one by one: " + "; ".join(parts) + ".\n\n"


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    RESULTS.mkdir(exist_ok=True)
    if argv == ["--render"]:
        text = render(_load_raw())
        (ROOT / "docs" / "benchmarks.md").write_text(text)
        print(text)
        return 0
    if argv:
        unknown = [a for a in argv if a not in SECTIONS]
        if unknown:
            print(f"unknown section(s) {', '.join(unknown)} (known: {', '.join(SECTIONS)})", file=sys.stderr)
            return 2
        for name in argv:
            print(SECTIONS[name][1](measure(name)))
        return 0
    (RESULTS / "raw.json").unlink(missing_ok=True)
    for name in ORDER:
        measure(name)
    text = render(_load_raw())
    (ROOT / "docs" / "benchmarks.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
