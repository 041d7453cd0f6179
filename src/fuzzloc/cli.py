"""The ``fuzzloc`` command: parses arguments, calls the library, prints, sets the exit status.

Exit status: 0 success, 1 the result is empty at some level (inconsistent measurements),
2 bad input (a clear one-line message naming the file, the entry and the reason).
"""

from __future__ import annotations

import math
import os
import re
import signal
import sys
import time
from contextlib import contextmanager

import click
import numpy as np

from .arguments import COUNT_MAX, names_in
from .errors import one_line
from .names import STATUS_OK
from .scenario import ScenarioError
from .scenario_read import load_scenario
from .scenario_write import save_scenario

from .cli_common import EXIT_BAD_INPUT, EXIT_EMPTY, EXIT_OK, fail as _fail, parse_levels as _levels  # noqa: F401
from .cli_common import FiniteFloat, compile_notice, figure_path, one_line_warnings, only_with, progress_shown, check_options
from .cli_common import not_the_input as _not_the_input, number_text, write_json as _write_json

def _names(text: str, known, option: str):
    names = names_in(text)
    if names and len(names) != len(text.split(",")):  # "az," or "az,,dist": as --levels refuses "0.5,"
        _fail(f"{option}: an empty name in {text!r}")
    for k, n in enumerate(names):
        if n not in known:
            _fail(f"{option}: unknown name {n!r} (known: {', '.join(known)})")
        if n in names[:k]:
            _fail(f"{option}: {n!r} is given twice")
    if not names:
        _fail(f"{option}: nothing given")
    return names


def _import_group():
    from .cli_import import import_group  # the subcommands do not import this module: no cycle

    return import_group


def _track_cmd():
    from .cli_track import track_cmd

    return track_cmd


def _warm_cmd():
    from .cli_setup import warm_cmd

    return warm_cmd


def _examples_cmd():
    from .cli_setup import examples_cmd

    return examples_cmd


@contextmanager
def _one_line_usage():
    """click's usage errors (an option's bad value, an unknown option or command) as the one line
    of every bad input, instead of the usage, a hint and the error on four lines."""
    try:
        yield
    except getattr(click.exceptions, "NoArgsIsHelpError", ()):  # no command given: the help, as usual
        raise
    except click.UsageError as exc:
        hint = f" (see '{exc.ctx.command_path} --help')" if exc.ctx is not None else ""
        _fail(f"{exc.format_message()}{hint}")


class _Commands(click.Group):
    """The commands; ``fuzzloc import`` and ``fuzzloc track`` loaded when named (or listed by
    --help): their modules (the MRCLAM error model, motion files) are not imported for the others."""

    LATE = {"import": _import_group, "track": _track_cmd, "warm": _warm_cmd, "examples": _examples_cmd}

    def list_commands(self, ctx):
        return sorted(set(super().list_commands(ctx)) | set(self.LATE))

    def get_command(self, ctx, name):
        if name in self.LATE and name not in self.commands:
            self.add_command(self.LATE[name](), name)
        return super().get_command(ctx, name)

    #: commands that leave by ``os._exit`` once their output is flushed, when run as the
    #: console command (``main()``, its arguments from ``sys.argv``; not ``main([...])`` from
    #: Python, nor CliRunner, which calls ``main.main``): the interpreter's shutdown
    #: after the compiled engine is loaded (numba's and LLVM's objects freed one by one) took
    #: 0.35-0.5 s of a 1.6-2 s ``localize``, and they leave nothing (files are closed, no
    #: worker to stop) for it to do
    QUICK_EXIT = frozenset({"localize", "contract"})

    def parse_args(self, ctx, args):
        with _one_line_usage():
            return super().parse_args(ctx, args)

    def invoke(self, ctx):
        with _one_line_usage():  # the subcommands' own arguments are parsed in here
            return super().invoke(ctx)

    def resolve_command(self, ctx, args):
        name, cmd, rest = super().resolve_command(ctx, args)
        if cmd is not None:
            check_options(ctx, cmd, rest)
        self._invoked = name
        return name, cmd, rest

    def __call__(self, *args, **kwargs):
        console = not args and kwargs.get("args") is None
        try:
            return self.main(*args, **kwargs)
        except SystemExit as exc:
            if console and getattr(self, "_invoked", None) in self.QUICK_EXIT and isinstance(exc.code, (int, type(None))):
                try:
                    for stream in (sys.stdout, sys.stderr):
                        if stream is not None:  # None: started with that descriptor closed
                            stream.flush()
                except (OSError, ValueError):  # a closed pipe: the interpreter reports it as usual
                    raise exc from None
                os._exit(exc.code or 0)
            raise


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="fuzzloc")
def main():
    """Guaranteed localization of robot groups by fuzzy matrix contractors."""
    from . import _kernels

    one_line_warnings()
    if _kernels.REQUEST_ERROR:
        _fail(_kernels.REQUEST_ERROR)


