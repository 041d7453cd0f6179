"""Defects a campaign audit found (18 December 2026); each test failed before its fix."""

import json
import os
import sys

import pytest

pytest.importorskip("pyarrow", reason="campaigns need pyarrow: pip install 'fuzzloc[campaign]'")

import fuzzloc  # noqa: E402
from fuzzloc.campaign import CampaignError, SpecError, load_spec, parse_spec, run  # noqa: E402
from fuzzloc.campaign.report import write_report  # noqa: E402
from fuzzloc.campaign.store import Store  # noqa: E402

SPEC = {"groups": 1, "levels": [0.5], "grid": {"robots": [3]}}


def _spec(**kw):
    return parse_spec({**SPEC, **kw}, "s.toml")


def _row(task, method, status="ok", error=None):
    return {"task": task, "robots": 3, "measure": "azimuth,distance", "noise": "bounded", "drop": 0.0, "seed": 0,
            "method": method, "level": 0.5, "status": status, "truth_kept": None if error else True,
            "robots_inside": None if error else 1.0, "mean_box_side": None if error else 1.0, "seconds": 0.1,
            "sweeps": 3, "error": error}


@pytest.mark.skipif(sys.platform == "win32", reason="the lock is POSIX's flock")
def test_two_runs_into_one_directory_at_once_are_refused(tmp_path):
    """Both stored every row, and the report counted each group twice."""
    lock = run._check_dir(tmp_path, _spec(), False, Store(tmp_path))  # a run holding the directory
    try:
        with pytest.raises(CampaignError, match=f"another run of a campaign is writing into it \\(pid {os.getpid()}\\)"):
            fuzzloc.run_campaign(_spec(), tmp_path, quiet=True, resume=True)
    finally:
        lock.close()


def test_a_report_that_cannot_be_written_is_one_error_naming_it(tmp_path):
    (tmp_path / "summary.md").mkdir()  # where the report goes: a traceback (IsADirectoryError), exit 1
    with pytest.raises(CampaignError, match="summary.md: cannot write the report .*; the rows are kept in"):
        run._write_report(tmp_path, _spec(), Store(tmp_path), set())


@pytest.mark.parametrize("settings", [[], "x", 3])
def test_a_record_whose_settings_are_no_object_is_refused(tmp_path, settings):
    (tmp_path / "campaign.json").write_text(json.dumps({"format": run.FORMAT, "settings": settings}))
    with pytest.raises(CampaignError, match="campaign.json: settings: expected an object"):
        fuzzloc.run_campaign(_spec(), tmp_path, quiet=True, resume=True)


def test_an_empty_path_is_no_directory(tmp_path):
    with pytest.raises(CampaignError, match="out: expected the path of a directory, got ''"):
        fuzzloc.run_campaign(_spec(), "", quiet=True)


@pytest.mark.parametrize("resume", [False, True])
def test_a_folder_of_other_files_is_not_written_into(tmp_path, resume):
    (tmp_path / "index.html").write_text("mine")
    with pytest.raises(CampaignError, match="holds other files and no campaign"):
        fuzzloc.run_campaign(_spec(), tmp_path, quiet=True, resume=resume)
    assert (tmp_path / "index.html").read_text() == "mine" and not (tmp_path / "campaign.json").exists()


@pytest.mark.parametrize("kw, error", [
    ({"resume": "no"}, TypeError), ({"report": 1}, TypeError), ({"flush_seconds": float("nan")}, ValueError),
    ({"report_seconds": "x"}, ValueError), ({"scheduler": 5}, TypeError), ({"client": 3}, TypeError),
])
def test_options_are_checked_before_anything_starts(tmp_path, kw, error):
    with pytest.raises(error):
        fuzzloc.run_campaign(_spec(), tmp_path / "c", quiet=True, **kw)
    assert not (tmp_path / "c").exists()


def test_the_failed_tasks_are_counted_as_tasks_and_a_cut_list_says_so(tmp_path):
    store = Store(tmp_path)
    rows = [_row(f"t{k}", m, "error", f"boom {m}") for k in range(30) for m in ("fuzzloc", "gtsam")]
    store.write(rows)
    spec = _spec(groups=30, methods=["fuzzloc", "gtsam"])
    write_report(tmp_path, spec, store.read_tasks({r["task"] for r in rows}), figures=False)
    text = (tmp_path / "summary.md").read_text()
    assert "## Failed tasks (30; the first 50 of 60 errors)" in text  # it said 60, and cut the list silently
    assert text.count("\n- `t") == 50


def test_close_levels_are_written_apart(tmp_path):
    spec = _spec(levels=[0.5, 0.5000001])
    write_report(tmp_path, spec, Store(tmp_path).read_tasks(set()), figures=False)
    assert "levels 0.5, 0.5000001;" in (tmp_path / "summary.md").read_text()


def test_a_name_with_a_newline_is_refused():
    with pytest.raises(SpecError, match=r"name: 'a\\nb' holds a control character"):
        _spec(name="a\nb")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no named pipes here")
def test_a_pipe_or_a_device_is_no_spec(tmp_path):
    fifo = tmp_path / "spec.toml"
    os.mkfifo(fifo)  # it hung, reading a pipe no one writes
    with pytest.raises(SpecError, match="not a regular file"):
        load_spec(fifo)
    if os.path.exists("/dev/zero"):  # read whole: a MemoryError under a memory limit
        with pytest.raises(SpecError, match="not a regular file"):
            load_spec("/dev/zero")


def test_a_huge_file_is_no_spec(tmp_path):
    p = tmp_path / "big.toml"
    p.write_text("# " + "x" * (1 << 20) + "\n")
    with pytest.raises(SpecError, match="more than 1,048,576 bytes"):
        load_spec(p)


def test_gtsam_s_factor_at_two_robots_in_one_place_has_no_gradient_and_no_warning():
    """An iterate putting both robots at one place divided 0 by 0 (a nan Jacobian, and numpy's
    RuntimeWarning on the workers' stderr through -q)."""
    import numpy as np

    from fuzzloc.campaign.factor_graph import _azimuth_error

    class Keys:
        def keys(self):
            return [0, 1]

    class Values:
        def atPoint2(self, k):
            return np.array([2.0, 3.0])

    H = [None, None]
    e = _azimuth_error(0.5, 1.0)(Keys(), Values(), H)
    assert np.array_equal(e, [0.0 - 0.5, -1.0]) and np.array_equal(H[1], np.zeros((2, 2))) and np.array_equal(H[0], -H[1])
