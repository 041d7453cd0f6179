"""Simulated moving groups: the truth follows eq. 1 (against an independent RK4), each
measurement is the geometry of the truth at its own time, every cut up to truth_level holds
the truth, measurement times are off the step grid, and some steps have no measurement."""

import json
import math

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzloc.cli import main
from fuzzloc.io import load_motion, motion_to_dict
from fuzzloc.simulate import truth_inside
from fuzzloc.simulate_motion import OFF_GRID, arc, simulate_motion

SETUPS = {
    "sync-gfn": dict(n=4, steps=24, dt=0.4, seed=3, landmarks=3, measure=("azimuth", "bearing", "distance")),
    "async-tfn": dict(n=3, steps=30, dt=0.25, seed=11, landmarks=2, landmark_spread=0.3, initial_spread=0.2,
                      family="tfn", async_odometry=True, odometry_rate=7.0, rate=3.0, omega_range=(-2.0, 2.0),
                      measure=("bearing", "distance", "azimuth")),
}


def peak(v):
    """The value of membership 1 of a number written in a file (crisp, gfn or tfn)."""
    if isinstance(v, float):
        return v
    return v["gfn"][0] if "gfn" in v else v["tfn"][1]


def exact_of(motion):
    """What a run at truth_level 1 holds exactly (its peaks), from its file form."""
    d = motion_to_dict(motion)
    out = {k: np.array([peak(it[k]) for it in d["odometry"]]) for k in ("v", "omega")}
    for kind in motion.kinds:
        out[kind] = np.array([peak(it[kind]) for it in d["measurements"] if kind in it])
    for c in ("x", "y"):
        out["landmark_" + c] = np.array([peak(lm[c]) for lm in d.get("landmarks", [])])
        if "initial" in d:
            out["initial_" + c] = np.array([peak(v) for v in d["initial"][c]])
    if "initial" in d:
        out["initial_heading"] = np.array([peak(v) for v in d["initial"]["heading"]])
    return out


def rk4(state, v, omega, h, sub):
    """``sub`` RK4 steps of eq. 1 over ``h`` with constant inputs (arrays over robots)."""
    f = lambda s: np.array([v * np.cos(s[2]), v * np.sin(s[2]), np.broadcast_to(omega, s[2].shape)])
    dt = h / sub
    for _ in range(sub):
        k1 = f(state)
        k2 = f(state + 0.5 * dt * k1)
        k3 = f(state + 0.5 * dt * k2)
        k4 = f(state + dt * k3)
        state = state + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return state


def rk4_poses(motion, v, omega, robot, times, sub=40):
    """One robot's poses at ``times`` (increasing), by RK4 from its true pose at 0 through its
    odometry samples (each input held until the next sample)."""
    sel = motion.odo_robot == robot
    ts, vs, ws = motion.odo_t[sel], v[sel], omega[sel]
    tr = motion.truth
    state = np.array([tr.x[0, robot], tr.y[0, robot], tr.heading[0, robot]])
    marks = sorted(set(ts.tolist()) | set(np.asarray(times).tolist()))
    out, now = {}, 0.0
    for mark in marks:
        k = np.searchsorted(ts, now, side="right") - 1  # the sample in force on [now, mark)
        if mark > now:
            state = rk4(state, vs[k], ws[k], mark - now, sub)
        now = mark
        out[mark] = state
    return np.array([out[t] for t in times])


@pytest.fixture(scope="module", params=list(SETUPS))
def runs(request):
    """The same group at truth level 1 (peaks = exact values) and at a lower one."""
    kw = SETUPS[request.param]
    return simulate_motion(truth_level=1.0, **kw), simulate_motion(truth_level=0.4, **kw)


def test_arc_is_exact_also_for_straight_lines_and_tiny_turns():
    x, y, th = arc(1.0, 2.0, 0.3, 2.0, 0.0, 1.5)
    assert (x, y, th) == (1.0 + 3.0 * math.cos(0.3), 2.0 + 3.0 * math.sin(0.3), 0.3)
    for omega in (1e-300, 1e-12, -1e-7, 0.4, -3.0, 25.0):
        got = np.array(arc(0.5, -1.0, 2.0, 1.3, omega, 0.8))
        want = rk4(np.array([0.5, -1.0, 2.0]), 1.3, omega, 0.8, sub=4000 if abs(omega) > 10 else 400)
        assert np.max(np.abs(got - want)) < 1e-10, omega
    # the limit omega -> 0 is continuous (no 0/0, no cancellation)
    a, b = np.array(arc(0.0, 0.0, 1.0, 1.0, 1e-9, 2.0)), np.array(arc(0.0, 0.0, 1.0, 1.0, 0.0, 2.0))
    assert np.max(np.abs(a - b)) < 1e-8


