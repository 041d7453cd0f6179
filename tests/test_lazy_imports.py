"""``import fuzzloc`` and the command line import only what is used: numba (the compiled
engine) with the first fixed point, motion files, campaigns and tracking on first use,
matplotlib only for a figure (and never pyplot); the names imported late are the same
objects as before."""

from __future__ import annotations

import json
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
LATE = ("numba", "fuzzloc.engine", "fuzzloc.track", "fuzzloc.io.motion", "fuzzloc.campaign", "fuzzloc.simulate_motion",
        "matplotlib")


def _python(code: str) -> str:
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip().splitlines()[-1]


def _loaded(names) -> str:
    return f"import sys, json; print(json.dumps(sorted(m for m in {list(names)!r} if m in sys.modules)))"


def test_import_fuzzloc_and_its_cli_load_no_engine_tracking_or_figures():
    assert json.loads(_python("import fuzzloc; " + _loaded(LATE))) == []
    # `fuzzloc import`, `track`, `warm` and `examples` are loaded when named.
    late_commands = LATE + ("fuzzloc.cli_import", "fuzzloc.cli_track", "fuzzloc.cli_setup")
    assert json.loads(_python("import fuzzloc.cli; " + _loaded(late_commands))) == []
    code = ("import fuzzloc.cli as c, click; ctx = click.Context(c.main); "
            "print(sorted(c.main.list_commands(ctx)), c.main.get_command(ctx, 'track').name)")
    assert _python(code) == str(sorted(["campaign", "contract", "demo", "examples", "import", "localize", "plot", "simulate", "track", "warm"])) + " track"


def test_the_names_imported_late_are_the_functions_and_the_packages():
    code = ("import types, fuzzloc\n"
            "import fuzzloc.track, fuzzloc.simulate_motion  # the submodules first: the names stay the functions\n"
            "from fuzzloc.track import track\n"
            "from fuzzloc.simulate_motion import simulate_motion\n"
            "from fuzzloc.io.motion import Motion\nfrom fuzzloc.io.motion_read import load_motion\n"
            "from fuzzloc.campaign import run_campaign\n"
            "ok = [fuzzloc.track is track, fuzzloc.simulate_motion is simulate_motion, fuzzloc.Motion is Motion,\n"
            "      fuzzloc.load_motion is load_motion, fuzzloc.run_campaign is run_campaign,\n"
            "      isinstance(fuzzloc.campaign, types.ModuleType), callable(fuzzloc.track),\n"
            "      all(hasattr(fuzzloc, n) for n in fuzzloc.__all__), set(fuzzloc.__all__) <= set(dir(fuzzloc))]\n"
            "print(ok)")
    assert _python(code) == str([True] * 9)
    # Accessed first through the package: the same objects.
    code = ("import fuzzloc\nt, m = fuzzloc.track, fuzzloc.Motion\nimport fuzzloc.track\n"
            "from fuzzloc.track import track\nfrom fuzzloc.io.motion import Motion\n"
            "print([t is track is fuzzloc.track, m is Motion])")
    assert _python(code) == str([True, True])
    assert "has no attribute 'nothing'" in subprocess.run(
        [sys.executable, "-c", "import fuzzloc; fuzzloc.nothing"], capture_output=True, text=True).stderr


def test_localize_with_a_figure_draws_it_in_its_own_process(tmp_path):
    # The figure's process imports matplotlib (never pyplot) while this one solves; this
    # one imports neither, and still has its PNG.
    fig = tmp_path / "g.png"
    code = ("import sys, json, fuzzloc.cli as cli\n"
            "try:\n"
            f"    cli.main(['localize', 'examples/paper-example-4.json', '-q', '--plot', {str(fig)!r}, '--paving-depth', '1'])\n"
            "except SystemExit:\n"
            "    pass\n"
            "print(json.dumps([m in sys.modules for m in ('matplotlib', 'matplotlib.pyplot', 'fuzzloc.track', 'fuzzloc.campaign')]))")
    assert json.loads(_python(code)) == [False, False, False, False]
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_stand_in_assigned_to_a_late_name_replaces_it(monkeypatch):
    import fuzzloc
    from fuzzloc.track import track

    monkeypatch.setattr(fuzzloc, "track", len)
    assert fuzzloc.track is len
    monkeypatch.undo()
    assert fuzzloc.track is track
