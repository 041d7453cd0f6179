"""The report of a campaign: ``DIR/summary.md`` and ``DIR/index.html`` (tables, figures, progress).

Tables, from every row in ``DIR/results.parquet``:

* coverage per method, noise and level: the groups whose every true position lies in its
  region (``truth_kept``), the mean fraction of robots inside (``robots_inside``); rows of
  empty levels count as lost, rows that failed or were skipped are counted apart;
* box size and time against the number of robots, per method, measure and level: the median
  of the groups' mean box sides, the mean seconds and the median sweeps of the runs that
  finished (status ``ok``).

The aggregates are :mod:`fuzzloc.campaign.aggregate`'s; the figures :mod:`fuzzloc.campaign.figures`'s.
"""

from __future__ import annotations

import html
from pathlib import Path

import numpy as np

from ..names import STATUS_EMPTY, STATUS_OK
from .aggregate import columns, group, mean, median

__all__ = ["write_report", "coverage_table", "size_table"]

RAN = (STATUS_OK, STATUS_EMPTY)


def coverage_table(cols):
    """Rows ``[method, noise, level, groups run, truth kept %, robots inside %, errors, skipped]``."""
    everything = np.ones(len(cols["task"]), dtype=bool)
    values, index = group(cols, ("method", "noise", "level"), everything)
    n = len(values)
    ran = np.isin(cols["status"], RAN)
    runs = np.bincount(index, ran, minlength=n)
    kept = mean(np.where(ran, cols["truth_kept"], np.nan), index, n)
    inside = mean(np.where(ran, cols["robots_inside"], np.nan), index, n)
    errors = np.bincount(index, cols["status"] == "error", minlength=n)
    skipped = np.bincount(index, cols["status"] == "skipped", minlength=n)
    return [[m, z, _level(r), int(runs[k]), _pct(kept[k]), _pct(inside[k]), int(errors[k]), int(skipped[k])]
            for k, (m, z, r) in enumerate(values)]


def size_table(cols):
    """Rows ``[method, measure, robots, level, groups, median box side, mean s, median sweeps]``."""
    ok = cols["status"] == STATUS_OK
    values, index = group(cols, ("method", "measure", "robots", "level"), ok)
    n = len(values)
    side = median(cols["mean_box_side"][ok], index, n)
    secs = mean(cols["seconds"][ok], index, n)
    sweeps = median(cols["sweeps"][ok], index, n)
    count = np.bincount(index, minlength=n)
    return [[m, ms, int(float(nr)), _level(r), int(count[k]), f"{side[k]:.4g}", f"{secs[k]:.4f}", f"{sweeps[k]:g}"]
            for k, (m, ms, nr, r) in enumerate(values)]


def _in_spec_order(rows, spec, column, key):
    """Table rows ordered by method and by ``key`` as the spec lists them (values it lacks last),
    then by the numbers of the other columns (robots, level), as they are sorted already."""
    methods, values = list(spec.methods), list(getattr(spec, key))

    def rank(row):
        m, v = row[0], row[column]
        return (methods.index(m) if m in methods else len(methods), values.index(v) if v in values else len(values), v)

    return sorted(rows, key=rank)  # stable: the numeric order of the other columns is kept


def _pct(x):
    return "" if not np.isfinite(x) else f"{100 * x:.1f} %"


COVERAGE_HEADER = ["method", "noise", "level", "groups run", "truth kept", "robots inside", "errors", "skipped"]
SIZE_HEADER = ["method", "measure", "robots", "level", "groups", "median box side", "mean s", "median sweeps"]


def _md(header, rows):
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    return "\n".join(lines + ["| " + " | ".join(str(c) for c in r) + " |" for r in rows])


def _html(header, rows):
    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def _facts(cols):
    """Tasks in the rows, rows repeating a (task, method, level), and the failed tasks' errors."""
    task = cols["task"].astype(str)
    keys = task
    for k in ("method", "level"):
        keys = np.char.add(np.char.add(keys, "|"), cols[k].astype(str))
    failed = cols["status"] == "error"
    errors = sorted(set(zip(task[failed], cols["error"][failed].astype(str))))
    return len(np.unique(task)), len(keys) - len(np.unique(keys)), errors


#: the (task, error) pairs a report lists at most
ERRORS_LISTED = 50


def _level(r) -> str:
    """A level as written: ``0.5``, and ``0.5000001`` apart from it (the shortest digits that read back)."""
    text = repr(float(r))
    return text[:-2] if text.endswith(".0") else text


def write_report(out, spec, table, progress: str | None = None, figures: bool = True):
    """Write ``summary.md`` and ``index.html`` (and, with ``figures``, the PNGs) into ``out``."""
    out = Path(out)
    cols = columns(table)
    tasks, dup, errors = _facts(cols)
    cov, size = _in_spec_order(coverage_table(cols), spec, 1, "noise"), _in_spec_order(size_table(cols), spec, 1, "measure")
    images = []
    if figures and len(cols["task"]):
        from .figures import draw

        images = draw(out, cols)
    status = progress or f"{tasks} of {len(spec.points()) * spec.groups} tasks in the directory"
    intro = [f"# Campaign {spec.name}", "", f"{status}; {len(cols['task'])} rows "
             f"(levels {', '.join(_level(r) for r in spec.levels)}; methods {', '.join(spec.methods)})."]
    if dup:
        intro.append(f"\n**{dup} rows repeat a (task, method, level)**: the directory holds two campaigns' rows.")
    md = intro + ["", "## Coverage per method and noise", "", _md(COVERAGE_HEADER, cov),
                  "", "## Box size and time against robots", "", _md(SIZE_HEADER, size)]
    md += [f"\n![{alt}]({name})" for name, alt in images]
    failed_tasks = len({t for t, _ in errors})  # a task may fail with one error per method
    listed = "" if len(errors) <= ERRORS_LISTED else f"; the first {ERRORS_LISTED} of {len(errors)} errors"
    if errors:
        md += ["", f"## Failed tasks ({failed_tasks}{listed})", ""] + [f"- `{t}`: {e}" for t, e in errors[:ERRORS_LISTED]]
    (out / "summary.md").write_text("\n".join(md) + "\n")
    refresh = "<meta http-equiv='refresh' content='15'>" if progress else ""
    page = [f"<!doctype html><html><head><meta charset='utf-8'>{refresh}<title>{html.escape(spec.name)}</title>",
            "<style>body{font-family:sans-serif;margin:2em}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:2px 8px;text-align:right}</style></head><body>",
            f"<h1>Campaign {html.escape(spec.name)}</h1><p>{html.escape(' '.join(intro[2:]))}</p>",
            "<h2>Coverage per method and noise</h2>", _html(COVERAGE_HEADER, cov),
            "<h2>Box size and time against robots</h2>", _html(SIZE_HEADER, size)]
    page += [f"<p><img src='{name}' alt='{html.escape(alt)}'></p>" for name, alt in images]
    if errors:
        page += [f"<h2>Failed tasks ({failed_tasks}{listed})</h2><ul>"]
        page += [f"<li><code>{html.escape(t)}</code>: {html.escape(str(e))}</li>" for t, e in errors[:ERRORS_LISTED]] + ["</ul>"]
    (out / "index.html").write_text("\n".join(page + ["</body></html>"]) + "\n")
