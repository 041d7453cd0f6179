"""Every gallery example runs and passes its own checks."""

import os
import pathlib
import subprocess
import sys

import pytest

GALLERY = sorted((pathlib.Path(__file__).resolve().parents[1] / "examples" / "gallery").glob("plot_*.py"))


@pytest.mark.parametrize("script", GALLERY, ids=[p.name for p in GALLERY])
def test_gallery_example_runs(script, tmp_path):
    p = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr


SABOTAGE = '''
import fuzzloc
from fuzzloc.fuzzy import FuzzyArray

_contract, _localize, _fixpoint = fuzzloc.contract, fuzzloc.localize, fuzzloc.fixpoint


def _shifted(res, where):
    for name, f in list(where.items()):
        where[name] = FuzzyArray(f.levels, f.cuts + 1e6)  # every box far from the truth
    return res


fuzzloc.contract = lambda *a, **k: (lambda r: _shifted(r, r.matrices))(_contract(*a, **k))
fuzzloc.localize = lambda *a, **k: (lambda r: _shifted(r, r.poses))(_localize(*a, **k))
fuzzloc.fixpoint = lambda ctc, box, **k: (dict(box), _fixpoint(ctc, box, **k)[1])  # nothing contracted
'''


def test_gallery_examples_check_without_assert():
    import ast

    for script in GALLERY:
        tree = ast.parse(script.read_text(encoding="utf-8"))
        assert not any(isinstance(node, ast.Assert) for node in ast.walk(tree)), f"{script.name}: python -O strips assert"


@pytest.mark.parametrize("script", GALLERY, ids=[p.name for p in GALLERY])
def test_gallery_example_exits_nonzero_when_its_check_fails(script, tmp_path):
    # Under python -O, with the library sabotaged (boxes moved away from the truth, or no
    # contraction at all): each script must notice, say so and exit with a non-zero status.
    (tmp_path / "sitecustomize.py").write_text(SABOTAGE, encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(tmp_path)}
    p = subprocess.run([sys.executable, "-O", str(script), str(tmp_path)], capture_output=True, text=True, env=env)
    assert p.returncode != 0 and script.stem.split("_")[0] + "_" + script.stem.split("_")[1] in p.stderr, p.stderr
