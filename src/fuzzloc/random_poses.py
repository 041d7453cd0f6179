"""Random configurations of a group: pairwise distinct positions and headings, and the pairs within a range.

:func:`random_poses` draws the truth of a simulated group (still or moving); :func:`pairs_near`
finds the pairs within a distance without the ``n x n`` matrix (the simulator's sensing range and
the separation test), on the same doubles as that matrix's test.
"""

from __future__ import annotations

import math

import numpy as np

from .scenario import Truth

__all__ = ["random_poses", "pairs_near", "row_blocks", "block_rows", "as_rng", "check_n", "BLOCK"]

_TWO_PI = 2.0 * math.pi


def _circular_distance(a, b):
    """``|a - b|`` modulo 2 pi, in ``[0, pi]``."""
    d = np.mod(np.asarray(a) - np.asarray(b), _TWO_PI)
    return np.minimum(d, _TWO_PI - d)


def as_rng(rng):
    """``rng`` itself if a numpy Generator, else ``numpy.random.default_rng(rng)``."""
    if isinstance(rng, np.random.Generator):
        return rng
    return np.random.default_rng(rng)


#: elements per block of rows of an n x n computation (32 MB per float64 temporary)
BLOCK = 2**22


def block_rows(n):
    """Rows per block of an ``n x n`` computation: :data:`BLOCK` elements at most (one row at least)."""
    return max(1, BLOCK // max(n, 1))


def row_blocks(n):
    """``(r0, r1)`` blocks of the rows of an ``n x n`` computation (:func:`block_rows` rows each)."""
    step = block_rows(n)
    return [(r0, min(n, r0 + step)) for r0 in range(0, n, step)]


#: candidate pairs beyond which the neighbour searches give way to blocks of rows
_MAX_CANDIDATES = 2**25


def _windows(keys, lo, hi):
    """For each query ``k``, the indices of the sorted ``keys`` in ``[lo[k], hi[k]]``:
    ``(query, index)`` arrays, or None if there are more than :data:`_MAX_CANDIDATES`."""
    start = np.searchsorted(keys, lo, side="left")
    count = np.searchsorted(keys, hi, side="right") - start
    total = int(count.sum())
    if total > _MAX_CANDIDATES:
        return None
    query = np.repeat(np.arange(len(lo)), count)
    offset = np.arange(total) - np.repeat(np.cumsum(count) - count, count)
    return query, start[query] + offset


def pairs_near(x, y, radius, strict):
    """The pairs ``(i, j)``, ``i != j``, with ``hypot(x_j - x_i, y_j - y_i) < radius`` (``strict``)
    or ``<= radius``, sorted by ``(i, j)``, and their distances; None if the search would
    take too many candidates.

    The same test, on the same doubles, as on the whole ``n x n`` matrix: candidates are the
    pairs whose x lie within a window wider than ``radius`` (a pair outside it has
    ``|x_j - x_i| > radius``, hence a distance above it, whatever the rounding).
    """
    if not np.isfinite(radius):
        return None
    order = np.argsort(x, kind="stable")
    xs = x[order]
    w = radius * (1.0 + 1e-6) + 4.0 * float(np.spacing(np.max(np.abs(x)) if len(x) else 0.0))
    found = _windows(xs, x - w, x + w)
    if found is None:
        return None
    i, j = found[0], order[found[1]]
    d = np.hypot(x[j] - x[i], y[j] - y[i])
    keep = (i != j) & ((d < radius) if strict else (d <= radius))
    i, j, d = i[keep], j[keep], d[keep]
    by = np.argsort(i * len(x) + j, kind="stable")
    return i[by], j[by], d[by]


def _close_to_earlier_positions(x, y, separation):
    """Per robot j, whether some robot i < j is closer than ``separation``."""
    n = len(x)
    near = pairs_near(x, y, separation, strict=True)
    if near is None:
        return _close_to_earlier(n, lambda r0, r1: np.hypot(x[None, :] - x[r0:r1, None], y[None, :] - y[r0:r1, None]),
                                 separation)
    i, j, _ = near
    bad = np.zeros(n, dtype=bool)
    bad[j[i < j]] = True
    return bad


def _close_to_earlier_headings(theta, separation):
    """Per robot j, whether some robot i < j has a heading closer than ``separation`` (mod 2 pi).

    Candidates: the headings within a window wider than ``separation`` above each one, on
    the sorted headings followed by the same plus 2 pi (the pairs across the cut at pi);
    the test is the one on the whole matrix, ``_circular_distance(theta_j, theta_i)``.
    """
    n = len(theta)
    order = np.argsort(theta, kind="stable")
    ts = theta[order]
    keys = np.concatenate([ts, ts + _TWO_PI])
    w = separation * (1.0 + 1e-6) + 1e-12
    found = _windows(keys, theta, theta + w) if np.isfinite(w) else None
    if found is None:
        return _close_to_earlier(n, lambda r0, r1: _circular_distance(theta[None, :], theta[r0:r1, None]), separation)
    i, j = found[0], np.concatenate([order, order])[found[1]]
    a, b = np.minimum(i, j), np.maximum(i, j)  # the earlier robot and the later one
    close = (a != b) & (_circular_distance(theta[b], theta[a]) < separation)
    bad = np.zeros(n, dtype=bool)
    bad[b[close]] = True
    return bad


def _close_to_earlier(n, distance_rows, separation):
    """Per robot j, whether some robot i < j is closer than ``separation``; ``distance_rows(r0, r1)``
    gives the distances of rows ``r0:r1`` (an ``(r1 - r0, n)`` block of the ``n x n`` matrix)."""
    bad = np.zeros(n, dtype=bool)
    cols = np.arange(n)
    for r0, r1 in row_blocks(n):
        close = (cols[None, :] > np.arange(r0, r1)[:, None]) & (distance_rows(r0, r1) < separation)
        bad |= close.any(axis=0)
    return bad


#: the smallest square side :func:`random_poses` draws in (its uniform draws keep 53 bits above it)
_SIZE_MIN = 1e-290


def random_poses(n, rng=None, size=100.0, min_separation=None, heading_separation=None, max_rounds=1000):
    """Random, pairwise distinct poses of ``n`` robots.

    Parameters
    ----------
    n : int
        Number of robots (at least 1).
    rng : numpy.random.Generator or int or None
        Random generator, or a seed for :func:`numpy.random.default_rng`.
    size : float
        Positions are uniform in the square ``[0, size]^2``.
    min_separation : float, optional
        Minimal distance between two robots. Robots closer than this to an earlier robot
        are redrawn. Default ``size / (10 sqrt(n))``.
    heading_separation : float, optional
        Minimal difference (modulo 2 pi) between two headings. Default ``pi / (10 n)``.
    max_rounds : int
        Maximum number of redraw rounds before giving up.

    Returns
    -------
    Truth
        Positions ``x``, ``y`` and headings ``heading`` uniform in ``[-pi, pi)``.

    Raises
    ------
    ValueError
        If the arguments are invalid or no configuration was found within ``max_rounds``
        redraw rounds (the separations are too large for ``n`` robots).
    """
    n = check_n(n)
    rng = as_rng(rng)
    size = float(size)
    if not (size > 0 and math.isfinite(size)):
        raise ValueError(f"size must be a positive finite number, got {size!r}")
    if size < _SIZE_MIN:  # uniform draws lose their bits near the subnormals: robots would coincide
        raise ValueError(f"size must be at least {_SIZE_MIN:g}, got {size!r}: positions drawn in so small a square round "
                         "onto each other")
    if min_separation is None:
        min_separation = size / (10.0 * math.sqrt(n))
    if heading_separation is None:
        heading_separation = math.pi / (10.0 * n)
    if min_separation < 0 or heading_separation < 0:
        raise ValueError("separations must not be negative")

    x = rng.uniform(0.0, size, n)
    y = rng.uniform(0.0, size, n)
    for _ in range(max_rounds):
        # robot j is too close to an earlier robot: redraw j
        bad = _close_to_earlier_positions(x, y, min_separation)
        if not bad.any():
            break
        k = int(bad.sum())
        x[bad] = rng.uniform(0.0, size, k)
        y[bad] = rng.uniform(0.0, size, k)
    else:
        raise ValueError(f"no positions of {n} robots at least {min_separation:g} apart found in a square of side {size:g}")

    theta = rng.uniform(-math.pi, math.pi, n)
    for _ in range(max_rounds):
        bad = _close_to_earlier_headings(theta, heading_separation)
        if not bad.any():
            break
        theta[bad] = rng.uniform(-math.pi, math.pi, int(bad.sum()))
    else:
        raise ValueError(f"no headings of {n} robots at least {heading_separation:g} apart found")
    return Truth(x=x, y=y, heading=theta)


def check_n(n):
    """``n`` as an int, or ValueError unless it is a positive integer."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")
    return int(n)
