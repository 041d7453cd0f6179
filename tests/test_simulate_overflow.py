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
