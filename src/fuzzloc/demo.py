"""Reproduce the paper's examples into ``out/``: tables (text and CSV), figures, ``index.html``.

Run with ``python -m fuzzloc.demo --out out`` (``make demo``). Each step checks its own
numbers against the paper and fails loudly if a guarantee is broken.
"""

from __future__ import annotations

import argparse
import csv
import html
import pathlib
from importlib import resources
import sys

import numpy as np

from .demo_fuzzy import section2
from .demo_tracking import moving_group, mrclam_stretch
from . import fuzzy
from .names import STATUS_OK
from .plot import localization_figure, membership_figure, save_figure
from .scenario_read import load_scenario
from .solve import contract, localize

PAVING_DEPTH = 6  # bisections per region in the figures (finer shapes cost more)


def _localization(out, stem, sc, constraints, levels, title, pose_matrices=None):
    """Localize, check the truth is inside every consistent level, save the figure; returns (png, text)."""
    res = localize(sc, constraints, levels=levels, pose_matrices=pose_matrices)
    truth = res.truth_in_frame()
    lines = [f"{title}: {res.sweeps} sweeps, {res.seconds:.2f} s"]
    X, Y = res.poses["x"].cuts, res.poses["y"].cuts
    for l, r in enumerate(res.levels):
        if res.status[l] != STATUS_OK:
            lines.append(f"  r = {r:g}: empty")
            continue
        w = np.where(np.isfinite(X.hi[l] - X.lo[l]), X.hi[l] - X.lo[l], np.nan)
        h = np.where(np.isfinite(Y.hi[l] - Y.lo[l]), Y.hi[l] - Y.lo[l], np.nan)
        line = f"  r = {r:g}: mean position box {np.nanmean(w):.3g} x {np.nanmean(h):.3g}"
        if truth is not None:
            lost = res.robots_outside(l)
            if len(lost):
                raise AssertionError(f"{title}: the true position of robot(s) {lost + 1} is lost at r = {r}")
            line += ", every true position inside"
        lines.append(line)
    fig = localization_figure(res, paving_depth=PAVING_DEPTH, title=title)
    save_figure(fig, str(out / stem))
    return f"{stem}.png", "\n".join(lines)

TABLE1_LEVELS = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
# The paper's Table 1: r, [S21_r], C_sym([S21_r]) ("---" at r = 1: no contraction shown).
TABLE1_PRINTED = [
    (0.0, "[-1,5]", "[1,4]"),
    (0.2, "[-0.2,4.6]", "[1.4,3.8]"),
    (0.4, "[0.6,4.2]", "[1.8,3.6]"),
    (0.6, "[1.4,3.8]", "[2.2,3.4]"),
    (0.8, "[2.2,3.4]", "[2.6,3.2]"),
    (1.0, "[3,3]", "---"),
]
TABLE2_LEVELS = [0.2, 0.4, 0.6, 0.8, 1.0]
TABLE2_PRINTED = [
    (0.2, "[1.1430,1.6812]", "[1.2176,1.6812]"),
    (0.4, "[1.2301,1.6362]", "[1.2864,1.6362]"),
    (0.6, "[1.2979,1.6011]", "[1.3399,1.6011]"),
    (0.8, "[1.3656,1.5661]", "[1.3934,1.5661]"),
    (1.0, "[1.4977,1.4977]", "---"),
]


def find_data(name: str):
    """The paper's scenario ``name``, shipped as package data (``fuzzloc/data``): any install has it."""
    path = resources.files("fuzzloc") / "data" / name
    if not path.is_file():
        known = sorted(p.name for p in (resources.files("fuzzloc") / "data").iterdir() if p.name.endswith(".json"))
        raise FileNotFoundError(f"{name}: not among the shipped scenarios ({', '.join(known)})")
    return path


def fmt_interval(lo: float, hi: float, digits: int) -> str:
    """``[lo,hi]`` rounded to ``digits`` decimals, trailing zeros dropped as the paper prints."""
    if np.isnan(lo):
        return "empty"

    def f(v):
        s = f"{v:.{digits}f}"
        if "." in s and digits <= 1:
            s = s.rstrip("0").rstrip(".")
        return "0" if s in ("-0", "-0.0") else s

    return f"[{f(lo)},{f(hi)}]"


