"""The guarantee of tracking on the motions the random groups of ``test_track`` never draw.

Robots standing still (crisp zero inputs), spinning on the spot, turning by about pi and more a
step (headings across ±pi many times), running straight along the axes (headings exactly 0,
±pi/2, ±pi, crisp odometry and the tightest measurements), thousands of steps of drift, steps of
1e-6 s at Unix times and of 1000 s, initial poses known within the run (headings written turns
away), odometry at irregular times, four times a step, every few
steps, late (inputs unknown at first), inputs changing inside their cuts, spans of odometry (the
exact turns, sweeps and path lengths); measurements of every kind alone and mixed, none for a
while, on the step grid, at odometry times, one way, to landmarks or not, with peaks written
turns away; crisp, interval, triangular, trapezoidal and two-spread gaussian numbers, the truth
at the very end of a support (level 0) or of a core (level 1); windows 0, 1, 2, 10 and the whole
run, restarts or not, an outlier budget with no outlier, one and two threads, early stops
(``passes``, ``rtol``), another step than the file's, the reference robot chosen, shaving or not.

The truth is exact (:mod:`_track_exact`: arcs of eq. 1 in mpmath from double inputs); every box
of every step of every level up to the truth level must hold it, in the result's frame, and no
such level may be found empty.
"""

from __future__ import annotations

import dataclasses
import json
from fractions import Fraction

import numpy as np
import pytest

from _track_exact import build, check, fuzzy
import _track_exact
from fuzzloc.io.motion_read import parse_motion
from fuzzloc.track import track
from fuzzloc.track_result import TrackResult

# Angle peaks are written up to three turns away on purpose (``peaks_turns``): radians, not degrees.
pytestmark = pytest.mark.filterwarnings("ignore::fuzzloc.errors.AngleUnitWarning")

FAMILIES = ["tfn", "trap", "gfn", "crisp", "interval"]
KINDSETS = [("bearing",), ("azimuth",), ("distance",), ("bearing", "distance"), ("azimuth", "distance"),
            ("azimuth", "bearing", "distance"), ("azimuth", "bearing")]
RUNS = {"still": 14, "spin": 10, "axis": 16, "edge": 12, "measurements": 14, "odometry": 10, "dt": 10, "random": 10,
        "spans": 6, "initial": 10}


def _options(rng):
    """Tracking options: window, restart, threads, shaving, early stops, reference, step, outliers."""
    o = {"window": [0, 1, 2, 10, None][int(rng.integers(5))], "restart": bool(rng.random() < 0.7),
         "threads": int(rng.choice([1, 2])), "shave": bool(rng.random() < 0.75)}
    if rng.random() < 0.3:
        o["passes"] = int(rng.choice([1, 2, 3]))
    if rng.random() < 0.3:
        o["rtol"] = float(rng.choice([1e-9, 0.5]))
    if rng.random() < 0.3:
        o["reference"] = int(rng.integers(2))
    if rng.random() < 0.2:
        o["dt_factor"] = float(rng.choice([0.37, 3.0, 1.0]))
    if rng.random() < 0.2:  # a budget for an outlier there is not
        o.update(outliers=1, outlier_unit=str(rng.choice(["measurement", "episode"])))
        if o["window"] is None or o["window"] > 2:
            o["window"] = int(rng.choice([0, 1, 2]))
    return o


def _levels(rng, family, tau):
    low = 0.02 if family == "gfn" else 0.0
    lv = {low, tau} | ({round((low + tau) / 2, 3)} if tau > low else set())
    return tuple(sorted(lv | ({1.0} if tau < 1 and rng.random() < 0.5 else set())))