class _Progress:
    """A one-line progress report on stderr, shown once a run has lasted half a second."""

    def __init__(self, quiet: bool):
        self.hidden = not progress_shown(quiet)
        self.t0 = time.perf_counter()
        self.shown = False

    def __call__(self, sweep, box):
        if self.hidden or time.perf_counter() - self.t0 < 0.5:
            return
        total = 0.0
        for v in box.values():
            w = v.hi - v.lo
            total += float(np.sum(w[np.isfinite(w)]))
        click.echo(f"\r  sweep {sweep}: total width {total:.6g}   ", err=True, nl=False)
        self.shown = True

    def close(self):
        if self.shown:
            click.echo("", err=True)


#: outlier variants from which a run says, before it starts, how many it contracts
_MANY_VARIANTS = 1000


def _say_variants(sc, names, kw, quiet):
    """A long run of outlier variants said ahead (its progress line comes once every variant has
    made a few passes): their number, from the same count that refuses too many."""
    if not kw.get("outliers") or quiet:
        return
    from .outliers import MAX_VARIANTS
    from .solve import outlier_variants

    count = outlier_variants(sc, names, kw["outliers"], kw.get("max_variants", MAX_VARIANTS), kw.get("pose_matrices"))
    if count >= _MANY_VARIANTS:
        click.echo(f"  tolerating {kw['outliers']} wrong measurement(s): {count:,} variants, each contracted at every "
                   "level (this may take long)", err=True)


def _count(k: int, noun: str) -> str:
    return f"{k} {noun}{'' if k == 1 else 's'}"


def _report(sc, scenario, names, lv, res, out_path, reference_given=True):
    chosen = "" if names else " (chosen from the scenario's matrices)"
    click.echo(f"{one_line(sc.name or scenario)}: {', '.join(res.constraints)}{chosen} on {_count(sc.n, 'robot')}, "
               f"{_count(len(lv), 'level')}")
    click.echo(f"  sweeps {res.sweeps} ({'converged' if res.converged else 'sweep limit'}), {res.seconds:.3f} s")
    kept = res.truth_kept() if res.poses else None
    if res.reference is not None:
        click.echo(f"  frame: {res.frame}, reference robot {res.reference} (R{res.reference + 1} in figures)"
                   f"{'' if reference_given else ', the best connected'}")
        if kept is None and sc.truth is not None:
            click.echo(f"  truth not checked: the frame turns with robot {res.reference}'s (R{res.reference + 1}'s) heading, "
                       "which the truth does not give")
    for l, (r, st) in enumerate(zip(res.levels, res.status)):
        line = f"  r = {r:g}: {st}"
        if st == STATUS_OK and res.poses:
            X, Y = res.poses["x"].cuts, res.poses["y"].cuts
            bounded = np.isfinite(X.lo[l]) & np.isfinite(X.hi[l]) & np.isfinite(Y.lo[l]) & np.isfinite(Y.hi[l])
            with np.errstate(over="ignore"):  # bounds near the largest double: their width is no double
                w = (X.hi[l] - X.lo[l]) + (Y.hi[l] - Y.lo[l])
                others = np.arange(len(w)) != (res.reference if res.reference is not None else -1)  # the reference's box is a point
                fin = bounded & others
                if fin.any():
                    line += f", mean position box half-perimeter {np.mean(w[fin]):.4g} over {_count(int(fin.sum()), 'other robot')}"
            if (~bounded).any():
                line += f", {int((~bounded).sum())} robot(s) unbounded"
                if not fin.any() and "distance" not in res.matrices:
                    line += " (no distance measured: angles alone fix no scale)"
        if kept is not None:
            lost = res.robots_outside(l) if not kept[l] and st == STATUS_OK else ()
            if kept[l]:
                line += ", truth inside"
            elif st == STATUS_OK:  # an empty level says so already
                line += f", TRUTH LOST (robots {', '.join(map(str, lost))})" if len(lost) else ", TRUTH LOST (a heading)"
        click.echo(line)
    if res.any_empty:
        c = res.consistency
        click.echo(f"  measurements consistent up to r = {c:g}" if c is not None else "  inconsistent at every level")
    if out_path:
        click.echo(f"  wrote {out_path}")


