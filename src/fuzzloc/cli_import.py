"""``fuzzloc import``: recordings from elsewhere as motion files (added to the command by :mod:`fuzzloc.cli`).

``fuzzloc import mrclam DATASET_DIR --start S --duration D --out motion.json`` reads a stretch of
a UTIAS MRCLAM dataset with the calibrated error model (``docs/tracking.md``); options change it.
"""

from __future__ import annotations

import dataclasses
import math
import os

import click
import numpy as np

from .cli_common import fail as _fail, number_text
from .io.mrclam_model import CALIBRATED_SPANS, SPREADS, MrclamErrorModel, Spread, calibrated_spans

_DEFAULT = MrclamErrorModel()




def _number(text, option, minimum=0.0, strict=False):
    """A finite number from an option's text, or one error line and exit 2."""
    try:
        value = float(text) if number_text(text) else math.nan
    except (TypeError, ValueError):
        value = math.nan
    if not math.isfinite(value) or value < minimum or (strict and value == minimum):
        _fail(f"{option}: expected a finite number {'>' if strict else '>='} {minimum:g}, got {text!r}")
    return value


def _spread(text, option) -> Spread:
    """``BELOW_ABS,BELOW_REL,ABOVE_ABS,ABOVE_REL[,CORE_ABS,CORE_REL]`` as a :class:`Spread`."""
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) not in (4, 6):
            raise ValueError("expected 4 or 6 comma-separated numbers: below_abs,below_rel,above_abs,above_rel[,core_abs,core_rel]")
        if not number_text(text):
            raise ValueError(text)
        return Spread(*[float(p) for p in parts])
    except ValueError as exc:
        reason = str(exc) if "expected" in str(exc) or "must" in str(exc) else f"not a number in {text!r}"
        _fail(f"{option}: {reason}")


def _spans(text):
    """``--spans``: ``none`` or comma-separated lengths (s) among the calibrated ones."""
    if text.strip().lower() == "none":
        return ()
    try:
        if not number_text(text):
            raise ValueError(text)
        return calibrated_spans(tuple(float(p) for p in text.split(",")))
    except ValueError as exc:
        reason = str(exc) if "calibrated" in str(exc) else f"not a number in {text!r}"
        _fail(f"--spans: {reason}")


def _model(options) -> MrclamErrorModel:
    changes = {}
    for name in ("merge", "lag", "landmark_sigmas"):
        if options[name] is not None:
            changes[name] = _number(options[name], "--" + name.replace("_", "-"))
    for name in SPREADS:
        if options[name] is not None:
            changes[name] = _spread(options[name], "--" + name.replace("_", "-"))
            if name in ("range", "landmark_range"):  # a range spread given: that one, not the band
                changes[name + "_band"] = None
    if options["plain_ranges"]:
        changes["range_band"] = changes["landmark_range_band"] = None
    if options["spans"] is not None:
        changes["spans"] = _spans(options["spans"])
    model = dataclasses.replace(_DEFAULT, **changes)
    if options["widen"] is not None:
        model = model.widened(_number(options["widen"], "--widen", strict=True))
    return model


def _spread_option(name):
    s = getattr(_DEFAULT, name)
    now = ",".join(f"{v:g}" for v in dataclasses.astuple(s))
    return click.option("--" + name.replace("_", "-"), name, metavar="BA,BR,AA,AR[,CA,CR]",
                        help=f"{name} spread: support below_abs + below_rel |m| under the value m and above_abs + "
                             f"above_rel |m| over it, core m (1 + core_rel) + core_abs [default: {now}]")


@click.group("import")
def import_group():
    """Import recordings from elsewhere as fuzzloc-motion/1 files."""


