"""The paper's Section 2 figures in ``make demo``: fuzzy numbers, their intersection and union, hypographs.

Figs. 2 and 3 draw a triangular and a Gaussian fuzzy number (eqs. 7-9), Figs. 4-7 the
intersection (eq. 14, the minimum of the memberships) and the union (eq. 16, the maximum) of two
of each, with their hypographs ``{(x, y) : 0 < y < mu(x)}`` (eqs. 15 and 17) shaded. The paper
prints no parameters for them; these are chosen to show each shape. Each curve is checked
against its equation before it is drawn (an example that fails loudly), and the r-cuts of the
intersection and the union against the memberships they enclose.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from . import fuzzy
from .plot import _figure, save_figure

__all__ = ["section2"]

#: the pairs of numbers drawn (the paper prints none): triangular, then Gaussian
TFNS = ((1.0, 3.0, 6.0), (2.5, 5.0, 7.0))
GFNS = ((3.0, 0.6, 1.2), (5.0, 1.0, 0.5))


def _tfn_eq8(x, a, b, c):
    return np.maximum(np.minimum((x - a) / (b - a), (c - x) / (c - b)), 0.0)


def _gfn_eq9(x, a, s1, s2):
    return np.exp(-((x - a) ** 2) / (2 * np.where(x < a, s1, s2) ** 2))


def _checked(pairs):
    """The fuzzy numbers of ``pairs`` (their families' parameters), each membership checked against its
    equation (eq. 8 or 9) on a grid, and the grid."""
    x = np.linspace(0.0, 8.0, 1601)
    out = []
    for make, eq, params in pairs:
        f = make(*params)
        if not np.allclose(f.membership(x), eq(x, *params), rtol=0, atol=1e-12):
            raise AssertionError(f"{f}: its membership is not its equation's")
        out.append(f)
    return x, out


def _check_cuts(c, mu, x, levels):
    """The r-cuts of ``c`` enclose ``{x : mu(x) >= r}`` (on the grid ``x``): a union's cut is their hull."""
    cuts = c.cut(levels)
    for r, lo, hi in zip(levels, cuts.lo, cuts.hi):
        inside = x[mu >= r]
        if len(inside) and not (lo <= inside.min() and inside.max() <= hi):
            raise AssertionError(f"the cut of {c} at r = {r} misses part of its set")


def _panel(ax, x, members, combined, label, title):
    for f, style in zip(members, ("C0", "C2")):
        ax.plot(x, f.membership(x), color=style, lw=1.2, label=str(f))
    if combined is not None:
        ax.fill_between(x, 0, combined, color="C1", alpha=0.35, lw=0, label=f"hypograph of the {label}")
        ax.plot(x, combined, color="C1", lw=2, label=label)
    ax.set_ylim(0, 1.05)
    ax.set_xlim(x[0], x[-1])
    ax.set_title(title, fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6, loc="best")


def section2(out: pathlib.Path) -> dict:
    """Figs. 2-7: a triangular and a Gaussian number, the intersection and union of two of each, and
    their hypographs."""
    x, tfns = _checked([(fuzzy.tfn, _tfn_eq8, p) for p in TFNS])
    _, gfns = _checked([(fuzzy.gfn, _gfn_eq9, p) for p in GFNS])
    levels = np.linspace(0.05, 1.0, 20)
    fig = _figure((9, 9), layout="constrained")
    axes = fig.subplots(3, 2)
    _panel(axes[0, 0], x, tfns[:1], None, "", "Fig. 2: a triangular fuzzy number (eqs. 7-8)")
    _panel(axes[0, 1], x, gfns[:1], None, "", "Fig. 3: a Gaussian fuzzy number (eq. 9)")
    rows = []
    for row, (op, mu_op, word) in enumerate(((fuzzy.intersection, np.minimum, "intersection"),
                                             (fuzzy.union, np.maximum, "union")), start=1):
        figs = "4-5" if row == 1 else "6-7"
        for col, (kind, pair) in enumerate((("TFNs", tfns), ("GFNs", gfns))):
            c = op(*pair)
            mu = c.membership(x)
            if not np.array_equal(mu, mu_op(pair[0].membership(x), pair[1].membership(x))):
                raise AssertionError(f"the {word} of {pair[0]} and {pair[1]} is not the {mu_op.__name__} of them")
            _check_cuts(c, mu, x, levels)
            _panel(axes[row, col], x, pair, mu, word, f"Figs. {figs} ({'ab'[col]}): {word} of two {kind}, its hypograph")
            rows.append(f"{word} of {pair[0]} and {pair[1]}: height {mu.max():.3f}, cut at r = 0.5 "
                        f"{_interval(c.cut(0.5))}")
    for ax in axes[-1]:
        ax.set_xlabel("x")
    for ax in axes[:, 0]:
        ax.set_ylabel("membership")
    png, _ = save_figure(fig, str(out / "fig02_07_fuzzy_sets"))
    text = "\n".join(rows)
    (out / "fuzzy_sets.txt").write_text(text + "\n")
    return {
        "title": "Section 2: fuzzy numbers, their intersection and union, hypographs (Figs. 2-7)",
        "text": text,
        "files": [pathlib.Path(png).name, "fig02_07_fuzzy_sets.svg", "fuzzy_sets.txt"],
        "image": pathlib.Path(png).name,
        "caption": "A triangular and a Gaussian number (the paper prints no parameters: these are chosen), the "
        "intersection (eq. 14: minimum) and union (eq. 16: maximum) of two of each, and their hypographs "
        "(eqs. 15, 17) shaded. The intersection is not normal (its height is below 1); the union's r-cut is "
        "the hull of the two cuts (fuzzloc's union is outer: a union of two intervals is not one).",
    }


def _interval(iv) -> str:
    lo, hi = float(iv.lo), float(iv.hi)
    return "empty" if math.isnan(lo) else f"[{lo:.3f}, {hi:.3f}]"