def _solve(solver, scenario, names, levels, quiet, reference=None, **kw):
    """Load the scenario and run ``solver`` with a progress line; bad input exits 2."""
    from .limits import ResourceLimitError
    from .outliers import OutlierBudgetError

    progress = _Progress(quiet)
    if kw.get("engine") == "compiled":
        from .engine import propagate
        from .jit_cache import cached

        compile_notice(quiet, "the engine", cached(propagate._run_levels))
    try:
        sc = load_scenario(scenario)
        if reference is not None:
            if not 0 <= reference < sc.n:
                _fail(f"--reference: robot {reference} is not in 0..{sc.n - 1}")
            kw["reference"] = reference
        _say_variants(sc, names, kw, quiet)
        res = solver(sc, constraints=names, levels=levels, progress=progress, **kw)
    except (ResourceLimitError, OutlierBudgetError) as exc:  # the file's group against the options' limits: name both
        _fail(f"{scenario}: {exc}")
    except ScenarioError as exc:  # names its file
        _fail(str(exc))
    except ValueError as exc:  # the group against the options (constraints, levels, ...): name the file too
        _fail(f"{scenario}: {exc}")
    except MemoryError:  # the limits lifted (--max-robots, --max-memory inf) on a group too large
        _fail(f"{scenario}: out of memory (the group is too large for this machine; --max-memory bounds it ahead)")
    finally:
        progress.close()
    return sc, res


def _solver_options(f):
    """The options common to ``contract`` and ``localize``."""
    for opt in reversed([
        click.option("--constraints", help="comma-separated constraint names (default: those of the scenario's matrices: "
                     "az,dist,azdist for azimuths and distances, br,dist,brdist for bearings and distances, ...)"),
        click.option("--levels", default="0.2,0.4,0.6,0.8,1", show_default=True, help="comma-separated r-levels"),
        click.option("--max-sweeps", default=1000, show_default=True, type=click.IntRange(min=1),
                     help="stop the fixed point after this many sweeps (reported as the sweep limit)"),
        click.option("--max-robots", default=5000, show_default=True, type=click.IntRange(min=1), help="refuse larger groups"),
        click.option("--max-memory", type=FiniteFloat(min=1, allow_inf=True), help="refuse runs estimated above this many MB (default: 80% of RAM)"),
        click.option("--outliers", default=0, show_default=True, type=click.IntRange(min=0),
                     help="tolerate up to this many wrong measurements"),
        click.option("--max-variants", default=5000, show_default=True, type=click.IntRange(min=1),
                     help="with --outliers: refuse runs of more variants (ways of discarding that many measurements)"),
        click.option("--engine", type=click.Choice(["compiled", "reference"]), default="compiled", show_default=True,
                     help="fixed-point engine: compiled (numba, propagation) or the numpy reference"),
        click.option("--quiet", "-q", is_flag=True, help="print nothing but errors"),
    ]):
        f = opt(f)
    return f


@main.command("contract")
@click.argument("scenario", type=click.Path(dir_okay=False))
@_solver_options
@click.option("--out", "out_path", type=click.Path(dir_okay=False), help="write the fuzzloc-result/1 JSON here")
def contract_cmd(scenario, constraints, levels, out_path, max_sweeps, max_robots, max_memory, outliers, max_variants, engine,
                 quiet):
    """Contract the measurement matrices of SCENARIO to the fixed point of the constraints."""
    from .solve import CONSTRAINTS, contract

    names = _names(constraints, list(CONSTRAINTS), "--constraints") if constraints is not None else None
    lv = _levels(levels)
    _not_the_input(scenario, ("--out", out_path))
    only_with("--max-variants", "--outliers", not outliers)
    sc, res = _solve(contract, scenario, names, lv, quiet, max_sweeps=max_sweeps, max_robots=max_robots,
                     max_memory_mb=max_memory, outliers=outliers, max_variants=max_variants, engine=engine)
    if out_path:
        _write_json(res.to_dict(), out_path)
    if not quiet:
        _report(sc, scenario, names, lv, res, out_path)
    sys.exit(EXIT_EMPTY if res.any_empty else EXIT_OK)


