"""``fuzzloc localize --plot`` draws its figure in a process started before the fixed point
(``fuzzloc.figure_process``); where that process cannot start or fails, the figure is drawn
in-process, with the same file and the same messages."""

from __future__ import annotations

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


def _localize(*args):
    return CliRunner().invoke(main, ["localize", EXAMPLE, "--paving-depth", "1", *args])


def _pixels(path):
    from matplotlib import image

    return image.imread(path)


@pytest.fixture(scope="module")
def in_process_figure(tmp_path_factory):
    """The figure drawn in this process (no figure process), to compare with."""
    path = tmp_path_factory.mktemp("fig") / "here.png"
    mp = pytest.MonkeyPatch()
    mp.setattr(figure_process, "_command", lambda: ["/nonexistent/python"])  # Popen raises OSError
    try:
        r = _localize("--plot", str(path))
    finally:
        mp.undo()
    assert r.exit_code in (0, 1), r.output
    assert path.read_bytes()[:8] == PNG
    return path


def test_the_process_draws_the_same_figure_as_this_process(tmp_path, in_process_figure):
    path = tmp_path / "there.png"
    r = _localize("--plot", str(path))
    assert r.exit_code in (0, 1), r.output
    assert f"wrote {path}" in r.output
    np.testing.assert_array_equal(_pixels(path), _pixels(in_process_figure))


def test_a_process_that_fails_leaves_the_figure_to_this_one(tmp_path, monkeypatch, in_process_figure):
    # It dies before it answers (a crash, a missing module there): no traceback, same figure.
    monkeypatch.setattr(figure_process, "_command", lambda: [sys.executable, "-c", "import sys; sys.exit(3)"])
    path = tmp_path / "fallback.png"
    r = _localize("--plot", str(path))
    assert r.exit_code in (0, 1), r.output
    assert "Traceback" not in r.output
    np.testing.assert_array_equal(_pixels(path), _pixels(in_process_figure))


def test_a_figure_that_cannot_be_written_is_reported_with_its_file(tmp_path):
    path = tmp_path / "missing-folder" / "g.png"
    r = _localize("--plot", str(path))
    assert r.exit_code == 2
    assert f"{path}: cannot write the figure" in r.output
    assert "Traceback" not in r.output


def test_leaving_the_block_ends_the_process_without_a_result():
    with FigureProcess() as figure:
        assert figure._proc.poll() is None  # importing matplotlib
    assert figure._proc.poll() is not None
    # Bad input with --plot: the command fails at once, as without a figure.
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
