"""``fuzzloc localize --plot`` draws its figure in a process started before the fixed point
(``fuzzloc.figure_process``: a fork on Linux, a new interpreter elsewhere), which builds the
figure's frame while this process computes the pavings; where that process cannot start or
fails, the figure is drawn in-process, with the same file and the same messages."""

from __future__ import annotations

import os
import pathlib
import sys

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzloc import figure_process
from fuzzloc.cli import main
from fuzzloc.figure_process import FigureProcess

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = str(ROOT / "examples" / "paper-example-4.json")
PNG = b"\x89PNG\r\n\x1a\n"
#: how the process starts: a fork of this one, or a new interpreter
MODES = ["fork", "spawn"] if figure_process._can_fork() else ["spawn"]


def _localize(*args):
    return CliRunner().invoke(main, ["localize", EXAMPLE, "--paving-depth", "1", *args])


def _pixels(path):
    from matplotlib import image

    return image.imread(path)


def _mode(monkeypatch, mode):
    monkeypatch.setattr(figure_process, "_can_fork", lambda: mode == "fork")


@pytest.fixture(scope="module")
def in_process_figure(tmp_path_factory):
    """The figure drawn in this process (no figure process), to compare with."""
    path = tmp_path_factory.mktemp("fig") / "here.png"
    mp = pytest.MonkeyPatch()
    _mode(mp, "spawn")
    mp.setattr(figure_process, "_command", lambda: ["/nonexistent/python"])  # Popen raises OSError
    try:
        r = _localize("--plot", str(path))
    finally:
        mp.undo()
    assert r.exit_code in (0, 1), r.output
    assert path.read_bytes()[:8] == PNG
    return path


@pytest.mark.parametrize("mode", MODES)
def test_the_process_draws_the_same_figure_as_this_process(tmp_path, monkeypatch, in_process_figure, mode):
    _mode(monkeypatch, mode)
    drawn = []
    draw = FigureProcess.draw
    monkeypatch.setattr(FigureProcess, "draw", lambda self, *a: drawn.append(draw(self, *a)) or drawn[-1])
    path = tmp_path / "there.png"
    r = _localize("--plot", str(path))
    assert r.exit_code in (0, 1), r.output
    assert f"wrote {path}" in r.output
    assert drawn and drawn[0][0], drawn  # the process drew it, not this one
    np.testing.assert_array_equal(_pixels(path), _pixels(in_process_figure))


def _dies_before_the_result():
    os._exit(3)


def _dies_with_the_result(fd):
    figure_process._receive(fd)  # the result, not the boxes
    os._exit(3)


def _assert_drawn_here(path, in_process_figure):
    """``localize --plot path`` ends well, without a traceback, with the in-process figure."""
    r = _localize("--plot", str(path))
    assert r.exit_code in (0, 1), r.output
    assert "Traceback" not in r.output
    np.testing.assert_array_equal(_pixels(path), _pixels(in_process_figure))


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("when", ["before the result", "with the result"])
def test_a_process_that_fails_leaves_the_figure_to_this_one(tmp_path, monkeypatch, in_process_figure, mode, when):
    # It dies before it answers (a crash, a missing module there): no traceback, same figure.
    _mode(monkeypatch, mode)
    if mode == "spawn":
        code = "import sys; sys.exit(3)" if when == "before the result" else \
            "import os; from fuzzloc.figure_process import _receive; _receive(0); os._exit(3)"
        monkeypatch.setattr(figure_process, "_command", lambda: [sys.executable, "-c", code])
    elif when == "before the result":  # the forked process runs this module's functions as they are now
        monkeypatch.setattr(figure_process, "_prepare", _dies_before_the_result)
    else:
        monkeypatch.setattr(figure_process, "_answer", _dies_with_the_result)
    _assert_drawn_here(tmp_path / "fallback.png", in_process_figure)


def _hangs(fd):
    import time

    time.sleep(600)


@pytest.mark.parametrize("mode", MODES)
def test_a_process_that_hangs_is_killed_and_the_figure_drawn_here(tmp_path, monkeypatch, in_process_figure, mode):
    _mode(monkeypatch, mode)
    monkeypatch.setattr(figure_process, "DRAW_TIMEOUT_S", 1.0)
    if mode == "spawn":
        monkeypatch.setattr(figure_process, "_command", lambda: [sys.executable, "-c", "import time; time.sleep(600)"])
    else:  # the forked process runs this module's functions as they are now
        monkeypatch.setattr(figure_process, "_answer", _hangs)
    _assert_drawn_here(tmp_path / "after-the-timeout.png", in_process_figure)


@pytest.mark.parametrize("mode", MODES)
def test_a_figure_that_cannot_be_written_is_reported_with_its_file(tmp_path, monkeypatch, mode):
    _mode(monkeypatch, mode)
    path = tmp_path / "missing-folder" / "g.png"
    r = _localize("--plot", str(path))
    assert r.exit_code == 2
    assert f"{path}: cannot write the figure" in r.output
    assert "Traceback" not in r.output


def _running(figure):
    if figure._pid is not None:
        return os.waitpid(figure._pid, os.WNOHANG) == (0, 0)
    return figure._proc.poll() is None


@pytest.mark.parametrize("mode", MODES)
def test_leaving_the_block_ends_the_process_without_a_result(monkeypatch, mode):
    with FigureProcess(fork=mode == "fork") as figure:
        pid, proc = figure._pid, figure._proc
        assert (pid if mode == "fork" else proc) is not None
        assert _running(figure)  # importing matplotlib
    assert figure._pid is None and figure._proc is None
    if mode == "fork":
        with pytest.raises(ChildProcessError):  # ended and reaped
            os.waitpid(pid, os.WNOHANG)
    else:
        assert proc.poll() is not None
    # Bad input with --plot: the command fails at once, as without a figure.
    _mode(monkeypatch, mode)
    r = CliRunner().invoke(main, ["localize", str(ROOT / "examples" / "no-such-file.json"), "--plot", "g.png"])
    assert r.exit_code == 2 and "no-such-file.json" in r.output


def test_a_membership_figure_that_cannot_be_written_is_reported_with_its_file(tmp_path):
    result = tmp_path / "r.json"
    r = CliRunner().invoke(main, ["localize", EXAMPLE, "-q", "--out", str(result)])
    assert result.exists(), r.output
    path = tmp_path / "missing-folder" / "m.png"
    r = CliRunner().invoke(main, ["plot", str(result), "--entry", "azimuth:0:2", "--out", str(path)])
    assert r.exit_code == 2
    assert f"{path}: cannot write the figure" in r.output
    assert "Traceback" not in r.output


def test_laying_the_texts_out_first_changes_no_pixel(tmp_path):
    # The process lays the frame's texts out while it waits for the boxes (plot.lay_out).
    from fuzzloc import localize, plot
    from fuzzloc.scenario_read import load_scenario

    res = localize(load_scenario(EXAMPLE), levels=(0.2, 0.6))
    boxes = plot.region_boxes(res, None, 2)
    paths = []
    for first in (False, True):
        frame = plot.localization_frame(res)
        if first:
            plot.lay_out(frame, plot.DPI)
        paths.append(tmp_path / f"{first}.png")
        assert plot.write_figure(plot.add_regions(frame, boxes), paths[-1]) is None
    np.testing.assert_array_equal(_pixels(paths[0]), _pixels(paths[1]))