@main.command("localize")
@click.argument("scenario", type=click.Path(dir_okay=False))
@_solver_options
@click.option("--reference", type=int, help="index of the robot at the origin (0-based, as in files; default: the best-connected robot)")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), help="write the result JSON (with poses) here")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), help="save the localization figure (.png or .svg)")
@click.option("--paving-depth", default=6, show_default=True, type=click.IntRange(0, 14), help="bisections per region in the figure")
def localize_cmd(scenario, constraints, levels, reference, out_path, plot_path, paving_depth, max_sweeps, max_robots, max_memory, outliers,
                 max_variants, engine, quiet):
    """Localize every robot of SCENARIO (poses jointly with the matrices) in a relative frame."""
    from contextlib import nullcontext

    from .figure_process import FigureProcess

    figure_path(plot_path, "--plot")
    _not_the_input(scenario, ("--out", out_path), ("--plot", plot_path))
    only_with("--paving-depth", "--plot", not plot_path)
    only_with("--max-variants", "--outliers", not outliers)
    # The figure's process imports matplotlib while this one loads the engine and solves.
    with FigureProcess() if plot_path else nullcontext() as figure:
        from .solve import CONSTRAINTS, localize

        names = _names(constraints, list(CONSTRAINTS), "--constraints") if constraints is not None else None
        lv = _levels(levels)
        sc, res = _solve(localize, scenario, names, lv, quiet, reference=reference, max_sweeps=max_sweeps,
                         max_robots=max_robots, max_memory_mb=max_memory, outliers=outliers, max_variants=max_variants,
                         engine=engine)
        if out_path:
            _write_json(res.to_dict(), out_path)
        if plot_path:
            _save_plot(res, plot_path, paving_depth, figure)
    if not quiet:
        _report(sc, scenario, names, lv, res, out_path, reference_given=reference is not None)
        if plot_path:
            click.echo(f"  wrote {plot_path}")
    sys.exit(EXIT_EMPTY if res.any_empty else EXIT_OK)


def _save_plot(res, plot_path, paving_depth, figure=None):
    """Save the localization figure: drawn by ``figure`` (a :class:`FigureProcess`) where it
    can, here otherwise."""
    from .figure_process import save_localization_figure

    done, error, boxes = figure.draw(res, plot_path, paving_depth) if figure is not None else (False, None, None)
    if not done:
        error = save_localization_figure(res, plot_path, paving_depth, boxes)
    if error:
        _fail(f"{plot_path}: {error}")


@main.command("plot")
@click.argument("result", type=click.Path(dir_okay=False))
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="figure file (.png or .svg)")
@click.option("--scenario", type=click.Path(dir_okay=False), help="the scenario, to mark the true positions")
@click.option("--entry", help="plot one entry's membership instead, e.g. azimuth:0:2 (0-based, as in files)")
@click.option("--paving-depth", default=0, show_default=True, type=click.IntRange(0, 14),
              help="bisections per region (0: the position boxes alone)")
@click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")
def plot_cmd(result, out_path, scenario, entry, paving_depth, quiet):
    """Draw a result file: the localized group, or one matrix entry's membership (--entry)."""
    from .result_file import load_result
    from .plot import membership_figure, write_figure

    figure_path(out_path, "--out")
    _not_the_input(result, ("--out", out_path))
    if scenario:
        _not_the_input(scenario, ("--out", out_path))
    only_with("--paving-depth", "a figure of the group (not --entry)", entry is not None)

    try:
        res = load_result(result)
    except ScenarioError as exc:
        _fail(str(exc))
    if scenario:
        try:
            sc = load_scenario(scenario)
        except ScenarioError as exc:
            _fail(str(exc))
        if sc.n != res.n:  # its truth would mark other robots than the result's
            _fail(f"--scenario: {scenario} has {sc.n} robots, the result {res.n}")
        res.truth = sc.truth
    if entry is not None:
        try:
            name, i, j = entry.split(":")
            if not (number_text(i) and number_text(j)):
                raise ValueError(entry)
            i, j = int(i), int(j)
            if name not in res.matrices:
                raise KeyError(name)
            n = res.n
            if not (0 <= i < n and 0 <= j < n):
                raise IndexError
        except (ValueError, KeyError, IndexError):
            _fail(f"--entry: expected MATRIX:I:J with a matrix of the result ({', '.join(res.matrices)}) and robots in 0..n-1, got {entry!r}")
        if i == j:
            _fail(f"--entry: {entry} is on the diagonal (a robot does not measure itself)")
        c = res.entry(name, i, j)  # full or pair form
        fig = membership_figure([(f"{name}[{i}][{j}] contracted", res.levels, c.lo, c.hi, {"color": "tab:red"})],
                                xlabel=name)
        error = write_figure(fig, out_path)
        if error:
            _fail(f"{out_path}: {error}")
    else:
        if not res.poses:
            _fail(f"{result}: the result has no poses (make it with 'fuzzloc localize')")
        _save_plot(res, out_path, paving_depth)
    if not quiet:
        click.echo(f"wrote {out_path}")


