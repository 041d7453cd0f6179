"""Elementary interval kernels over numpy arrays, behind one thin interface.

Every kernel takes interval operands as pairs of float64 arrays ``(lo, hi)`` and
returns the pair ``(lo, hi)`` of an enclosure of the exact real result set. An empty
interval is ``[nan, nan]`` (as in IEEE 1788 implementations); unbounded endpoints are
``-inf`` / ``+inf``.

Two backends implement the same functions:

``crival``
    crnumerics' libival through the ``crival`` package (module ``ival``): IEEE 1788.1
    tight results built on CORE-MATH's correctly rounded functions. Every bound is the
    closest double on the outer side of the exact result. The library sets and restores
    the rounding mode itself; the caller's FPU mode is never changed. ``atan2`` alone is
    the numpy backend's: CORE-MATH's bivariate atan2 ends the whole process on an
    argument pair outside its table of hard cases.
``numpy``
    Plain numpy, round-to-nearest, then every bound moved outward with
    ``numpy.nextafter``: by 1 ulp for the correctly rounded IEEE operations
    (``+ - * /`` and ``sqrt``), by ``LIBM_ULPS`` ulps for ``exp log sin cos tan asin
    acos`` and ``ATAN2_ULPS`` for ``atan2``, whose libm implementations are faithful but
    not correctly rounded. Trigonometric functions give ``[-1, 1]`` beyond
    ``|x| > 2**30`` where the location of extrema would no longer be certain.

The ``crival`` backend calls libival's C functions directly on contiguous float64 arrays
(one call per operation over the whole array; our bounds are already canonical, so the
binding's per-call validation is skipped). The ``crival`` backend is used where the package imports (its wheels exist for Linux
x86-64 / aarch64 and macOS arm64); set ``FUZZLOC_KERNELS=numpy`` to force the fallback.
Both are checked by the same rigor suite (``tests/test_intervals_rigor.py``).
"""

from __future__ import annotations

import os
import sys
import warnings
from types import SimpleNamespace

import numpy as np

__all__ = ["backend", "numpy_backend", "crival_backend", "BACKEND_NAME", "PI_LO", "PI_HI"]

INF = np.inf
PI_LO = 3.141592653589793  # the double just below pi
PI_HI = float(np.nextafter(PI_LO, INF))  # the double just above pi
HALF_PI_LO = PI_LO / 2  # exact halving: the double just below pi/2
HALF_PI_HI = PI_HI / 2
TWO_PI_LO = 2 * PI_LO
TWO_PI_HI = 2 * PI_HI

LIBM_ULPS = 3
ATAN2_ULPS = 4
TRIG_SAFE_MAX = 2.0**30
#: the crival backend's functions that are the numpy backend's (libm widened): see its ``atan2``
WIDENED_IN_CRIVAL = ("atan2",)


def _down(x, ulps=1):
    for _ in range(ulps):
        x = np.nextafter(x, -INF)
    return x


def _up(x, ulps=1):
    for _ in range(ulps):
        x = np.nextafter(x, INF)
    return x


def _empty_mask(*los):
    m = np.isnan(los[0])
    for lo in los[1:]:
        m = m | np.isnan(lo)
    return m


def _finish(lo, hi, empty):
    """Set the empty entries to [nan, nan] and return plain arrays."""
    lo = np.where(empty, np.nan, lo)
    hi = np.where(empty, np.nan, hi)
    return lo, hi


# ---------------------------------------------------------------- numpy backend


def _np_add(al, ah, bl, bh):
    with np.errstate(all="ignore"):
        return _down(al + bl), _up(ah + bh)


def _np_sub(al, ah, bl, bh):
    with np.errstate(all="ignore"):
        return _down(al - bh), _up(ah - bl)


def _np_mul(al, ah, bl, bh):
    with np.errstate(all="ignore"):
        empty = _empty_mask(al, bl)
        prods = [al * bl, al * bh, ah * bl, ah * bh]
        # 0 * inf is 0 in interval multiplication (the set {0 * y} is {0}).
        prods = [np.where(np.isnan(p), 0.0, p) for p in prods]
        lo = _down(np.minimum(np.minimum(prods[0], prods[1]), np.minimum(prods[2], prods[3])))
        hi = _up(np.maximum(np.maximum(prods[0], prods[1]), np.maximum(prods[2], prods[3])))
        return _finish(lo, hi, empty)


