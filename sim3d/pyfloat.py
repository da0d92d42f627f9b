"""Compiled (numba) scalar arithmetic that rounds exactly as the Python and numpy code of the control loop does.

The robot side of the control loop runs compiled (sim3d.gait_kernel and friends) so that a control tick costs a
fraction of the physics it drives. Compiled code must not change a single recorded trajectory, so wherever LLVM or
libm would round differently from CPython or numpy, the kernels call these instead:

- `hypot(x, y)`: CPython's math.hypot (3.11: scaled, compensated sum of squares with a final square-root
  correction), not libm's hypot; the exact error of each product comes from Veltkamp-Dekker splitting (it is the
  same exact value that CPython's fma gives);
- `pow2(x)`: CPython's x ** 2 is libm's pow(x, 2.0), which is not x * x in the last bit for about 1 input in 1,000;
  LLVM turns a pow whose exponent it can see to be 2.0 into x * x, so the exponent is computed at run time;
- `pymin(a, b)`, `pymax(a, b)`: Python's min / max of two floats (the first argument on ties);
- `np_sum4`, `np_sum8`: numpy's sum of 4 and 8 float64 (0 + sequential, and 0 + pairwise for 8).
numpy.dot of vectors and matrix-vector products inside numba call SciPy's OpenBLAS, numpy calls its own (another
build): they agree bit for bit here, which tests/test_pyfloat.py checks, as it checks each helper above against
the Python it replaces (a numpy or SciPy upgrade that broke the agreement would fail there first). numba does not
fuse multiplies and adds.
"""

from __future__ import annotations

import math

from numba import njit

_SPLIT = 134217729.0  # 2**27 + 1: Veltkamp's splitting constant for float64
_DBL_MIN = 2.2250738585072014e-308  # the smallest normal float64


@njit(cache=True)
def _two_product(a: float, b: float) -> tuple[float, float]:
    """(a * b rounded, its exact rounding error): Dekker's product with Veltkamp splitting."""
    p = a * b
    c = _SPLIT * a
    ah = c - (c - a)
    al = a - ah
    c = _SPLIT * b
    bh = c - (c - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(cache=True)
def hypot(a: float, b: float) -> float:
    """CPython 3.11's math.hypot(a, b) (its `vector_norm` for two coordinates)."""
    x, y = abs(a), abs(b)
    if math.isinf(x) or math.isinf(y):
        return math.inf
    if math.isnan(x) or math.isnan(y):
        return math.nan
    top = x if x > y else y
    if top == 0.0:
        return top
    _, e = math.frexp(top)
    factor = 1.0
    if e < -1023:  # subnormal: ldexp(1.0, -e) would overflow, so scale up to normal numbers first
        x, y, top, factor = x / _DBL_MIN, y / _DBL_MIN, top / _DBL_MIN, _DBL_MIN
        _, e = math.frexp(top)
    scale = math.ldexp(1.0, -e)  # lossless: the coordinates scaled into [0.5, 1)
    csum, frac1, frac2 = 1.0, 0.0, 0.0  # a sum started at 1 keeps |csum| >= each term (compensated summation)
    for v in (x * scale, y * scale):
        hi, lo = _two_product(v, v)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
    h = math.sqrt(csum - 1.0 + (frac1 + frac2))
    hi, lo = _two_product(-h, h)  # the square root's residual, for one differential correction
    s = csum + hi
    frac2 += (csum - s) + hi
    csum = s
    frac1 += lo
    h += (csum - 1.0 + (frac1 + frac2)) / (2.0 * h)
    return factor * (h / scale)


@njit(cache=True)
def pow2(x: float) -> float:
    """x ** 2 as CPython computes it for a finite x (libm's pow; 2 + 0 x is 2, but not to LLVM, which cannot assume
    x finite)."""
    return x ** (2.0 + 0.0 * x)


@njit(cache=True)
def pymin(a: float, b: float) -> float:
    """Python's min(a, b)."""
    return b if b < a else a


@njit(cache=True)
def pymax(a: float, b: float) -> float:
    """Python's max(a, b)."""
    return b if b > a else a


@njit(cache=True)
def np_sum4(a) -> float:  # noqa: ANN001 (a float64 array of 4)
    """float(numpy.sum(a)) of 4 float64."""
    return (((0.0 + a[0]) + a[1]) + a[2]) + a[3]


@njit(cache=True)
def np_sum8(a) -> float:  # noqa: ANN001 (a float64 array of 8)
    """float(numpy.sum(a)) of 8 float64: numpy's pairwise sum, added to its 0 start."""
    return 0.0 + (((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7])))
