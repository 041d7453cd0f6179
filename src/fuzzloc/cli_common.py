"""What every ``fuzzloc`` command shares: the exit statuses, the one-line failure, levels, JSON out."""

from __future__ import annotations

import math
import os
import re
import sys
import warnings

import click

from .errors import one_line
from .scenario import dumps, write_text

__all__ = ["EXIT_OK", "EXIT_EMPTY", "EXIT_BAD_INPUT", "fail", "parse_levels", "write_json", "figure_path", "FiniteFloat",
           "progress_shown", "compile_notice", "one_line_warnings"]

EXIT_OK, EXIT_EMPTY, EXIT_BAD_INPUT = 0, 1, 2


def fail(msg: str):
    """One line on stderr (``fuzzloc: error: ...``) and exit status 2 (bad input)."""
    click.echo(f"fuzzloc: error: {one_line(msg)}", err=True)
    sys.exit(EXIT_BAD_INPUT)


def only_with(option: str, needed: str, when: bool) -> None:
    """One error line if ``option`` was given on the command line but ``when`` (the option it
    serves, ``needed``, is absent) says it would be silently unused."""
    ctx = click.get_current_context()
    if when and ctx.get_parameter_source(option.lstrip("-").replace("-", "_")) == click.core.ParameterSource.COMMANDLINE:
        fail(f"{option}: only with {needed} (it would be unused)")


def progress_shown(quiet: bool) -> bool:
    """Whether a progress line goes to stderr: not with ``--quiet``, and only on a terminal (a log
    file or a pipe would keep every carriage-return update of the line)."""
    try:
        return not quiet and sys.stderr is not None and sys.stderr.isatty()
    except (AttributeError, ValueError):  # a replaced or closed stream
        return False


def compile_notice(quiet: bool, what: str, cached) -> None:
    """One line on stderr when numba is about to compile ``what`` (``cached`` is False: the first
    run after an install), so that a minute of compiling is not taken for the run's own time."""
    if not quiet and cached is False:
        click.echo(f"fuzzloc: compiling {what} into numba's cache: once after an install, about a minute "
                   "('fuzzloc warm' does it ahead)", err=True)


def one_line_warnings() -> None:
    """The library's warnings (an angle given in degrees, perhaps) as one line each on stderr,
    ``fuzzloc: warning: ...``, instead of Python's two lines with a source line."""
    def show(message, category, filename, lineno, file=None, line=None):
        click.echo(f"fuzzloc: warning: {one_line(str(message))}", err=True)

    warnings.showwarning = show


_DECIMAL = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")


def parse_levels(text: str) -> list:
    """The levels of ``--levels`` (comma-separated, in [0, 1], distinct), or one error line."""
    parts = [t.strip() for t in text.split(",")]
    if not any(parts):
        fail("--levels: no level given")
    if not all(_DECIMAL.fullmatch(t) for t in parts):  # float() would also take '0_5' (5.0), 'nan', 'inf'; '' a typo
        fail(f"--levels: expected comma-separated numbers in [0, 1], got {text!r}")
    levels = [float(t) + 0.0 for t in parts]  # + 0.0: -0 is 0
    # A level that is not 0 but reads as 0 (its digits are not all zeros): below the smallest double.
    tiny = next((t for t, r in zip(parts, levels) if r == 0.0 and any(c in "123456789" for c in re.split("[eE]", t)[0])), None)
    if tiny is not None:
        fail(f"--levels: {tiny} is below the smallest double: give 0 or a level of at least 5e-324")
    bad = [r for r in levels if not (0.0 <= r <= 1.0)]
    if bad:
        fail(f"--levels: {bad[0]} is outside [0, 1]")
    if len(set(levels)) != len(levels):
        fail("--levels: a level is repeated")
    return levels


def write_json(d, out_path):
    """``d`` as JSON into ``out_path``, or one error line."""
    text = dumps(d) + "\n"  # whole before the file is opened
    try:
        write_text(out_path, text)
    except OSError as exc:
        fail(f"{out_path}: cannot write ({exc.strerror})")


def figure_path(path, option: str, suffixes=(".png", ".svg")):
    """``path`` if it names a figure file of one of ``suffixes`` (checked before any work is done:
    a figure written under another name would be another format than the name says), or one
    error line."""
    if path is not None and os.path.splitext(str(path))[1].lower() not in suffixes:
        fail(f"{option}: {path}: expected a file name ending in {' or '.join(suffixes)}")
    return path


class FiniteFloat(click.FloatRange):
    """click's ``FloatRange`` that also refuses NaN (which passes every range comparison) and,
    unless ``allow_inf``, the infinities."""

    def __init__(self, *args, allow_inf: bool = False, **kwargs):
        super().__init__(*args, **kwargs)
        self.allow_inf = allow_inf

    def convert(self, value, param, ctx):
        rv = super().convert(value, param, ctx)
        if math.isnan(rv) or (math.isinf(rv) and not self.allow_inf):
            self.fail(f"{value!r} is not a finite number", param, ctx)
        return rv
