#!/usr/bin/env python3
"""Audit the relations of Section 4.2 of the seed paper against planar geometry.

Standalone (numpy + standard library only); does not import fuzzloc.

Conventions (the project's, see docs/paper-notes.md):
  * angles in radians; ``a ~ b`` means a = b (mod 2 pi);
  * azimuth  alpha_ij = atan2(x_j - x_i, y_j - y_i)     (clockwise from north, eq. 30);
  * heading  theta_i counterclockwise from the x axis;
  * bearing  beta_ij  = atan2(y_j - y_i, x_j - x_i) - theta_i (counterclockwise from the heading);
  * d_ij = Euclidean distance.

For every printed relation of eqs. 31-40, every corrected relation and every stronger relation,
the script evaluates the residual on all ordered triples (or pairs / quadruples) of pairwise
distinct robots of many seeded random configurations and prints the maximum residual and a
verdict.  Residuals: ``~`` relations |wrap(lhs - rhs)|; equalities |lhs - rhs| (vector ones: the
Euclidean norm); inequalities max(0, lhs - rhs).  For each failing printed relation it prints
one concrete counter-example.  It then recomputes the numbers of Table 2 from the printed
2-decimal matrix of Example 2.

Usage:  python3 tools/check_paper_relations.py [--seed S] [--configs N] [--robots N]
"""

from __future__ import annotations

import argparse
import itertools
import math
import sys

import numpy as np

PI = math.pi
TWO_PI = 2.0 * math.pi
TOL = 1e-9          # verdict threshold on (suitably normalised) residuals
SQUARE = 10.0       # positions uniform in [0, SQUARE]^2


# ----------------------------------------------------------------------------------------------
# geometry
# ----------------------------------------------------------------------------------------------

def wrap(x):
    """Representative of x modulo 2 pi in [-pi, pi)."""
    return (np.asarray(x, dtype=float) + PI) % TWO_PI - PI


def u_az(a):
    """Unit vector of azimuth a (clockwise from north): (sin a, cos a)."""
    return np.array([math.sin(a), math.cos(a)])


def e_ccw(t):
    """Unit vector of a counterclockwise angle t from the x axis: (cos t, sin t)."""
    return np.array([math.cos(t), math.sin(t)])


class Config:
    """Poses of n robots and their exact azimuth, bearing and distance matrices."""

    def __init__(self, P, theta):
        self.P = np.asarray(P, dtype=float)
        self.theta = np.asarray(theta, dtype=float)
        self.n = len(self.P)
        dx = self.P[None, :, 0] - self.P[:, None, 0]   # dx[i, j] = x_j - x_i
        dy = self.P[None, :, 1] - self.P[:, None, 1]
        self.A = np.arctan2(dx, dy)                            # eq. 30
        self.B = np.arctan2(dy, dx) - self.theta[:, None]      # bearing (not wrapped on purpose)
        self.D = np.hypot(dx, dy)
        np.fill_diagonal(self.A, 0.0)
        np.fill_diagonal(self.B, 0.0)

    @staticmethod
    def random(rng, n, min_sep=0.5, min_heading_gap=1e-3):
        while True:
            P = rng.uniform(0.0, SQUARE, size=(n, 2))
            th = rng.uniform(-PI, PI, size=n)
            d = np.hypot(*(P[:, None, :] - P[None, :, :]).transpose(2, 0, 1))
            gaps = np.abs(wrap(th[:, None] - th[None, :]))
            off = ~np.eye(n, dtype=bool)
            if d[off].min() >= min_sep and gaps[off].min() >= min_heading_gap:
                return Config(P, th)


def cross(p, q):
    return p[0] * q[1] - p[1] * q[0]


def signed_area2(c, i, j, k):
    """Twice the signed area of triangle (p_i, p_j, p_k), counterclockwise positive."""
    return cross(c.P[j] - c.P[i], c.P[k] - c.P[i])


def cayley_menger(D4):
    """Cayley-Menger determinant of 4 points from their distance matrix (0 iff coplanar)."""
    M = np.ones((5, 5))
    M[0, 0] = 0.0
    M[1:, 1:] = D4 ** 2
    return float(np.linalg.det(M))


# ----------------------------------------------------------------------------------------------
# relations
# ----------------------------------------------------------------------------------------------
# Each relation is (name, arity, kind, function).  The function takes (config, *indices) and
# returns (lhs, rhs).  kind: "mod" (~), "eq" (=, scalar or vector), "le" (<=), "sign" (the values
# in lhs all have the same sign; rhs unused), "scaled" (= with residual divided by max(d)^6).