#: the most records (measured pairs; or poses, odometry samples and measurements) a simulation writes
_SIMULATE_MAX_RECORDS = 50_000_000


def _check_group_size(robots, sensing_range, size):
    """Refuse at once a still group whose file would hold more than :data:`_SIMULATE_MAX_RECORDS` pairs."""
    share = 1.0 if sensing_range is None else min(1.0, math.pi * sensing_range**2 / size**2)
    pairs = robots * (robots - 1) * share
    if pairs > _SIMULATE_MAX_RECORDS:
        given = "--robots" if sensing_range is None else "--robots, --sensing-range, --size"
        hint = "give --sensing-range for a sparse group" if sensing_range is None else "a shorter range or a larger --size"
        _fail(f"{given}: about {pairs:,.0f} measured pairs, more than {_SIMULATE_MAX_RECORDS:,} ({hint})")


def _check_motion_size(robots, steps, dt, landmarks, rate, odometry_rate):
    """Refuse at once a moving group whose file would hold more than :data:`_SIMULATE_MAX_RECORDS`
    records (the simulator's defaults for the options left out: 1 event per robot and second, one
    odometry sample per step)."""
    if dt is None:
        return  # write_moving_group says so
    seconds = steps * dt
    records = (robots * (steps + 1) + (landmarks or 0) + robots * (seconds * odometry_rate if odometry_rate else steps)
               + robots * seconds * (1.0 if rate is None else rate) * (robots - 1 + (landmarks or 0)))
    if records > _SIMULATE_MAX_RECORDS:
        _fail(f"--robots, --steps, --dt, --rate, --odometry-rate, --landmarks: about {records:,.0f} poses, odometry "
              f"samples and measurements, more than {_SIMULATE_MAX_RECORDS:,} (fewer robots, steps or landmarks, or "
              "lower rates)")


#: simulate's parameters named in its messages, as the options that give them
_SIMULATE_OPTIONS = ("angle_spread", "distance_spread", "truth_level", "sensing_range", "measure", "family", "drop",
                     "size", "odometry_rate", "silent", "rate", "landmarks", "dt", "steps")


def _as_options(message: str) -> str:
    """A message of :func:`fuzzloc.simulate` in the command's words: ``angle_spread`` as ``--angle-spread``
    (``distance_floor``, which no option sets, left out)."""
    message = message.replace("distance_spread and distance_floor", "distance_spread")
    return re.sub(r"\b(" + "|".join(_SIMULATE_OPTIONS) + r")\b(?= (must|and|=))",
                  lambda m: "--" + m.group(1).replace("_", "-"), message)


@main.command("simulate")
@click.option("--robots", "-n", required=True, type=click.IntRange(min=2), help="number of robots")
@click.option("--seed", default=0, show_default=True, type=click.IntRange(min=0),
              help="seed of everything random: the same seed, the same group")
@click.option("--measure", help="matrices to measure  [default: azimuth,distance,bearing; with --steps: bearing,distance]")
@click.option("--family", type=click.Choice(["gfn", "tfn"]),
              help="the fuzzy numbers  [default: gfn; with --steps: tfn, whose 0-cut fuzzloc track's default level 0 takes]")
@click.option("--angle-spread", default=0.05, show_default=True, type=click.FloatRange(min=0, min_open=True),
              help="radians; an entry's spreads are clipped so that its lowest cut is at most pi wide")
