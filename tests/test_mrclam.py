"""The MRCLAM importer: parsing, index mapping, times, merging, errors; real data where present.

The tests on the real recordings read ``$FUZZLOC_MRCLAM`` or ``../shared/data/real/mrclam`` and
skip with a reason when neither is there; a tiny synthetic dataset written to ``tmp_path``
tests the parser without them. Ground truth is recomputed here from the raw tables
(``numpy.interp``), not through the importer's own helpers.
"""

from __future__ import annotations

import dataclasses
import gzip
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from fuzzloc.io.motion_read import parse_motion
from fuzzloc.io.mrclam import import_mrclam
from fuzzloc.io.mrclam_files import read_dataset
from fuzzloc.io.mrclam_model import SPREADS, MrclamErrorModel, Spread, calibrated_spans, merge_odometry, trap_params
from fuzzloc.scenario import ScenarioError

ROOT = pathlib.Path(__file__).resolve().parents[1]
DATA = pathlib.Path(os.environ.get("FUZZLOC_MRCLAM", ROOT.parent / "shared" / "data" / "real" / "mrclam"))
BARCODES = [5, 14, 41, 32, 23, 63, 81, 7, 70, 45, 27, 18, 54, 61, 90, 36, 16, 9, 72, 25]
T0 = 1248446182.116
ZERO = MrclamErrorModel(**{k: Spread(0.0, 0.0, 0.0, 0.0) for k in SPREADS}, landmark_sigmas=0.0, range_band=None,
                        landmark_range_band=None)


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


# ---------------------------------------------------------------- a synthetic dataset


def _write(path: pathlib.Path, header: str, rows, gz: bool):
    text = "# UTIAS Multi-Robot Cooperative Localization and Mapping Dataset\n# " + header + "\n"
    text += "".join(" \t ".join(repr(float(v)) if isinstance(v, float) else str(v) for v in r) + "\n" for r in rows)
    if gz:
        with gzip.open(str(path) + ".gz", "wt") as fh:
            fh.write(text)
    else:
        path.write_text(text)


def tiny_dataset(directory: pathlib.Path, seconds=20.0):
    """Robot r drives along y = r at 0.1 m/s heading 0 from x = 0; robot 0 measures robot 1, landmark
    L0, a misread barcode and its own barcode every 0.5 s. Some files gzipped, some plain."""
    directory.mkdir(parents=True, exist_ok=True)
    _write(directory / "Barcodes.dat", "Subject # Barcode #", [(s + 1, b) for s, b in enumerate(BARCODES)], gz=False)
    _write(directory / "Landmark_Groundtruth.dat", "Subject # x y sx sy",
           [(6 + k, float(k), float(-k), 1e-4, 2e-4) for k in range(15)], gz=True)
    tg = T0 + np.arange(0.0, seconds, 0.016)
    for r in range(5):
        _write(directory / f"Robot{r + 1}_Groundtruth.dat", "Time x y orientation",
               [(float(t), 0.1 * (t - T0), float(r), 0.0) for t in tg], gz=r % 2 == 0)
        to = T0 + 1.0 + np.arange(0.0, seconds - 2.0, 0.013)
        _write(directory / f"Robot{r + 1}_Odometry.dat", "Time v w", [(float(t), 0.1, 0.0) for t in to], gz=r % 2 == 1)
        rows = []
        if r == 0:
            for t in T0 + 2.0 + np.arange(0.0, seconds - 4.0, 0.5):
                x = 0.1 * (t - T0)
                rows += [(float(t), BARCODES[1], 1.0, float(np.pi / 2)),  # robot 1: straight left, 1 m
                         (float(t), BARCODES[5], float(np.hypot(x, 0.0)), float(np.pi)),  # L0 at the origin, behind
                         (float(t), 99, 2.0, 0.0), (float(t), BARCODES[0], 1.0, 0.0)]  # misread, own barcode
        _write(directory / f"Robot{r + 1}_Measurement.dat", "Time Subject range bearing", rows, gz=False)
    return directory


