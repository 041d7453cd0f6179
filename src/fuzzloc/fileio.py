"""Text files out: JSON of numpy values, and a file written whole or not at all.

Every file fuzzloc writes (scenarios, motion files, results) is made as one text first, so that
a value JSON cannot hold (an object left in a scenario's ``meta``) fails before the file is
opened, and is then written in place, as ``open(path, "w")`` would (through links, to devices
and pipes such as ``/dev/stdout``, with the file's own permissions). A write that fails part way
(a full disk, a quota) removes what it wrote: no half file is left to read as a whole one.
"""

from __future__ import annotations

import json
import os

import numpy as np

__all__ = ["dumps", "write_text"]


def _json_value(value):
    """A numpy number or array (a seed from ``np.arange``, a spread in float32) as JSON can hold it."""
    if isinstance(value, (np.generic, np.ndarray)):
        return value.tolist()
    raise TypeError(f"{type(value).__name__} is not a JSON value: {value!r}")


def dumps(value, **kw) -> str:
    """``json.dumps`` of ``value``, numpy numbers and arrays written as plain ones."""
    return json.dumps(value, default=_json_value, **kw)


def write_text(path, text: str) -> None:
    """``text`` (UTF-8, lines ended by ``\n`` on every system) into the file ``path``; ``OSError`` if
    it cannot be written, and then no part of it is left in a regular file (emptied through a
    link, removed otherwise). Unbuffered: nothing is left to be written again at the close."""
    data = memoryview(text.encode("utf-8"))
    with open(path, "wb", buffering=0) as fh:
        try:
            while data:
                data = data[fh.write(data):]
        except OSError:
            if os.path.isfile(path):  # not a device, nor a pipe
                fh.truncate(0) if os.path.islink(path) else os.unlink(path)
            raise