@click.option("--distance-spread", default=0.05, show_default=True, type=click.FloatRange(min=0), help="relative")
@click.option("--truth-level", default=0.5, show_default=True, type=click.FloatRange(0, 1), help="cuts up to this level hold the truth (> 0 with gfn)")
@click.option("--sensing-range", type=click.FloatRange(min=0),
              help="pairs farther apart are not measured (the file then lists the measured pairs)")
@click.option("--drop", default=0.0, show_default=True, type=click.FloatRange(0, 1), help="probability to drop a measurement")
@click.option("--size", type=click.FloatRange(min=0, min_open=True), help="side of the square  [default: 100; with --steps: 20]")
@click.option("--steps", type=click.IntRange(min=1), help="a moving group (fuzzloc-motion/1) over this many steps of --dt")
@click.option("--dt", type=click.FloatRange(min=0, min_open=True), help="with --steps: the step, in seconds")
@click.option("--landmarks", type=click.IntRange(min=0), help="with --steps: landmarks of known position  [default: 0]")
@click.option("--rate", type=click.FloatRange(min=0), help="with --steps: measurement events per robot and second  [default: 1]")
@click.option("--odometry-rate", type=click.FloatRange(min=0, min_open=True), help="with --steps: odometry samples per robot and second  [default: 1/dt]")
@click.option("--silent", type=click.FloatRange(0, 1), help="with --steps: probability of a step without measurements  [default: 0.2]")
@click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False),
              help="the scenario file to write (with --steps, the motion file)")
@click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")
def simulate_cmd(robots, seed, measure, family, angle_spread, distance_spread, truth_level, sensing_range, drop, size,
                 steps, dt, landmarks, rate, odometry_rate, silent, out_path, quiet):
    """Write a random group with ground truth and fuzzy measurements to a scenario file
    (with --steps, a moving group to a motion file)."""
    from .simulate import simulate

    motion = dict(dt=dt, landmarks=landmarks, rate=rate, odometry_rate=odometry_rate, silent=silent)
    default = "azimuth,distance,bearing" if steps is None else "bearing,distance"
    family = family or ("gfn" if steps is None else "tfn")  # a gfn has no 0-cut: a track at r = 0 would refuse it
    _not_the_input(None, ("--out", out_path))
    names = _names(default if measure is None else measure, ["azimuth", "distance", "bearing"], "--measure")
    if steps is not None:
        from .cli_simulate_motion import write_moving_group

        _check_motion_size(robots, steps, dt, landmarks, rate, odometry_rate)
        try:
            summary = write_moving_group(robots, steps, names, seed=seed, family=family, angle_spread=angle_spread,
                                         distance_spread=distance_spread, truth_level=truth_level,
                                         sensing_range=sensing_range, drop=drop, size=size, out_path=out_path, **motion)
        except ValueError as exc:
            _fail(_as_options(str(exc)))
        except MemoryError:
            _fail(f"--robots, --steps: not enough memory to simulate {robots} robots over {steps} steps")
        if not quiet:
            click.echo(summary)
        return
    given = next((k for k, v in motion.items() if v is not None), None)
    if given is not None:
        _fail(f"--{given.replace('_', '-')}: only for a moving group (give --steps)")
    size = 100.0 if size is None else size
    _check_group_size(robots, sensing_range, size)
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
        _fail(_as_options(str(exc)))
    except MemoryError:  # n^2 pairs without --sensing-range
        _fail(f"--robots: not enough memory to simulate {robots} robots")
    form = "list" if sensing_range is not None else "matrix"  # a sparse group never as n x n matrices
    try:
        save_scenario(sc, out_path, form=form)
    except OSError as exc:
        _fail(f"{out_path}: cannot write ({exc.strerror})")
    if not quiet:
        count = sum(len(sc.entries(k)) for k in sc.kinds)
        click.echo(f"wrote {out_path}: {robots} robots, {', '.join(names)}, {count} measurements ({form} form)")
        _warn_unmeasured(sc)


