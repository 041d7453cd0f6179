"""What a new user met in a first trial of the command (scratch folders, redirected output, a bad
environment variable, angles in degrees), each once a defect: now as a user would expect."""

import json
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import fuzzloc
import fuzzloc.errors

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(*args, cwd=None, env=None):
    p = subprocess.run([sys.executable, "-m", "fuzzloc", *map(str, args)], capture_output=True, text=True, cwd=cwd,
                       env=None if env is None else {**os.environ, **env}, timeout=300)
    return p.returncode, p.stdout, p.stderr


def test_examples_copies_the_shipped_scenarios_into_any_folder(tmp_path):
    """Once the examples' paths worked from the repository's root only (the files are package data)."""
    rc, so, se = run("examples", tmp_path / "ex", cwd=tmp_path)
    assert rc == 0, se
    names = sorted(p.name for p in (tmp_path / "ex").iterdir())
    data = ROOT / "src" / "fuzzloc" / "data"
    assert names == sorted(p.name for p in [*data.glob("*.json"), *data.glob("*.toml")]) and len(names) == 5
    assert (tmp_path / "ex" / "paper-example-4.json").read_bytes() == (ROOT / "examples" / "paper-example-4.json").read_bytes()
    assert (tmp_path / "ex" / "coverage.toml").read_bytes() == (ROOT / "examples" / "campaign" / "coverage.toml").read_bytes()
    # An edited copy is kept, named, unless --force (a hunt's edited example was replaced without a word).
    edited = tmp_path / "ex" / "paper-example-1.json"
    edited.write_text(edited.read_text() + "\n")
    mine = edited.read_bytes()
    rc, so, se = run("examples", tmp_path / "ex", cwd=tmp_path)
    assert rc == 2 and "paper-example-1.json: differs from the shipped copy" in se and "--force" in se, se
    assert edited.read_bytes() == mine
    rc, so, se = run("examples", tmp_path / "ex", "--force", cwd=tmp_path)
    assert rc == 0 and edited.read_bytes() == (data / "paper-example-1.json").read_bytes(), se
    rc, so, se = run("localize", "ex/paper-example-4.json", "--levels", "0.5", cwd=tmp_path)
    assert rc == 0 and "on 14 robots, 1 level\n" in so and "truth inside" in so, so + se
    (tmp_path / "file").write_text("")
    rc, so, se = run("examples", tmp_path / "file" / "ex")
    assert rc == 2 and se.startswith("fuzzloc: error: ") and "Traceback" not in se, se


def test_warm_compiles_or_loads_everything():
    rc, so, se = run("warm")
    assert rc == 0 and so.startswith("fuzzloc ready in "), so + se


def test_a_bad_kernels_variable_is_one_line_and_exit_2(tmp_path):
    """Once an ImportError traceback, and exit status 1 (which means "some level is empty")."""
    rc, so, se = run("localize", ROOT / "examples" / "paper-example-1.json", env={"FUZZLOC_KERNELS": "bogus"})
    assert rc == 2 and "Traceback" not in se, se
    assert se == "fuzzloc: error: FUZZLOC_KERNELS='bogus': expected 'crival' or 'numpy'\n", se  # no import warning above it
    p = subprocess.run([sys.executable, "-c", "import fuzzloc; print(fuzzloc.IntervalArray(1.0, 2.0).hi)"],
                       capture_output=True, text=True, env={**os.environ, "FUZZLOC_KERNELS": "bogus"})
    assert p.returncode == 0 and p.stdout == "2.0\n" and "expected 'crival' or 'numpy'; using the default" in p.stderr


def test_quiet_prints_nothing_but_errors_in_every_command(tmp_path):
    """``track -q`` once printed its whole report, and ``plot`` had no ``-q``."""
    m, res = tmp_path / "m.json", tmp_path / "r.json"
    assert run("simulate", "-n", "3", "--steps", "4", "--dt", "0.5", "--seed", "2", "--out", m, "-q")[1:] == ("", "")
    assert run("track", m, "-q") == (0, "", "")
    assert run("localize", ROOT / "examples" / "paper-example-4.json", "--levels", "0.5", "--out", res, "-q") == (0, "", "")
    assert run("plot", res, "--out", tmp_path / "g.png", "-q") == (0, "", "")
    assert (tmp_path / "g.png").stat().st_size > 0


def test_no_progress_line_in_a_redirected_stderr(tmp_path):
    """The ``\\r`` progress updates went into logs and captured output; now only to a terminal."""
    sc = fuzzloc.simulate(40, seed=3, measure=["azimuth", "distance"])
    fuzzloc.save_scenario(sc, tmp_path / "g.json")
    rc, so, se = run("localize", tmp_path / "g.json", "--engine", "reference", "--levels", "0.2")
    assert rc == 0 and "\r" not in se and "sweep " not in se, se


