"""The fuzzloc command: outputs, exit statuses 0 / 1 / 2, one-line errors without traceback."""

import json
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
EX = ROOT / "examples"


def run(*args, cwd=None):
    p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", *map(str, args)], capture_output=True, text=True, cwd=cwd)
    return p.returncode, p.stdout, p.stderr


def test_contract_writes_the_result_format(tmp_path):
    out = tmp_path / "r.json"
    rc, so, se = run("contract", EX / "paper-example-4.json", "--constraints", "az,dist,azdist",
                     "--levels", "0.2,0.4,0.6,0.8", "--out", out)
    assert rc == 0, se
    d = json.loads(out.read_text())
    assert d["format"] == "fuzzloc-result/1" and d["levels"] == [0.2, 0.4, 0.6, 0.8]
    assert d["status"] == ["ok"] * 4 and d["constraints"] == ["az", "dist", "azdist"]
    assert len(d["matrices"]["azimuth"]["lo"]) == 4 and len(d["matrices"]["distance"]["hi"][0]) == 14
    assert d["sweeps"] >= 1 and d["seconds"] > 0


def test_inconsistent_levels_exit_1_and_name_the_consistency(tmp_path):
    rc, so, se = run("contract", EX / "paper-examples-2-3.json", "--constraints", "az", "--levels", "0.2,1")
    assert rc == 1
    assert "r = 1: empty" in so and "consistent up to r = 0.2" in so