def _np_div(al, ah, bl, bh):
    """Hull of {a / b : a in A, b in B, b != 0}."""
    with np.errstate(all="ignore"):
        al, ah, bl, bh = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (al, ah, bl, bh)))
        empty = _empty_mask(al, bl) | ((bl == 0) & (bh == 0))
        # Denominator away from zero: the four quotients.
        q = [al / bl, al / bh, ah / bl, ah / bh]
        q = [np.where(np.isnan(v), 0.0, v) for v in q]  # inf/inf cannot be a bound here
        lo = np.minimum(np.minimum(q[0], q[1]), np.minimum(q[2], q[3]))
        hi = np.maximum(np.maximum(q[0], q[1]), np.maximum(q[2], q[3]))
        lo, hi = _down(lo), _up(hi)
        zero_num = (al == 0) & (ah == 0)
        inner = (bl < 0) & (bh > 0)
        # Denominator [0, bh]: a >= 0 gives [al/bh, inf], a <= 0 gives [-inf, ah/bh].
        right = (bl == 0) & (bh > 0)
        left = (bl < 0) & (bh == 0)
        pos_num = al >= 0
        neg_num = ah <= 0
        r_lo = np.where(pos_num, _down(al / bh), -INF)
        r_hi = np.where(neg_num, _up(ah / bh), INF)
        l_lo = np.where(neg_num, _down(ah / bl), -INF)
        l_hi = np.where(pos_num, _up(al / bl), INF)
        lo = np.where(right, r_lo, np.where(left, l_lo, lo))
        hi = np.where(right, r_hi, np.where(left, l_hi, hi))
        lo = np.where(inner, -INF, lo)
        hi = np.where(inner, INF, hi)
        lo = np.where(zero_num & ~empty, 0.0, lo)
        hi = np.where(zero_num & ~empty, 0.0, hi)
        return _finish(lo, hi, empty)


def _np_sqr(al, ah):
    with np.errstate(all="ignore"):
        a2, b2 = al * al, ah * ah
        straddle = (al <= 0) & (ah >= 0)
        lo = np.where(straddle, 0.0, np.maximum(_down(np.minimum(a2, b2)), 0.0))
        hi = _up(np.maximum(a2, b2))
        return lo, hi


def _np_sqrt(al, ah):
    with np.errstate(all="ignore"):
        empty = np.isnan(al) | (ah < 0)
        lo = np.maximum(_down(np.sqrt(np.maximum(al, 0.0))), 0.0)
        hi = _up(np.sqrt(np.maximum(ah, 0.0)))
        return _finish(lo, hi, empty)


def _np_exp(al, ah):
    with np.errstate(all="ignore"):
        lo = np.maximum(_down(np.exp(al), LIBM_ULPS), 0.0)
        hi = _up(np.exp(ah), LIBM_ULPS)
        return lo, hi


def _np_log(al, ah):
    with np.errstate(all="ignore"):
        empty = np.isnan(al) | (ah <= 0)
        lo = np.where(al <= 0, -INF, _down(np.log(np.maximum(al, 0.0)), LIBM_ULPS))
        hi = _up(np.log(np.maximum(ah, 0.0)), LIBM_ULPS)
        return _finish(lo, hi, empty)


def _contains_critical(al, ah, phase):
    """Whether [al, ah] may contain a point phase + 2 k pi (never a false 'no')."""
    mag = np.maximum(np.abs(al), np.abs(ah))
    slack = 2.0**-40 + 2.0**-50 * mag
    k_first = np.ceil((al - phase) / TWO_PI_LO - slack)
    k_last = np.floor((ah - phase) / TWO_PI_LO + slack)
    return k_last >= k_first


def _np_trig(f, max_phase, min_phase):
    def kernel(al, ah):
        with np.errstate(all="ignore"):
            empty = np.isnan(al)
            wide = ~np.isfinite(al) | ~np.isfinite(ah) | (ah - al >= TWO_PI_LO)
            wide |= np.maximum(np.abs(al), np.abs(ah)) > TRIG_SAFE_MAX
            fa, fb = f(al), f(ah)
            lo = _down(np.minimum(fa, fb), LIBM_ULPS)
            hi = _up(np.maximum(fa, fb), LIBM_ULPS)
            hi = np.where(_contains_critical(al, ah, max_phase), 1.0, hi)
            lo = np.where(_contains_critical(al, ah, min_phase), -1.0, lo)
            lo = np.where(wide, -1.0, np.maximum(lo, -1.0))
            hi = np.where(wide, 1.0, np.minimum(hi, 1.0))
            return _finish(lo, hi, empty)

    return kernel


