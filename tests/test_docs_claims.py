"""What the documents tell a user is true: their snippets run and give what they say, their links
and paths exist, the CLI's stated defaults are the library's, docs/api.md is the docstrings' own.

Each test reads the text of a document (README.md, docs/tutorial.md, docs/conventions.md,
examples/gallery/README.md), so that an edit of the text or of the code that makes them disagree
fails here.
"""

from __future__ import annotations

import contextlib
import dataclasses
import importlib.util
import inspect
import io
import json
import os
import pathlib
import re
import shlex
import subprocess
import sys

import numpy as np
import pytest

import fuzzloc
from fuzzloc.result_file import parse_result
from fuzzloc.scenario_read import parse_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: the documents a user reads first (docs/benchmarks.md and docs/engine.md are measured reports)
DOCS = ["README.md", "docs/tutorial.md", "docs/api.md", "docs/conventions.md", "docs/reliability.md",
        "docs/campaigns.md", "docs/tracking.md", "docs/paper-notes.md", "examples/gallery/README.md"]


def _text(name: str) -> str:
    return (ROOT / name).read_text(encoding="utf-8")


def _blocks(name: str, lang: str) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```", _text(name), re.S | re.M)


# ------------------------------------------------------------------ snippets


def test_tutorial_snippets_run_and_give_what_their_comments_say(monkeypatch):
    monkeypatch.chdir(ROOT)  # the snippets name examples/... as from the repository
    blocks = _blocks("docs/tutorial.md", "python")
    assert len(blocks) == 5, "the tutorial's python blocks changed: update the checks below"
    ns: dict = {}
    exec(blocks[0], ns)
    assert repr(ns["a"].cut(0.2)) == "IntervalArray(-0.19999999999999996, 4.6000000000000005)"
    assert "IntervalArray(-0.19999999999999996, 4.6000000000000005)" in blocks[0]
    exec(blocks[1], ns)  # Example 1: C_sym(tfn(-1, 3, 5)) = tfn(1, 3, 4), Table 1
    s21, want = ns["res"].matrices["matrix"].cuts[:, 1, 0], fuzzloc.tfn(1, 3, 4).cut(np.linspace(0, 1, 6))
    assert np.allclose(s21.lo, want.lo, atol=1e-12) and np.allclose(s21.hi, want.hi, atol=1e-12)
    exec(blocks[2], ns)  # Example 2: alpha_13's lower side cut, r = 1 empty
    res = ns["res"]
    after, before = res.matrices["azimuth"].cuts[:4, 0, 2], res.initial["azimuth"].cuts[:4, 0, 2]
    assert (after.lo > before.lo).all() and (after.hi == before.hi).all()
    assert res.status == ["ok"] * 4 + ["empty"] and res.consistency == 0.8
    exec(blocks[3], ns)  # Example 3: (L, n) boxes, robot 0 at the origin
    res = ns["res"]
    assert res.poses["x"].cuts.shape == (5, 4) and res.reference == 0 and res.frame == "world"
    assert res.poses["x"].cuts.lo[0, 0] == res.poses["x"].cuts.hi[0, 0] == 0.0
    exec(blocks[4], ns)  # Example 5: bearings, the reference frame of robot 0
    res = ns["res"]
    assert res.frame == "reference" and res.reference == 0 and res.poses["heading"].cuts.shape == (4, 10)
    assert res.truth_kept().all()


def test_readme_snippet_runs_and_prints_what_it_says(monkeypatch):
    monkeypatch.chdir(ROOT)
    (block,) = _blocks("README.md", "python")
    out = io.StringIO()
    ns: dict = {}
    with contextlib.redirect_stdout(out):
        exec(block, ns)
    res = ns["res"]
    assert ns["sc"].n == 14 and set(ns["sc"].kinds) == {"azimuth", "distance"}  # "14 robots, fuzzy azimuths and distances"
    assert isinstance(res.poses["x"].cuts.lo, np.ndarray) and res.poses["x"].cuts.lo.shape == (4, 14)
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("['ok', 'ok', 'ok', 'ok']")
    assert 0.0 <= float(lines[1]) <= 0.8  # a membership, at most the highest level computed


def _doc_commands() -> list[str]:
    """The ``fuzzloc ...`` lines of the README's and the tutorial's shell blocks (campaigns aside:
    thousands of groups)."""
    lines = []
    for name in ("README.md", "docs/tutorial.md"):
        for block in _blocks(name, "sh"):
            for line in block.splitlines():
                line = line.split("#")[0].strip()
                if line.startswith("fuzzloc ") and not line.startswith("fuzzloc campaign"):
                    lines.append(line)
    return lines


def test_the_documented_commands_run_with_the_exit_status_they_are_said_to_have(tmp_path):
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    commands = _doc_commands()
    assert len(commands) == 5, commands
    for line in commands:
        args = shlex.split(line)[1:]
        p = subprocess.run([sys.executable, "-m", "fuzzloc", *args], cwd=tmp_path, capture_output=True, text=True,
                           timeout=120)
        assert "Traceback" not in p.stderr, (line, p.stderr)
        if args[:2] == ["contract", "examples/paper-examples-2-3.json"]:
            # README: exit 1 when some level is empty; the report names the highest consistent level
            assert p.returncode == 1 and "measurements consistent up to r = 0.8" in p.stdout, (line, p.stdout)
        else:
            assert p.returncode == 0, (line, p.stdout, p.stderr)
        for flag in ("--out", "--plot"):
            if flag in args:
                assert (tmp_path / args[args.index(flag) + 1]).stat().st_size > 0, line


# ------------------------------------------------------------------ links and paths


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def _anchors(path: pathlib.Path) -> set[str]:
    return {_slug(h) for h in re.findall(r"^#+ (.*)$", path.read_text(encoding="utf-8"), re.M)}


@pytest.mark.parametrize("name", DOCS)
def test_links_and_named_paths_exist(name):
    here = (ROOT / name).parent
    text = _text(name)
    broken = []
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if re.match(r"\w+://", target):
            continue
        path, _, anchor = target.partition("#")
        file = (here / path).resolve() if path else ROOT / name
        if not file.exists():
            broken.append(target)
        elif anchor and file.suffix == ".md" and anchor not in _anchors(file):
            broken.append(target)
    # paths of the repository named in backquotes: `tests/test_x.py`, `examples/...`, `tools/...`
    for path in re.findall(r"`((?:tests|examples|tools|bench|docs|src)/[\w./-]*[\w/])`", text):
        if not (ROOT / path).exists():
            broken.append(path)
    assert not broken, f"{name}: links or paths that do not exist: {broken}"


def test_the_gallery_readme_lists_every_example():
    listed = set(re.findall(r"`(plot_\w+\.py)`", _text("examples/gallery/README.md")))
    there = {p.name for p in (ROOT / "examples" / "gallery").glob("plot_*.py")}
    assert listed == there


# ------------------------------------------------------------------ CLI defaults


def _option(command, name):
    return next(p for p in command.params if name in p.opts)


def test_the_cli_defaults_are_the_librarys():
    from fuzzloc.cli import main
    from fuzzloc.simulate_motion import simulate_motion
    from fuzzloc.solve import DEFAULT_LEVELS, contract

    solve = inspect.signature(contract).parameters
    for cmd in ("contract", "localize"):
        c = main.commands[cmd]
        assert tuple(float(v) for v in _option(c, "--levels").default.split(",")) == DEFAULT_LEVELS
        for opt, arg in (("--max-sweeps", "max_sweeps"), ("--max-robots", "max_robots"), ("--outliers", "outliers"),
                         ("--max-variants", "max_variants"), ("--engine", "engine")):
            assert _option(c, opt).default == solve[arg].default, (cmd, opt)
    sim = main.commands["simulate"]
    still = inspect.signature(fuzzloc.simulate).parameters
    for opt, arg in (("--seed", "seed"), ("--angle-spread", "angle_spread"),
                     ("--distance-spread", "distance_spread"), ("--truth-level", "truth_level"), ("--drop", "drop")):
        assert _option(sim, opt).default == still[arg].default, opt
    moving = inspect.signature(simulate_motion).parameters
    # the defaults the help states in its text: the simulators' own
    stated = {"--size": (still["size"], moving["size"]), "--measure": (still["measure"], moving["measure"]),
              "--family": (still["family"],), "--landmarks": (moving["landmarks"],), "--rate": (moving["rate"],), "--silent": (moving["silent"],)}
    for opt, params in stated.items():
        shown = re.search(r"\[default: ([^\]]*)\]", _option(sim, opt).help).group(1)
        values = [p.default for p in params]
        if opt == "--family":  # moving groups: tfn, as fuzzloc track's default level 0 needs
            assert shown.startswith(f"{values[0]}; with --steps: tfn,")
        elif opt == "--measure":
            assert shown == f"{','.join(values[0])}; with --steps: {','.join(values[1])}"
        elif opt == "--size":
            assert shown == f"{values[0]:g}; with --steps: {values[1]:g}"
        else:
            assert shown == f"{values[0]:g}", opt


def test_every_option_of_every_command_says_what_it_does():
    # README: "`fuzzloc CMD --help` documents every option"
    import click

    from fuzzloc.cli import main

    ctx = click.Context(main)
    silent = []
    for name in main.list_commands(ctx):
        command = main.get_command(ctx, name)
        subs = [command.get_command(ctx, s) for s in command.list_commands(ctx)] if isinstance(command, click.Group) else [command]
        for c in subs:
            silent += [f"{name} {c.name} {p.opts[0]}" for p in c.params
                       if isinstance(p, click.Option) and not p.help and "--help" not in p.opts]
    assert not silent, f"options without a help text: {silent}"


# ------------------------------------------------------------------ conventions


def test_the_default_reference_is_the_best_connected_robot():
    # docs/conventions.md, Robots and frames: the default reference is the best-connected robot
    # (the smallest index on a tie); entries edited through ``sc.azimuth`` and ``sc.distance``
    sc = fuzzloc.simulate(5, seed=2, measure=("azimuth", "distance"))
    for kind in ("azimuth", "distance"):
        getattr(sc, kind)[0, 1] = getattr(sc, kind)[1, 0] = None  # robots 0 and 1 lose 4 entries each
    res = fuzzloc.localize(sc, levels=(0.5,))
    assert res.reference == 2 and res.poses["x"].cuts.lo[0, 2] == res.poses["x"].cuts.hi[0, 2] == 0.0
    assert res.truth_kept().all()


@pytest.mark.parametrize("distance", [0.0, {"interval": [0, 1e-9]}])
def test_a_zero_distance_with_a_measured_direction(distance):
    # docs/conventions.md, Scenario files: where the robots may coincide, every direction is kept
    ms = [{"from": 0, "to": 1, "distance": distance, "azimuth": 0.5},
          {"from": 1, "to": 2, "distance": 2.0, "azimuth": 1.0}, {"from": 0, "to": 2, "distance": 2.0}]
    sc = parse_scenario({"format": "fuzzloc-scenario/1", "n": 3, "measurements": ms}, "zero.json")
    for engine in ("compiled", "reference"):
        res = fuzzloc.localize(sc, levels=(0.5, 1), engine=engine)
        assert res.status == ["ok"] * 2
        x, y = res.poses["x"].cuts, res.poses["y"].cuts  # robot 1 on robot 0 (the reference) when the 0 is crisp
        assert distance != 0.0 or (x.lo[:, 1] == 0).all() and (x.hi[:, 1] == 0).all() and (y.hi[:, 1] == 0).all()
    assert fuzzloc.contract(sc, levels=(0.5, 1)).status == ["ok"] * 2


GFN_BAD = {"gfn": [1, -1, 1]}  # its own parameters wrong


@pytest.mark.parametrize("data, named", [
    ({"distance": [[None, GFN_BAD, None], [None] * 3, [None]]}, "distance[2]: has 1 entries"),  # structure first
    ({"distance": [[None, -2.0, None], [GFN_BAD, None, None], [None] * 3]}, "distance[1][0]: gfn"),  # then parameters
    ({"measurements": [{"from": 0, "to": 1, "distance": GFN_BAD}, {"from": 0, "to": 9}]}, "measurements[1].to"),
    ({"measurements": [{"from": 0, "to": 1, "distance": -1.0}, {"from": 1, "to": 0, "distance": GFN_BAD}]},
     "measurements[1].distance: gfn"),
    ({"azimuth": [[None, {"interval": [0, 4]}, None], [None] * 3, [None] * 3],  # the first matrix first
      "distance": [[None, GFN_BAD, None], [None] * 3, [None]]}, "azimuth[0][1]: an angle entry wider than pi"),
    ({"distance": [[None, -2.0, None], [None] * 3, [None] * 3], "measurements": [{"from": 0, "to": 1, "azimuth": GFN_BAD}]},
     "distance[0][1]: a distance must not be below 0"),
])
def test_the_problem_named_among_several(data, named):
    # docs/conventions.md, Scenario files: which of several problems a file's error names
    with pytest.raises(fuzzloc.ScenarioError, match=re.escape(f"several.json: {named}")):
        parse_scenario({"format": "fuzzloc-scenario/1", "n": 3, **data}, "several.json")


def test_a_result_read_back_says_what_the_run_said(tmp_path):
    """A run stopped by its sweep limit read back as converged, and the file's truth_kept was dropped
    (truth_kept() answered None): both now come back as written."""
    res = fuzzloc.localize(fuzzloc.load_scenario(ROOT / "examples" / "paper-example-4.json"), levels=(0.5,), max_sweeps=1)
    assert not res.converged and res.truth_kept().tolist() == [True]
    path = tmp_path / "r.json"
    path.write_text(json.dumps(res.to_dict()))
    back = fuzzloc.load_result(path)
    assert back.converged is False and back.truth_kept().tolist() == [True]
    d = res.to_dict()
    d.pop("converged"), d.pop("truth_kept")  # a file without them: not known, nothing recorded
    back = parse_result(d)
    assert back.converged is None and back.truth_kept() is None and "converged" not in back.to_dict()
    with pytest.raises(fuzzloc.ResultError, match="converged: expected true or false, got 1"):
        parse_result({**d, "converged": 1}, "r.json")


def test_result_files_have_the_keys_the_conventions_name():
    for measure, heading in ((("azimuth", "distance"), set()), (("bearing", "distance"), {"heading"})):
        sc = fuzzloc.simulate(4, seed=1, measure=measure)
        d = fuzzloc.localize(sc, levels=(0.2, 0.5)).to_dict()
        assert set(d) == {"format", "levels", "constraints", "status", "sweeps", "converged", "seconds", "matrices", "poses",
                          "truth_kept"}
        assert d["format"] == "fuzzloc-result/1" and set(d["poses"]) == {"reference", "frame", "x", "y"} | heading
        assert set(d["matrices"]["distance"]) == {"lo", "hi"} and np.shape(d["matrices"]["distance"]["lo"]) == (2, 4, 4)


def test_the_motion_file_example_tracks_with_its_truth_inside(tmp_path):
    # docs/conventions.md, Moving groups: the example file is valid, consistent, and runs as it is
    (example,) = re.findall(r"^## Moving groups.*?^```json\n(.*?)^```", _text("docs/conventions.md"), re.S | re.M)
    (tmp_path / "run.json").write_text(example, encoding="utf-8")
    p = subprocess.run([sys.executable, "-m", "fuzzloc", "track", "run.json"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    levels = [line for line in p.stdout.splitlines() if line.strip().startswith("r = ")]
    assert len(levels) == 2 and all("2/2 steps ok" in line and "truth inside" in line for line in levels), p.stdout
    assert "LOST" not in p.stdout


# ------------------------------------------------------------------ the API reference


def test_api_md_is_the_docstrings_own():
    spec = importlib.util.spec_from_file_location("make_api_doc", ROOT / "tools" / "make_api_doc.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    assert tool.render() == _text("docs/api.md"), "docs/api.md is stale: run .venv/bin/python tools/make_api_doc.py"


def test_python_m_fuzzloc_is_the_command():
    p = subprocess.run([sys.executable, "-m", "fuzzloc", "--version"], capture_output=True, text=True,
                       env={**os.environ, "PYTHONWARNINGS": "ignore"}, timeout=60)
    assert p.returncode == 0 and p.stdout.startswith("fuzzloc, version"), p.stdout + p.stderr


def test_a_result_file_s_truth_record_is_checked_and_answered_only_for_itself():
    """A file's truth_kept answered for a result given another truth later (a bearings result, a
    truth without headings: "not checked", not the file's record); robots_outside on a read-back
    result was a TypeError; a record true on an empty level, or without poses, was taken as read."""
    sc = fuzzloc.simulate(4, seed=1, measure=("bearing", "distance"))
    d = fuzzloc.localize(sc, levels=(0.2, 0.5)).to_dict()
    d["truth_kept"] = [False, False]
    back = parse_result(d)
    assert back.truth_kept().tolist() == [False, False]
    with pytest.raises(ValueError, match="robots_outside: the result has no truth in its frame"):
        back.robots_outside(0)
    no_heading = fuzzloc.scenario.Truth(sc.truth.x, sc.truth.y, None)
    assert dataclasses.replace(back, truth=no_heading).truth_kept() is None
    with pytest.raises(fuzzloc.ResultError, match=r"truth_kept\[1\]: true on a level reported empty"):
        parse_result({**d, "status": ["ok", "empty"], "truth_kept": [True, True]}, "r.json")
    bare = {k: v for k, v in d.items() if k != "poses"}
    with pytest.raises(fuzzloc.ResultError, match="truth_kept: only with poses"):
        parse_result(bare, "r.json")
