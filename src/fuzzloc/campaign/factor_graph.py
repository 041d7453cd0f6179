"""The GTSAM method: a factor-graph least-squares estimate with marginal covariances.

Each fuzzy measurement becomes a Gaussian one: ``gfn(a, s1, s2)`` of mean ``a`` and sigma
``(s1 + s2) / 2``, ``tfn(l, a, u)`` of mean ``a`` and sigma ``(u - l) / 6``. Azimuth groups have
Point2 unknowns and a custom factor (azimuth clockwise from north, distance, or both of a pair);
bearing groups Pose2 unknowns with GTSAM's bearing, range and bearing-range factors. The
reference robot is fixed at the origin by a tight prior (heading 0 with bearings: the frame of
fuzzloc's result). Levenberg-Marquardt starts from the given positions (the midpoints of
fuzzloc's boxes), so that a campaign compares covariances, not convergence.

At level ``r`` a robot counts as covered when its true position lies in the ellipse of its
marginal at Mahalanobis distance ``k = sqrt(-2 ln r)``, the sigma multiple of a gfn's cut at
``r`` (``k = 3`` at r = 0.011), or a fixed ``k`` (``gtsam_sigmas`` in a spec; 3 in
``bench/gtsam_compare.py``).

gtsam is optional (``pip install gtsam``): :func:`unavailable` says why it cannot be used.
Building the graph adds one factor per measured pair through GTSAM's Python API (no
vectorized form exists); everything around it is numpy over the pairs.
"""

from __future__ import annotations

import math

import numpy as np

from ..entries import GFN, TFN

__all__ = ["unavailable", "sigmas", "azimuth_graph", "bearing_graph", "solve", "positions", "inside", "box_side",
           "sigma_multiple"]

_MIN_SIGMA = 1e-6
_PRIOR_SIGMA = 1e-6


def unavailable() -> str | None:
    """``None`` if gtsam can be imported, else the reason (one line)."""
    try:
        import gtsam  # noqa: F401
    except ImportError as exc:
        return f"gtsam is not importable ({exc}); pip install gtsam"
    return None


def sigmas(e):
    """Means and sigmas of the Gaussian measurements of the fuzzy entries ``e`` (arrays over them)."""
    p, fam = e.params, e.family
    if np.any((fam != GFN) & (fam != TFN)):
        raise ValueError("the gtsam method reads gfn and tfn measurements only")
    gfn = fam == GFN
    mean = np.where(gfn, p[:, 0], p[:, 1])
    sigma = np.where(gfn, 0.5 * (p[:, 1] + p[:, 2]), (p[:, 2] - p[:, 0]) / 6.0)
    return mean, np.maximum(sigma, _MIN_SIGMA)


def _pairs(sc, angle):
    """The off-diagonal pairs measured by ``angle`` or ``distance``: ``i, j`` and per kind (mean,
    sigma) arrays, NaN where that kind is missing."""
    keys, parts = [], {}
    for kind in (angle, "distance"):
        e = sc.entries(kind) if sc.has(kind) else None
        if e is not None and len(e):
            off = e.i != e.j
            mean, sig = sigmas(e)
            parts[kind] = (e.key[off], mean[off], sig[off])
            keys.append(e.key[off])
    key = np.unique(np.concatenate(keys)) if keys else np.zeros(0, dtype=np.intp)
    out = {}
    for kind in (angle, "distance"):
        m = np.full((2, len(key)), np.nan)
        if kind in parts:
            k, mean, sig = parts[kind]
            at = np.searchsorted(key, k)
            m[0, at], m[1, at] = mean, sig
        out[kind] = m
    return key // sc.n, key % sc.n, out


def _wrap(a):
    return (a + math.pi) % (2 * math.pi) - math.pi


def _azimuth_error(a, d):
    """A CustomFactor error of (azimuth ``a``, distance ``d``), either of them None when missing."""
    rows = [r for r, v in ((0, a), (1, d)) if v is not None]

    def err(this, v, H):
        pi_, pj = v.atPoint2(this.keys()[0]), v.atPoint2(this.keys()[1])
        dx, dy = pj[0] - pi_[0], pj[1] - pi_[1]
        r2 = dx * dx + dy * dy
        r = math.sqrt(r2)
        e = np.array([_wrap(math.atan2(dx, dy) - a) if a is not None else 0.0, r - d if d is not None else 0.0])[rows]
        if H is not None:
            # d atan2(dx, dy) / d(dx, dy) = (dy, -dx) / r²; d r / d(dx, dy) = (dx, dy) / r; at r = 0
            # (an iterate putting both robots at one place) neither has a direction: no gradient, not
            # 0 / 0 (a nan Jacobian, and numpy's warning on the workers' stderr)
            J = np.array([[dy / r2, -dx / r2], [dx / r, dy / r]])[rows] if r2 > 0.0 else np.zeros((len(rows), 2))
            H[0] = -J
            H[1] = J
        return e

    return err


