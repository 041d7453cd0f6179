"""Code structure: the README's layer table is true of the imports, and functions stay short.

The layers are read from the README's table (``## Architecture``), the imports from the
source of every module of ``src/fuzzloc`` (every ``import`` statement, inside functions too:
a lazy import is a dependency all the same).
"""

from __future__ import annotations

import ast
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SRC = ROOT / "src"
PACKAGE = SRC / "fuzzloc"
#: about 60 lines at most per function: its ``def`` line to its last line, without its docstring
#: (the numpydoc parameter lists of a public function are as long as its options)
MAX_FUNCTION_LINES = 62


def module_name(path: pathlib.Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def imports_of(path: pathlib.Path, name: str | None = None) -> set[str]:
    """The fuzzloc modules that ``path`` (module ``name``) imports; ``from . import x`` names module ``x``."""
    name = module_name(path) if name is None else name
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == "fuzzloc"}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "fuzzloc":
                continue
            subs = {f"{target}.{a.name}" for a in node.names} & set(MODULES)
            # `from pkg import submodule` depends on the submodule; any other name, on the module itself
            found |= subs | ({target} if len(subs) < len(node.names) else set())
    return {m for m in found if m in MODULES} - {name}


def readme_layers() -> dict[str, int]:
    """Module (or package, as ``fuzzloc.engine``) -> its row in the README's layer table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    table = text[text.index("## Architecture"):].split("\n\n")
    rows = next(block for block in table if block.startswith("| layer |")).splitlines()[2:]
    layers = {}
    for rank, row in enumerate(rows):
        cells = [c.strip() for c in row.strip("|").split("|")]
        for token in re.findall(r"`([\w/]+?(?:\.py|/))`", cells[1]):
            stem = token.rstrip("/").removesuffix(".py")
            layers["fuzzloc" if stem == "__init__" else f"fuzzloc.{stem.replace('/', '.')}"] = rank
    return layers


def layer_of(module: str, layers: dict[str, int]) -> int | None:
    """The row of ``module``: its own, or that of the subpackage it is in (``fuzzloc.engine``)."""
    if module == "fuzzloc":
        return layers.get(module)
    parts = module.split(".")
    for k in range(len(parts), 1, -1):
        if ".".join(parts[:k]) in layers:
            return layers[".".join(parts[:k])]
    return None


def test_the_table_names_every_module():
    layers = readme_layers()
    assert len(layers) > 10
    missing = sorted(m for m in MODULES if layer_of(m, layers) is None)
    assert not missing, f"modules missing from the README's layer table: {missing}"
    stale = sorted(m for m in layers if m not in MODULES)
    assert not stale, f"the README's layer table names modules that do not exist: {stale}"


def test_imports_point_down_the_layers():
    layers = readme_layers()
    upward = []
    for name, path in MODULES.items():
        own = layer_of(name, layers)
        for target in sorted(imports_of(path)):
            there = layer_of(target, layers)
            if own is not None and there is not None and there > own:
                upward.append(f"{name} (row {own}) imports {target} (row {there})")
    assert not upward, "imports of a row below (README's layer table):\n" + "\n".join(upward)


def test_no_import_cycle():
    graph = {name: imports_of(path) for name, path in MODULES.items()}
    state, cycles = {}, []

    def visit(m, stack):
        state[m] = "open"
        for t in sorted(graph[m]):
            if state.get(t) == "open":
                cycles.append(" -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t, stack + [t])
        state[m] = "done"

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def test_the_import_reader_sees_relative_and_lazy_imports(tmp_path):
    # The checks above are only as good as this reader: it must see every form of import.
    assert {"fuzzloc.intervals", "fuzzloc.reverse"} <= imports_of(PACKAGE / "angles.py")
    assert "fuzzloc.pairs" in imports_of(PACKAGE / "constraints" / "matrix.py")
    assert "fuzzloc.engine.kernels" in imports_of(PACKAGE / "engine" / "problem.py")
    probe = tmp_path / "probe.py"
    probe.write_text("import numpy\n\ndef f():\n    from .solve import contract\n    import fuzzloc.result\n")
    assert imports_of(probe, "fuzzloc.probe") == {"fuzzloc.solve", "fuzzloc.result"}


def long_functions(limit: int = MAX_FUNCTION_LINES):
    out = []
    for name, path in MODULES.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                lines = node.end_lineno - node.lineno + 1
                first = node.body[0]
                if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                    lines -= first.end_lineno - first.lineno + 1
                if lines > limit:
                    out.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines} lines)")
    return out


def test_no_function_is_longer_than_about_60_lines():
    too_long = long_functions()
    assert not too_long, "functions longer than about 60 lines:\n" + "\n".join(too_long)


@pytest.mark.parametrize("limit", [5])
def test_the_length_check_finds_long_functions(limit):
    assert any("solve.py" in f and "contract" in f for f in long_functions(limit))


def test_one_rtol_default():
    import inspect

    from fuzzloc.contractors import DEFAULT_RTOL, fixpoint
    from fuzzloc.engine import contract_box
    from fuzzloc.solve import contract

    defaults = {f.__name__: inspect.signature(f).parameters["rtol"].default for f in (fixpoint, contract, contract_box)}
    assert set(defaults.values()) == {DEFAULT_RTOL}, defaults


def test_truth_checks_have_their_own_module_and_stay_importable_from_simulate():
    import importlib

    simulate_module = importlib.import_module("fuzzloc.simulate")
    truth = importlib.import_module("fuzzloc.truth")
    for name in ("exact_measurements", "exact_at", "truth_inside", "truth_contained", "ANGLE_TOLERANCE"):
        assert getattr(simulate_module, name) is getattr(truth, name)
    assert truth.truth_contained.__module__ == "fuzzloc.truth"