def rel_printed():
    R = []
    # eq. 31, az(A)
    R.append(("eq31.1  a_ij - a_ji ~ pi", 2, "mod",
              lambda c, i, j: (c.A[i, j] - c.A[j, i], PI)))
    R.append(("eq31.2  (a_ij-a_ik)+(a_jk-a_ji)+(a_ki-a_kj) ~ pi", 3, "mod",
              lambda c, i, j, k: ((c.A[i, j] - c.A[i, k]) + (c.A[j, k] - c.A[j, i])
                                  + (c.A[k, i] - c.A[k, j]), PI)))
    R.append(("eq31.3  (a_ij-a_ki) ~ (a_ji-a_jk)+(a_kj-a_ki)", 3, "mod",
              lambda c, i, j, k: (c.A[i, j] - c.A[k, i],
                                  (c.A[j, i] - c.A[j, k]) + (c.A[k, j] - c.A[k, i]))))
    # eq. 35, dist(D)
    R.append(("eq35.1  d_ij = d_ji", 2, "eq",
              lambda c, i, j: (c.D[i, j], c.D[j, i])))
    R.append(("eq35.2  d_ij <= d_ik + d_kj", 3, "le",
              lambda c, i, j, k: (c.D[i, j], c.D[i, k] + c.D[k, j])))
    # eq. 37, azdist(A, D)  (as printed)
    R.append(("eq37    sin(a_ik-a_ij) d_ij = sin(a_ki-a_kj) d_kj", 3, "eq",
              lambda c, i, j, k: (math.sin(c.A[i, k] - c.A[i, j]) * c.D[i, j],
                                  math.sin(c.A[k, i] - c.A[k, j]) * c.D[k, j])))
    # eq. 39, br(B)
    R.append(("eq39.1  (b_ij-b_ik)+(b_jk-b_ji)+(b_ki-b_kj) ~ pi", 3, "mod",
              lambda c, i, j, k: ((c.B[i, j] - c.B[i, k]) + (c.B[j, k] - c.B[j, i])
                                  + (c.B[k, i] - c.B[k, j]), PI)))
    R.append(("eq39.2  (b_ij-b_ki) ~ (b_ji-b_jk)+(b_kj-b_ki)", 3, "mod",
              lambda c, i, j, k: (c.B[i, j] - c.B[k, i],
                                  (c.B[j, i] - c.B[j, k]) + (c.B[k, j] - c.B[k, i]))))
    # eq. 40, brdist(B, D)  (as printed)
    R.append(("eq40    sin(b_ik-b_ij) d_ij = sin(b_ki-b_kj) d_kj", 3, "eq",
              lambda c, i, j, k: (math.sin(c.B[i, k] - c.B[i, j]) * c.D[i, j],
                                  math.sin(c.B[k, i] - c.B[k, j]) * c.D[k, j])))
    return R


def rel_corrected():
    """The valid relation kept under each of the paper's names."""
    R = []
    R.append(("az      a_ji ~ a_ij + pi  (eq31.1; 31.2-3 implied)", 2, "mod",
              lambda c, i, j: (c.A[j, i], c.A[i, j] + PI)))
    R.append(("dist    d_ij = d_ji  (eq35.1)", 2, "eq",
              lambda c, i, j: (c.D[i, j], c.D[j, i])))
    R.append(("dist    d_ij <= d_ik + d_kj  (eq35.2)", 3, "le",
              lambda c, i, j, k: (c.D[i, j], c.D[i, k] + c.D[k, j])))
    R.append(("azdist  sin(a_ik-a_ij) d_ij = sin(a_kj-a_ki) d_kj", 3, "eq",
              lambda c, i, j, k: (math.sin(c.A[i, k] - c.A[i, j]) * c.D[i, j],
                                  math.sin(c.A[k, j] - c.A[k, i]) * c.D[k, j])))
    R.append(("br      (b_ij-b_ik)+(b_jk-b_ji)+(b_ki-b_kj) ~ pi  (eq39.1)", 3, "mod",
              lambda c, i, j, k: ((c.B[i, j] - c.B[i, k]) + (c.B[j, k] - c.B[j, i])
                                  + (c.B[k, i] - c.B[k, j]), PI)))
    R.append(("brdist  sin(b_ik-b_ij) d_ij = sin(b_kj-b_ki) d_kj", 3, "eq",
              lambda c, i, j, k: (math.sin(c.B[i, k] - c.B[i, j]) * c.D[i, j],
                                  math.sin(c.B[k, j] - c.B[k, i]) * c.D[k, j])))
    return R


def _quad_sine(M):
    """sin(m_jl-m_ji) sin(m_kl-m_kj) sin(m_il-m_ik) = sin(m_ij-m_il) sin(m_jk-m_jl) sin(m_ki-m_kl)."""
    def f(c, i, j, k, l):
        X = getattr(c, M)
        lhs = (math.sin(X[j, l] - X[j, i]) * math.sin(X[k, l] - X[k, j])
               * math.sin(X[i, l] - X[i, k]))
        rhs = (math.sin(X[i, j] - X[i, l]) * math.sin(X[j, k] - X[j, l])
               * math.sin(X[k, i] - X[k, l]))
        return lhs, rhs
    return f