def _base(rng):
    """The arguments of :func:`_track_exact.build` every family starts from, and the truth level."""
    fam = str(rng.choice(FAMILIES))
    tau = float(rng.choice([0.0, 0.3, 0.7, 1.0])) if fam != "gfn" else float(rng.choice([0.05, 0.5, 1.0]))
    kw = dict(n=int(rng.integers(2, 5)), steps=int(rng.integers(10, 60)), dt=float(rng.choice([0.1, 0.5, 1.0])),
              odo_family=fam, meas_family=str(rng.choice(FAMILIES)), kinds=KINDSETS[int(rng.integers(len(KINDSETS)))],
              rate=float(rng.uniform(0.3, 2.5)), landmarks=int(rng.choice([0, 0, 1, 3])),
              silent=float(rng.uniform(0, 0.5)), odo_spread=float(rng.choice([1e-6, 0.01, 0.1])),
              meas_spread=float(rng.choice([1e-6, 0.02, 0.1, 0.4])), initial=[None, None, "all", "some"][int(rng.integers(4))],
              lm_fuzzy=bool(rng.random() < 0.3))
    if "gfn" in (kw["meas_family"], fam):  # unbounded supports: every number gfn, levels > 0
        kw["meas_family"] = kw["odo_family"] = "gfn"
        tau = 0.5 if tau == 0 else tau
    return kw, tau


def _modes(rng, n, choices):
    return [str(rng.choice(choices)) for _ in range(n)]


def _family(name, rng):
    """A case of the stress family ``name``: ``(build arguments, truth level)``."""
    kw, tau = _base(rng)
    n, gfn = kw["n"], kw["odo_family"] == "gfn"
    if name == "still":
        kw.update(modes=["still"] * n, odo_family="gfn" if gfn else str(rng.choice(["crisp", kw["odo_family"]])))
    elif name == "spin":
        kw.update(modes=_modes(rng, n, ["spin", "fast", "still"]), steps=int(rng.integers(20, 120)))
    elif name == "axis":
        kw["modes"] = ["axis"] * n
        if not gfn:
            kw.update(odo_family="crisp", meas_family=str(rng.choice(["crisp", "interval", kw["odo_family"]])))
    elif name == "dt":
        if rng.random() < 0.5:
            kw.update(dt=float(rng.choice([1e-4, 1e-3, 1e-6])), t0=float(rng.choice([0.0, 1.7e9, 1234.5678])))
        else:
            kw.update(dt=float(rng.choice([50.0, 1000.0])), modes=_modes(rng, n, ["random", "fast", "spin"]),
                      size=1000.0 if rng.random() < 0.5 else 10.0)
    elif name == "odometry":
        kw.update(odo=str(rng.choice(["irregular", "sparse", "fine", "grid"])), vary=bool(rng.random() < 0.6),
                  late_odometry=bool(rng.random() < 0.4), modes=_modes(rng, n, ["random", "reverse", "fast", "spin", "still"]))
    elif name == "measurements":
        kw.update(when=str(rng.choice(["off", "grid", "odo", "mixed"])), oneway=bool(rng.random() < 0.5),
                  rate=float(rng.choice([0.0, 0.1, 1.0, 4.0])), peaks_turns=int(rng.choice([0, 0, 3])))
    elif name == "edge":  # the truth at the end of a support (level 0) or of a core (level 1)
        fam = str(rng.choice(["tfn", "trap"]))
        tau = float(rng.choice([0.0, 1.0])) if fam == "trap" else 0.0
        kw.update(odo_family=fam, meas_family=fam, edge=str(rng.choice(["lo", "hi"])), vary=bool(rng.random() < 0.4),
                  modes=_modes(rng, n, ["random", "axis", "still", "fast"]), when=str(rng.choice(["off", "grid", "mixed"])),
                  odo=str(rng.choice(["irregular", "grid"])))
    elif name == "spans":  # the exact turn, sweep and path length over 1-5 spans per robot (speeds >= 0)
        kw.update(modes=_modes(rng, n, ["random", "fast", "spin", "still", "axis"]), spans=int(rng.integers(1, 6)),
                  odo=str(rng.choice(["irregular", "grid", "fine"])), vary=bool(rng.random() < 0.4))
    elif name == "initial":  # the poses known at a time within the run, headings written turns away
        kw.update(initial=str(rng.choice(["all", "some"])), initial_at=float(rng.uniform(0.05, 0.95)),
                  modes=_modes(rng, n, ["random", "fast", "spin", "reverse"]), rate=float(rng.choice([0.0, 0.3, 1.0])))
    else:  # random: everything at once
        kw.update(modes=_modes(rng, n, ["random", "reverse", "fast", "spin", "still", "axis"]),
                  odo=str(rng.choice(["irregular", "sparse", "fine", "grid"])),
                  when=str(rng.choice(["off", "grid", "odo", "mixed"])), vary=bool(rng.random() < 0.3))
    if kw.get("rate") == 0.0:
        kw["initial"] = "all"  # dead reckoning from known poses
    if kw.get("vary") and kw["odo_family"] == "crisp":
        kw["odo_family"] = "interval"  # varying inputs are no crisp number
    kw["tau"] = tau
    return kw, tau


