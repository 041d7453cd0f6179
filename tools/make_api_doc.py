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
    "fuzzloc.track_result", "fuzzloc.limits", "fuzzloc.solve", "fuzzloc.motion", "fuzzloc.track", "fuzzloc.scenario", "fuzzloc.scenario_read", "fuzzloc.scenario_write",
    "fuzzloc.result_file", "fuzzloc.io.motion", "fuzzloc.io.motion_read", "fuzzloc.io.mrclam", "fuzzloc.simulate", "fuzzloc.simulate_motion", "fuzzloc.plot", "fuzzloc.plot_track", "fuzzloc.cli",
    "fuzzloc.campaign",
]


def _first_paragraph(doc):
    doc = inspect.cleandoc(doc or "")
    return doc.split("\n\n")[0].replace("\n", " ") if doc else ""


def _members(cls) -> list:
    """The public methods and properties a class defines itself (not its bases'), one line each."""
    out = []
    for name, member in vars(cls).items():
        if name.startswith("_"):
            continue
        func = member.__func__ if isinstance(member, (classmethod, staticmethod)) else member
        doc = getattr(func, "__doc__", None)
        if not doc and any(name in vars(base) for base in cls.__mro__[1:]):
            continue  # an override, documented where it is first defined
        if isinstance(member, property):
            out.append(f"  - `.{name}` (property)" + (f": {_first_paragraph(doc)}" if doc else ""))
        elif inspect.isfunction(func):
            try:
                sig = str(inspect.signature(func)).replace("(self, ", "(").replace("(self)", "()").replace("(cls, ", "(")
            except (TypeError, ValueError):
                sig = "(...)"
            out.append(f"  - `.{name}{sig}`" + (f": {_first_paragraph(doc)}" if doc else ""))
    return out


def render() -> str:
    """The text of docs/api.md, from the docstrings of the modules imported now."""
    lines = ["# API reference", "", "Generated from the docstrings by `tools/make_api_doc.py`; `help(name)` shows the full text.", ""]
    for modname in MODULES:
        mod = importlib.import_module(modname)
        lines += [f"## `{modname}`", "", _first_paragraph(mod.__doc__), ""]
        package, _, short = modname.rpartition(".")
        if package == "fuzzloc" and inspect.isfunction(getattr(importlib.import_module("fuzzloc"), short, None)):
            lines += [f"`fuzzloc.{short}` is this module's function of that name (the package's attribute hides the "
                      f"module): take the other names with `from fuzzloc.{short} import ...`.", ""]
        names = getattr(mod, "__all__", [])
        if not names and modname == "fuzzloc.cli":
            lines += ["The commands and their options: `fuzzloc --help`, `fuzzloc COMMAND --help`.", ""]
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
                if inspect.isclass(obj):
                    lines += _members(obj)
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
