"""What an installed package needs lives inside it: the paper's scenarios are package data."""

import pathlib
import shutil
import subprocess
import sys
import tomllib

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHIPPED = ("paper-example-1.json", "paper-examples-2-3.json", "paper-example-4.json", "paper-example-5.json")


def test_pyproject_ships_the_scenarios():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "data/*.json" in meta["tool"]["setuptools"]["package-data"]["fuzzloc"]


def test_the_demo_finds_its_scenarios_in_a_copy_of_the_package_alone(tmp_path):
    """A copy of the package (as pip installs it), away from the source tree and ../shared."""
    site = tmp_path / "site"
    shutil.copytree(ROOT / "src" / "fuzzloc", site / "fuzzloc", ignore=shutil.ignore_patterns("__pycache__"))
    code = ("import sys; from fuzzloc.demo import find_data; from fuzzloc import load_scenario\n"
            f"for name in {SHIPPED!r}:\n"
            "    p = find_data(name); assert str(p).startswith(sys.argv[1]), p; print(name, load_scenario(p).n)\n")
    run = subprocess.run([sys.executable, "-c", code, str(site)], cwd=tmp_path, capture_output=True, text=True,
                         env={"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 0, run.stderr
    assert [line.split()[0] for line in run.stdout.splitlines()] == list(SHIPPED)