@pytest.mark.parametrize(
    "args, needle",
    [
        (("contract", "missing.json"), "missing.json: no such file"),
        (("contract", EX / "paper-example-4.json", "--levels", "0.2,1.5"), "1.5 is outside [0, 1]"),
        (("contract", EX / "paper-example-4.json", "--constraints", "az,foo"), "unknown name 'foo'"),
        (("contract", EX / "paper-example-4.json", "--constraints", "br"), "needs the 'bearing' matrix"),
        (("contract", EX / "paper-example-4.json", "--levels", "0,0.5"), "levels must be > 0"),
        (("localize", EX / "paper-example-4.json", "--reference", "14"), "--reference"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle):
    rc, so, se = run(*args)
    assert rc == 2
    assert needle in se
    assert "Traceback" not in se and len(se.strip().splitlines()) == 1


def test_bad_scenario_file_names_file_and_entry(tmp_path):
    bad = json.loads((EX / "paper-example-1.json").read_text())
    bad["matrix"][1][0] = {"tfn": [3, 2, 5]}
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(bad))
    rc, so, se = run("contract", p, "--constraints", "sym")
    assert rc == 2 and f"{p}: matrix[1][0]:" in se and "a <= b <= c" in se


def test_simulate_then_localize_then_plot(tmp_path):
    sc = tmp_path / "s.json"
    rc, so, se = run("simulate", "--robots", "5", "--seed", "3", "--measure", "azimuth,distance", "--out", sc)
    assert rc == 0, se
    res, fig = tmp_path / "r.json", tmp_path / "f.png"
    rc, so, se = run("localize", sc, "--levels", "0.2,0.4", "--out", res, "--plot", fig, "--paving-depth", "3")
    assert rc == 0, se
    d = json.loads(res.read_text())
    assert d["poses"]["frame"] == "world" and len(d["poses"]["x"]["lo"][0]) == 5
    assert fig.stat().st_size > 1000
    svg = tmp_path / "g.svg"
    rc, so, se = run("plot", res, "--out", svg, "--scenario", sc)
    assert rc == 0 and svg.read_text().lstrip().startswith("<?xml")
    rc, so, se = run("plot", res, "--out", tmp_path / "e.png", "--entry", "distance:0:2")
    assert rc == 0, se


def test_help_on_every_subcommand():
    for cmd in ("simulate", "contract", "localize", "plot", "demo"):
        rc, so, se = run(cmd, "--help")
        assert rc == 0 and "Usage" in so


def test_quiet_prints_nothing(tmp_path):
    rc, so, se = run("contract", EX / "paper-example-4.json", "--levels", "0.3", "--quiet")
    assert rc == 0 and so == "" and se == ""


def test_default_constraints_follow_the_scenario_matrices(tmp_path):
    """A bearing + distance group localizes without --constraints, and the output says what was chosen."""
    group = tmp_path / "g.json"
    rc, so, se = run("simulate", "--robots", 5, "--seed", 2, "--measure", "bearing,distance", "--out", group)
    assert rc == 0, se
    out = tmp_path / "r.json"
    rc, so, se = run("localize", group, "--levels", "0.2,0.5", "--out", out)
    assert rc == 0, se
    assert "br, dist, brdist (chosen from the scenario's matrices)" in so
    assert json.loads(out.read_text())["constraints"] == ["br", "dist", "brdist"]


def test_default_constraints_of_each_kind_of_scenario():
    import fuzzloc
    from fuzzloc.simulate import simulate
    from fuzzloc.solve import default_constraints

    assert default_constraints(simulate(4, seed=1, measure=("azimuth", "distance"))) == ("az", "dist", "azdist")
    assert default_constraints(simulate(4, seed=1, measure=("bearing",))) == ("br",)
    assert default_constraints(simulate(4, seed=1, measure=("distance",))) == ("dist",)
    assert default_constraints(fuzzloc.load_scenario(EX / "paper-example-1.json")) == ("sym",)


def test_deeply_nested_json_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "nested.json"
    bad.write_text("[" * 100_000 + "]" * 100_000)
    rc, so, se = run("contract", bad)
    assert rc == 2 and "Traceback" not in se
    assert se.strip().count("\n") == 0 and "nested.json" in se and "nested too deeply" in se


def test_truth_is_reported_per_level_and_a_lost_truth_is_named(tmp_path):
    """Status "ok" does not mean the truth is inside: the report and the JSON say it per level."""
    group = tmp_path / "g.json"
    rc, so, se = run("simulate", "--robots", 5, "--seed", 3, "--truth-level", 0.5, "--out", group)
    assert rc == 0, se
    out = tmp_path / "r.json"
    rc, so, se = run("localize", group, "--levels", "0.2,0.5", "--out", out)
    assert rc == 0, se
    assert so.count("truth inside") == 2
    assert json.loads(out.read_text())["truth_kept"] == [True, True]
    d = json.loads(group.read_text())
    d["truth"]["x"][3] += 500.0  # a truth the measurements do not describe
    group.write_text(json.dumps(d))
    rc, so, se = run("localize", group, "--levels", "0.2,0.5", "--out", out)
    assert rc == 0, se
    assert "TRUTH LOST (robots 3)" in so
    assert json.loads(out.read_text())["truth_kept"] == [False, False]


def test_default_reference_is_the_best_connected_robot(tmp_path):
    """Robot 0 measures nothing: the frame is put on the robot with the most measurements, and said so."""
    t = lambda c, s: {"tfn": [c - s, c, c + s]}  # noqa: E731
    meas = [{"from": i, "to": j, "distance": t(5.0, 0.1)} for i in (1, 2, 3) for j in (1, 2, 3) if i != j]
    meas += [{"from": 2, "to": 0, "distance": t(3.0, 0.1)}]
    path = tmp_path / "s.json"
    path.write_text(json.dumps({"format": "fuzzloc-scenario/1", "name": "iso", "n": 4, "measurements": meas}))
    rc, so, se = run("localize", path, "--levels", "0.5")
    assert rc == 0, se
    assert "reference robot 2 (R3 in figures), the best connected" in so
    rc, so, se = run("localize", path, "--levels", "0.5", "--reference", 1)
    assert rc == 0, se
    assert "reference robot 1 (R2 in figures)\n" in so


def test_plot_of_a_file_that_is_not_a_result_names_its_format(tmp_path):
    """A scenario given to ``fuzzloc plot`` for its result: one line naming the file and its format."""
    rc, so, se = run("plot", EX / "paper-example-4.json", "--out", tmp_path / "f.png")
    assert rc == 2 and "Traceback" not in se and len(se.strip().splitlines()) == 1, se
    assert "paper-example-4.json: format: \"fuzzloc-scenario/1\" is not a result (fuzzloc-result/1" in se
    assert not (tmp_path / "f.png").exists()


def test_simulate_angle_spread_zero_is_refused_by_its_option(tmp_path):
    """The help's range is the simulator's: angle spreads must be > 0 (the option named, not angle_spread)."""
    rc, so, se = run("simulate", "-n", "3", "--angle-spread", "0", "--out", tmp_path / "s.json")
    assert rc == 2 and "'--angle-spread': 0.0 is not in the range x>0" in se and len(se.strip().splitlines()) == 1, se
    assert not (tmp_path / "s.json").exists()


def test_outlier_budget_names_the_file_and_the_option_that_lifts_it(tmp_path):
    """Too many variants: the file and the remedy named (--max-variants exists), exit status 2; raised, it runs."""
    sc = tmp_path / "g.json"
    assert run("simulate", "-n", "4", "--seed", "1", "--measure", "azimuth,distance", "--out", sc)[0] == 0  # 24 entries
    rc, so, se = run("contract", sc, "--outliers", "1", "--max-variants", "10", "--levels", "0.5")
    assert rc == 2 and len(se.strip().splitlines()) == 1, se
    assert f"{sc}: tolerating 1 wrong measurement(s) among 24 takes 24 variants, above the limit of 10" in se
    assert "--max-variants" in se
    rc, so, se = run("contract", sc, "--outliers", "1", "--max-variants", "24", "--levels", "0.5")
    assert rc == 0 and "variants" not in se, se


def test_a_long_run_of_outlier_variants_says_so_first(tmp_path):
    """Hunt H: 117,480 variants ran for minutes without a word (the progress line comes between
    rounds of every variant)."""
    sc = tmp_path / "g.json"
    assert run("simulate", "-n", "6", "--seed", "1", "--measure", "azimuth,distance", "--out", sc)[0] == 0  # 60 entries
    rc, so, se = run("localize", sc, "--outliers", "2", "--levels", "0.5")
    assert rc == 0 and "tolerating 2 wrong measurement(s): 1,770 variants, each contracted at every level" in se, se
    assert run("localize", sc, "--outliers", "2", "--levels", "0.5", "-q")[2] == ""


def test_more_outliers_than_measurements_are_refused(tmp_path):
    """Asking to tolerate more wrong measurements than the group holds is a mistake, not a request (the
    result would carry no measurement at all): one line naming the file and the count, exit status 2;
    as many as there are still runs (nothing trusted: the prior box)."""
    sc = tmp_path / "g.json"
    assert run("simulate", "-n", "2", "--measure", "azimuth,distance", "--out", sc)[0] == 0  # 4 entries
    rc, so, se = run("localize", sc, "--outliers", "5", "--levels", "0.5")
    assert rc == 2 and len(se.strip().splitlines()) == 1, se
    assert f"{sc}: outliers: 5 wrong measurements asked for" in se and "hold 4 measured entries" in se
    assert run("localize", sc, "--outliers", "4", "--levels", "0.5")[0] == 0


def test_a_simulated_moving_group_tracks_with_the_default_levels(tmp_path):
    """``fuzzloc simulate --steps`` then ``fuzzloc track`` (default levels 0, 0.5): tfn numbers, whose 0-cut is
    bounded (a gfn's is the whole line, and the track refused the file)."""
    m = tmp_path / "m.json"
    rc, so, se = run("simulate", "-n", "3", "--steps", "6", "--dt", "0.5", "--seed", "2", "--out", m)
    assert rc == 0, se
    assert '"tfn"' in m.read_text() and '"gfn"' not in m.read_text()
    rc, so, se = run("track", m)
    assert rc == 0 and "r = 0: 7/7 steps ok" in so and "truth inside" in so, so + se
