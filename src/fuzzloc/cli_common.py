"""What every ``fuzzloc`` command shares: the exit statuses, the one-line failure, levels, JSON out."""

from __future__ import annotations

import math
import os
import re
import sys
import warnings

import click

from .errors import one_line
from .fileio import dumps, write_text

__all__ = ["EXIT_OK", "EXIT_EMPTY", "EXIT_BAD_INPUT", "fail", "parse_levels", "write_json", "not_the_input", "check_options",
           "number_text", "figure_path", "FiniteFloat", "progress_shown", "compile_notice", "one_line_warnings"]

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
    from .engine.parallel_warm import tell_cold_compiles

    tell_cold_compiles(False)  # this line instead of the library's (which --quiet could not silence)
    if not quiet and cached is False:
        click.echo(f"fuzzloc: compiling {what} into numba's cache: once after an install, up to a minute "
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


def number_text(text: str) -> bool:
    """Whether an option's text may be read as a number: Python's ``int()`` and ``float()`` also
    read ``1_0`` as 10, a typo refused here (as ``--levels`` refuses ``0_5``)."""
    return "_" not in text


def _short_options(token, names):
    """The options of one ``-abc`` token as ``(name, attached value or "")``, as click reads them:
    flags one letter each, and the first option taking a value takes the rest of the token."""
    out = []
    for k, letter in enumerate(token[1:], start=1):
        name = "-" + letter
        if name not in names:
            return out
        if not names[name][0].is_flag:
            return out + [(name, token[k + 1:])]
        out.append((name, ""))
    return out


def check_options(ctx, command, args) -> None:
    """One error line if ``args`` give an option of ``command`` twice, or a number with an
    underscore (:func:`number_text`). click would keep the last value of a repeat and drop the
    first without a word (``--constraints az --constraints dist`` would run ``dist`` alone); a
    flag may repeat itself, not its opposite (``--restart --no-restart``). For a group (``fuzzloc
    import``), its subcommand's options. Not while completing or with ``--help``."""
    if ctx.resilient_parsing or any(a in ctx.help_option_names for a in args):
        return
    if isinstance(command, click.Group):
        name = next((a for a in args if not a.startswith("-")), None)
        sub = command.get_command(ctx, name) if name is not None else None
        if sub is not None:
            check_options(ctx, sub, args[args.index(name) + 1:])
        return
    names = {}
    for p in command.params:
        if isinstance(p, click.Option) and not p.multiple and not p.count and not p.is_eager:
            names.update({o: (p, False) for o in p.opts})
            names.update({o: (p, True) for o in p.secondary_opts})
    seen, k = {}, 0
    while k < len(args) and args[k] != "--":
        token, k = args[k], k + 1
        given = ([tuple(token.split("=", 1)) if "=" in token else (token, "")] if token.startswith("--") else
                 _short_options(token, names) if token.startswith("-") and len(token) > 1 else [])
        for name, value in given:
            if name not in names:
                continue
            if not value and not names[name][0].is_flag and k < len(args):
                value, k = args[k], k + 1
            _seen_once(seen, name, value, *names[name])


def _seen_once(seen, token, value, param, negated):
    """:func:`check_options` for one option as given: ``seen`` maps what was given before."""
    first = seen.setdefault(param.name, (token, negated))
    if param.is_flag:
        if first[1] != negated:
            fail(f"{first[0]} and {token}: give one of them")
        return
    if first != (token, negated) or seen.get("_" + param.name):
        fail(f"{token}: given twice{'' if first[0] == token else f' (also as {first[0]})'} (one value is used): "
             "give it once")
    seen["_" + param.name] = True
    if not number_text(value) and isinstance(param.type, (click.types.IntParamType, click.types.FloatParamType)):
        fail(f"{token}: {value!r} is not a number (an underscore: a typo?)")


def not_the_input(source, *outputs):
    """One error line if an output option is given an empty name, names the input file ``source``
    itself (it would be overwritten), or names the file of another output option (one would
    overwrite the other): ``outputs`` are ``(option, path)`` pairs, ``path`` None when not given."""
    given = [(option, str(path)) for option, path in outputs if path is not None]
    for k, (option, path) in enumerate(given):
        if not path.strip():
            fail(f"{option}: an empty file name")
        if source is not None and _same_file(path, source):
            fail(f"{option} {path}: is the input file {source} itself (it would be overwritten)")
        other = next((o for o, p in given[:k] if _same_file(path, p)), None)
        if other is not None:
            fail(f"{option} {path}: is also the {other} file (one would overwrite the other)")


def _same_file(a, b) -> bool:
    """Whether paths ``a`` and ``b`` name one file (the same path, or one existing file)."""
    if os.path.abspath(a) == os.path.abspath(b):
        return True
    return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)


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