def _run(name, seed):
    rng = np.random.default_rng([sum(map(ord, name)), seed])
    kw, tau = _family(name, rng)
    opts = _options(rng)
    levels = _levels(rng, kw["odo_family"], tau)
    if "dt_factor" in opts:
        opts["dt"] = kw["dt"] * opts.pop("dt_factor")
    d, truth = build(seed, **kw)
    initial = d.get("initial") or {}
    if d.get("landmarks") or any(v is not None for k in ("x", "y") for v in initial.get(k) or ()):
        opts.pop("reference", None)  # the world's frame: no reference robot to choose (one is refused)
    lost, empty, res, robot_steps = check(d, truth, tau, levels, **opts)
    return (kw, opts, levels), lost, empty, res, robot_steps


@pytest.mark.parametrize("name", sorted(RUNS))
def test_every_box_keeps_the_exact_truth(name):
    """Each family's seeded cases: no box of a level up to the truth level misses the exact truth,
    no such level found empty, and the project's own ``truth_inside`` agrees."""
    bounded = []
    for seed in range(RUNS[name]):
        case, lost, empty, res, _ = _run(name, seed)
        assert not lost, (name, seed, case, f"truth lost at (level, step, robot, key) {lost[:5]}")
        assert not empty, (name, seed, case, f"a level holding the truth found empty at (level, step) {empty[:5]}")
        upto = res.levels <= case[0]["tau"]
        assert res.truth_inside()[upto].all(), (name, seed, case, "truth_inside reports a truth the boxes keep as lost")
        bounded.append(np.isfinite(res.box_sides()[upto]).mean())
    assert np.mean(bounded) > 0.3, (name, bounded)  # not won by unbounded boxes


def test_thousands_of_steps_of_drift():
    """2000 steps of spinning and fast-turning robots seen every ~30 steps (headings wound around
    dozens of times): the truth kept, and the boxes bounded."""
    kw = dict(n=3, steps=2000, dt=0.1, modes=["spin", "fast", "random"], odo_family="tfn", meas_family="tfn",
              kinds=("bearing", "distance"), rate=0.1, silent=0.7, landmarks=2, tau=0.5, odo_spread=0.01)
    d, truth = build(7, **kw)
    lost, empty, res, robot_steps = check(d, truth, 0.5, (0.0, 0.5), window=10)
    assert robot_steps >= 3 * 2000 and not lost and not empty and res.truth_inside().all()
    assert np.abs(res.truth.heading).max() > 100  # wound around dozens of times
    assert np.isfinite(res.box_sides()).mean() > 0.9


