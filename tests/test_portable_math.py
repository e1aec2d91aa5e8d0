"""portable_math.arctan: one set of bits for numpy, numba and plain Python, and accurate."""

from __future__ import annotations

import math

import numpy as np

from swarmforage.portable_math import HUGE, TINY, arctan, atan



def arguments() -> np.ndarray:
    rng = np.random.default_rng(0)
    scale = rng.choice([1e-12, 1e-3, 0.3, 1.0, 3.0, 1e3, 1e30], size=200_000)
    edges = np.array([0.4375, 0.6875, 1.1875, 2.4375, TINY, HUGE, 0.0, 1.0, 1.5])
    return np.concatenate([rng.normal(size=scale.size) * scale, edges, -edges,
                           np.nextafter(edges, 0), np.nextafter(edges, np.inf)])


def test_within_one_ulp_of_numpys_arctan():
    x = arguments()
    got, ref = arctan(x), np.arctan(x)
    ulps = np.abs(got - ref) / np.spacing(np.abs(ref))
    assert ulps.max() <= 1.0
    assert np.mean(got == ref) > 0.95  # and most often its very bits


def test_special_values():
    x = np.array([0.0, -0.0, np.inf, -np.inf, np.nan, 1e300, -1e-300])
    got = arctan(x)
    assert got[0] == 0.0 and not np.signbit(got[0]) and np.signbit(got[1])
    assert got[2] == np.pi / 2 and got[3] == -np.pi / 2 and np.isnan(got[4])
    assert got[5] == np.pi / 2 and got[6] == -1e-300


def test_python_scalar_and_numpy_give_the_same_bits():
    x = arguments()[::50]
    assert np.array_equal(np.array([atan(float(v)) for v in x]), arctan(x))
    assert math.isnan(atan(math.nan))


def test_numba_compiles_the_scalar_to_the_same_bits():
    import numba
    compiled = numba.njit(atan)

    @numba.njit
    def every(x):
        out = np.empty_like(x)
        for i in range(x.size):
            out[i] = compiled(x[i])
        return out

    x = arguments()
    assert np.array_equal(every(x), arctan(x))
