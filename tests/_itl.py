"""A small reader of ITF1788 ``.itl`` test-vector files (IEEE Std 1788-2015 interval tests).

Only what the rigor tests need: ``testcase NAME { op arg... = result... [signal X]; }`` in
Polish prefix notation, block and line comments, interval literals ``[lo, hi]``, ``[x]``,
``[empty]``, ``[entire]``, ``[nai]`` with an optional decoration suffix (``_com`` ...),
numbers (decimal, C99 hex, ``[+-]infinity``, ``NaN``), lists ``{a, b}``, booleans, words
and strings. A decimal bound is read as the nearest double (``float``), a hex bound exactly
(``float.fromhex``), as the framework's C and Octave plugins read them.

A statement whose tokens cannot be read is kept with ``error`` set (never silently dropped):
a caller can insist that the operations it runs have none.
"""

from __future__ import annotations

import bisect
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["Interval", "Vector", "parse_text", "parse_file", "parse_dir", "read_number"]


@dataclass(frozen=True)
class Interval:
    """A bare interval literal: ``(lo, hi)`` doubles, ``(nan, nan)`` for the empty set."""

    lo: float
    hi: float
    decoration: str | None = None  # "com", "dac", "def", "trv", "ill" or None
    nai: bool = False

    @property
    def empty(self) -> bool:
        return math.isnan(self.lo)

    @property
    def bounds(self) -> tuple[float, float]:
        return self.lo, self.hi


@dataclass
class Vector:
    """One test statement: ``op args = expected``."""

    file: str
    testcase: str
    line: int
    op: str
    args: list = field(default_factory=list)
    expected: list = field(default_factory=list)
    signal: str | None = None
    text: str = ""
    error: str | None = None

    @property
    def decorated(self) -> bool:
        """Whether any operand or result is decorated or NaI (the bare-interval tests skip these)."""
        return any(isinstance(v, Interval) and (v.decoration is not None or v.nai) for v in self.args + self.expected)

    def where(self) -> str:
        return f"{self.file}:{self.line} ({self.testcase}): {self.text}"


_COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)
_TESTCASE = re.compile(r"testcase\s+([^\s{]+)\s*\{")
_TOKEN = re.compile(r'\[[^\]]*\](?:_[A-Za-z]+)?|"[^"]*"|\{[^}]*\}|[^\s\[\]"{}]+')
_DECORATIONS = {"com", "dac", "def", "trv", "ill"}


def read_number(text: str) -> float:
    """A decimal, hex or infinity literal as a double (ValueError if it is none of these)."""
    t = text.strip()
    low = t.lower()
    sign = -1.0 if low.startswith("-") else 1.0
    body = low.lstrip("+-")
    if body in ("infinity", "inf"):
        return sign * math.inf
    if body == "nan":
        return math.nan
    if body.startswith("0x"):
        return float.fromhex(t)
    if not re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?", low):
        raise ValueError(f"not a number literal: {text!r}")
    return float(t)


def _interval(token: str) -> Interval:
    m = re.fullmatch(r"\[([^\]]*)\](?:_([A-Za-z]+))?", token)
    if m is None:
        raise ValueError(f"not an interval literal: {token!r}")
    inside, deco = m.group(1).strip(), m.group(2)
    if deco is not None and deco not in _DECORATIONS:
        raise ValueError(f"unknown decoration in {token!r}")
    word = inside.lower()
    if word == "empty":
        return Interval(math.nan, math.nan, deco)
    if word == "entire":
        return Interval(-math.inf, math.inf, deco)
    if word == "nai":
        return Interval(math.nan, math.nan, deco, nai=True)
    parts = [p.strip() for p in inside.split(",")]
    if len(parts) == 1:
        parts = parts * 2
    if len(parts) != 2 or not all(parts):
        raise ValueError(f"bad interval literal: {token!r}")
    lo, hi = read_number(parts[0]), read_number(parts[1])
    if not (lo <= hi) or lo == math.inf or hi == -math.inf:
        raise ValueError(f"not a valid interval: {token!r}")
    return Interval(lo, hi, deco)


def _value(token: str):
    if token.startswith("["):
        return _interval(token)
    if token.startswith('"'):
        return token[1:-1]
    if token.startswith("{"):  # a list of numbers (the reduction operations)
        return [read_number(t) for t in token[1:-1].split(",")]
    if token.lower() in ("true", "false"):
        return token.lower() == "true"
    if re.fullmatch(r"[A-Za-z_]\w*", token) and token.lower() not in ("infinity", "inf", "nan"):
        return token  # a word result, e.g. overlap's "starts"
    return read_number(token)


def _statement(text: str, file: str, testcase: str, line: int) -> Vector | None:
    flat = " ".join(text.split())
    if not flat:
        return None
    tokens = _TOKEN.findall(flat)
    vec = Vector(file=file, testcase=testcase, line=line, op=tokens[0] if tokens else "", text=flat)
    try:
        if "=" not in tokens:
            raise ValueError("no '='")
        eq = tokens.index("=")
        rhs = tokens[eq + 1:]
        if "signal" in rhs:
            s = rhs.index("signal")
            vec.signal = " ".join(rhs[s + 1:]) or None
            rhs = rhs[:s]
        vec.args = [_value(t) for t in tokens[1:eq]]
        vec.expected = [_value(t) for t in rhs]
    except (ValueError, IndexError) as exc:
        vec.error = str(exc)
    return vec


def _closing_brace(text: str, start: int) -> int:
    """The index of the ``}`` closing the block that starts at ``start`` (strings skipped)."""
    depth, i, in_string = 1, start, False
    while i < len(text):
        c = text[i]
        if c == '"':
            in_string = not in_string
        elif not in_string and c == "{":
            depth += 1
        elif not in_string and c == "}":
            depth -= 1
            if depth == 0:
                return i
        i += 1
    raise ValueError(f"unclosed testcase block at offset {start}")


def parse_text(text: str, file: str = "<text>") -> list[Vector]:
    """Every statement of every testcase of an ``.itl`` text, in order."""
    # Blank the comments but keep their newlines, so that line numbers stay right.
    text = _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") or " ", text)
    newlines = [i for i, c in enumerate(text) if c == "\n"]
    out = []
    for case in _TESTCASE.finditer(text):
        name, offset = case.group(1), case.end()
        body = text[offset:_closing_brace(text, offset)]
        pos = 0
        for chunk in body.split(";"):
            start = offset + pos + (len(chunk) - len(chunk.lstrip()))
            pos += len(chunk) + 1
            vec = _statement(chunk, file, name, bisect.bisect_left(newlines, start) + 1)
            if vec is not None:
                out.append(vec)
    return out


def parse_file(path) -> list[Vector]:
    path = Path(path)
    return parse_text(path.read_text(encoding="utf-8"), path.name)


def parse_dir(folder) -> list[Vector]:
    """The vectors of every ``.itl`` file in ``folder`` (sorted by file name)."""
    out = []
    for path in sorted(Path(folder).glob("*.itl")):
        out.extend(parse_file(path))
    return out
