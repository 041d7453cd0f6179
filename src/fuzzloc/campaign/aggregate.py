"""Aggregates of a campaign's rows, whole-array numpy: a group index per row, then bincounts.

Never a loop over rows: the report's tables and figures are a few array operations over the
columns, whatever the number of tasks.
"""

from __future__ import annotations

import numpy as np

__all__ = ["columns", "group", "mean", "median"]


def columns(table) -> dict:
    """The table's columns as numpy arrays: numbers and booleans as floats (null as NaN), strings as objects."""
    import pyarrow as pa
    import pyarrow.compute as pc

    out = {}
    for name in table.column_names:
        col = table.column(name)
        if pa.types.is_string(col.type):
            out[name] = col.to_numpy(zero_copy_only=False).astype(object)
        else:
            out[name] = pc.cast(col, pa.float64()).to_numpy(zero_copy_only=False).astype(float)
    return out


def group(cols: dict, keys, mask):
    """The distinct values of ``keys`` among the rows of ``mask`` (sorted) and each row's group index.

    Returns ``(values, index)``: ``values[k]`` the key tuple of group k, ``index`` the group of
    each masked row.
    """
    codes, uniques = [], []
    for k in keys:
        u, inv = np.unique(cols[k][mask].astype(str) if cols[k].dtype == object else cols[k][mask], return_inverse=True)
        codes.append(inv)
        uniques.append(u)
    if not mask.any():
        return [], np.zeros(0, dtype=np.intp)
    flat = np.ravel_multi_index(codes, [len(u) for u in uniques])
    ids, index = np.unique(flat, return_inverse=True)
    values = list(zip(*(u[c] for u, c in zip(uniques, np.unravel_index(ids, [len(u) for u in uniques])))))
    return values, index


def mean(x, index, n):
    """Per group, the mean of the finite values of ``x`` (NaN where there are none)."""
    ok = np.isfinite(x)
    s = np.bincount(index[ok], x[ok], minlength=n)
    c = np.bincount(index[ok], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(c > 0, s / np.maximum(c, 1), np.nan)


def median(x, index, n):
    """Per group, the median of ``x`` (infinities sort last; NaN ignored)."""
    order = np.lexsort((x, index))
    x, index = x[order], index[order]
    keep = ~np.isnan(x)
    x, index = x[keep], index[keep]
    counts = np.bincount(index, minlength=n)
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    lo, hi = start + (counts - 1) // 2, start + counts // 2
    out = np.full(n, np.nan)
    has = counts > 0
    out[has] = 0.5 * (x[lo[has]] + x[hi[has]]) if len(x) else np.nan
    return out