@pytest.fixture()
def tiny(tmp_path):
    return tiny_dataset(tmp_path / "MRCLAM_Tiny")


def test_tiny_counts_mapping_and_values(tiny):
    d = import_mrclam(tiny, start=0.0, duration=20.0, error_model=ZERO)
    m = parse_motion(d)
    meas = d["measurements"]
    assert len(meas) == 2 * 32 and d["meta"]["dropped_unknown_barcode"] == 32 and d["meta"]["dropped_own_barcode"] == 32
    assert {it["to"] for it in meas} == {1, "L0"} and {it["from"] for it in meas} == {0}
    robot = [it for it in meas if it["to"] == 1]
    assert all(it["distance"] == {"trap": [1.0, 1.0, 1.0, 1.0]} for it in robot)
    assert all(abs(it["bearing"]["trap"][0] - np.pi / 2) <= 1e-6 for it in robot)
    assert m.n == 5 and m.landmarks == 15 and d["landmarks"][3] == {"x": 3.0, "y": -3.0}
    assert np.all(m.meas_to[m.meas_to >= 5] == 5)  # "L0" is n + 0


def test_tiny_times_stay_in_the_dataset_time_base(tiny):
    d = import_mrclam(tiny, start=5.0, duration=6.0)
    ws, we = d["meta"]["window"]
    assert ws == pytest.approx(T0 + 5.0, abs=1e-6) and we == pytest.approx(T0 + 11.0, abs=1e-6)
    t_odo = np.array([o["t"] for o in d["odometry"]])
    assert t_odo.min() == ws and t_odo.max() < we  # the sample active at the start holds from it
    assert all(ws <= it["t"] <= we for it in d["measurements"])
    tt = np.array(d["truth"]["t"])
    assert tt[0] == pytest.approx(ws) and np.allclose(np.diff(tt), 0.1, atol=1e-5) and tt[-1] <= we + 1e-6
    x = np.array(d["truth"]["x"])
    assert np.allclose(x, 0.1 * (tt - T0)[:, None], atol=1e-5)
    # merged over 1 s (the default): about 6 samples per robot of 6 s, sorted by (robot, t)
    robots = [o["robot"] for o in d["odometry"]]
    assert robots == sorted(robots) and 5 <= robots.count(2) <= 7
    assert d["meta"]["dt"] == 1.0
    assert "spans" not in d  # no 10 s span (the default) fits in 6 s
    # spans of 2, 5 and 10 s starting every second, inside the window, after the robot's first command
    model = dataclasses.replace(MrclamErrorModel(), spans=calibrated_spans((2, 5, 10)))
    spans = import_mrclam(tiny, start=5.0, duration=6.0, error_model=model)["spans"]
    assert {round(s["t1"] - s["t0"], 6) for s in spans} == {2.0, 5.0}  # no 10 s span fits in 6 s
    assert all(ws <= s["t0"] < s["t1"] <= we for s in spans) and {"turn", "sweep", "advance"} <= set(spans[0])


def test_tiny_truth_holds_under_the_default_model(tiny):
    d = import_mrclam(tiny, start=0.0, duration=20.0)
    m = parse_motion(d)
    rows, dist = m.measurement_cuts("distance", [0.0])
    assert np.all(dist.lo[0, m.meas_to[rows] == 1] <= 1.0) and np.all(dist.hi[0, m.meas_to[rows] == 1] >= 1.0)
    V, W = m.odometry_cuts([0.0, 1.0])
    assert np.all(V.lo[0] <= 0.1) and np.all(V.hi[0] >= 0.1) and np.all(W.lo[0] <= 0) and np.all(W.hi[0] >= 0)