@pytest.mark.parametrize("window", [0, 1, 2, 10, None])
def test_every_option_keeps_the_truth(window):
    """One crisp-odometry group with landmarks and one in a robot's frame, under every window,
    restart or not, 1 or 2 threads, and at windows up to 2 an outlier budget of 1 (by measurement
    and by episode; a longer window has too many ways of leaving one out to be quick)."""
    cases = [build(3, n=3, steps=16, modes=["axis", "fast", "random"], odo_family="crisp", meas_family="tfn",
                   kinds=("bearing", "distance"), rate=1.5, landmarks=2, tau=0.7),
             build(4, n=3, steps=16, modes=["random", "spin", "still"], odo_family="trap", meas_family="trap",
                   kinds=("bearing", "distance"), rate=1.5, tau=1.0, edge="lo")]
    budgets = ((0, "measurement"),) + (((1, "measurement"), (1, "episode")) if window is not None and window <= 2 else ())
    for (d, truth), tau in zip(cases, (0.7, 1.0)):
        for restart in (True, False):
            for outliers, unit in budgets:
                for threads in (1, 2):
                    lost, empty, res, _ = check(d, truth, tau, (0.0, tau), window=window, restart=restart,
                                                outliers=outliers, outlier_unit=unit, threads=threads)
                    case = (tau, window, restart, outliers, unit, threads)
                    assert not lost and not empty and res.truth_inside().all(), (case, lost[:5], empty[:5])


def _dead_reckoning(x0, v, steps=4):
    """One robot dead reckoning along x from ``x0`` at the crisp speed ``v``: its truth in the file
    is each exact position rounded to the nearest double."""
    xs = [float(Fraction(x0) + Fraction(v) * Fraction(k, 2)) for k in range(steps + 1)]
    return {"format": "fuzzloc-motion/1", "n": 1, "meta": {"dt": 0.5}, "measurements": [],
            "odometry": [{"t": 0.0, "robot": 0, "v": v, "omega": 0.0}, {"t": steps / 2, "robot": 0, "v": v, "omega": 0.0}],
            "truth": {"t": [k / 2 for k in range(steps + 1)], "x": [[x] for x in xs], "y": [[7.1]] * (steps + 1),
                      "heading": [[0.0]] * (steps + 1)}}


def test_a_box_contracted_onto_the_truth_in_a_robot_frame_is_not_reported_lost():
    """Regression: in a robot's frame the truth is the file's world coordinates minus the
    reference's, each rounded, so off by ulps of 5.3, not of the offset 0.05: ``truth_inside``
    (and ``fuzzloc track``'s report) read the boxes of crisp dead reckoning, [0.05, 0.05] to a few ulps, as
    TRUTH LOST (truth 0.04999999999999982). The slack of the frame's transform keeps it."""
    res = track(parse_motion(_dead_reckoning(5.3, 0.1)), levels=(0.0,), window=0)
    x = res.poses["x"]
    assert res.frame.startswith("robot 0") and np.all(x.hi[0, :, 0] - x.lo[0, :, 0] < 1e-15)
    for k in range(5):  # the exact offsets 0.05 k (of the double 0.1) inside the boxes
        exact = Fraction(0.1) * Fraction(k, 2)
        assert Fraction(x.lo[0, k, 0]) <= exact <= Fraction(x.hi[0, k, 0])
    assert res.truth_inside().all()
    exact_truth = dataclasses.replace(res.truth, slack=None)  # the float offsets, without the slack
    assert not dataclasses.replace(res, truth=exact_truth).truth_inside().all()
    back = TrackResult.from_dict(json.loads(json.dumps(res.to_dict())))
    assert back.truth_inside().all() and res.to_dict()["truth_inside"] == [[True] * 5]
    world = dict(_dead_reckoning(5.3, 0.1), initial={"t": 0.0, "x": [5.3], "y": [7.1], "heading": [0.0]})
    res = track(parse_motion(world), levels=(0.0,), window=0)
    assert res.frame == "world" and res.truth.slack is None and res.truth_inside().all()


