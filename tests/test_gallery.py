"""Every gallery example runs and passes its own checks."""

import pathlib
import subprocess
import sys

import pytest

GALLERY = sorted((pathlib.Path(__file__).resolve().parents[1] / "examples" / "gallery").glob("plot_*.py"))


@pytest.mark.parametrize("script", GALLERY, ids=[p.name for p in GALLERY])
def test_gallery_example_runs(script, tmp_path):
    p = subprocess.run([sys.executable, str(script), str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
