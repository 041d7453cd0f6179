"""Reading one UTIAS MRCLAM dataset directory into arrays (no error model, no windowing).

The dataset (K. Y. K. Leung et al., IJRR 30(8), 2011) has 17 whitespace tables per directory,
each as ``NAME.dat`` or ``NAME.dat.gz`` (``#`` comments): ``Barcodes``, ``Landmark_Groundtruth``
and, for robots ``N = 1..5``, ``RobotN_Groundtruth``, ``RobotN_Measurement``, ``RobotN_Odometry``.
Robots are renumbered from 0 (dataset robot ``N`` is fuzzloc robot ``N - 1``); the landmarks,
subjects 6-20, become landmarks 0-14. The measurement files hold **barcodes** in their second
column (their header says "Subject #"): :func:`read_dataset` maps them through ``Barcodes.dat``.
"""

from __future__ import annotations

import os
import re
import warnings
from dataclasses import dataclass

import numpy as np

from ..scenario import ScenarioError

__all__ = ["MrclamDataset", "read_dataset", "ROBOTS", "FIRST_LANDMARK_SUBJECT"]

ROBOTS = 5
#: subjects 1-5 are the robots, 6-20 the landmarks
FIRST_LANDMARK_SUBJECT = 6
_COLUMNS = {"Barcodes": 2, "Landmark_Groundtruth": 5, "Groundtruth": 4, "Measurement": 4, "Odometry": 3}


@dataclass(frozen=True)
class MrclamDataset:
    """The tables of one MRCLAM dataset, robots indexed from 0.

    Attributes
    ----------
    name : str
        The directory's name (e.g. ``"MRCLAM_Dataset7"``).
    truth, odometry : list of ndarray
        Per robot, ``(T, 4)`` Vicon rows ``t, x, y, heading`` and ``(K, 3)`` rows ``t, v, omega``
        (commanded speed and turn rate), sorted by time.
    meas : ndarray
        ``(M, 5)`` rows ``t, from, to, range, bearing`` of every robot, sorted by time (stable),
        ``to`` a subject index: ``0..4`` a robot, ``5 + k`` landmark ``k``.
    landmarks : ndarray
        ``(15, 4)`` rows ``x, y, x std-dev, y std-dev`` of landmarks 0..14.
    misread_t, own_t : ndarray
        The times of the measurements dropped: barcode in no file (misreads), or the measuring
        robot's own barcode.
    t0 : float
        The dataset's first record (Unix time, s), over all the robots' files.
    """

    name: str
    truth: list
    odometry: list
    meas: np.ndarray
    landmarks: np.ndarray
    misread_t: np.ndarray
    own_t: np.ndarray
    t0: float

    @property
    def dropped_unknown(self) -> int:
        return len(self.misread_t)


def _path(directory, stem):
    for ext in (".dat", ".dat.gz"):
        p = os.path.join(directory, stem + ext)
        if os.path.isfile(p):
            return p
    raise ScenarioError(os.path.join(directory, stem + ".dat"), None, "no such file (nor .dat.gz): not a MRCLAM dataset directory")


def _table(directory, stem, kind) -> np.ndarray:
    """One table as a float array with the kind's column count; bad rows name the file."""
    path = _path(directory, stem)
    try:
        with warnings.catch_warnings():  # an empty table (a robot that measured nothing) is valid
            warnings.simplefilter("ignore", UserWarning)
            a = np.loadtxt(path, comments="#", ndmin=2, dtype=np.float64)
    except (ValueError, OSError, EOFError) as exc:  # gzip errors are OSError / EOFError
        reason = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        at = re.search(r" at row (\d+), column (\d+)\.?$", reason)  # numpy counts the data rows from 0
        if at:
            raise ScenarioError(path, f"data row {int(at.group(1)) + 1}",
                                f"not a MRCLAM table ({reason[:at.start()]}, column {at.group(2)})") from None
        raise ScenarioError(path, None, f"not a MRCLAM table ({reason})") from None
    cols = _COLUMNS[kind]
    if a.size == 0:
        a = np.empty((0, cols))
    if a.shape[1] != cols:
        raise ScenarioError(path, None, f"expected {cols} columns, got {a.shape[1]}")
    _refuse_rows(path, ~np.isfinite(a).all(axis=1), "is not finite")
    _refuse_rows(path, (np.abs(a) > _LARGEST).any(axis=1), f"holds a number beyond {_LARGEST:g} (no table of a "
                                                             "recording holds one)")
    if kind == "Measurement":  # a range below 0 would be clipped to a certain 0: the robots at one place
        _refuse_rows(path, a[:, 2] < 0, "has a range below 0: {}", a[:, 2])
    if kind in ("Groundtruth", "Measurement", "Odometry") and np.any(np.diff(a[:, 0]) < 0):
        row = int(np.argmax(np.diff(a[:, 0]) < 0)) + 2
        raise ScenarioError(path, f"data row {row}", "time goes backwards")
    return a