def test_a_hole_in_the_ground_truth_is_left_out(tmp_path):
    d = tiny_dataset(tmp_path / "MRCLAM_Hole")
    p = d / "Robot2_Groundtruth.dat"
    lines = p.read_text().splitlines(keepends=True)
    head = [ln for ln in lines if ln.startswith("#")]
    rows = [ln for ln in lines if not ln.startswith("#")]
    p.write_text("".join(head + rows[:300] + rows[350:]))  # a 0.8 s hole from 4.8 s
    out = import_mrclam(d, start=0.0, duration=20.0)
    tt = np.array(out["truth"]["t"]) - T0
    assert out["meta"]["truth_times_dropped"] >= 7
    assert not np.any((tt > 4.81) & (tt < 5.58)) and np.any(tt < 4.8) and np.any(tt > 5.6)


def test_merged_odometry_contains_every_sample_at_every_level():
    rng = np.random.default_rng(3)
    t = T0 + np.cumsum(rng.choice([0.0, 0.01, 0.011, 0.3], size=3000, p=[0.02, 0.5, 0.46, 0.02]))
    odo = np.column_stack([t, rng.choice([0.0, 0.05, 0.086], size=len(t)), rng.uniform(-0.6, 0.6, len(t))])
    model = MrclamErrorModel()
    ws, we = T0 + 1.234, T0 + 25.0
    m = merge_odometry(odo, ws, we, model.merge, model.lag)
    assert np.all(np.diff(m["t"]) > 0) and m["t"][0] == ws
    raw = (odo[:, 0] < we) & (np.r_[odo[1:, 0], np.inf] > ws)  # every sample holding during the window
    group = np.searchsorted(m["t"], np.maximum(odo[raw, 0], ws), side="right") - 1
    for col, name in ((1, "v"), (2, "omega")):
        s = getattr(model, name)
        merged = trap_params(s, *m[name])[group]
        own = trap_params(s, odo[raw, col], odo[raw, col])
        for r in (0.0, 0.3, 0.7, 1.0):
            lo_m, hi_m = merged[:, 0] + r * (merged[:, 1] - merged[:, 0]), merged[:, 3] - r * (merged[:, 3] - merged[:, 2])
            lo_o, hi_o = own[:, 0] + r * (own[:, 1] - own[:, 0]), own[:, 3] - r * (own[:, 3] - own[:, 2])
            assert np.all(lo_m <= lo_o + 1e-12) and np.all(hi_m >= hi_o - 1e-12), (name, r)


def test_outward_rounding_never_tightens():
    x = np.random.default_rng(0).uniform(-5, 5, 10000)
    p = trap_params(Spread(0.0, 0.0, 0.0, 0.0), x, x)
    assert np.all(p[:, 0] <= x) and np.all(p[:, 3] >= x) and np.all(p[:, 3] - p[:, 0] <= 2.1e-6)