def test_a_track_file_given_to_plot_points_to_track_plot(tmp_path):
    m, t = tmp_path / "m.json", tmp_path / "t.json"
    run("simulate", "-n", "3", "--steps", "4", "--dt", "0.5", "--seed", "2", "--out", m, "-q")
    assert run("track", m, "--out", t, "-q")[0] == 0
    rc, so, se = run("plot", t, "--out", tmp_path / "g.png")
    assert rc == 2 and "fuzzloc track --plot FILE" in se and "--animate" in se, se


def test_angles_given_in_degrees_are_warned_about(tmp_path):
    """A scenario in degrees (90 for a quarter turn) ran silently, as 90 radians."""
    deg = {"format": "fuzzloc-scenario/1", "n": 2,
           "azimuth": [[0, {"tfn": [89, 90, 91]}], [{"tfn": [269, 270, 271]}, 0]],
           "distance": [[0, {"tfn": [9, 10, 11]}], [{"tfn": [9, 10, 11]}, 0]]}
    p = tmp_path / "deg.json"
    p.write_text(json.dumps(deg))
    rc, so, se = run("localize", p, "--levels", "0.5", "-q")
    assert f"fuzzloc: warning: {p}: azimuth[0][1]: its cut at r = 0.5 lies beyond two turns (4π) (as 1 other" in se, se
    assert "angles are in radians" in se and se.count("\n") == 1
    sc = fuzzloc.simulate(4, seed=1)
    with pytest.warns(fuzzloc.errors.AngleUnitWarning, match="angles are in radians"):
        sc2 = fuzzloc.load_scenario(p)
        fuzzloc.localize(sc2, levels=[0.5])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")  # angles within two turns (unwrapped bearings too): nothing to say
        fuzzloc.localize(sc, levels=[0.5])
        unwrapped = fuzzloc.simulate(4, seed=1, measure=["bearing"])
        for i, j in zip(*np.nonzero(unwrapped.bearing != None)):  # noqa: E711 (object array)
            b = unwrapped.bearing[i, j]
            if i != j:  # one more turn (within two): still no warning
                unwrapped.bearing[i, j] = fuzzloc.gfn(b.params[0] + 2 * np.pi, *b.params[1:])
        fuzzloc.localize(unwrapped, levels=[0.5])


def test_a_bearings_only_group_says_why_it_is_unbounded(tmp_path):
    """It once printed "mean position box half-perimeter 0" (the reference's point box) beside 4
    unbounded robots."""
    sc = fuzzloc.simulate(5, seed=0, measure=["bearing"])
    fuzzloc.save_scenario(sc, tmp_path / "b.json")
    rc, so, se = run("localize", tmp_path / "b.json", "--levels", "0.2")
    assert rc == 0 and "half-perimeter" not in so, so
    assert "r = 0.2: ok, 4 robot(s) unbounded (no distance measured: angles alone fix no scale)" in so, so


def test_the_compile_notice_follows_numbas_cache(tmp_path, capsys):
    """The first ``track`` after an install compiled for 35 s and reported it as its own time."""
    from fuzzloc.cli_common import compile_notice
    from fuzzloc.jit_cache import cached

    (tmp_path / "tiny_kernel.py").write_text("from numba import njit\n\n@njit(cache=True)\ndef twice(x):\n    return 2 * x\n")
    code = ("import sys; sys.path.insert(0, sys.argv[1]); import tiny_kernel as t; from fuzzloc.jit_cache import cached; "
            "before = cached(t.twice); t.twice(1.0); print(before, cached(t.twice))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    p = subprocess.run([sys.executable, "-c", code, str(tmp_path)], capture_output=True, text=True, env=env, timeout=120)
    assert p.stdout.split() == ["False", "True"], p.stdout + p.stderr
    assert cached(print) is None  # not a numba function: unknown, never a notice
    for state, shown in ((False, True), (True, False), (None, False)):
        compile_notice(False, "the tracking kernels", state)
        err = capsys.readouterr().err
        assert ("compiling the tracking kernels into numba's cache" in err) == shown, err
    compile_notice(True, "the engine", False)
    assert capsys.readouterr().err == ""


def test_a_folder_named_coverage_in_the_working_folder_is_harmless(tmp_path):
    """A hunt as a new user: after ``fuzzloc campaign ... --out coverage`` every Python started in
    that folder crashed inside numba (it imports ``coverage``, and found the plain folder)."""
    (tmp_path / "coverage").mkdir()
    code = ("import fuzzloc, sys; fuzzloc.localize(fuzzloc.simulate(3, seed=1), levels=[0.5]); "
            "import coverage; print('ok', sys.modules['coverage'].__spec__.origin)")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    # the name given back afterwards: the folder (a namespace package), or a coverage tool installed here
    assert p.returncode == 0 and p.stdout.startswith("ok "), p.stderr
    rc, so, se = run("simulate", "-n", "3", "--out", tmp_path / "s.json", "-q", cwd=tmp_path)  # python -m fuzzloc
    assert rc == 0, se