#: the largest magnitude a table may hold (times are about 1.2e9 s)
_LARGEST = 1e15


def _refuse_rows(path, bad, reason, values=None):
    """A ``ScenarioError`` naming the first row of ``bad`` and ``reason``, if any row is bad
    (``reason`` formatted with that row's entry of ``values``, if given)."""
    if bad.any():
        row = int(np.argmax(bad))
        raise ScenarioError(path, f"data row {row + 1}", reason if values is None else reason.format(f"{values[row]:g}"))


def _integers(column):
    """A column of indices as int64; a number that is no index (a fraction, or beyond int64,
    which the cast would turn into garbage with a warning) becomes -1."""
    whole = (column == np.floor(column)) & (np.abs(column) < 2.0**62)
    return np.where(whole, column, -1).astype(np.int64)


def _subjects(directory):
    """Barcode -> subject index (0-based: robots 0-4, landmarks 5-19) as a lookup array."""
    path = _path(directory, "Barcodes")
    b = _table(directory, "Barcodes", "Barcodes")
    subj, code = _integers(b[:, 0]), _integers(b[:, 1])
    if set(subj.tolist()) != set(range(1, 21)) or len(subj) != 20 or code.min() < 0 or len(set(code.tolist())) != 20:
        raise ScenarioError(path, None, "expected subjects 1..20, each with its own non-negative barcode")
    lookup = np.full(int(code.max()) + 1, -1, dtype=np.int64)
    lookup[code] = subj - 1
    return lookup


def _landmarks(directory):
    path = _path(directory, "Landmark_Groundtruth")
    a = _table(directory, "Landmark_Groundtruth", "Landmark_Groundtruth")
    subj = _integers(a[:, 0])  # 6.7 is no subject (a cast would read it as 6)
    if sorted(subj.tolist()) != list(range(FIRST_LANDMARK_SUBJECT, 21)) or np.any(a[:, 3:] < 0):
        raise ScenarioError(path, None, "expected landmarks 6..20 once each, with std-devs >= 0")
    return a[np.argsort(subj), 1:]


def _measurements(directory, lookup):
    """Every robot's measurements with barcodes mapped to subjects; misreads dropped and counted."""
    rows, unknown, own = [], [], []
    for r in range(ROBOTS):
        m = _table(directory, f"Robot{r + 1}_Measurement", "Measurement")
        code = _integers(m[:, 1])
        known = (code >= 0) & (code < len(lookup)) & (code == m[:, 1])
        subj = np.full(len(m), -1, dtype=np.int64)
        subj[known] = lookup[code[known]]
        keep = (subj >= 0) & (subj != r)
        unknown.append(m[subj < 0, 0])
        own.append(m[subj == r, 0])
        rows.append(np.column_stack([m[keep, 0], np.full(keep.sum(), r), subj[keep], m[keep, 2], m[keep, 3]]))
    meas = np.concatenate(rows)
    return meas[np.argsort(meas[:, 0], kind="stable")], np.sort(np.concatenate(unknown)), np.sort(np.concatenate(own))


def read_dataset(directory) -> MrclamDataset:
    """Read a MRCLAM dataset directory (``.dat`` or ``.dat.gz`` files).

    Parameters
    ----------
    directory : path
        The folder holding the 17 files (e.g. ``MRCLAM_Dataset7``).

    Raises
    ------
    ScenarioError
        A missing directory or file, or a table that is not the dataset's, naming the file.
    """
    directory = os.fspath(directory)
    if not os.path.isdir(directory):
        raise ScenarioError(directory, None, "no such directory")
    lookup = _subjects(directory)
    landmarks = _landmarks(directory)
    truth = [_table(directory, f"Robot{r + 1}_Groundtruth", "Groundtruth") for r in range(ROBOTS)]
    odometry = [_table(directory, f"Robot{r + 1}_Odometry", "Odometry") for r in range(ROBOTS)]
    meas, unknown, own = _measurements(directory, lookup)
    for r, g in enumerate(truth):
        if len(g) < 2:
            raise ScenarioError(_path(directory, f"Robot{r + 1}_Groundtruth"), None, "needs at least 2 rows")
    firsts = [a[0, 0] for a in (*truth, *odometry) if len(a)] + ([meas[0, 0]] if len(meas) else [])
    return MrclamDataset(os.path.basename(os.path.normpath(directory)), truth, odometry, meas, landmarks,
                         unknown, own, float(min(firsts)))
