"""The compiled arithmetic of sim3d.pyfloat rounds exactly as the Python and numpy it replaces (bit for bit)."""

import math

import numpy as np
import pytest

from sim3d import pyfloat
from sim3d.sensors import foot_cop_mm

RNG_SEED = 20261214


def _spread(rng: np.random.Generator, n: int) -> np.ndarray:
    """n floats of both signs over twelve decades, with the special values mixed in."""
    x = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 4, n)
    special = [0.0, -0.0, 1.0, 5e-324, 1e-310, 2.2250738585072014e-308, 1e300, math.inf, -math.inf, math.nan]
    return np.concatenate([x, special])


def test_hypot_is_cpythons():
    rng = np.random.default_rng(RNG_SEED)
    a, b = _spread(rng, 100_000), rng.permutation(_spread(rng, 100_000))
    for x, y in zip(a.tolist(), b.tolist(), strict=True):
        want, got = math.hypot(x, y), pyfloat.hypot(x, y)
        assert got == want or (math.isnan(got) and math.isnan(want)), (x, y, got, want)


def test_pow2_is_cpythons_square_not_the_product():
    x = np.random.default_rng(RNG_SEED).uniform(-2.0, 2.0, 200_000).tolist()
    assert all(pyfloat.pow2(v) == v ** 2 for v in x)
    assert any(v ** 2 != v * v for v in x)  # the case this helper exists for (about 1 in 1,000)


def test_min_max_and_numpy_sums():
    assert (pyfloat.pymin(1.0, 1.0), pyfloat.pymax(-0.0, 0.0), pyfloat.pymin(0.0, -0.0)) == (1.0, -0.0, 0.0)
    assert math.copysign(1.0, pyfloat.pymax(-0.0, 0.0)) == math.copysign(1.0, max(-0.0, 0.0))
    rng = np.random.default_rng(RNG_SEED)
    for _ in range(20_000):
        a4, a8 = rng.normal(size=4) * 10.0 ** rng.uniform(-3, 3), rng.normal(size=8) * 10.0 ** rng.uniform(-3, 3)
        assert pyfloat.np_sum4(a4) == float(np.sum(a4))
        assert pyfloat.np_sum8(a8) == float(np.sum(a8))


def _cop_numpy(f: np.ndarray, d: np.ndarray, min_total: float = 1.0) -> float | None:
    """Eq 8 as sim3d.sensors wrote it in numpy before it was compiled."""
    ok = np.isfinite(f) & np.isfinite(d)
    f, d = np.where(ok, np.maximum(f, 0.0), 0.0), np.where(ok, d, 0.0)
    total = float(f.sum())
    return float(np.dot(d, f) / total) if total >= min_total else None


@pytest.mark.parametrize("n", [4, 8])
def test_compiled_eq8_cop_is_the_numpy_one(n):
    rng = np.random.default_rng(RNG_SEED + n)
    for _ in range(5_000):
        f = rng.normal(5.0, 8.0, n)
        f[rng.random(n) < 0.05] = np.nan
        d = rng.uniform(-80.0, 80.0, n)
        assert foot_cop_mm(f, d) == _cop_numpy(f, d)


def test_numbas_dot_products_are_numpys():
    """Inside the kernels numpy.dot runs on SciPy's OpenBLAS, outside on numpy's: the kernels' bit-identity with
    the numpy code they replaced rests on the two agreeing (vectors of 2-8, 3x3 matrices of both layouts)."""
    from numba import njit

    @njit
    def dot(a, b):  # noqa: ANN001, ANN202
        return np.dot(a, b)

    rng = np.random.default_rng(RNG_SEED)
    for n in (2, 3, 4, 8):
        for _ in range(3000):
            a, b = (rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3) for _ in range(2))
            assert dot(a, b) == np.dot(a, b)
    for _ in range(3000):
        m, v = rng.normal(size=(3, 3)), rng.normal(size=3)
        assert np.array_equal(dot(m, v), m @ v)
        mf = np.asfortranarray(m)  # Pinocchio's rotations are column-major
        assert np.array_equal(dot(mf, v), mf @ v)
