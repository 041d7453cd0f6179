"""``fuzzloc simulate --steps K --dt h``: a simulated moving group written to a motion file
(called by the ``simulate`` command of :mod:`fuzzloc.cli`, which reports its errors; this
module does not import the command's)."""

from __future__ import annotations

__all__ = ["write_moving_group"]


def write_moving_group(robots, steps, measure, dt, out_path, landmarks=None, rate=None, odometry_rate=None,
                       silent=None, size=None, **options) -> str:
    """Simulate (:func:`fuzzloc.simulate_motion.simulate_motion`) and write ``out_path``.

    Options left at None take the simulator's defaults; ``options`` go to the simulator as
    they are. Returns the line to print; raises ``ValueError`` with the one-line message of
    a bad option or an unwritable file.
    """
    from .io.motion import save_motion
    from .simulate_motion import simulate_motion

    if dt is None:
        raise ValueError("--steps: give the step too (--dt, in seconds)")
    optional = dict(size=size, landmarks=landmarks, rate=rate, odometry_rate=odometry_rate, silent=silent)
    motion = simulate_motion(robots, steps, dt, measure=measure, **options,
                             **{k: v for k, v in optional.items() if v is not None})
    try:
        save_motion(motion, out_path)
    except OSError as exc:
        raise ValueError(f"{out_path}: cannot write ({exc.strerror})") from None
    return (f"wrote {out_path}: {robots} robots, {steps} steps of {dt:g} s, {len(motion.odo_t)} odometry samples, "
            f"{len(motion.meas_t)} measurements ({', '.join(measure)}), {motion.landmarks} landmarks")