def _warn_unmeasured(sc):
    """A warning naming the robots in no measured pair (``--drop 1``, a short ``--sensing-range``):
    ``localize`` would leave them unbounded, which a group simulated to be localized rarely means."""
    seen = np.zeros(sc.n, dtype=bool)
    for k in sc.kinds:
        e = sc.entries(k)
        seen[e.i] = seen[e.j] = True
    alone = np.flatnonzero(~seen)
    if len(alone):
        listed = ", ".join(map(str, alone[:5])) + (f" and {len(alone) - 5} more" if len(alone) > 5 else "")
        many = len(alone) > 1
        click.echo(f"fuzzloc: warning: robot{'s' if many else ''} {listed} {'are' if many else 'is'} in no measured pair "
                   "(localize leaves them unbounded)", err=True)


def _interrupt(signum, frame):
    raise KeyboardInterrupt


@main.command("campaign")
@click.argument("spec", type=click.Path(dir_okay=False))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False), help="the campaign directory")
@click.option("--workers", type=click.IntRange(min=1, max=COUNT_MAX), help="local worker processes (default: the machine's cores)")
@click.option("--scheduler", help="run on this Dask scheduler instead, e.g. tcp://10.0.0.5:8786")
@click.option("--resume", is_flag=True, help="compute only the tasks missing from --out, and those that failed")
@click.option("--quiet", "-q", is_flag=True, help="no progress on stderr")
@click.option("--groups-per-task", type=click.IntRange(min=1, max=COUNT_MAX),
              help="groups each Dask task computes (default: up to 16 groups of 10 robots; 1: one per task)")
def campaign_cmd(spec, out_dir, workers, scheduler, resume, quiet, groups_per_task):
    """Localize and score the simulated groups of a TOML grid on Dask (see docs/campaigns.md).

    Exit status 0 when every task is in OUT (a task that failed is a row with its error),
    1 when some did not finish (run again with --resume), 2 for a bad spec or directory, or a
    --scheduler that cannot be reached within 20 s.
    """
    from .campaign import CampaignError, SpecError, load_spec, run_campaign

    if scheduler is not None and not scheduler.strip():  # else read as none given: a local cluster
        _fail("--scheduler: an empty address (give e.g. tcp://HOST:PORT, or leave the option out for a local cluster)")
    stop = signal.signal(signal.SIGTERM, _interrupt)  # as Ctrl-C: the rows so far kept, the report written
    try:
        s = run_campaign(load_spec(spec), out_dir, workers=workers, scheduler=scheduler, resume=resume, quiet=quiet,
                         groups_per_task=groups_per_task)
    except (SpecError, CampaignError) as exc:
        _fail(str(exc))
    except ImportError as exc:
        _fail(f"campaigns need dask[distributed] and pyarrow ({exc}): pip install 'fuzzloc[campaign]'")
    except KeyboardInterrupt:  # (click's "Aborted!" read as if nothing was kept: hunt I)
        click.echo(f"fuzzloc: stopped; the rows so far are kept in {out_dir} (run again with --resume for the rest)",
                   err=True)
        sys.exit(EXIT_EMPTY)
    finally:
        signal.signal(signal.SIGTERM, stop)
    click.echo(f"{out_dir}: {s['tasks']} tasks ({s['already']} already there, {s['computed']} computed, "
               f"{s['failed']} failed, {s['unfinished']} unfinished) in {s['seconds']:.1f} s; "
               f"report {out_dir}/summary.md, {out_dir}/index.html")
    sys.exit(EXIT_OK if not s["unfinished"] else EXIT_EMPTY)


@main.command("demo")
@click.option("--out", default="out", show_default=True, type=click.Path(file_okay=False), help="the folder to write into")
@click.option("--mrclam", type=click.Path(file_okay=False), help="folder holding MRCLAM_Dataset7, for the real-data tracking section")
def demo_cmd(out, mrclam):
    """Reproduce the paper's examples and the tracking examples into OUT (tables, figures, index.html)."""
    from .demo import main as demo_main

    if mrclam is not None and not os.path.isdir(os.path.join(mrclam, "MRCLAM_Dataset7")):  # else another copy, or none, is used
        _fail(f"--mrclam: {mrclam}: no MRCLAM_Dataset7 folder in it")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        _fail(f"{out}: cannot create the folder ({exc.strerror})")
    sys.exit(demo_main(["--out", out] + (["--mrclam", mrclam] if mrclam else [])))


if __name__ == "__main__":
    # `python -m fuzzloc.cli`: this file runs as __main__; run the group of the module
    # fuzzloc.cli, the one other modules see.
    from fuzzloc.cli import main as _registered

    _registered()
