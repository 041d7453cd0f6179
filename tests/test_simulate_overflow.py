"""Spreads so large that the simulated fuzzy numbers would pass the largest double are refused by
the option's name, without numpy's warnings (a hunt: the static simulator blamed an entry of a
file nobody wrote, the moving one wrote NaN and infinite measurements into its file)."""

import json

import pytest
from click.testing import CliRunner

import fuzzloc
from fuzzloc.cli import main


@pytest.mark.parametrize("call, needle", [
    (lambda: fuzzloc.simulate(3, distance_spread=1e308), "distance_spread and distance_floor must be smaller"),
    (lambda: fuzzloc.simulate(3, size=1e200, distance_spread=1e200), "distance_spread and distance_floor must be smaller"),
    (lambda: fuzzloc.simulate_motion(3, 4, 1.0, distance_spread=1e308), "distance_spread and distance_floor must be smaller"),
    (lambda: fuzzloc.simulate_motion(3, 4, 1.0, speed_spread=1e308), "speed_spread must be smaller"),
    (lambda: fuzzloc.simulate_motion(3, 4, 1.0, landmarks=2, landmark_spread=1e308), "landmark_spread must be smaller"),
])
def test_an_overflowing_spread_is_refused_by_name(call, needle):
    with pytest.raises(ValueError, match=needle):  # filterwarnings=error: no numpy warning on the way
        call()


def test_large_spreads_that_fit_still_simulate():
    sc = fuzzloc.simulate(3, distance_spread=1e306, seed=2)
    assert fuzzloc.localize(sc, levels=[0.5]).truth_kept().all()


@pytest.mark.parametrize("args", [["-n", "3", "--distance-spread", "1e308"],
                                  ["-n", "3", "--steps", "4", "--dt", "1", "--size", "1e200", "--distance-spread", "1e200"]])
def test_the_command_names_the_option(tmp_path, args):
    out = tmp_path / "s.json"
    r = CliRunner().invoke(main, ["simulate", *args, "--out", str(out)])
    assert r.exit_code == 2 and "--distance-spread must be smaller" in r.output and "warning" not in r.output, r.output
    assert not out.exists()
    ok = CliRunner().invoke(main, ["simulate", "-n", "3", "--steps", "4", "--dt", "1", "--out", str(out)])
    assert ok.exit_code == 0 and "NaN" not in out.read_text() and json.loads(out.read_text())["measurements"]


@pytest.mark.parametrize("spread", [1e308, 3e307, 1e300])
def test_a_huge_angle_spread_is_clipped_not_crisp(spread):
    """A review: the clip of angle spreads (a cut at the lowest level at most π wide) divided by a
    width past the largest double, and the spreads became 0: crisp angles, the truth lost."""
    sc = fuzzloc.simulate(4, seed=3, angle_spread=spread)
    clipped = fuzzloc.simulate(4, seed=3, angle_spread=100.0)  # clipped too: the same spreads
    for kind in ("azimuth", "bearing"):
        got, ref = sc.entries(kind).params[:, 1:3], clipped.entries(kind).params[:, 1:3]
        assert (got > 0).all() and abs(got - ref).max() <= 1e-12 * ref.max()
    assert fuzzloc.localize(sc, levels=[0.2, 0.5]).truth_kept().all()
    _, cuts = fuzzloc.simulate_motion(3, 4, 1.0, angle_spread=spread, seed=1).measurement_cuts("bearing", [0.5])
    assert len(cuts.lo[0]) and (cuts.hi - cuts.lo > 0.1).all()  # not crisp