def _mrclam_options(f):
    opts = [
        click.option("--start", required=True, metavar="S", help="seconds after the dataset's first record"),
        click.option("--duration", required=True, metavar="D", help="seconds of recording to import"),
        click.option("--out", "out_path", required=True, type=click.Path(dir_okay=False), help="the motion file to write"),
        click.option("--merge", metavar="S", help=f"merge odometry samples over periods of S seconds [default: {_DEFAULT.merge:g}]"),
        click.option("--lag", metavar="S", help=f"the robots' response lag to their commands [default: {_DEFAULT.lag:g}]"),
        *(_spread_option(n) for n in SPREADS),
        click.option("--landmark-sigmas", "landmark_sigmas", metavar="K",
                     help=f"landmark positions: listed position +- K std-devs (0: crisp) [default: {_DEFAULT.landmark_sigmas:g}]"),
        click.option("--widen", metavar="K", help="multiply every support term by K (> 1 widens)"),
        click.option("--plain-ranges", "plain_ranges", is_flag=True,
                     help="range supports by --range and --landmark-range alone, not by the bearing they were read at "
                          "(docs/tracking.md, \"The MRCLAM error model\"; giving --range or --landmark-range does this for it)"),
        click.option("--spans", "spans", metavar="S[,S...]|none",
                     help="the spans written (the commands' turn, sweep and advance over S seconds, docs/tracking.md, "
                          "\"Spans\"): lengths among the calibrated " + ", ".join(f"{c[0]:g}" for c in CALIBRATED_SPANS)
                          + " s, or none [default: " + ",".join(f"{sp.length:g}" for sp in _DEFAULT.spans) + "]"),
        click.option("--truth-rate", "truth_rate", default="10", show_default=True, metavar="HZ", help="ground-truth resampling rate"),
        click.option("--quiet", "-q", is_flag=True, help="print nothing but errors"),
    ]
    for opt in reversed(opts):
        f = opt(f)
    return f


def _not_a_dataset_file(dataset_dir, out_path):
    """One error line if ``out_path`` lies in the dataset's folder: it could overwrite one of its
    tables, or shadow one (a ``Barcodes.dat`` is read before ``Barcodes.dat.gz``)."""
    folder = os.path.dirname(os.path.realpath(out_path))  # a link's target: what is written
    if os.path.isdir(dataset_dir) and os.path.isdir(folder) and os.path.samefile(folder, dataset_dir):
        _fail(f"--out {out_path}: is in the dataset's folder {dataset_dir} (it could overwrite or shadow one of its "
              "tables): write it elsewhere")


@import_group.command("mrclam")
@click.argument("dataset_dir", metavar="DATASET_DIR")
@_mrclam_options
def mrclam_cmd(dataset_dir, start, duration, out_path, truth_rate, quiet, **options):
    """A stretch of a UTIAS MRCLAM dataset (DATASET_DIR: e.g. MRCLAM_Dataset7, .dat or .dat.gz files).

    Robots 0-4 are the dataset's robots 1-5, landmarks L0-L14 its subjects 6-20. Error model
    defaults calibrated on Datasets 6 and 7 (docs/tracking.md, "The MRCLAM error model").
    """
    from .io.motion import save_motion
    from .io.motion_read import parse_motion
    from .io.mrclam import import_mrclam
    from .scenario import ScenarioError

    s, d = _number(start, "--start"), _number(duration, "--duration", strict=True)
    rate = _number(truth_rate, "--truth-rate", strict=True)
    model = _model(options)
    _not_a_dataset_file(dataset_dir, out_path)
    try:
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow is refused below, by its entry
            data = import_mrclam(dataset_dir, s, d, error_model=model, truth_rate=rate)
        # its checks name the entry of the motion made (nothing is written yet)
        motion = parse_motion(data, source=f"{dataset_dir} (imported)")
    except (ScenarioError, ValueError) as exc:
        _fail(str(exc))
    try:
        save_motion(motion, out_path)
    except OSError as exc:
        _fail(f"{out_path}: cannot write ({exc.strerror})")
    if not quiet:
        meta = data["meta"]
        click.echo(f"wrote {out_path}: {motion.name}: {len(motion.odo_t)} odometry samples ({meta['odometry_raw_samples']} "
                   f"raw, merged over {model.merge:g} s), {len(motion.spans)} spans, {meta['measurements_robot']} robot and "
                   f"{meta['measurements_landmark']} landmark measurements ({meta['dropped_unknown_barcode']} misread "
                   f"barcodes dropped), truth at {rate:g} Hz ({len(data.get('truth', {}).get('t', []))} times)")
