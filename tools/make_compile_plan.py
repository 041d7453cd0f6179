"""Write src/fuzzloc/engine/compile_plan.json: the plan of a cold compile shared among processes.

Run: .venv/bin/python tools/make_compile_plan.py   (after any change to a compiled module;
tests/test_compile_plan.py says when the plan is stale). It compiles once for each step of
``fuzzloc warm`` (``cli_setup.warm_steps``), each in a process of its own into an empty
temporary numba cache (the project's own is not touched), so that each stage lists all its
call compiles: the
engine of still groups (stage ``engine``), one tiny ``localize`` (``solve``), one tiny
``track`` (``track``). About two minutes.

For each compiled function of fuzzloc it records its signatures, the fuzzloc functions whose
machine code numba linked into it (its callees: they must be compiled first), and its own
compile time (its callees' excluded; numba's own helpers it compiled counted in).
"""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "src" / "fuzzloc" / "engine" / "compile_plan.json"

CHILD = r"""
import json, sys, time
from numba.core import event
stack, own = [], {}
class Listen(event.Listener):
    def on_start(self, e):
        stack.append([e.data["dispatcher"], time.perf_counter(), 0.0])
    def on_end(self, e):
        d, t0, inner = stack.pop()
        spent = time.perf_counter() - t0
        # numba's own helpers count for the nearest fuzzloc function compiling them
        mine = d if d.py_func.__module__.startswith("fuzzloc") else next(
            (s[0] for s in reversed(stack) if s[0].py_func.__module__.startswith("fuzzloc")), None)
        if mine is not None:
            own[id(mine)] = own.get(id(mine), 0.0) + spent - inner
        if stack:
            stack[-1][2] += spent
event.register("numba:compile", Listen())
from fuzzloc.engine import compile_plan
from fuzzloc import cli_setup
registry = compile_plan.dispatchers()
stage = sys.argv[1]
dict(cli_setup.warm_steps())[stage]()
owner = {}
for name, d in registry.items():
    for cres in d.overloads.values():
        owner[id(cres.library)] = name
functions = {}
for name, d in registry.items():
    if not d.overloads:
        continue
    callees = set()
    for cres in d.overloads.values():
        callees |= {owner[id(lib)] for lib in cres.library._linking_libraries if id(lib) in owner}
    sigs = [[compile_plan.encode_type(t) for t in sig] for sig in d.signatures]
    for sig, texts in zip(d.signatures, sigs):
        assert tuple(compile_plan.decode_type(t) for t in texts) == tuple(sig), (name, sig)
    functions[name] = {"stages": [stage], "cost": round(own.get(id(d), 0.0), 3),
                       "callees": sorted(callees - {name}), "signatures": sigs}
import numba
json.dump({"stamp": compile_plan.current_stamp(), "numba": numba.__version__, "functions": functions}, sys.stdout)
"""


def _dumps(plan) -> str:
    """The plan as JSON, one function a line (diffs show which changed)."""
    lines = [f"{json.dumps(name)}: {json.dumps(spec, sort_keys=True)}" for name, spec in sorted(plan["functions"].items())]
    return (f'{{"stamp": {json.dumps(plan["stamp"])}, "numba": {json.dumps(plan["numba"])}, "functions": {{\n'
            + ",\n".join(lines) + "\n}}\n")


def _merge(runs) -> dict:
    """One plan of the stages' runs: a function's stages are those whose run compiled it, its
    signatures and callees the union, its cost the first run's."""
    plan = dict(runs[0], functions={})
    for run in runs:
        for name, spec in run["functions"].items():
            have = plan["functions"].setdefault(name, spec)
            if have is not spec:
                have["stages"] = have["stages"] + spec["stages"]
                have["callees"] = sorted(set(have["callees"]) | set(spec["callees"]))
                have["signatures"] += [s for s in spec["signatures"] if s not in have["signatures"]]
    return plan


def main() -> None:
    from fuzzloc.cli_setup import warm_steps

    runs = []
    for stage, _ in warm_steps():  # each in a process of its own, from an empty cache: what that call needs
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, FUZZLOC_COMPILE_WORKERS="1")
            out = subprocess.run([sys.executable, "-c", CHILD, stage], env=env, cwd=ROOT, check=True,
                                 stdout=subprocess.PIPE, text=True).stdout
        runs.append(json.loads(out))
    plan = _merge(runs)
    OUT.write_text(_dumps(plan))
    costs = [f["cost"] for f in plan["functions"].values()]
    print(f"wrote {OUT.relative_to(ROOT)}: {len(costs)} functions, {sum(costs):.1f} s of compile recorded")


if __name__ == "__main__":
    main()