@pytest.mark.parametrize("damage, needle", [
    (lambda d: (d / "Robot2_Odometry.dat.gz").unlink(), "Robot2_Odometry.dat: no such file"),
    (lambda d: (d / "Robot1_Measurement.dat").write_text("1 2 3\n"), "Robot1_Measurement.dat: expected 4 columns, got 3"),
    (lambda d: (d / "Robot1_Measurement.dat").write_text("1 2 x 4\n"), "Robot1_Measurement.dat: data row 1: not a MRCLAM table"),
    # numpy's own row number counts from 0 (hunt I: "row 95" for data row 96); comments are no data row
    (lambda d: (d / "Robot1_Measurement.dat").write_text("# header\n1 2 3 4\n2 14 x 0\n"),
     "Robot1_Measurement.dat: data row 2: not a MRCLAM table"),
    (lambda d: (d / "Robot1_Groundtruth.dat.gz").write_bytes(b"\x1f\x8b\x08garbage"), "Robot1_Groundtruth.dat.gz: not a MRCLAM table"),
    (lambda d: (d / "Barcodes.dat").write_text("1 5\n2 14\n"), "Barcodes.dat: expected subjects 1..20"),
    (lambda d: (d / "Robot1_Measurement.dat").write_text("5 14 1 0\n4 14 1 0\n"), "Robot1_Measurement.dat: data row 2: time goes backwards"),
    # a range below 0 was clipped to a certain 0 (the robots at one place): the truth was lost
    (lambda d: (d / "Robot1_Measurement.dat").write_text("5 14 1 0\n6 14 -1 0\n"), "Robot1_Measurement.dat: data row 2: has a range below 0: -1"),
    # a finite number that overflows the error model named the motion's entry, not the table's row
    (lambda d: (d / "Robot1_Measurement.dat").write_text("5 14 1e308 0\n"), "Robot1_Measurement.dat: data row 1: holds a number beyond"),
    (lambda d: _write(d / "Landmark_Groundtruth.dat", "Subject # x y sx sy",
                      [(6.7 if k == 0 else 6 + k, float(k), float(-k), 1e-4, 2e-4) for k in range(15)], gz=False),
     "Landmark_Groundtruth.dat: expected landmarks 6..20 once each"),  # 6.7 was read as 6
])
def test_bad_files_name_the_file_and_the_reason(tiny, damage, needle):
    damage(tiny)
    with pytest.raises(ScenarioError, match=needle.replace(".", r"\.")):
        import_mrclam(tiny, 0.0, 10.0)


@pytest.mark.parametrize("kw, needle", [
    ({"start": -1.0, "duration": 1.0}, "start: expected a finite number >= 0"),
    ({"start": 0.0, "duration": 0.0}, "duration: expected a finite number > 0"),
    ({"start": 1e4, "duration": 1.0}, "start: 10000 s is after the end of the recording"),
    ({"start": 0.0, "duration": 0.5}, "holds neither odometry nor measurements"),
])
def test_bad_windows(tiny, kw, needle):
    with pytest.raises(ValueError, match=needle):
        import_mrclam(tiny, **kw)


def _cli(*args):
    p = subprocess.run([sys.executable, "-m", "fuzzloc.cli", "import", "mrclam", *map(str, args)], capture_output=True, text=True)
    return p.returncode, p.stdout, p.stderr


def test_cli_writes_a_loadable_file(tiny, tmp_path):
    from fuzzloc.io.motion_read import load_motion

    out = tmp_path / "m.json"
    rc, so, se = _cli(tiny, "--start", 1, "--duration", 10, "--out", out, "--widen", 2, "--bearing", "0.1,0,0.1,0")
    assert rc == 0 and se == "" and so.startswith(f"wrote {out}"), se
    m = load_motion(out)
    assert m.meta["error_model"]["bearing"]["below_abs"] == pytest.approx(0.2) and m.meta["start"] == 1.0
    rc, so, se = _cli(tiny, "--start", 1, "--duration", "ten", "--out", out)  # a real process: no traceback
    assert rc == 2 and se == "fuzzloc: error: --duration: expected a finite number > 0, got 'ten'\n"