def test_truth_follows_eq1_against_rk4(runs):
    exact, _ = runs
    e = exact_of(exact)
    tr = exact.truth
    assert np.array_equal(tr.t, np.arange(len(tr.t)) * exact.meta["dt"])
    worst = 0.0
    for r in range(exact.n):
        got = rk4_poses(exact, e["v"], e["omega"], r, tr.t)
        worst = max(worst, np.max(np.abs(got - np.stack([tr.x[:, r], tr.y[:, r], tr.heading[:, r]], axis=1))))
    assert worst < 1e-9


def test_measurements_are_the_geometry_of_the_truth_at_their_own_times(runs):
    exact, _ = runs
    e = exact_of(exact)
    n, t = exact.n, exact.meas_t
    pose = np.empty((n, len(t), 3))
    order = np.argsort(t, kind="stable")
    uniq = np.unique(t)
    for r in range(n):
        at = rk4_poses(exact, e["v"], e["omega"], r, uniq)
        pose[r] = at[np.searchsorted(uniq, t)]
    k = np.arange(len(t))
    fx, fy, fth = pose[exact.meas_from, k].T
    to = exact.meas_to
    robot = to < n
    tx, ty = np.empty(len(t)), np.empty(len(t))
    tx[robot], ty[robot] = pose[to[robot], k[robot], 0], pose[to[robot], k[robot], 1]
    tx[~robot], ty[~robot] = e["landmark_x"][to[~robot] - n], e["landmark_y"][to[~robot] - n]
    geometry = {"azimuth": np.arctan2(tx - fx, ty - fy), "bearing": np.arctan2(ty - fy, tx - fx) - fth,
                "distance": np.hypot(tx - fx, ty - fy)}
    assert len(order) and (~robot).any() and robot.any()
    for kind in exact.kinds:
        rows, _ = exact.measurement_cuts(kind, [1.0])
        diff = e[kind] - geometry[kind][rows]
        if kind != "distance":
            diff = np.remainder(diff + math.pi, 2 * math.pi) - math.pi
        assert np.max(np.abs(diff)) < 1e-9, kind


def test_cuts_hold_the_truth_up_to_truth_level_and_not_beyond(runs):
    exact, noisy = runs
    for key in ("t", "x", "y", "heading"):  # the noise changes the numbers only
        assert np.array_equal(getattr(exact.truth, key), getattr(noisy.truth, key))
    assert np.array_equal(exact.meas_t, noisy.meas_t) and np.array_equal(exact.meas_to, noisy.meas_to)
    e = exact_of(exact)
    family = noisy.meta["simulate"]["family"]
    levels = [0.0 if family == "tfn" else 0.01, 0.2, 0.4]
    above = [0.95]
    v, omega = noisy.odometry_cuts(levels)
    cuts = {"v": v, "omega": omega}
    x, y = noisy.landmark_cuts(levels)
    cuts.update(landmark_x=x, landmark_y=y)
    if noisy.initial_t is not None:
        cuts.update({"initial_" + k: c for k, c in noisy.initial_cuts(levels).items()})
    for key, c in cuts.items():
        assert np.all((c.lo <= e[key]) & (e[key] <= c.hi)), key
    inside = truth_inside({k: e[k] for k in noisy.kinds}, {k: noisy.measurement_cuts(k, levels)[1] for k in noisy.kinds})
    assert all(v.all() for v in inside.values())
    # Above the truth level the noise shows: some cut leaves its exact value out.
    outside = truth_inside({k: e[k] for k in noisy.kinds}, {k: noisy.measurement_cuts(k, above)[1] for k in noisy.kinds})
    v_above = noisy.odometry_cuts(above)[0]
    assert not all(v.all() for v in outside.values())
    assert not np.all((v_above.lo <= e["v"]) & (e["v"] <= v_above.hi))