_np_sin = _np_trig(np.sin, HALF_PI_LO, -HALF_PI_LO)
_np_cos = _np_trig(np.cos, 0.0, PI_LO)


def _np_tan(al, ah):
    with np.errstate(all="ignore"):
        empty = np.isnan(al)
        wide = ~np.isfinite(al) | ~np.isfinite(ah) | (ah - al >= PI_LO)
        wide |= np.maximum(np.abs(al), np.abs(ah)) > TRIG_SAFE_MAX
        # A pole at pi/2 + k pi inside (or possibly inside) makes the range the line.
        pole = _contains_critical(al, ah, HALF_PI_LO) | _contains_critical(al, ah, -HALF_PI_LO)
        lo = _down(np.tan(al), LIBM_ULPS)
        hi = _up(np.tan(ah), LIBM_ULPS)
        entire = wide | pole
        lo = np.where(entire, -INF, lo)
        hi = np.where(entire, INF, hi)
        return _finish(lo, hi, empty)


def _np_asin(al, ah):
    with np.errstate(all="ignore"):
        empty = np.isnan(al) | (ah < -1) | (al > 1)
        lo = np.maximum(_down(np.arcsin(np.clip(al, -1, 1)), LIBM_ULPS), -HALF_PI_HI)
        hi = np.minimum(_up(np.arcsin(np.clip(ah, -1, 1)), LIBM_ULPS), HALF_PI_HI)
        return _finish(lo, hi, empty)


def _np_acos(al, ah):
    with np.errstate(all="ignore"):
        empty = np.isnan(al) | (ah < -1) | (al > 1)
        lo = np.maximum(_down(np.arccos(np.clip(ah, -1, 1)), LIBM_ULPS), 0.0)
        hi = np.minimum(_up(np.arccos(np.clip(al, -1, 1)), LIBM_ULPS), PI_HI)
        return _finish(lo, hi, empty)


def _np_atan2(yl, yh, xl, xh):
    """Hull of {atan2(y, x) : y in Y, x in X, (x, y) != (0, 0)}, within [-pi, pi]."""
    with np.errstate(all="ignore"):
        yl, yh, xl, xh = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (yl, yh, xl, xh)))
        empty = _empty_mask(yl, xl)
        # -0.0 + 0.0 is +0.0: a bound y = 0 (of either sign) has the angle +pi on the cut.
        yl0, yh0, xl0 = yl + 0.0, yh + 0.0, xl + 0.0
        corners = [np.arctan2(y, x) for y in (yl0, yh0) for x in (xl0, xh)]
        lo = np.minimum(np.minimum(corners[0], corners[1]), np.minimum(corners[2], corners[3]))
        hi = np.maximum(np.maximum(corners[0], corners[1]), np.maximum(corners[2], corners[3]))
        lo = np.maximum(_down(lo, ATAN2_ULPS), -PI_HI)
        hi = np.minimum(_up(hi, ATAN2_ULPS), PI_HI)
        origin = (xl <= 0) & (xh >= 0) & (yl <= 0) & (yh >= 0)
        # The box meets the negative x half-axis and has points below it: both -pi and pi.
        cut = (xl < 0) & (yl < 0) & (yh >= 0)
        full = origin | cut
        lo = np.where(full, -PI_HI, lo)
        hi = np.where(full, PI_HI, hi)
        only_origin = (xl == 0) & (xh == 0) & (yl == 0) & (yh == 0)
        return _finish(lo, hi, empty | only_origin)


numpy_backend = SimpleNamespace(
    name="numpy",
    add=_np_add,
    sub=_np_sub,
    mul=_np_mul,
    div=_np_div,
    sqr=_np_sqr,
    sqrt=_np_sqrt,
    exp=_np_exp,
    log=_np_log,
    sin=_np_sin,
    cos=_np_cos,
    tan=_np_tan,
    asin=_np_asin,
    acos=_np_acos,
    atan2=_np_atan2,
)


# ---------------------------------------------------------------- crival backend