@pytest.mark.parametrize("args, needle", [
    (("none", "--start", 0, "--duration", 1), "none: no such directory"),
    (("TINY", "--start", "x", "--duration", 1), "--start: expected a finite number >= 0, got 'x'"),
    (("TINY", "--start", 0, "--duration", 5, "--v", "1,2"), "--v: expected 4 or 6"),
    (("TINY", "--start", 0, "--duration", 5, "--range", "0,0,0,x"), "--range: not a number in '0,0,0,x'"),
    (("TINY", "--start", 0, "--duration", 5, "--merge", "-1"), "--merge: expected a finite number >= 0"),
    (("TINY", "--start", 0, "--duration", 5, "--widen", "0"), "--widen: expected a finite number > 0"),
    (("TINY", "--start", 0, "--duration", 5, "--spans", "3"), "--spans: no calibrated span of 3 s (calibrated: 2, 5, 10 s)"),
    (("TINY", "--start", 0, "--duration", 5, "--spans", "ten"), "--spans: not a number in 'ten'"),
    (("TINY", "--start", 0, "--duration", 5, "--out", "NO/m.json"), "cannot write"),
    (("TINY", "--start", "1_0", "--duration", 5), "--start: expected a finite number >= 0, got '1_0'"),
    (("TINY", "--start", 0, "--duration", 5, "--spans", "2,2"), "--spans: the span of 2 s is given twice"),
    (("TINY", "--start", 0, "--duration", 5, "--range", "0,0,0,1_0"), "--range: not a number in '0,0,0,1_0'"),
    (("TINY", "--start", 0, "--duration", 5, "--merge", "1", "--merge", "2"), "--merge: given twice"),
    (("TINY", "--start", 0, "--duration", 5, "--out", "TINY/Barcodes.dat"), "is in the dataset's folder"),
    (("TINY", "--start", 0, "--duration", 5, "--out", "TINY/new.json"), "is in the dataset's folder"),
    (("TINY", "--start", 0, "--duration", 5, "--out", "LINK"), "is in the dataset's folder"),  # a link to its table
    (("TINY", "--start", 0, "--duration", 5, "--merge", "1e-18", "--spans", "2"),
     "per robot, more than 1,000,000: give a longer merge period (--merge) or no spans (--spans none)"),
])
def test_cli_bad_input_is_one_line_and_exit_2(tiny, tmp_path, args, needle):
    from click.testing import CliRunner

    from fuzzloc.cli import main

    (tmp_path / "link.json").symlink_to(tiny / "Barcodes.dat")
    before = (tiny / "Barcodes.dat").read_text()
    args = [str(a).replace("TINY", str(tiny)).replace("NO", str(tmp_path / "no")).replace("LINK", str(tmp_path / "link.json"))
            for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "m.json")]
    r = CliRunner().invoke(main, ["import", "mrclam", *args])
    assert r.exit_code == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert r.exception is None or isinstance(r.exception, SystemExit)
    assert (tiny / "Barcodes.dat").read_text() == before


def test_span_times_at_tiny_periods():
    """Regression (audit): a merge period of 1e-18 s made ``round(length / every)`` an integer
    beyond int64 (a traceback), and a span every 1e-18 s an array beyond memory (numpy's message)."""
    from fuzzloc.io.mrclam_spans import span_times

    t0, t1 = span_times(0.0, 10.0, 1e-18, 10.0, 0.0, 0.0)
    assert t0.tolist() == [0.0] and t1.tolist() == [10.0]
    assert [a.tolist() for a in span_times(0.0, 10.0, 0.5, 2.0, 0.0, 0.0)] == [[0.5 * k for k in range(17)],
                                                                            [0.5 * k + 2.0 for k in range(17)]]
    with pytest.raises(ValueError, match="starting every 1e-18 s over 10 s would be 8e"):
        span_times(0.0, 10.0, 1e-18, 2.0, 0.0, 0.0)


# ---------------------------------------------------------------- the real recordings

need_data = pytest.mark.skipif(not (DATA / "MRCLAM_Dataset7").is_dir(),
                               reason=f"the MRCLAM recordings are not at {DATA} (set FUZZLOC_MRCLAM to their folder)")
START, DURATION = 120.0, 60.0


def _raw(name):
    return np.loadtxt(DATA / "MRCLAM_Dataset7" / (name + ".dat.gz"), comments="#", ndmin=2)


@pytest.fixture(scope="module")
def dataset7():
    return read_dataset(DATA / "MRCLAM_Dataset7")


@pytest.fixture(scope="module")
def d7(dataset7):
    """The 60 s stretch, imported with the default model and with a zero one; the raw tables."""
    default = import_mrclam(dataset7, START, DURATION)
    zero = import_mrclam(dataset7, START, DURATION, error_model=ZERO)
    gt = [_raw(f"Robot{r + 1}_Groundtruth") for r in range(5)]
    meas = [_raw(f"Robot{r + 1}_Measurement") for r in range(5)]
    return default, parse_motion(default), zero, gt, meas