def test_measurement_times_are_off_the_grid_and_some_steps_are_silent(runs):
    _, m = runs
    dt = m.meta["dt"]
    frac = m.meas_t / dt - np.floor(m.meas_t / dt)
    assert np.all((frac > OFF_GRID - 1e-9) & (frac < 1 - OFF_GRID + 1e-9))
    step = np.floor(m.meas_t / dt).astype(int)
    counts = np.bincount(step, minlength=m.meta["simulate"]["steps"])
    assert (counts == 0).any() and (counts > 0).sum() >= len(counts) // 2
    assert m.t_start == 0.0 and m.t_end == m.truth.t[-1]
    # every robot has inputs from 0 to the end
    for r in range(m.n):
        ts = m.odo_t[m.odo_robot == r]
        assert ts[0] == 0.0 and ts[-1] == m.truth.t[-1]


def test_default_odometry_is_on_the_step_grid_and_sensing_range_holds():
    m = simulate_motion(5, steps=12, dt=0.5, seed=4, sensing_range=6.0, size=10.0, rate=2.0, silent=0.0)
    grid = np.arange(13) * 0.5
    for r in range(5):
        assert np.array_equal(m.odo_t[m.odo_robot == r], grid)
    e = exact_of(simulate_motion(5, steps=12, dt=0.5, seed=4, sensing_range=6.0, size=10.0, rate=2.0, silent=0.0,
                                 truth_level=1.0))
    assert len(e["distance"]) and e["distance"].max() <= 6.0
    assert len(simulate_motion(5, steps=12, dt=0.5, seed=4, drop=1.0).meas_t) == 0


def test_same_seed_same_group_other_seed_other_group():
    a, b = (motion_to_dict(simulate_motion(3, 8, 0.5, seed=s, landmarks=1)) for s in (5, 5))
    assert json.dumps(a) == json.dumps(b)
    c = motion_to_dict(simulate_motion(3, 8, 0.5, seed=6, landmarks=1))
    assert c["truth"] != a["truth"]


@pytest.mark.parametrize("kw, match", [
    (dict(n=0), "n must be"), (dict(steps=0), "steps must be"), (dict(dt=0.0), "dt must be"),
    (dict(measure=("speed",)), "measure must be"), (dict(v_range=(1.0, 0.0)), "v_range"),
    (dict(silent=1.5), "silent"), (dict(truth_level=0.0, family="gfn"), "truth_level"), (dict(truth_level=1.5), "truth_level"), (dict(odometry_rate=-1.0), "odometry_rate"),
    (dict(landmarks=-1), "landmarks"), (dict(initial_spread=math.inf), "initial_spread"),
])
def test_bad_arguments(kw, match):
    args = dict(n=3, steps=5, dt=0.5)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        simulate_motion(**args)


def test_cli_writes_a_moving_group_or_a_still_one(tmp_path):
    out = tmp_path / "moving.json"
    r = CliRunner().invoke(main, ["simulate", "--robots", "3", "--steps", "6", "--dt", "0.5", "--landmarks", "2",
                                  "--measure", "bearing", "--rate", "2", "--sensing-range", "50", "--out", str(out)])
    assert r.exit_code == 0, r.output
    m = load_motion(out)
    assert m.n == 3 and m.landmarks == 2 and m.kinds == ("bearing",) and m.meta["dt"] == 0.5 and len(m.truth.t) == 7
    still = tmp_path / "still.json"
    r = CliRunner().invoke(main, ["simulate", "--robots", "3", "--out", str(still)])
    assert r.exit_code == 0 and json.loads(still.read_text())["format"] == "fuzzloc-scenario/1"
    for args, needle in ((["--dt", "0.5"], "--dt: only for a moving group"), (["--steps", "4"], "give the step too")):
        r = CliRunner().invoke(main, ["simulate", "--robots", "3", "--out", str(still), *args])
        assert r.exit_code == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_the_defaults_of_simulate_motion_and_track_go_together():
    """``fuzzloc.track(fuzzloc.simulate_motion(...))`` with both functions' defaults: triangular
    numbers, which have the 0-cut that track's default levels start from (gfn ones refused it)."""
    import fuzzloc

    res = fuzzloc.track(fuzzloc.simulate_motion(3, 6, 0.5, seed=2, landmarks=1))
    assert res.levels[0] == 0.0 and res.status.all()
    assert res.truth_inside().all()
