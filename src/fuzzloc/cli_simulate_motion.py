"""``fuzzloc simulate --steps K --dt h``: a simulated moving group written to a motion file
(called by the ``simulate`` command of :mod:`fuzzloc.cli`)."""

from __future__ import annotations

import click

from . import cli as _cli

__all__ = ["write_moving_group"]


def write_moving_group(robots, steps, dt, seed, measure, family, angle_spread, distance_spread, truth_level,
                       sensing_range, drop, size, landmarks, rate, odometry_rate, silent, out_path, quiet):
    """Simulate (:func:`fuzzloc.simulate_motion.simulate_motion`) and write ``out_path``;
    options left at None take the simulator's defaults."""
    from .io.motion import save_motion
    from .simulate_motion import simulate_motion

    if dt is None:
        _cli._fail("--steps: give the step too (--dt, in seconds)")
    names = _cli._names(measure or "bearing,distance", ["azimuth", "distance", "bearing"], "--measure")
    optional = dict(size=size, landmarks=landmarks, rate=rate, odometry_rate=odometry_rate, silent=silent)
    try:
        motion = simulate_motion(robots, steps, dt, seed=seed, measure=names, family=family, angle_spread=angle_spread,
                                 distance_spread=distance_spread, truth_level=truth_level, sensing_range=sensing_range,
                                 drop=drop, **{k: v for k, v in optional.items() if v is not None})
    except ValueError as exc:
        _cli._fail(str(exc))
    try:
        save_motion(motion, out_path)
    except OSError as exc:
        _cli._fail(f"{out_path}: cannot write ({exc.strerror})")
    if not quiet:
        click.echo(f"wrote {out_path}: {robots} robots, {steps} steps of {dt:g} s, {len(motion.odo_t)} odometry samples, "
                   f"{len(motion.meas_t)} measurements ({', '.join(names)}), {motion.landmarks} landmarks")
