"""Write src/fuzzloc/engine/compile_plan.json: the plan of a cold compile shared among processes.

Run: .venv/bin/python tools/make_compile_plan.py   (after any change to a compiled module;
tests/test_compile_plan.py says when the plan is stale). About a minute: it compiles the whole
package once, in one process, into an empty temporary numba cache (the project's own cache is
not touched), as ``fuzzloc warm`` does (``cli_setup.warm_steps``): the engine of still groups
(stage ``engine``), one tiny ``localize`` (stage ``solve``), one tiny ``track`` (stage ``track``).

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
stage_of = {}
for stage, call in cli_setup.warm_steps():
    call()
    stage_of.update({name: stage for name, d in registry.items() if d.overloads and name not in stage_of})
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
    functions[name] = {"stage": stage_of[name], "cost": round(own.get(id(d), 0.0), 3),
                       "callees": sorted(callees - {name}), "signatures": sigs}
from fuzzloc import jit_cache
import numba
stamp = jit_cache.package_stamp(jit_cache.compiled_sources()).hex()
json.dump({"stamp": stamp, "numba": numba.__version__, "functions": functions}, sys.stdout)
"""


def _dumps(plan) -> str:
    """The plan as JSON, one function a line (diffs show which changed)."""
    lines = [f"{json.dumps(name)}: {json.dumps(spec, sort_keys=True)}" for name, spec in sorted(plan["functions"].items())]
    return (f'{{"stamp": {json.dumps(plan["stamp"])}, "numba": {json.dumps(plan["numba"])}, "functions": {{\n'
            + ",\n".join(lines) + "\n}}\n")


def main() -> None:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache, FUZZLOC_COMPILE_WORKERS="1")
        out = subprocess.run([sys.executable, "-c", CHILD], env=env, cwd=ROOT, check=True,
                             stdout=subprocess.PIPE, text=True).stdout
    plan = json.loads(out)
    OUT.write_text(_dumps(plan))
    costs = [f["cost"] for f in plan["functions"].values()]
    print(f"wrote {OUT.relative_to(ROOT)}: {len(costs)} functions, {sum(costs):.1f} s of compile recorded")


if __name__ == "__main__":
    main()