def rel_stronger():
    R = []
    # --- azimuths only
    R.append(("S1  az orientation: sin(a_ij-a_ik), sin(a_jk-a_ji), sin(a_ki-a_kj) same sign",
              3, "sign",
              lambda c, i, j, k: ((math.sin(c.A[i, j] - c.A[i, k]),
                                   math.sin(c.A[j, k] - c.A[j, i]),
                                   math.sin(c.A[k, i] - c.A[k, j])), None)))
    R.append(("S2  az angle sum: |w(a_ij-a_ik)+w(a_jk-a_ji)+w(a_ki-a_kj)| = pi", 3, "eq",
              lambda c, i, j, k: (abs(float(wrap(c.A[i, j] - c.A[i, k])
                                            + wrap(c.A[j, k] - c.A[j, i])
                                            + wrap(c.A[k, i] - c.A[k, j]))), PI)))
    R.append(("S3  az quadrilateral sine condition (4 robots)", 4, "eq", _quad_sine("A")))
    # --- azimuths and distances
    R.append(("S4  az closure: d_ij u(a_ij) + d_jk u(a_jk) + d_ki u(a_ki) = 0", 3, "eq",
              lambda c, i, j, k: (c.D[i, j] * u_az(c.A[i, j]) + c.D[j, k] * u_az(c.A[j, k])
                                  + c.D[k, i] * u_az(c.A[k, i]), np.zeros(2))))
    R.append(("S5  az position: p_j - p_i = d_ij u(a_ij)", 2, "eq",
              lambda c, i, j: (c.P[j] - c.P[i], c.D[i, j] * u_az(c.A[i, j]))))
    R.append(("S6  az law of cosines: d_jk^2 = d_ij^2+d_ik^2-2 d_ij d_ik cos(a_ik-a_ij)", 3, "eq",
              lambda c, i, j, k: (c.D[j, k] ** 2,
                                  c.D[i, j] ** 2 + c.D[i, k] ** 2
                                  - 2 * c.D[i, j] * c.D[i, k] * math.cos(c.A[i, k] - c.A[i, j]))))
    R.append(("S7  az double area: d_ij d_ik sin(a_ij-a_ik) = d_jk d_ji sin(a_jk-a_ji)"
              " = d_ki d_kj sin(a_ki-a_kj) = 2S", 3, "eq",
              lambda c, i, j, k: (np.array([c.D[i, j] * c.D[i, k] * math.sin(c.A[i, j] - c.A[i, k]),
                                            c.D[j, k] * c.D[j, i] * math.sin(c.A[j, k] - c.A[j, i]),
                                            c.D[k, i] * c.D[k, j] * math.sin(c.A[k, i] - c.A[k, j])]),
                                  np.full(3, signed_area2(c, i, j, k)))))
    # --- bearings (with / without headings)
    R.append(("S8  br reverse: b_ji - b_ij ~ pi + theta_i - theta_j", 2, "mod",
              lambda c, i, j: (c.B[j, i] - c.B[i, j], PI + c.theta[i] - c.theta[j])))
    R.append(("S9  br/az link: b_ij ~ pi/2 - a_ij - theta_i", 2, "mod",
              lambda c, i, j: (c.B[i, j], PI / 2 - c.A[i, j] - c.theta[i])))
    R.append(("S10 br orientation: sin(b_ik-b_ij), sin(b_ji-b_jk), sin(b_kj-b_ki) same sign",
              3, "sign",
              lambda c, i, j, k: ((math.sin(c.B[i, k] - c.B[i, j]),
                                   math.sin(c.B[j, i] - c.B[j, k]),
                                   math.sin(c.B[k, j] - c.B[k, i])), None)))
    R.append(("S11 br angle sum: |w(b_ik-b_ij)+w(b_ji-b_jk)+w(b_kj-b_ki)| = pi", 3, "eq",
              lambda c, i, j, k: (abs(float(wrap(c.B[i, k] - c.B[i, j])
                                            + wrap(c.B[j, i] - c.B[j, k])
                                            + wrap(c.B[k, j] - c.B[k, i]))), PI)))
    R.append(("S12 br quadrilateral sine condition (4 robots)", 4, "eq", _quad_sine("B")))
    # --- bearings and distances
    R.append(("S13 br law of cosines: d_jk^2 = d_ij^2+d_ik^2-2 d_ij d_ik cos(b_ik-b_ij)", 3, "eq",
              lambda c, i, j, k: (c.D[j, k] ** 2,
                                  c.D[i, j] ** 2 + c.D[i, k] ** 2
                                  - 2 * c.D[i, j] * c.D[i, k] * math.cos(c.B[i, k] - c.B[i, j]))))
    R.append(("S14 br double area: d_ij d_ik sin(b_ik-b_ij) = d_ji d_jk sin(b_ji-b_jk)"
              " = d_ki d_kj sin(b_kj-b_ki) = 2S", 3, "eq",
              lambda c, i, j, k: (np.array([c.D[i, j] * c.D[i, k] * math.sin(c.B[i, k] - c.B[i, j]),
                                            c.D[j, i] * c.D[j, k] * math.sin(c.B[j, i] - c.B[j, k]),
                                            c.D[k, i] * c.D[k, j] * math.sin(c.B[k, j] - c.B[k, i])]),
                                  np.full(3, signed_area2(c, i, j, k)))))
    R.append(("S15 br closure (heading-free, frame of i):"
              " d_ij e(b_ij) - d_ik e(b_ik) - d_jk e(b_ij-b_ji+b_jk) = 0", 3, "eq",
              lambda c, i, j, k: (c.D[i, j] * e_ccw(c.B[i, j]) - c.D[i, k] * e_ccw(c.B[i, k])
                                  - c.D[j, k] * e_ccw(c.B[i, j] - c.B[j, i] + c.B[j, k]),
                                  np.zeros(2))))
    R.append(("S16 br closure with headings:"
              " sum d e(b_ij+th_i) + d e(b_jk+th_j) + d e(b_ki+th_k) = 0", 3, "eq",
              lambda c, i, j, k: (c.D[i, j] * e_ccw(c.B[i, j] + c.theta[i])
                                  + c.D[j, k] * e_ccw(c.B[j, k] + c.theta[j])
                                  + c.D[k, i] * e_ccw(c.B[k, i] + c.theta[k]), np.zeros(2))))
    # --- distances only
    R.append(("S17 dist planarity: Cayley-Menger det of 4 robots = 0 (/max d^6)", 4, "scaled",
              lambda c, i, j, k, l: (cayley_menger(c.D[np.ix_([i, j, k, l], [i, j, k, l])]),
                                     float(c.D[np.ix_([i, j, k, l], [i, j, k, l])].max()) ** 6)))
    return R


