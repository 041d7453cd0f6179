"""The ``fuzzloc`` command: parses arguments, calls the library, prints, sets the exit status.

Exit status: 0 success, 1 the result is empty at some level (inconsistent measurements),
2 bad input (a clear one-line message naming the file, the entry and the reason).
"""

from __future__ import annotations

import json
import sys

import click

from .scenario import ScenarioError, load_scenario, save_scenario

EXIT_OK, EXIT_EMPTY, EXIT_BAD_INPUT = 0, 1, 2


def _fail(msg: str):
    click.echo(f"fuzzloc: error: {msg}", err=True)
    sys.exit(EXIT_BAD_INPUT)


def _levels(text: str):
    try:
        levels = [float(t) for t in text.split(",") if t.strip()]
    except ValueError:
        _fail(f"--levels: expected comma-separated numbers in [0, 1], got {text!r}")
    if not levels:
        _fail("--levels: no level given")
    bad = [r for r in levels if not (0.0 <= r <= 1.0)]
    if bad:
        _fail(f"--levels: {bad[0]} is outside [0, 1]")
    if len(set(levels)) != len(levels):
        _fail("--levels: a level is repeated")
    return levels


def _names(text: str, known, option: str):
    names = [t.strip() for t in text.split(",") if t.strip()]
    for n in names:
        if n not in known:
            _fail(f"{option}: unknown name {n!r} (known: {', '.join(known)})")
    if not names:
        _fail(f"{option}: nothing given")
    return tuple(names)


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="fuzzloc")
def main():
    """Guaranteed localization of robot groups by fuzzy matrix contractors."""


@main.command("contract")
@click.argument("scenario", type=click.Path(dir_okay=False))
@click.option("--constraints", default="az,dist,azdist", show_default=True, help="comma-separated constraint names")
@click.option("--levels", default="0.2,0.4,0.6,0.8,1", show_default=True, help="comma-separated r-levels")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), help="write the fuzzloc-result/1 JSON here")
@click.option("--max-sweeps", default=1000, show_default=True, type=click.IntRange(min=1))
@click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")
def contract_cmd(scenario, constraints, levels, out_path, max_sweeps, quiet):
    """Contract the measurement matrices of SCENARIO to the fixed point of the constraints."""
    from .solve import CONSTRAINTS, contract

    names = _names(constraints, list(CONSTRAINTS), "--constraints")
    lv = _levels(levels)
    try:
        sc = load_scenario(scenario)
        res = contract(sc, constraints=names, levels=lv, max_sweeps=max_sweeps)
    except ScenarioError as exc:
        _fail(str(exc))
    d = res.to_dict()
    if out_path:
        try:
            with open(out_path, "w", encoding="utf-8") as fh:
                json.dump(d, fh)
                fh.write("\n")
        except OSError as exc:
            _fail(f"{out_path}: cannot write ({exc.strerror})")
    if not quiet:
        click.echo(f"{sc.name or scenario}: {', '.join(names)} on {sc.n} robots, {len(lv)} levels")
        click.echo(f"  sweeps {res.sweeps} ({'converged' if res.converged else 'sweep limit'}), {res.seconds:.3f} s")
        for r, s in zip(res.levels, res.status):
            click.echo(f"  r = {r:g}: {s}")
        if res.any_empty:
            c = res.consistency
            click.echo(f"  measurements consistent up to r = {c:g}" if c is not None else "  inconsistent at every level")
        if out_path:
            click.echo(f"  wrote {out_path}")
    sys.exit(EXIT_EMPTY if res.any_empty else EXIT_OK)


@main.command("simulate")
@click.option("--robots", "-n", required=True, type=click.IntRange(min=2), help="number of robots")
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--measure", default="azimuth,distance,bearing", show_default=True, help="matrices to measure")
@click.option("--family", default="gfn", show_default=True, type=click.Choice(["gfn", "tfn"]))
@click.option("--angle-spread", default=0.05, show_default=True, type=click.FloatRange(min=0), help="radians")
@click.option("--distance-spread", default=0.05, show_default=True, type=click.FloatRange(min=0), help="relative")
@click.option("--truth-level", default=0.5, show_default=True, type=click.FloatRange(0, 1), help="cuts up to this level hold the truth")
@click.option("--sensing-range", type=click.FloatRange(min=0), help="pairs farther apart are not measured")
@click.option("--drop", default=0.0, show_default=True, type=click.FloatRange(0, 1), help="probability to drop a measurement")
@click.option("--size", default=100.0, show_default=True, type=click.FloatRange(min=0, min_open=True), help="side of the square")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False))
@click.option("--quiet", "-q", is_flag=True)
def simulate_cmd(robots, seed, measure, family, angle_spread, distance_spread, truth_level, sensing_range, drop, size, out_path, quiet):
    """Write a random group with ground truth and fuzzy measurements to a scenario file."""
    from .simulate import simulate

    names = _names(measure, ["azimuth", "distance", "bearing"], "--measure")
    try:
        sc = simulate(
            robots,
            seed=seed,
            measure=names,
            family=family,
            angle_spread=angle_spread,
            distance_spread=distance_spread,
            truth_level=truth_level,
            sensing_range=sensing_range,
            drop=drop,
            size=size,
        )
    except ValueError as exc:
        _fail(str(exc))
    try:
        save_scenario(sc, out_path)
    except OSError as exc:
        _fail(f"{out_path}: cannot write ({exc.strerror})")
    if not quiet:
        click.echo(f"wrote {out_path}: {robots} robots, {', '.join(names)}")


@main.command("demo")
@click.option("--out", default="out", show_default=True, type=click.Path(file_okay=False))
def demo_cmd(out):
    """Reproduce the paper's examples into OUT (tables, figures, index.html)."""
    from .demo import main as demo_main

    sys.exit(demo_main(["--out", out]))


if __name__ == "__main__":
    main()