def _pose(gt, t):
    return np.interp(t, gt[:, 0], gt[:, 1]), np.interp(t, gt[:, 0], gt[:, 2]), np.interp(t, gt[:, 0], np.unwrap(gt[:, 3]))


@need_data
def test_d7_counts_mapping_and_times(d7):
    default, m, zero, gt, meas = d7
    subject = {b: s for s, b in enumerate(BARCODES)}
    ws = round(T0 + START, 6)
    expected, misread = [], 0
    for r, a in enumerate(meas):
        a = a[(a[:, 0] >= ws) & (a[:, 0] <= ws + DURATION)]
        for t, code, rng, brg in a.tolist():
            s = subject.get(int(code))
            if s is None:
                misread += 1
            elif s != r:
                expected.append((t, r, s if s < 5 else f"L{s - 5}", rng, brg))
    got = [(it["t"], it["from"], it["to"], it["distance"]["trap"][1], it["bearing"]["trap"][1]) for it in zero["measurements"]]
    got, expected = (sorted(a, key=lambda g: (g[0], g[1], str(g[2]), g[3])) for a in (got, expected))
    assert [g[:3] for g in got] == [e[:3] for e in expected]
    assert np.allclose([g[3:] for g in got], [e[3:] for e in expected], rtol=0, atol=1.1e-6)
    assert zero["meta"]["dropped_unknown_barcode"] == misread
    assert m.meta["measurements_robot"] == sum(1 for e in expected if isinstance(e[2], int))
    assert np.all(np.diff(m.meas_t) >= 0) and m.meas_t[0] >= ws and m.meas_t[-1] <= ws + DURATION
    assert m.t_start == ws and m.odo_t.min() == ws and 5 * 57 <= len(m.odo_t) <= 5 * 63  # merged over 1 s
    assert m.truth is not None and m.truth.t[0] == ws and len(m.truth.t) == 601
    x, y, h = _pose(gt[3], m.truth.t)
    assert np.allclose(m.truth.x[:, 3], x, atol=1e-6) and np.allclose(m.truth.y[:, 3], y, atol=1e-6)
    assert np.allclose(wrap(m.truth.heading[:, 3] - h), 0.0, atol=1e-6)
    assert np.all(np.abs(np.diff(m.truth.heading, axis=0)) < 0.5)  # unwrapped: no 2 pi jumps


def _truth_of_measurements(m, gt):
    t, i, j = m.meas_t, m.meas_from, m.meas_to
    xi, yi, hi = (np.empty(len(t)) for _ in range(3))
    xj, yj = np.empty(len(t)), np.empty(len(t))
    for r in range(5):
        s = i == r
        xi[s], yi[s], hi[s] = _pose(gt[r], t[s])
        s = j == r
        xj[s], yj[s], _ = _pose(gt[r], t[s])
    lx, ly = m.landmark_cuts([1.0])
    lm = j >= 5
    xj[lm], yj[lm] = lx.lo[0, j[lm] - 5], ly.lo[0, j[lm] - 5]
    return np.hypot(xj - xi, yj - yi), wrap(np.arctan2(yj - yi, xj - xi) - hi)