def azimuth_graph(sc, init, ref):
    """The factor graph and initial Point2 values of an azimuth (and distance) group."""
    import gtsam

    graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
    for k in range(sc.n):
        values.insert(k, np.array(init[k, :2], dtype=float))
    graph.add(gtsam.PriorFactorPoint2(ref, np.zeros(2), gtsam.noiseModel.Isotropic.Sigma(2, _PRIOR_SIGMA)))
    i, j, m = _pairs(sc, "azimuth")
    az, dist = m["azimuth"], m["distance"]
    for k in range(len(i)):  # one GTSAM factor per measured pair, through its Python API
        a = None if np.isnan(az[0, k]) else float(az[0, k])
        d = None if np.isnan(dist[0, k]) else float(dist[0, k])
        s = [x for x, v in ((az[1, k], a), (dist[1, k], d)) if v is not None]
        model = gtsam.noiseModel.Diagonal.Sigmas(np.array(s))
        graph.add(gtsam.CustomFactor(model, [int(i[k]), int(j[k])], _azimuth_error(a, d)))
    return graph, values


def bearing_graph(sc, init, ref):
    """The factor graph and initial Pose2 values of a bearing (and distance) group."""
    import gtsam

    graph, values = gtsam.NonlinearFactorGraph(), gtsam.Values()
    for k in range(sc.n):
        values.insert(k, gtsam.Pose2(*(float(v) for v in init[k, :3])))
    graph.add(gtsam.PriorFactorPose2(ref, gtsam.Pose2(0, 0, 0), gtsam.noiseModel.Isotropic.Sigma(3, _PRIOR_SIGMA)))
    i, j, m = _pairs(sc, "bearing")
    br, dist = m["bearing"], m["distance"]
    for k in range(len(i)):  # one GTSAM factor per measured pair, through its Python API
        a, b = int(i[k]), int(j[k])
        hb, hd = not np.isnan(br[0, k]), not np.isnan(dist[0, k])
        if hb and hd:
            model = gtsam.noiseModel.Diagonal.Sigmas(np.array([br[1, k], dist[1, k]]))
            graph.add(gtsam.BearingRangeFactorPose2(a, b, gtsam.Rot2(float(br[0, k])), float(dist[0, k]), model))
        elif hb:
            graph.add(gtsam.BearingFactorPose2(a, b, gtsam.Rot2(float(br[0, k])), gtsam.noiseModel.Isotropic.Sigma(1, br[1, k])))
        else:
            graph.add(gtsam.RangeFactorPose2(a, b, float(dist[0, k]), gtsam.noiseModel.Isotropic.Sigma(1, dist[1, k])))
    return graph, values


def solve(graph, values):
    """Levenberg-Marquardt and the marginals: ``(estimate, marginals, iterations)``."""
    import gtsam

    opt = gtsam.LevenbergMarquardtOptimizer(graph, values)
    result = opt.optimize()
    return result, gtsam.Marginals(graph, result), int(opt.iterations())


def positions(kind, result, marginals, n):
    """Estimated positions ``(n, 2)`` and their marginal covariances ``(n, 2, 2)`` in the
    reference frame (a pose's position block rotated out of the pose's own frame)."""
    mu, cov = np.empty((n, 2)), np.empty((n, 2, 2))
    for i in range(n):  # one marginal per robot, through GTSAM's API
        if kind == "azimuth":
            mu[i] = result.atPoint2(i)
            cov[i] = marginals.marginalCovariance(i)
        else:
            pose = result.atPose2(i)
            c, s = math.cos(pose.theta()), math.sin(pose.theta())
            R = np.array([[c, -s], [s, c]])
            mu[i] = (pose.x(), pose.y())
            cov[i] = R @ marginals.marginalCovariance(i)[:2, :2] @ R.T
    return mu, cov


def sigma_multiple(level: float, fixed: float | None = None) -> float:
    """The Mahalanobis radius of the ellipse standing for level ``level`` (see the module's doc)."""
    return float(fixed) if fixed is not None else math.sqrt(-2.0 * math.log(level))


def inside(mu, cov, truth_xy, k: float) -> np.ndarray:
    """Per robot, whether the true position lies within Mahalanobis distance ``k`` of the estimate."""
    e = np.asarray(truth_xy, float) - mu
    d2 = np.einsum("ni,ni->n", e, np.linalg.solve(cov, e[..., None])[..., 0])
    return d2 <= k * k


def box_side(cov, k: float) -> np.ndarray:
    """Per robot, half of width + height of the bounding box of the ellipse of radius ``k``."""
    return k * (np.sqrt(cov[:, 0, 0]) + np.sqrt(cov[:, 1, 1]))
