"""``fuzzloc track``: a moving group (fuzzloc-motion/1) tracked over time (added to the command by :mod:`fuzzloc.cli`)."""

from __future__ import annotations

import re
import time

import click
import numpy as np

from .cli_common import (EXIT_EMPTY, EXIT_OK, FiniteFloat, compile_notice, fail, figure_path, not_the_input, number_text,
                         only_with, parse_levels, progress_shown, write_json)
from .errors import one_line
from .names import TRACK_LEVELS


class _StepProgress:
    """``steps done/total`` and the time left on stderr, once a run has lasted half a second."""

    def __init__(self, quiet: bool):
        self.hidden, self.t0, self.shown = not progress_shown(quiet), time.perf_counter(), False

    def __call__(self, done, total):
        elapsed = time.perf_counter() - self.t0
        if self.hidden or elapsed < 0.5 or not done:
            return
        left = elapsed * (total - done) / done
        click.echo(f"\r  step {done}/{total}, {left:.0f} s left   ", err=True, nl=False)
        self.shown = True

    def close(self):
        if self.shown:
            click.echo("", err=True)


def _window(text: str):
    if text == "all":
        return None
    try:
        w = int(text) if number_text(text) else -1
    except ValueError:
        w = -1
    if w < 0:
        fail(f"--window: expected a number of steps >= 0 or 'all', got {text!r}")
    return w


def _report(motion, res, out_path):
    unit = f" {res.info['outlier_unit']}" if res.info.get("outliers") else ""
    click.echo(f"{one_line(motion.name or 'motion')}: {motion.n} robots, {len(res.times)} steps of {res.info['dt']:g} s, "
               f"window {res.info['window']}, {res.info['outliers']}{unit} outlier(s) per window, "
               f"{res.info['seconds']:.3f} s")
    frame = re.sub(r"^robot (\d+)", lambda m: f"robot {m[1]} (R{int(m[1]) + 1} in figures)", res.frame)
    click.echo(f"  frame: {frame}")
    restarts = res.info.get("restarts") or [[] for _ in res.levels]
    inside, known = res.truth_inside(), res.truth_known()
    sides = res.box_sides()
    for l, r in enumerate(res.levels):
        ok = res.status[l]
        line = f"  r = {r:g}: {int(ok.sum())}/{len(ok)} steps ok"
        if restarts[l]:
            line += f" ({len(restarts[l])} restart{'s' if len(restarts[l]) > 1 else ''} after an empty step)"
        s = sides[l][ok]
        fin = np.isfinite(s)
        if fin.any():
            line += f", box side median {np.median(s[fin]):.3g} m, p90 {np.percentile(s[fin], 90):.3g} m"
        if (~fin).any():
            line += f", {int((~fin).sum())} robot-steps unbounded"
        held = ok[:, None] & known if known is not None else None  # robot-steps with a truth on ok steps
        if held is not None and held.any():
            frac = inside[l][held].mean()
            line += ", truth inside" if frac == 1 else f", TRUTH LOST in {100 * (1 - frac):.2f} % of robot-steps"
            if not held[ok].all():
                line += f" (of the {int(held.sum())} the truth covers)"
        click.echo(line)
    if out_path:
        click.echo(f"  wrote {out_path}")


@click.command("track")
@click.argument("motion_file", type=click.Path(dir_okay=False))
@click.option("--levels", default=",".join(f"{r:g}" for r in TRACK_LEVELS), show_default=True,
              help="comma-separated levels in [0, 1]")
@click.option("--window", "window_text", default="10", show_default=True,
              help="steps whose relations are contracted again (0: filter; 'all': smoothing of the whole run)")
@click.option("--outliers", default=0, show_default=True, type=click.IntRange(min=0),
              help="at most this many wrong measurements (or episodes) per window")
@click.option("--outlier-unit", type=click.Choice(["measurement", "episode"]), default="measurement", show_default=True,
              help="what --outliers counts: single measurements, or episodes (a pair's run of measurements, left out whole)")