@need_data
def test_d7_every_measurement_truth_in_its_support(d7):
    default, m, zero, gt, meas = d7
    rng, brg = _truth_of_measurements(m, gt)
    rows, dist = m.measurement_cuts("distance", [0.0])
    rows_b, bear = m.measurement_cuts("bearing", [0.0])
    assert np.array_equal(rows, np.arange(len(m.meas_t))) and np.array_equal(rows_b, rows)
    in_d = (dist.lo[0] <= rng) & (rng <= dist.hi[0])
    in_b = wrap(brg - bear.lo[0]) <= bear.hi[0] - bear.lo[0]
    robot = m.meas_to < 5
    assert robot.sum() > 100 and np.all(in_d[robot]) and np.all(in_b[robot])  # Dataset7 has no robot->robot outlier
    # the readings, from the zero model's import (the same rows, in the same order)
    read_d = np.array([it["distance"]["trap"][1] for it in zero["measurements"]])
    read_b = np.array([it["bearing"]["trap"][1] for it in zero["measurements"]])
    gross = (np.abs(wrap(brg - read_b)) > 0.2) | (np.abs(rng - read_d) > 0.2 * rng)
    out = ~(in_d & in_b)
    assert np.all(gross[out]) and not np.any(gross[robot])  # outside: only the README's gross landmark misreads


@need_data
def test_d7_spans_hold_the_ground_truth(d7, dataset7):
    """Each span's turn holds the true heading change (raw Vicon, interpolated here), and the true
    poses at its ends, each allowed 3 mm and 0.03 rad (the truth's own noise), keep its advance
    relation (``x_b − x_a ∈ A cos Φ``, ``y_b − y_a ∈ A sin Φ``, Φ the headings the sweep allows)."""
    default, m, zero, gt, meas = d7
    model = dataclasses.replace(MrclamErrorModel(), spans=calibrated_spans((2, 5, 10)))
    m = parse_motion(import_mrclam(dataset7, START, DURATION, error_model=model))
    (T,), (W,), (A,) = ([m.span_cuts(k, [0.0])[1]] for k in ("turn", "sweep", "advance"))
    sp = m.spans
    assert len(sp) > 5 * 3 * 40 and {round(float(x), 6) for x in sp.t1 - sp.t0} == {2.0, 5.0, 10.0}
    for r in range(5):
        k = np.flatnonzero(sp.robot == r)
        xa, ya, ha = _pose(gt[r], sp.t0[k])
        xb, yb, hb = _pose(gt[r], sp.t1[k])
        assert np.all((T.lo[0, k] <= hb - ha) & (hb - ha <= T.hi[0, k])), r
        wl, wh = np.minimum(W.lo[0, k], 0), np.maximum(W.hi[0, k], 0)
        lo, hi = np.maximum(ha + wl, hb - wh) - 0.03, np.minimum(ha + wh, hb - wl) + 0.03
        assert np.all(lo <= hi), r
        phi = np.linspace(lo, hi, 200)  # cos and sin over Φ, finely sampled (their hull only grows with more)
        for d, f in ((xb - xa, np.cos), (yb - ya, np.sin)):
            ends = np.stack([A.lo[0, k] * f(phi), A.hi[0, k] * f(phi)])
            assert np.all((ends.min(axis=(0, 1)) - 0.006 <= d) & (d <= ends.max(axis=(0, 1)) + 0.006)), r


@need_data
def test_d7_spans_narrow_the_boxes_and_keep_the_truth(dataset7):
    """A 60 s stretch tracked at r = 0 with and without spans: the truth inside at every step both
    ways, the boxes narrower with them, the headings much narrower (p90)."""
    from fuzzloc.track import track

    sides, heading = {}, {}
    for spans in (True, False):
        model = MrclamErrorModel() if spans else dataclasses.replace(MrclamErrorModel(), spans=())
        res = track(parse_motion(import_mrclam(dataset7, 100.0, 60.0, error_model=model)), levels=(0.0,), window=10)
        assert res.status.all() and res.truth_inside().all(), spans
        sides[spans] = np.median(res.box_sides()[0])
        heading[spans] = np.quantile(res.poses["heading"].hi[0] - res.poses["heading"].lo[0], 0.9)
    assert sides[True] < 0.98 * sides[False] and heading[True] < 0.7 * heading[False], (sides, heading)