def residual(kind, lhs, rhs):
    if kind == "mod":
        return float(abs(wrap(lhs - rhs)))
    if kind == "eq":
        return float(np.linalg.norm(np.atleast_1d(np.asarray(lhs, float) - np.asarray(rhs, float))))
    if kind == "le":
        return max(0.0, float(lhs - rhs))
    if kind == "sign":
        s = lhs
        return max(0.0, -s[0] * s[1], -s[1] * s[2], -s[0] * s[2])
    if kind == "scaled":
        return abs(lhs) / rhs
    raise ValueError(kind)


def tuples(n, arity):
    return itertools.permutations(range(n), arity)


def evaluate(relations, configs):
    """Return {name: (max residual, arg)} over all configs and ordered tuples."""
    out = {}
    for name, arity, kind, f in relations:
        best = (-1.0, None)
        for ci, c in enumerate(configs):
            for t in tuples(c.n, arity):
                lhs, rhs = f(c, *t)
                r = residual(kind, lhs, rhs)
                if r > best[0]:
                    best = (r, (ci, t))
        out[name] = best
    return out


def verdict(r):
    return "holds" if r <= TOL else "FAILS"


def print_table(title, relations, results):
    print(f"\n== {title}")
    print(f"   {'relation':<92s} {'max residual':>13s}  verdict")
    for name, *_ in relations:
        r, _ = results[name]
        print(f"   {name:<92s} {r:13.3e}  {verdict(r)}")


# ----------------------------------------------------------------------------------------------
# counter-examples and special checks
# ----------------------------------------------------------------------------------------------

def fmt(x, d=4):
    return f"{x:.{d}f}"


def fp(x, d=4):
    """fmt, with parentheses around negative numbers (for printed formulas)."""
    return f"({x:.{d}f})" if x < 0 else f"{x:.{d}f}"


def describe_config(c, label):
    print(f"   {label}: n = {c.n} robots (1-based indices below)")
    for i in range(c.n):
        print(f"     R{i + 1}: x = {fmt(c.P[i, 0])}, y = {fmt(c.P[i, 1])}, theta = {fmt(c.theta[i])}")


def show_matrix(name, M):
    n = len(M)
    for i in range(n):
        row = "  ".join(f"{M[i, j]: .4f}" for j in range(n))
        print(f"     {name if i == 0 else ' ' * len(name)} [{row}]")


def counter_examples(ce):
    print("\n== Counter-examples for the failing printed relations")
    describe_config(ce, "configuration CE")
    show_matrix("A (azimuth) =", ce.A)
    show_matrix("B (bearing) =", ce.B)
    show_matrix("D (distance)=", ce.D)
    i, j, k = 0, 1, 2
    print(f"   triple (i, j, k) = (1, 2, 3)")

    # eq. 37
    lhs = math.sin(ce.A[i, k] - ce.A[i, j]) * ce.D[i, j]
    rhs = math.sin(ce.A[k, i] - ce.A[k, j]) * ce.D[k, j]
    cor = math.sin(ce.A[k, j] - ce.A[k, i]) * ce.D[k, j]
    print("   eq. 37: sin(a_13 - a_12) d_12 = "
          f"sin({fmt(ce.A[i, k])} - {fp(ce.A[i, j])}) * {fmt(ce.D[i, j])} = {fmt(lhs)}")
    print("           sin(a_31 - a_32) d_32 = "
          f"sin({fmt(ce.A[k, i])} - {fp(ce.A[k, j])}) * {fmt(ce.D[k, j])} = {fmt(rhs)}"
          f"   (printed: FAILS, |lhs - rhs| = {fmt(abs(lhs - rhs))})")
    print(f"           corrected rhs sin(a_32 - a_31) d_32 = {fmt(cor)}"
          f"   (|lhs - rhs| = {abs(lhs - cor):.1e})")

    # eq. 40
    lhs = math.sin(ce.B[i, k] - ce.B[i, j]) * ce.D[i, j]
    rhs = math.sin(ce.B[k, i] - ce.B[k, j]) * ce.D[k, j]
    cor = math.sin(ce.B[k, j] - ce.B[k, i]) * ce.D[k, j]
    print("   eq. 40: sin(b_13 - b_12) d_12 = "
          f"sin({fmt(ce.B[i, k])} - {fp(ce.B[i, j])}) * {fmt(ce.D[i, j])} = {fmt(lhs)}")
    print("           sin(b_31 - b_32) d_32 = "
          f"sin({fmt(ce.B[k, i])} - {fp(ce.B[k, j])}) * {fmt(ce.D[k, j])} = {fmt(rhs)}"
          f"   (printed: FAILS, |lhs - rhs| = {fmt(abs(lhs - rhs))})")
    print(f"           corrected rhs sin(b_32 - b_31) d_32 = {fmt(cor)}"
          f"   (|lhs - rhs| = {abs(lhs - cor):.1e})")

    # eq. 39 line 2
    lhs = ce.B[i, j] - ce.B[k, i]
    rhs = (ce.B[j, i] - ce.B[j, k]) + (ce.B[k, j] - ce.B[k, i])
    print("   eq. 39.2: b_12 - b_31 = "
          f"{fmt(ce.B[i, j])} - {fp(ce.B[k, i])} = {fmt(lhs)}")
    print("             (b_21 - b_23) + (b_32 - b_31) = "
          f"({fmt(ce.B[j, i])} - {fp(ce.B[j, k])}) + ({fmt(ce.B[k, j])} - {fp(ce.B[k, i])})"
          f" = {fmt(rhs)}")
    print(f"             wrap(lhs - rhs) = {fmt(float(wrap(lhs - rhs)))};"
          f" wrap(theta_3 - theta_1) = {fmt(float(wrap(ce.theta[k] - ce.theta[i])))}"
          "   (printed: FAILS; the two agree, see notes)")
    lhs1 = (ce.B[i, j] - ce.B[i, k]) + (ce.B[j, k] - ce.B[j, i]) + (ce.B[k, i] - ce.B[k, j])
    print(f"             for contrast eq. 39.1: lhs = {fmt(lhs1)}, wrap(lhs - pi) = "
          f"{float(wrap(lhs1 - PI)):.1e}  (holds)")

    # eq. 33 (sin = 0 as a test of ~)
    a, b = ce.A[i, j], ce.A[j, i]
    print("   eq. 33: take a = a_12 = "
          f"{fmt(a)}, b = a_21 = {fmt(b)}: sin(a - b) = {math.sin(a - b):.1e} (= 0 up to rounding),")
    print(f"           cos(a - b) = {fmt(math.cos(a - b))}, |wrap(a - b)| = {fmt(float(abs(wrap(a - b))))}"
          " -> eq. 33 accepts a ~ b, which is false (it is a ~ b + pi): FAILS")
    print("           consequence: eq. 31.1 via eq. 33, sin(a_12 - a_21 - pi) = 0, is also met by the"
          f" wrong value a_21' = a_12 = {fmt(a)}: sin(a_12 - a_21' - pi) = {math.sin(-PI):.1e}")


