"""Write docs/api.md from the docstrings of the public modules (the API reference).

Run: .venv/bin/python tools/make_api_doc.py
"""

from __future__ import annotations

import importlib
import inspect
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODULES = [  # in the order of the README's layer table
    "fuzzloc", "fuzzloc.names", "fuzzloc.intervals", "fuzzloc.reverse", "fuzzloc.angles", "fuzzloc.fuzzy",
    "fuzzloc.contractors", "fuzzloc.pairs", "fuzzloc.constraints", "fuzzloc.engine", "fuzzloc.errors", "fuzzloc.entries",
    "fuzzloc.measurements", "fuzzloc.truth", "fuzzloc.outliers", "fuzzloc.poses", "fuzzloc.regions", "fuzzloc.result",
    "fuzzloc.limits", "fuzzloc.solve", "fuzzloc.scenario", "fuzzloc.result_file", "fuzzloc.simulate", "fuzzloc.plot",
    "fuzzloc.cli",
    "fuzzloc.campaign",
]


def _first_paragraph(doc):
    doc = inspect.cleandoc(doc or "")
    return doc.split("\n\n")[0].replace("\n", " ") if doc else ""


def render() -> str:
    """The text of docs/api.md, from the docstrings of the modules imported now."""
    lines = ["# API reference", "", "Generated from the docstrings by `tools/make_api_doc.py`; `help(name)` shows the full text.", ""]
    for modname in MODULES:
        mod = importlib.import_module(modname)
        lines += [f"## `{modname}`", "", _first_paragraph(mod.__doc__), ""]
        names = getattr(mod, "__all__", [])
        if modname == "fuzzloc":
            lines += ["Public names: " + ", ".join(f"`{n}`" for n in names), ""]
            continue
        for name in names:
            obj = getattr(mod, name, None)
            if obj is None or inspect.ismodule(obj):
                continue
            if inspect.isclass(obj) or inspect.isfunction(obj):
                try:
                    sig = str(inspect.signature(obj))
                except (TypeError, ValueError):
                    sig = "(...)"
                lines.append(f"- **`{name}{sig}`**: {_first_paragraph(obj.__doc__)}")
            else:
                lines.append(f"- `{name}`: {type(obj).__name__}")
        lines.append("")
    return "\n".join(lines) + "\n"


def main():
    text = render()
    (ROOT / "docs" / "api.md").write_text(text)
    print(f"wrote docs/api.md ({text.count(chr(10))} lines)")


if __name__ == "__main__":
    main()