def _make_crival_backend():
    import ctypes

    import ival  # crival's module

    lib = getattr(ival, "_lib", None)
    if lib is None:  # a crival without the C handle: go through its public API
        return _make_crival_public_backend(ival)
    size_t, ptr = ctypes.c_size_t, ctypes.c_void_p

    def arrays(*bounds):
        # One C call over contiguous float64 arrays of one broadcast shape: no per-call
        # validation (our bounds are canonical already), no Interval objects.
        shape = getattr(bounds[0], "shape", None)
        if all(type(b) is np.ndarray and b.dtype == np.float64 and b.shape == shape and b.flags.c_contiguous
               for b in bounds):
            return bounds  # already so (most calls): nothing to broadcast or copy
        return [np.require(b, np.float64, "C") for b in np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in bounds))]

    def unary(name):
        cf = getattr(lib, "ival_" + name)

        def kernel(al, ah):
            al, ah = arrays(al, ah)
            zl, zh = np.empty(al.shape), np.empty(al.shape)
            cf(ptr(al.ctypes.data), ptr(ah.ctypes.data), ptr(zl.ctypes.data), ptr(zh.ctypes.data), size_t(al.size))
            return zl, zh

        return kernel

    def binary(name):
        cf = getattr(lib, "ival_" + name)

        def kernel(al, ah, bl, bh):
            al, ah, bl, bh = arrays(al, ah, bl, bh)
            zl, zh = np.empty(al.shape), np.empty(al.shape)
            cf(*(ptr(a.ctypes.data) for a in (al, ah, bl, bh, zl, zh)), size_t(al.size))
            return zl, zh

        return kernel

    return SimpleNamespace(
        name="crival",
        add=binary("add"),
        sub=binary("sub"),
        mul=binary("mul"),
        # IEEE 1788 division is the hull of {a / b : b != 0}, empty for b = [0, 0].
        div=binary("div"),
        sqr=unary("sqr"),
        sqrt=unary("sqrt"),
        exp=unary("exp"),
        log=unary("log"),
        sin=unary("sin"),
        cos=unary("cos"),
        tan=unary("tan"),
        asin=unary("asin"),
        acos=unary("acos"),
        # not libival's atan2: CORE-MATH's (crival 0.2.1) ends the process, exit status 1 and no
        # exception, on an argument pair outside its table of hard cases (y, x = 0x1.8000000000003p-49,
        # 0x1.0000000000003p+2, found by a random audit); libm's widened by ATAN2_ULPS instead
        atan2=_np_atan2,
    )


def _make_crival_public_backend(ival):
    Interval = ival.Interval

    def wrap1(f):
        def kernel(al, ah):
            r = f(Interval(np.asarray(al, dtype=float), np.asarray(ah, dtype=float)))
            return np.asarray(r.lo, dtype=float), np.asarray(r.hi, dtype=float)

        return kernel

    def wrap2(f):
        def kernel(al, ah, bl, bh):
            a = Interval(np.asarray(al, dtype=float), np.asarray(ah, dtype=float))
            b = Interval(np.asarray(bl, dtype=float), np.asarray(bh, dtype=float))
            r = f(a, b)
            return np.asarray(r.lo, dtype=float), np.asarray(r.hi, dtype=float)

        return kernel

    return SimpleNamespace(
        name="crival",
        add=wrap2(lambda a, b: a + b),
        sub=wrap2(lambda a, b: a - b),
        mul=wrap2(lambda a, b: a * b),
        div=wrap2(lambda a, b: a / b),
        sqr=wrap1(ival.sqr),
        sqrt=wrap1(ival.sqrt),
        exp=wrap1(ival.exp),
        log=wrap1(ival.log),
        sin=wrap1(ival.sin),
        cos=wrap1(ival.cos),
        tan=wrap1(ival.tan),
        asin=wrap1(ival.asin),
        acos=wrap1(ival.acos),
        atan2=_np_atan2,  # as above: CORE-MATH's atan2 may end the process
    )


def _load_crival():
    try:
        return _make_crival_backend()
    except (ImportError, OSError):
        return None


crival_backend = _load_crival()

_requested = os.environ.get("FUZZLOC_KERNELS", "").strip().lower()
#: what is wrong with ``FUZZLOC_KERNELS`` (None if nothing): the ``fuzzloc`` command refuses to run
#: on it (exit status 2); ``import fuzzloc`` warns and takes the default backend
REQUEST_ERROR = None
if _requested not in ("", "crival", "numpy"):
    REQUEST_ERROR = f"FUZZLOC_KERNELS={_requested!r}: expected 'crival' or 'numpy'"
    # the command says so in one line and exits 2; this import runs before it can format a warning
    _command = os.path.basename(sys.argv[0] if sys.argv else "") == "fuzzloc" or \
        list(getattr(sys, "orig_argv", [])[1:3]) == ["-m", "fuzzloc"]
    if not _command:
        warnings.warn(f"{REQUEST_ERROR}; using the default", stacklevel=2)
if _requested == "numpy" or crival_backend is None:
    backend = numpy_backend
else:
    backend = crival_backend

BACKEND_NAME = backend.name
