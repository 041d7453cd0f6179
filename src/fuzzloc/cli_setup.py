"""``fuzzloc warm`` and ``fuzzloc examples``: the set-up of a new install (added to the command by :mod:`fuzzloc.cli`)."""

from __future__ import annotations

import os
import time
from pathlib import Path

import click

from .cli_common import fail


def warm_steps() -> tuple:
    """The steps of ``fuzzloc warm``, each ``(stage, call)``: the stage of the compile plan
    (``engine/compile_plan.py``) that its call compiles. The engine of still groups with every
    relation; the passes around a fixed point (one tiny ``localize``: initial cuts, nesting,
    dense results); the tracking kernels (one tiny ``track`` of triangular numbers, with an outlier:
    its variants too); the cuts of Gaussian numbers' tables (a tiny ``track`` of them: a first
    ``track`` of other numbers does not compile these)."""
    from .engine.warm import warm
    from .simulate import simulate
    from .simulate_motion import simulate_motion
    from .solve import localize
    from .track import track

    return (("engine", lambda: warm(verbose=False)),
            ("solve", lambda: localize(simulate(4, seed=1), levels=[0.2, 0.5])),
            ("track", lambda: track(simulate_motion(3, 4, 0.5, landmarks=2, seed=1), levels=[0.1, 0.5], window=2,
                                    outliers=1)),
            ("gauss", lambda: track(simulate_motion(2, 2, 0.5, landmarks=1, seed=1, family="gfn"), levels=[0.5])))


def warm_calls() -> None:
    """Compile (or load from numba's cache) everything the library runs (:func:`warm_steps`), a
    cold compile shared among the cores first."""
    from .engine.parallel_warm import compile_ahead

    steps = warm_steps()
    compile_ahead(tuple(stage for stage, _ in steps))
    for _, call in steps:
        call()


@click.command("warm")
def warm_cmd():
    """Compile the engine and the tracking kernels into numba's cache ahead of the first run
    (once after an install: up to a minute, shared among the cores; later processes load them in
    about a second)."""
    t0 = time.perf_counter()
    warm_calls()
    click.echo(f"fuzzloc ready in {time.perf_counter() - t0:.1f} s (compiled, or loaded from numba's cache)")


@click.command("examples")
@click.argument("folder", type=click.Path(file_okay=False))
@click.option("--force", is_flag=True, help="overwrite files of FOLDER that differ from the shipped ones")
def examples_cmd(folder, force):
    """Copy the paper's example scenarios and the example campaign spec (shipped with the package)
    into FOLDER, to run ``fuzzloc localize FOLDER/paper-example-4.json`` and the like from anywhere.
    A file of FOLDER that differs from the shipped one (an edited copy) stops the command before
    anything is written (exit 2, naming it); --force overwrites it."""
    from importlib import resources

    data = resources.files("fuzzloc") / "data"
    shipped = {p.name: p.read_bytes() for p in data.iterdir() if p.name.endswith((".json", ".toml"))}
    try:
        targets = {name: os.path.join(folder, name) for name in sorted(shipped)}
        edited = [t for name, t in targets.items() if os.path.isfile(t) and Path(t).read_bytes() != shipped[name]]
        if edited and not force:  # before anything is written
            fail(f"{edited[0]}: differs from the shipped copy (an edited file?); pass --force to overwrite it")
        os.makedirs(folder, exist_ok=True)
        for name, target in targets.items():
            with open(target, "wb") as fh:
                fh.write(shipped[name])
            click.echo(f"wrote {target}")
    except OSError as exc:
        fail(f"{exc.filename or folder}: cannot write ({exc.strerror})")