def check_eq32_33(rng, m=20000):
    """Test the equivalences of eqs. 32 and 33 on pairs b = a + k pi + noise."""
    print("\n== eqs. 32 / 33 as tests of a ~ b, on pairs b = a + k*pi (k = -4..4) and random pairs")
    a = rng.uniform(-PI, PI, m)
    ks = rng.integers(-4, 5, m)
    b = a + ks * PI
    b[: m // 4] = rng.uniform(-PI, PI, m // 4)       # a quarter of unrelated pairs
    truth = np.abs(wrap(a - b)) < 1e-9
    eps = 1e-9
    p32 = np.abs(np.cos(a - b) - 1.0) < eps
    p33 = np.abs(np.sin(a - b)) < eps
    f32p, f32n = int(np.sum(p32 & ~truth)), int(np.sum(~p32 & truth))
    f33p, f33n = int(np.sum(p33 & ~truth)), int(np.sum(~p33 & truth))
    print(f"   pairs: {m}, truly ~: {int(truth.sum())}")
    print(f"   eq. 32  cos(a-b) = 1 <=> a ~ b : false accepts {f32p}, false rejects {f32n}"
          f"  -> {'holds' if f32p + f32n == 0 else 'FAILS'}")
    print(f"   eq. 33  sin(a-b) = 0 <=> a ~ b : false accepts {f33p}, false rejects {f33n}"
          f"  -> {'holds' if f33p + f33n == 0 else 'FAILS'} (sin(a-b) = 0 <=> a ~ b mod pi)")
    # tangency of cos at the solution: the tolerance on cos turns into sqrt(2 eps) on the angle
    for tol in (1e-6, 1e-12):
        print(f"   note: |cos(a-b) - 1| <= {tol:.0e} accepts |wrap(a-b)| up to {math.sqrt(2 * tol):.1e}")
    return [name for name, bad in (("eq32", f32p + f32n), ("eq33", f33p + f33n)) if bad]


def check_redundancy(rng, trials=2000):
    """Eq. 31 lines 2, 3 hold for ANY matrix with a_ji = a_ij + pi, even non-realisable ones."""
    print("\n== eq. 31: lines 2 and 3 are consequences of line 1")
    worst2 = worst3 = 0.0
    bad_orient = 0
    total = 0
    example = None
    n = 4
    for _ in range(trials):
        A = np.zeros((n, n))
        for i, j in itertools.combinations(range(n), 2):
            A[i, j] = rng.uniform(-PI, PI)
            A[j, i] = wrap(A[i, j] + PI)
        for i, j, k in tuples(n, 3):
            l2 = (A[i, j] - A[i, k]) + (A[j, k] - A[j, i]) + (A[k, i] - A[k, j])
            worst2 = max(worst2, abs(float(wrap(l2 - PI))))
            l3 = (A[i, j] - A[k, i]) - ((A[j, i] - A[j, k]) + (A[k, j] - A[k, i]))
            worst3 = max(worst3, abs(float(wrap(l3))))
            s = (math.sin(A[i, j] - A[i, k]), math.sin(A[j, k] - A[j, i]),
                 math.sin(A[k, i] - A[k, j]))
            total += 1
            if residual("sign", s, None) > 0:
                bad_orient += 1
                if example is None:
                    example = (A[i, j], A[j, k], A[k, i], s, (i, j, k))
    print(f"   {trials} random 4x4 matrices with only a_ji = a_ij + pi imposed (a_ij uniform):")
    print(f"   max residual eq31.2 = {worst2:.1e}, eq31.3 = {worst3:.1e}  (hold identically)")
    print(f"   but S1 (orientation) is violated on {bad_orient} of {total} ordered triples"
          f" ({100.0 * bad_orient / total:.1f} %): such matrices are not azimuth matrices")
    if example:
        aij, ajk, aki, s, t = example
        print(f"   e.g. a_ij = {fmt(aij)}, a_jk = {fmt(ajk)}, a_ki = {fmt(aki)}: sines "
              f"({fmt(s[0])}, {fmt(s[1])}, {fmt(s[2])}) have mixed signs (no triangle has these"
              " side directions)")


def check_degenerate():
    """Collinear robots: law of sines is 0 = 0 whatever the distances; closure is not."""
    print("\n== collinear robots (R1, R2, R3 on a line): corrected azdist is blind, closure is not")
    c = Config([[1.0, 2.0], [3.0, 3.0], [7.0, 5.0]], [0.1, 0.7, -1.3])
    D = c.D.copy()
    # A wrong d_13 (by -1) that the triangle inequalities (eq. 35) let through: |d_12 - d_23| <= d_13 <= d_12 + d_23
    # (a d_13 1 too long would break d_13 <= d_12 + d_23, which is tight on a line)
    D[0, 2] = D[2, 0] = D[0, 2] - 1.0
    i, j, k = 0, 1, 2
    print(f"   positions (1, 2), (3, 3), (7, 5); exact d_13 = {fmt(c.D[0, 2])}, used d_13 = {fmt(D[0, 2])}")
    worst = 0.0
    for t in tuples(3, 3):
        a, b_, cc = t
        lhs = math.sin(c.A[a, cc] - c.A[a, b_]) * D[a, b_]
        rhs = math.sin(c.A[cc, b_] - c.A[cc, a]) * D[cc, b_]
        worst = max(worst, abs(lhs - rhs))
    clos = np.linalg.norm(D[i, j] * u_az(c.A[i, j]) + D[j, k] * u_az(c.A[j, k]) + D[k, i] * u_az(c.A[k, i]))
    tri = all(D[a, b_] <= D[a, cc] + D[cc, b_] for a, b_, cc in tuples(3, 3))
    print(f"   corrected azdist, all 6 ordered triples: max residual {worst:.1e} (satisfied)")
    print(f"   eq. 35's triangle inequalities with the wrong d_13: {'all hold' if tri else 'one fails'}")
    print(f"   closure S4 on (1, 2, 3): residual {fmt(clos)} (violated)")
    w = {}
    for name, arity, kind, f in rel_printed()[:3] + rel_stronger()[:2]:
        w[name.split()[0]] = max(residual(kind, *f(c, *t)) for t in tuples(3, arity))
    print("   on the same collinear robots: max residual " +
          ", ".join(f"{k} {v:.1e}" for k, v in w.items()) + " (all hold; S1 only as 0 = 0)")


def check_tetrahedron():
    print("\n== eq. 35 is not sufficient for planarity (4 robots)")
    D = np.ones((4, 4)) - np.eye(4)                 # regular tetrahedron, edge 1
    ok = all(D[i, j] <= D[i, k] + D[k, j] for i, j, k in tuples(4, 3))
    print(f"   all d_ij = 1: triangle inequalities {'hold' if ok else 'fail'},"
          f" Cayley-Menger det = {fmt(cayley_menger(D))} (!= 0: not realisable in the plane)")


def check_heading_relation(configs):
    """eq. 39.2 residual equals |wrap(theta_k - theta_i)|."""
    worst = 0.0
    for c in configs:
        for i, j, k in tuples(c.n, 3):
            lhs = c.B[i, j] - c.B[k, i]
            rhs = (c.B[j, i] - c.B[j, k]) + (c.B[k, j] - c.B[k, i])
            worst = max(worst, abs(float(wrap(lhs - rhs - (c.theta[k] - c.theta[i])))))
    print("\n== eq. 39.2: lhs - rhs ~ theta_k - theta_i")
    print(f"   max |wrap(lhs - rhs - (theta_k - theta_i))| = {worst:.1e}  ->"
          f" {verdict(worst)} (so eq. 39.2 holds only when theta_i ~ theta_k)")


# ----------------------------------------------------------------------------------------------
# the paper's Examples 2 and 3, Table 2
# ----------------------------------------------------------------------------------------------

EX2 = [  # gfn(a, s1, s2); None on the diagonal
    [None, (0.69, 0.29, 0.01), (1.5, 0.2, 0.1), (2.23, 0.13, 0.07)],
    [(-2.45, 0.15, 0.15), None, (2.09, 0.29, 0.11), (-2.97, 0.03, 0.27)],
    [(-1.64, 0.16, 0.44), (-1.05, 0.15, 0.15), None, (-1.92, 0.08, 0.42)],
    [(-0.91, 0.09, 0.11), (0.17, 0.17, 0.52), (1.22, 0.22, 0.28), None],
]
EX3_CRISP = np.array([
    [0.0, 7.81, 13.7, 4.4],
    [7.81, 0.0, 10.0, 8.85],
    [13.7, 10.0, 0.0, 10.85],
    [4.4, 8.85, 10.85, 0.0],
])
TABLE2 = {  # r: (printed [alpha_13,r], printed C_az([alpha_13,r]))
    0.2: ((1.1430, 1.6812), (1.2176, 1.6812)),
    0.4: ((1.2301, 1.6362), (1.2864, 1.6362)),
    0.6: ((1.2979, 1.6011), (1.3399, 1.6011)),
    0.8: ((1.3656, 1.5661), (1.3934, 1.5661)),
    1.0: ((1.4977, 1.4977), None),
}


def gfn_cut(g, r):
    a, s1, s2 = g
    s = math.sqrt(-2.0 * math.log(r))
    return (a - s1 * s, a + s2 * s)


def table2():
    print("\n== Table 2 from the printed 2-decimal matrix of Example 2 (GFN cut [a - s1 w, a + s2 w],"
          " w = sqrt(-2 ln r))")
    a13, a31 = EX2[0][2], EX2[2][0]
    print(f"   alpha_13 = gfn{a13}, alpha_31 = gfn{a31}; alpha_31 + pi = gfn({fmt(a31[0] + PI)}, "
          f"{a31[1]}, {a31[2]})")
    hdr = ("   r    printed [a13_r]     matrix [a13_r]      printed C_az        "
           "(a31_r + pi) cap a13_r")
    print(hdr)
    for r, (p_cut, p_con) in TABLE2.items():
        c13 = gfn_cut(a13, r)
        c31 = gfn_cut(a31, r)
        c31p = (c31[0] + PI, c31[1] + PI)
        inter = (max(c13[0], c31p[0]), min(c13[1], c31p[1]))
        pc = f"[{fmt(p_con[0])}, {fmt(p_con[1])}]" if p_con else "---             "
        it = (f"[{fmt(inter[0])}, {fmt(inter[1])}]" if inter[0] <= inter[1] else
              f"empty ({fmt(c31p[0])} > {fmt(c13[1])})")
        print(f"   {r:.1f}  [{fmt(p_cut[0])}, {fmt(p_cut[1])}]  [{fmt(c13[0])}, {fmt(c13[1])}]"
              f"  {pc}  {it}")
    # unrounded parameters implied by the printed Table 2 (least squares on r = 0.2..0.8)
    rs = [0.2, 0.4, 0.6, 0.8]
    w = np.array([math.sqrt(-2 * math.log(r)) for r in rs])
    X = np.column_stack([np.ones_like(w), w])
    lo = np.array([TABLE2[r][0][0] for r in rs])
    hi = np.array([TABLE2[r][0][1] for r in rs])
    clo = np.array([TABLE2[r][1][0] for r in rs])
    (a_lo, m_lo), res_lo, *_ = np.linalg.lstsq(X, lo, rcond=None)
    (a_hi, m_hi), res_hi, *_ = np.linalg.lstsq(X, hi, rcond=None)
    (a_c, m_c), res_c, *_ = np.linalg.lstsq(X, clo, rcond=None)
    print("   parameters implied by the printed Table 2 (fit of bound = peak + slope * w, r = 0.2..0.8):")
    print(f"     [a13_r] lower: peak {fmt(a_lo)}, s1 = {fmt(-m_lo)};  upper: peak {fmt(a_hi)},"
          f" s2 = {fmt(m_hi)}")
    print(f"     C_az lower bound: peak {fmt(a_c)} (alpha_31 + pi -> alpha_31 = {fmt(a_c - PI)}),"
          f" s1(alpha_31) = {fmt(-m_c)}")
    print(f"     max fit residual {max(abs(X @ [a_lo, m_lo] - lo).max(), abs(X @ [a_hi, m_hi] - hi).max(), abs(X @ [a_c, m_c] - clo).max()):.1e}"
          " (i.e. the table is exactly GFN cuts with these unrounded parameters)")

    # line 1 on the printed peaks: a_ij - a_ji = +-3.14, not pi -> empty near r = 1
    print("   eq31.1 on the printed matrix: largest r at which a_ij,r and (a_ji,r + pi) still meet:")
    for i, j in itertools.combinations(range(4), 2):
        g1, g2 = EX2[i][j], EX2[j][i]
        p2 = g2[0] + PI
        p2 -= TWO_PI * round((p2 - g1[0]) / TWO_PI)
        delta = p2 - g1[0]
        wmin = delta / (g2[1] + g1[2]) if delta > 0 else -delta / (g1[1] + g2[2])
        rmax = math.exp(-wmin * wmin / 2.0)
        print(f"     ({i + 1},{j + 1}): a_{i + 1}{j + 1} - a_{j + 1}{i + 1} = {fmt(g1[0] - g2[0], 2)},"
              f" peak gap {delta:+.4f}, meet for r <= {rmax:.6f}")
    # can lines 2 and 3 of eq. 31 contract alpha_13 further? one forward pass after line 1:
    n = 4
    for r in (0.2, 0.8):
        W = np.zeros((n, n))
        for i, j in itertools.permutations(range(n), 2):
            c = gfn_cut(EX2[i][j], r)
            cr = gfn_cut(EX2[j][i], r)
            # line 1: a_ij in (a_ji + pi) mod 2 pi; shift cr + pi into the branch nearest c
            sh = (cr[0] + PI, cr[1] + PI)
            kshift = round(((c[0] + c[1]) - (sh[0] + sh[1])) / 2 / TWO_PI)
            sh = (sh[0] + kshift * TWO_PI, sh[1] + kshift * TWO_PI)
            W[i, j] = min(c[1], sh[1]) - max(c[0], sh[0])
        w13 = W[0, 2]
        # line 2 with (i, k) = (1, 3): a_13 ~ a_12 + a_23 - a_21 + a_31 - a_32 - pi (j = 2), same j = 4
        w_l2 = [W[0, j] + W[j, 2] + W[j, 0] + W[2, 0] + W[2, j] for j in (1, 3)]
        print(f"   r = {r}: width of a_13 after line 1 = {fmt(w13)}; width of its enclosure from one"
              f" pass of line 2 (j = 2, 4) = {fmt(w_l2[0])}, {fmt(w_l2[1])} (> width: no contraction)")


def examples_2_3_crisp():
    """Are the crisp values of Examples 2 and 3 one planar configuration?"""
    print("\n== crisp values (peaks) of Examples 2 and 3 as one configuration")
    A = np.array([[0.0 if g is None else g[0] for g in row] for row in EX2])
    D = EX3_CRISP
    n = 4
    P = np.array([D[0, j] * u_az(A[0, j]) if j else np.zeros(2) for j in range(n)])
    c = Config(P, np.zeros(n))
    print("   positions rebuilt from R1's row (p_1 = 0, p_j = d_1j u(a_1j)):")
    for i in range(n):
        print(f"     R{i + 1}: ({fmt(P[i, 0])}, {fmt(P[i, 1])})")
    print(f"   max |wrap(a_ij(rebuilt) - a_ij(printed))| = {float(np.abs(wrap(c.A - A)).max()):.4f},"
          f" max |d_ij(rebuilt) - d_ij(printed)| = {float(np.abs(c.D - D).max()):.4f}")
    worst_p = worst_c = worst_cl = 0.0
    arg = None
    for i, j, k in tuples(n, 3):
        lhs = math.sin(A[i, k] - A[i, j]) * D[i, j]
        rp = math.sin(A[k, i] - A[k, j]) * D[k, j]
        rc = math.sin(A[k, j] - A[k, i]) * D[k, j]
        if abs(lhs - rp) > worst_p:
            worst_p, arg = abs(lhs - rp), (i, j, k, lhs, rp, rc)
        worst_c = max(worst_c, abs(lhs - rc))
        worst_cl = max(worst_cl, float(np.linalg.norm(D[i, j] * u_az(A[i, j]) + D[j, k] * u_az(A[j, k])
                                                       + D[k, i] * u_az(A[k, i]))))
    i, j, k, lhs, rp, rc = arg
    print(f"   printed eq. 37 on the peaks: max |lhs - rhs| = {fmt(worst_p)}; worst triple"
          f" ({i + 1}, {j + 1}, {k + 1}): lhs = {fmt(lhs)}, printed rhs = {fmt(rp)}, corrected rhs = {fmt(rc)}")
    print(f"   corrected azdist on the peaks: max |lhs - rhs| = {fmt(worst_c)};"
          f" closure S4: max residual = {fmt(worst_cl)} (rounding of the 2-decimal data)")


# ----------------------------------------------------------------------------------------------

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=20240531)
    ap.add_argument("--configs", type=int, default=200, help="random configurations")
    ap.add_argument("--robots", type=int, default=5, help="robots per configuration (>= 4)")
    args = ap.parse_args(argv)
    if args.robots < 4:
        ap.error("--robots must be >= 4 (quadruple relations)")

    rng = np.random.default_rng(args.seed)
    configs = [Config.random(rng, args.robots) for _ in range(args.configs)]
    n3 = args.configs * math.perm(args.robots, 3)
    print(f"seed {args.seed}: {args.configs} configurations of {args.robots} robots, positions uniform"
          f" in [0, {SQUARE:g}]^2, headings uniform in [-pi, pi); {n3} ordered triples;"
          f" verdict 'holds' iff max residual <= {TOL:g}")

    printed, corrected, stronger = rel_printed(), rel_corrected(), rel_stronger()
    res_p = evaluate(printed, configs)
    res_c = evaluate(corrected, configs)
    res_s = evaluate(stronger, configs)
    print_table("Printed relations (eqs. 31, 35, 37, 39, 40)", printed, res_p)
    print_table("Corrected relations under the paper's names", corrected, res_c)
    print_table("Stronger relations (not in the paper)", stronger, res_s)

    ce = Config.random(np.random.default_rng(args.seed + 1), 3, min_sep=2.0, min_heading_gap=0.5)
    counter_examples(ce)
    failing_tests = check_eq32_33(np.random.default_rng(args.seed + 2))
    check_redundancy(np.random.default_rng(args.seed + 3))
    check_heading_relation(configs)
    check_degenerate()
    check_tetrahedron()
    examples_2_3_crisp()
    table2()

    failing = [name for name, *_ in printed if res_p[name][0] > TOL]
    bad = [name for name, *_ in corrected + stronger
           if (res_c.get(name) or res_s.get(name))[0] > TOL]
    print("\n== Summary")
    print("   printed relations that fail: "
          + ", ".join([n.split()[0] for n in failing] + failing_tests))
    print("   corrected/stronger relations that fail: " + (", ".join(bad) if bad else "none"))
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
