"""``fuzzloc localize`` and ``fuzzloc contract`` run as the console command leave by
``os._exit`` once their output is flushed (``fuzzloc.cli._Commands.QUICK_EXIT``): nothing they
print or write may be lost, and the exit status is the command's."""

from __future__ import annotations

import json
import os
import pathlib
import re
import subprocess
import sys

import pytest
from click.testing import CliRunner

from fuzzloc.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLE = str(ROOT / "examples" / "paper-example-4.json")


def _console(*args):
    """The command in a process of its own (``python -m fuzzloc.cli`` calls ``main()``, as the
    ``fuzzloc`` script does), its output piped (block-buffered: a lost buffer would show)."""
    return subprocess.run([sys.executable, "-m", "fuzzloc.cli", *args], capture_output=True, text=True, cwd=ROOT)


def _same(report, out):
    """The report with its output file and its run time taken out."""
    return re.sub(r"\d+\.\d+ s\b", "T s", report.replace(str(out), "OUT"))


@pytest.mark.parametrize("command", ["localize", "contract"])
def test_the_console_command_prints_and_writes_what_the_in_process_one_does(tmp_path, command):
    here, there = tmp_path / "here.json", tmp_path / "there.json"
    r = CliRunner().invoke(main, [command, EXAMPLE, "--levels", "0.2,0.6,1", "--out", str(here)])
    p = _console(command, EXAMPLE, "--levels", "0.2,0.6,1", "--out", str(there))
    assert p.returncode == r.exit_code and r.exit_code in (0, 1), (p.stderr, r.output)
    assert _same(p.stdout, there) == _same(r.stdout, here)
    a, b = json.loads(there.read_text()), json.loads(here.read_text())
    a.pop("seconds"), b.pop("seconds")
    assert a == b


def test_bad_input_still_exits_2_with_its_message():
    p = _console("localize", str(ROOT / "examples" / "no-such-file.json"))
    assert p.returncode == 2
    assert "no-such-file.json" in p.stderr and "Traceback" not in p.stderr


def test_main_called_from_python_with_its_arguments_returns_by_systemexit():
    code = ("import fuzzloc.cli as c\n"
            "try:\n"
            f"    c.main(['localize', {EXAMPLE!r}, '-q', '--levels', '0.2'])\n"
            "except SystemExit as exc:\n"
            "    print('returned', exc.code)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert p.returncode == 0 and p.stdout.split() == ["returned", "0"], (p.stdout, p.stderr)


@pytest.mark.parametrize("closed", [1, 2])
def test_a_command_started_with_stdout_or_stderr_closed_ends_well(tmp_path, closed):
    # Started with that descriptor closed (``>&-``), Python has None for the stream.
    out = tmp_path / "r.json"
    keep = {1: {"stderr": subprocess.PIPE}, 2: {"stdout": subprocess.PIPE}}[closed]
    p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "contract", EXAMPLE, "--levels", "0.2", "--out", str(out)],
                       cwd=ROOT, preexec_fn=lambda: os.close(closed), **keep)
    assert p.returncode == 0, p
    # the open stream may stay empty (a quick run prints no progress): check what was captured
    assert all(b"Traceback" not in stream for stream in (p.stdout, p.stderr) if stream is not None)
    assert json.loads(out.read_text())["levels"] == [0.2]