def _before_after(out, stem, levels, before, after, entry, labels, xlabel, title):
    """The membership of one matrix entry before (blue) and after (red) contraction, saved; returns the files."""
    i, j = entry
    fig = membership_figure(
        [(labels[0], levels, before.lo[:, i, j], before.hi[:, i, j], {"color": "tab:blue"}),
         (labels[1], levels, after.lo[:, i, j], after.hi[:, i, j], {"color": "tab:red", "lw": 2})],
        xlabel=xlabel, title=title)
    return save_figure(fig, str(out / stem))


def _entry_rows(res, name, entry, printed, digits):
    """Per printed row: (r, cut before, cut after, printed before, printed after) of one entry."""
    i, j = entry
    before, after = res.initial[name].cuts, res.matrices[name].cuts
    for l, (r, p_before, p_after) in enumerate(printed):
        yield (r, fmt_interval(float(before.lo[l, i, j]), float(before.hi[l, i, j]), digits),
               fmt_interval(float(after.lo[l, i, j]), float(after.hi[l, i, j]), digits), p_before, p_after)


def _write_table(out: pathlib.Path, stem: str, title: str, header, rows, note: str = ""):
    widths = [max(len(str(h)), *(len(str(r[i])) for r in rows)) for i, h in enumerate(header)]
    lines = [title, ""]
    lines.append("  ".join(str(h).ljust(w) for h, w in zip(header, widths)))
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)) for r in rows]
    if note:
        lines += ["", note]
    (out / f"{stem}.txt").write_text("\n".join(lines) + "\n")
    with open(out / f"{stem}.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return "\n".join(lines)


def example1(out: pathlib.Path) -> dict:
    """Example 1 (eq. 28-29): C_sym on the 2x2 triangular matrix; Table 1 and Fig. 9."""
    sc = load_scenario(find_data("paper-example-1.json"))
    res = contract(sc, constraints=("sym",), levels=TABLE1_LEVELS)
    after = res.matrices["matrix"].cuts
    rows = []
    for l, (r, b, a, p_before, p_after) in enumerate(_entry_rows(res, "matrix", (1, 0), TABLE1_PRINTED, 1)):
        rows.append([r, b, a, p_before, p_after, repr(float(after.lo[l, 1, 0])), repr(float(after.hi[l, 1, 0]))])
        if b != p_before or (p_after != "---" and a != p_after):
            raise AssertionError(f"Table 1 differs from the paper at r={r}: {b} -> {a}")
    text = _write_table(
        out,
        "table1",
        "Table 1. Contraction of S21 by C_sym (fuzzloc beside the paper's printed values)",
        ["r", "[S21_r]", "C_sym([S21_r])", "paper [S21_r]", "paper C_sym", "lo (float)", "hi (float)"],
        rows,
    )
    # Fig. 9: membership of S21 before and after, over a fine grid of levels.
    fine = np.linspace(0, 1, 101)
    res_f = contract(sc, constraints=("sym",), levels=fine)
    b, a = res_f.initial["matrix"].cuts, res_f.matrices["matrix"].cuts
    ref = fuzzy.tfn(1, 3, 4).cut(fine)
    if not (np.abs(a.lo[:, 1, 0] - ref.lo).max() < 1e-12 and np.abs(a.hi[:, 1, 0] - ref.hi).max() < 1e-12):
        raise AssertionError("C_sym(tfn(-1,3,5)) is not tfn(1,3,4)")
    figs = _before_after(out, "fig09_example1_sym", fine, b, a, (1, 0), ("S21 = tfn(-1, 3, 5) before", "C_sym(S21) = tfn(1, 3, 4)"),
                         "S21", "Fig. 9: contraction of tfn(-1,3,5) to tfn(1,3,4) by C_sym")
    return {
        "title": "Example 1: symmetric-matrix contractor C_sym (eq. 28)",
        "text": text,
        "files": ["table1.txt", "table1.csv"] + [pathlib.Path(p).name for p in figs],
        "image": "fig09_example1_sym.png",
        "caption": "Membership of S21 before (tfn(-1,3,5)) and after C_sym: S21 ∩ S12 = tfn(1,3,4), "
        "as in the paper's Fig. 9 and Table 1.",
    }


def example2(out: pathlib.Path) -> dict:
    """Example 2 (eq. 31): C_az on the 4-robot fuzzy azimuth matrix; Table 2 and Fig. 11."""
    sc = load_scenario(find_data("paper-examples-2-3.json"))
    res = contract(sc, constraints=("az",), levels=TABLE2_LEVELS)
    rows = [[*row, res.status[l]] for l, row in enumerate(_entry_rows(res, "azimuth", (0, 2), TABLE2_PRINTED, 4))]
    text = _write_table(
        out,
        "table2",
        "Table 2. Contraction of alpha_13 by C_az, from the printed (2-decimal) matrix, beside the paper",
        ["r", "[alpha_13,r]", "C_az([alpha_13,r])", "paper [alpha_13,r]", "paper C_az", "status"],
        rows,
        note="The paper's table was computed from unrounded parameters (its r = 1 cut is 1.4977, the printed "
        "matrix says 1.5): the bounds differ in the third decimal. The contraction is alpha_13 ∩ (alpha_31 + pi) "
        "(eq. 31, line 1), as in the paper. At r = 1 the printed crisp values are inconsistent "
        "(alpha_13 = 1.5 but alpha_31 + pi = 1.5016): the level is reported empty.",
    )
    fine = np.linspace(0.01, 1, 100)
    res_f = contract(sc, constraints=("az",), levels=fine)
    b, a = res_f.initial["azimuth"].cuts, res_f.matrices["azimuth"].cuts
    figs = _before_after(out, "fig11_example2_az", fine, b, a, (0, 2), ("alpha_13 = gfn(1.5, 0.2, 0.1) before", "C_az(alpha_13)"),
                         "alpha_13 (rad)", "Fig. 11: contraction of the azimuth alpha_13 by C_az")
    png, loc = _localization(out, "fig12_example2_localized", sc, ("az",), [0.2, 0.4, 0.6, 0.8],
                             "Fig. 12: C_az (scale from the distances of Ex. 3)",
                             pose_matrices=("azimuth", "distance"))
    return {
        "title": "Example 2: azimuth contractor C_az (eq. 31)",
        "text": text + "\n\n" + loc,
        "files": ["table2.txt", "table2.csv"] + [pathlib.Path(p).name for p in figs] + [png],
        "image": "fig11_example2_az.png",
        "images": [(png, "The 4 robots localized from the C_az-contracted azimuths, nested regions by level "
                    "(guaranteed pavings); the printed data hold no ground truth.")],
        "caption": "Membership of alpha_13 before and after C_az: the left side is cut by alpha_31 + pi "
        "(Table 2, Fig. 11).",
    }


def _mean_widths(f):
    """Mean finite cut width per level over the off-diagonal entries of a fuzzy matrix."""
    w = f.cuts.hi - f.cuts.lo
    n = w.shape[-1]
    off = ~np.eye(n, dtype=bool)
    w = np.where(np.isfinite(w), w, np.nan)[:, off]
    with np.errstate(invalid="ignore"):
        return [float(np.nanmean(row)) if np.isfinite(row).any() else float("nan") for row in w]


def _width_table(out, stem, title, sc, runs, levels):
    """Rows: level, then per run and matrix the mean width before -> after, and the status."""
    header = ["r"]
    cols = []
    for constraints in runs:
        res = contract(sc, constraints=constraints, levels=levels)
        for m in sorted(res.matrices):
            header.append(f"{m} {'+'.join(constraints)}")
            cols.append((_mean_widths(res.initial[m]), _mean_widths(res.matrices[m]), res.status))
        header.append(f"status {'+'.join(constraints)}")
        cols.append((None, None, res.status))
    rows = []
    for l, r in enumerate(levels):
        row = [r]
        for before, after, status in cols:
            if before is None:
                row.append(status[l])
            else:
                row.append(f"{before[l]:.4g} -> {after[l]:.4g}" if status[l] == STATUS_OK else f"{before[l]:.4g} -> empty")
        rows.append(row)
    return _write_table(out, stem, title, header, rows)


def example3(out: pathlib.Path) -> dict:
    """Example 3 (eq. 35) and the azimuth-distance case (eq. 37, corrected) on the 4 robots."""
    sc = load_scenario(find_data("paper-examples-2-3.json"))
    levels = [0.2, 0.4, 0.6, 0.8, 1.0]
    text = _width_table(
        out,
        "table_examples_2_3",
        "Examples 2-3: mean cut width of the off-diagonal entries, before -> after, per constraint set",
        sc,
        [("az",), ("dist",), ("az", "dist", "azdist")],
        levels,
    )
    fine = np.linspace(0.01, 1, 100)
    rd = contract(sc, constraints=("dist",), levels=fine)
    rad = contract(sc, constraints=("az", "dist", "azdist"), levels=fine)
    b = rd.initial["distance"].cuts
    fig = membership_figure(
        [
            ("d_13 = gfn(13.7, 3.7, 1.3) before", fine, b.lo[:, 0, 2], b.hi[:, 0, 2], {"color": "tab:blue"}),
            ("C_dist(d_13)", fine, rd.matrices["distance"].cuts.lo[:, 0, 2], rd.matrices["distance"].cuts.hi[:, 0, 2],
             {"color": "tab:orange", "lw": 2}),
            ("C_az & C_dist & C_azdist (d_13)", fine, rad.matrices["distance"].cuts.lo[:, 0, 2],
             rad.matrices["distance"].cuts.hi[:, 0, 2], {"color": "tab:red", "lw": 2}),
        ],
        xlabel="d_13",
        title="Examples 2-3: contraction of the distance d_13",
    )
    figs = save_figure(fig, str(out / "fig_examples_2_3_distance"))
    png13, loc13 = _localization(out, "fig13_example3_dist", sc, ("dist",), [0.2, 0.4, 0.6, 0.8],
                                 "Fig. 13: 4 robots, C_dist (distances only)")
    png14, loc14 = _localization(out, "fig14_examples_2_3_azdist", sc, ("az", "dist", "azdist"), [0.2, 0.4, 0.6, 0.8],
                                 "Fig. 14: 4 robots, C_az, C_dist, C_azdist")
    text = text + "\n\n" + loc13 + "\n" + loc14
    figs = list(figs) + [png13, png14]
    return {
        "images": [(png13, "Distances only: the frame puts R2 on the x axis and R3 above it (distances fix neither "
                    "rotation nor reflection); R2's regions are segments of that axis."),
                   (png14, "Azimuths and distances jointly: bounded regions that shrink with r.")],
        "title": "Examples 2-3: distance contractor C_dist (eq. 35) and azimuth-distance C_azdist (eq. 37, corrected)",
        "text": text,
        "files": ["table_examples_2_3.txt", "table_examples_2_3.csv"] + [pathlib.Path(p).name for p in figs],
        "image": "fig_examples_2_3_distance.png",
        "caption": "Membership of d_13 before and after C_dist, and after the joint fixed point with the azimuths. "
        "r = 1 is empty for the azimuth sets: the printed (rounded) crisp azimuths are inconsistent.",
    }


def _group_example(out, n, file, angle, figs, title, caption, image_caption) -> dict:
    """Examples 4 and 5: the angle contractor alone, then jointly with dist and the mixed one.

    ``figs``: ``((name, stem), (name, stem))`` of the angle-alone figure and the joint one."""
    sc = load_scenario(find_data(file))
    short, mixed = ("az", "azdist") if angle == "azimuth" else ("br", "brdist")
    stem = f"table_example{4 if angle == 'azimuth' else 5}"
    text = _width_table(out, stem, f"{title.split(':')[0]} ({n} robots): mean cut width of the off-diagonal entries, "
                        "before -> after", sc, [(short,), (short, "dist", mixed)], [0.2, 0.4, 0.6, 0.8, 1.0])
    (alone_name, alone_stem), (joint_name, joint_stem) = figs
    # An angle alone fixes no scale: its contracted cuts are localized with the measured distances as they are
    # (not contracted), as the paper's figure of that contractor alone, and as Fig. 12 for Example 2.
    png_alone, loc_alone = _localization(out, alone_stem, sc, (short,), [0.2, 0.4, 0.6, 0.8],
                                         f"{alone_name}: {n} robots, C_{short} (scale from the measured distances)",
                                         pose_matrices=(angle, "distance"))
    png, loc = _localization(out, joint_stem, sc, (short, "dist", mixed), [0.2, 0.4, 0.6, 0.8],
                             f"{joint_name}: {n} robots, C_{short}, C_dist, C_{mixed}")
    return {
        "images": [(png_alone, _alone_caption(sc, short, angle)), (png, image_caption)],
        "title": title,
        "text": text + "\n\n" + loc_alone + "\n" + loc,
        "files": [f"{stem}.txt", f"{stem}.csv", png_alone, png],
        "caption": caption,
    }


def _alone_caption(sc, short, angle) -> str:
    """The caption of an angle contractor's figure alone: by how much it narrowed the angles (measured
    here: on fully measured bearings C_br can narrow nothing, each term of its sum of six getting the
    width of the other five), localized with the measured distances."""
    res = contract(sc, (short,), levels=[0.2])
    before, after = res.dense(angle, initial=True).cuts, res.dense(angle).cuts
    with np.errstate(invalid="ignore"):
        narrowed = float(np.nanmax((before.hi - before.lo) - (after.hi - after.lo), initial=0.0))
    if narrowed > 0:
        return (f"The {angle}s contracted by C_{short} alone (narrowed by up to {narrowed:.3g} rad at r = 0.2), "
                "localized with the measured distances (not contracted): wider regions than the joint fixed point's below.")
    return (f"C_{short} alone narrows none of these {angle}s (at r = 0.2 each term of its relation would get the width "
            f"of the others, wider than its own): the measured {angle}s, localized with the measured distances; the "
            "joint fixed point below narrows them with the distances.")


def example4(out: pathlib.Path) -> dict:
    """Example 4: 14 robots, az alone, then with dist and azdist (scenario shipped in examples/)."""
    return _group_example(
        out, 14, "paper-example-4.json", "azimuth", (("Fig. 15", "fig15_example4_az"), ("Figs. 16-17", "fig16_17_example4")),
        "Example 4: 14 robots, C_az then C_dist and C_azdist",
        "Simulated 14-robot group (examples/paper-example-4.json, peaks at the true values). The joint fixed point "
        "narrows the distances of far robots through near ones; at r = 1 the crisp float values are inconsistent by "
        "rounding and the level is reported empty.",
        "14 robots, nested regions for r = 0.2 ... 0.8; red crosses are the true positions.",
    )


def example5(out: pathlib.Path) -> dict:
    """Example 5: 10 robots, br alone, then with dist and brdist."""
    return _group_example(
        out, 10, "paper-example-5.json", "bearing", (("Fig. 19", "fig19_example5_br"), ("Figs. 20-21", "fig20_21_example5")),
        "Example 5: 10 robots, C_br then C_dist and C_brdist (eqs. 39-40, corrected)",
        "Simulated 10-robot group (examples/paper-example-5.json) with bearings and distances only.",
        "10 robots without compass: positions in R1's frame (x along R1's heading), headings as orange arcs at the "
        "lowest level.",
    )


def write_index(out: pathlib.Path, sections):
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'><title>fuzzloc: the paper reproduced</title>",
        "<style>body{font-family:sans-serif;max-width:60em;margin:2em auto}pre{background:#f4f4f4;padding:1em;"
        "overflow-x:auto}img{max-width:100%}</style></head><body>",
        "<h1>fuzzloc: the paper's examples reproduced</h1>",
        "<p>Generated by <code>make demo</code>. Every contracted cut encloses the exact solution set of the "
        "constraints (outward-rounded interval arithmetic).</p>",
    ]
    for s in sections:
        parts.append(f"<h2>{html.escape(s['title'])}</h2>")
        if s.get("image"):
            parts.append(f"<p><img src='{s['image']}' alt='{html.escape(s['title'])}'></p>")
        parts.append(f"<p>{html.escape(s['caption'])}</p>")
        for img, cap in s.get("images", []):
            parts.append(f"<p><img src='{img}' alt='{html.escape(cap)}'><br>{html.escape(cap)}</p>")
        if s.get("text"):
            parts.append(f"<pre>{html.escape(s['text'])}</pre>")
        links = ", ".join(f"<a href='{f}'>{f}</a>" for f in s["files"])
        parts.append(f"<p>Files: {links}</p>")
    parts.append("</body></html>")
    (out / "index.html").write_text("\n".join(parts))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="fuzzloc-demo", description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="out", help="output folder (default: out)")
    ap.add_argument("--mrclam", help="folder holding MRCLAM_Dataset7 (real recordings; default: $FUZZLOC_MRCLAM)")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sections = []
    for step in (section2, example1, example2, example3, example4, example5):
        s = step(out)
        print(f"== {s['title']}\n{s['text']}\n", flush=True)
        sections.append(s)
    for s in (moving_group(out), mrclam_stretch(out, args.mrclam)):
        if s is not None:
            print(f"== {s['title']}\n{s['text']}\n", flush=True)
            sections.append(s)
    write_index(out, sections)
    print(f"wrote {out / 'index.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