@need_data
def test_d7_true_motion_in_the_odometry_supports(d7):
    default, m, zero, gt, meas = d7
    V, W = m.odometry_cuts([0.0])
    for r in range(5):
        s = np.flatnonzero(m.odo_robot == r)
        ta, tb = m.odo_t[s[:-1]], m.odo_t[s[1:]]
        xa, ya, ha = _pose(gt[r], ta)
        xb, yb, hb = _pose(gt[r], tb)
        w = (hb - ha) / (tb - ta)
        half = (hb - ha) / 2
        v = ((xb - xa) * np.cos(ha + half) + (yb - ya) * np.sin(ha + half)) / (tb - ta) * np.where(half == 0, 1, half / np.sin(np.where(half == 0, 1, half)))
        k = s[:-1]
        assert np.all((V.lo[0, k] <= v) & (v <= V.hi[0, k])), r
        assert np.all((W.lo[0, k] <= w) & (w <= W.hi[0, k])), r


@need_data
def test_whole_datasets_drop_the_readme_misreads(dataset7):
    assert dataset7.dropped_unknown == 9 and len(dataset7.own_t) == 0
    assert np.sum(dataset7.meas[:, 2] < 5) == 4206  # robot -> robot, as the README counts them
    assert read_dataset(DATA / "MRCLAM_Dataset6").dropped_unknown == 6


def test_model_options_are_checked():
    with pytest.raises(ValueError, match="support terms must be >= 0"):
        Spread(-1.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="below_rel must be < 1"):
        Spread(0.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="merge"):
        MrclamErrorModel(merge=-0.5)
    wide = MrclamErrorModel().widened(2.0)
    assert wide.range.above_abs == pytest.approx(2 * MrclamErrorModel().range.above_abs)
    assert dataclasses.asdict(wide)["range"]["core_rel"] == MrclamErrorModel().range.core_rel


def test_range_bands_widen_fall_back_and_are_switched_off():
    """A range's band by its bearing: inside the plain support near the image's centre, wider
    where the band is widened, the plain spread beyond the calibrated bearings; ``--plain-ranges``,
    or a range spread given on the command line, switch it off."""
    from fuzzloc.cli_import import _model
    from fuzzloc.io.mrclam_model import RangeBand, range_params

    model = MrclamErrorModel()
    m, beta = np.full(5, 3.0), np.array([0.0, 0.2, 0.4, 0.59, 1.2])
    band = range_params(model, "landmark_", m, beta)
    plain = trap_params(model.landmark_range, m, m, floor=0.0)
    assert np.all((band[:4, 3] - band[:4, 0]) < (plain[:4, 3] - plain[:4, 0]))
    np.testing.assert_array_equal(band[4], plain[4])  # beyond beta_max = 0.6
    assert np.all(np.diff(band[:4, 0]) > 0)  # nearer the edge, read nearer: the truth further
    wide = range_params(model.widened(1.5), "landmark_", m, beta)
    assert np.all(wide[:, 0] <= band[:, 0]) and np.all(wide[:, 3] >= band[:, 3])
    assert np.all(wide[:4, 3] - wide[:4, 0] > band[:4, 3] - band[:4, 0])
    with pytest.raises(ValueError, match="hi0 >= lo0"):
        RangeBand(0.1, 0.0, 0.0, 0.0)
    opts = {k: None for k in ("merge", "lag", "landmark_sigmas", "widen", *SPREADS)} | {"spans": None, "plain_ranges": False}
    assert _model(opts).landmark_range_band is not None and _model(opts).range_band is not None
    assert _model(opts | {"plain_ranges": True}).landmark_range_band is None
    given = _model(opts | {"range": "0.1,0,0.1,0"})
    assert given.range_band is None and given.landmark_range_band is not None
    assert [sp.length for sp in _model(opts).spans] == [10]
    assert [sp.length for sp in _model(opts | {"spans": "2,10"}).spans] == [2, 10] and _model(opts | {"spans": "none"}).spans == ()