def test_the_check_sees_a_truth_outside_the_cuts(monkeypatch):
    """The exact check is not vacuous: with a third of the numbers moved off the truth by three
    spreads, the truth is lost or a level found empty in nearly every case."""
    def moved(A, B, family, tau, rng, spread, edge=None, nonneg=False):
        if rng.random() < 0.3:
            shift = _track_exact.MP.mpf(max(spread, 1e-3)) * 3 * (1 if rng.random() < 0.5 else -1)
            A, B, edge = A + shift, B + shift, None
            if nonneg and A < 0:
                A, B = A - 2 * shift, B - 2 * shift
        return fuzzy(A, B, family, tau, rng, spread, edge, nonneg)
    monkeypatch.setattr(_track_exact, "fuzzy", moved)
    caught = [bool(lost or empty) for name in ("axis", "random") for seed in range(6)
              for _, lost, empty, _, _ in [_run(name, seed)]]
    assert sum(caught) >= 10, caught


def test_a_step_finer_than_the_times_is_refused(tmp_path):
    """Regression: 1e-8 s steps at Unix times (doubles 2.4e-7 s apart there) rounded onto each
    other (477 step times, 21 distinct) and tracking failed in numpy ('operands could not be
    broadcast together'); now one ValueError naming dt and the times' resolution (CLI: exit 2)."""
    from click.testing import CliRunner

    from fuzzloc.cli import main
    from fuzzloc.io.motion import save_motion

    d, _ = build(1, n=2, steps=5, dt=1e-6, t0=1.7e9, landmarks=1, tau=0.5)
    motion = parse_motion(d)
    with pytest.raises(ValueError, match=r"dt = 1e-08 s is finer than the times can tell apart .*2\.38419e-07 s apart"):
        track(motion, levels=(0.5,), dt=1e-8)
    assert track(motion, levels=(0.5,), dt=1e-6).status.all()  # the file's own step is fine
    save_motion(motion, tmp_path / "m.json")
    r = CliRunner().invoke(main, ["track", str(tmp_path / "m.json"), "--dt", "1e-8", "--levels", "0.5", "-q"])
    assert r.exit_code == 2 and "finer than the times can tell apart" in r.output and "Traceback" not in r.output
    assert f"{tmp_path / 'm.json'}: dt = 1e-08 s" in r.output  # the CLI names the file


@pytest.mark.parametrize("window", [None, 10])
def test_initial_poses_within_the_run_are_used(window):
    """Regression: the poses of ``initial`` were applied only where ``initial.t`` was each robot's
    first record; at a later time they were dropped without a word (and, without landmarks, still
    set the world's frame: every box unbounded). Known at t = 1 s of a crisp dead reckoning, they
    pin every step, those before it too."""
    exact = float(Fraction(5.3) + Fraction(0.1))  # the position at t = 1.0 (speed 0.1), rounded
    later = dict(_dead_reckoning(5.3, 0.1), initial={"t": 1.0, "x": [exact], "y": [7.1], "heading": [0.0]})
    res = track(parse_motion(later), levels=(0.0,), window=window)
    assert res.frame == "world" and res.status.all() and res.truth_inside().all()
    assert np.all(res.box_sides()[0] < 1e-12), res.box_sides()[0]


def test_initial_poses_after_the_data_are_refused(tmp_path):
    from click.testing import CliRunner

    from fuzzloc.cli import main

    after = dict(_dead_reckoning(5.3, 0.1), initial={"t": 50.0, "x": [5.3], "y": [7.1], "heading": [0.0]})
    with pytest.raises(ValueError, match=r"initial\.t = 50\.0 is after the data's last record \(t = 2\.0\)"):
        track(parse_motion(after), levels=(0.0,))
    path = tmp_path / "after.json"
    path.write_text(json.dumps(after))
    r = CliRunner().invoke(main, ["track", str(path), "--levels", "0"])
    assert r.exit_code == 2 and "after.json" in r.output and "initial.t" in r.output and "Traceback" not in r.output, r.output