@click.option("--episode-gap", type=FiniteFloat(min=0, min_open=True), default=1.0, show_default=True,
              help="seconds: a (from, to) pair's measurements closer than this are one episode")
@click.option("--max-variants", default=5000, show_default=True, type=click.IntRange(min=1),
              help="with --outliers: refuse a window with more ways than this of leaving them out")
@click.option("--restart/--no-restart", default=True, show_default=True,
              help="a level found empty at a step is tracked again from the next step (docs/tracking.md, Restarts)")
@click.option("--dt", type=FiniteFloat(min=0, min_open=True), help="step in seconds (default: the file's meta.dt, else 0.5)")
@click.option("--reference", type=int, help="without landmarks or initial poses: the robot at the origin (default: best connected)")
@click.option("--out", "out_path", type=click.Path(dir_okay=False), help="write the fuzzloc-track/1 JSON here")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False), help="trajectories with their boxes (.png or .svg)")
@click.option("--animate", "gif_path", type=click.Path(dir_okay=False), help="an animation of the group over time (.gif)")
@click.option("--shave/--no-shave", default=True, show_default=True,
              help="shave the heading of nodes with two measurements or more (docs/tracking.md, Shaving)")
@click.option("--quiet", "-q", is_flag=True, help="print nothing but errors")
def track_cmd(motion_file, levels, window_text, outliers, outlier_unit, episode_gap, max_variants, restart, dt, reference,
              out_path, plot_path, gif_path, shave, quiet):
    """Track a moving group (a fuzzloc-motion/1 file) over time, with boxes that keep the truth."""
    from .engine import tracking
    from .jit_cache import cached
    from .io.motion_read import load_motion
    from .scenario import ScenarioError
    from .track import track

    lv = sorted(parse_levels(levels))
    only_with("--outlier-unit", "--outliers", not outliers)
    only_with("--max-variants", "--outliers", not outliers)
    only_with("--episode-gap", "--outliers and --outlier-unit episode", not outliers or outlier_unit != "episode")
    window = _window(window_text)
    figure_path(plot_path, "--plot")
    figure_path(gif_path, "--animate", (".gif",))
    not_the_input(motion_file, ("--out", out_path), ("--plot", plot_path), ("--animate", gif_path))
    progress = _StepProgress(quiet)
    compile_notice(quiet, "the tracking kernels", cached(tracking._relaxed_levels))
    motion = None
    try:
        motion = load_motion(motion_file)
        if reference is not None and not 0 <= reference < motion.n:
            fail(f"--reference: robot {reference} is not in 0..{motion.n - 1}")
        res = track(motion, levels=lv, window=window, outliers=outliers, dt=dt, reference=reference, progress=progress,
                    shave=shave, restart=restart, outlier_unit=outlier_unit, episode_gap=episode_gap,
                    max_variants=max_variants)
    except (ScenarioError, ValueError) as exc:  # the reader's errors name the file; track's (a number without a
        text = str(exc)                        # cut at the levels asked, a dt too fine) are about its data: name it
        fail(text if str(motion_file) in text else f"{motion_file}: {text}")
    except MemoryError:  # arrays over every robot: n = 10**9 in the file
        fail(f"{motion_file}: not enough memory to " + (f"track its {motion.n} robots" if motion else "read it"))
    finally:
        progress.close()
    if out_path:
        write_json(res.to_dict(), out_path)
    if not quiet:
        _report(motion, res, out_path)
    if plot_path or gif_path:
        from . import plot_track

        for path, draw in ((plot_path, plot_track.track_figure), (gif_path, plot_track.track_animation)):
            if path:
                try:
                    draw(res, path)
                except (OSError, ValueError) as exc:  # a missing folder, no permission, a full disk
                    fail(f"{path}: cannot write the figure ({exc.__class__.__name__}: {exc})")
                if not quiet:
                    click.echo(f"  wrote {path}")
    raise SystemExit(EXIT_OK if res.status.all() else EXIT_EMPTY)
