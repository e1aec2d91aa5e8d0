"""An arctangent that gives the same bits in numpy and in numba, on every CPU.

numpy's ``arctan`` is not one function: on CPUs with AVX-512 it runs Intel's SVML, else the
C library's ``atan``, and numba always calls the C library. Measured on an AVX-512 machine,
numpy and numba disagree in the last bit for 0.1 % of arguments, so the same seed gave
different trajectories on different machines, and a compiled kernel had to hand eq. 4
back to numpy. This module is fdlibm's ``atan`` (Sun Microsystems, ``s_atan.c``, also
musl's and OpenLibm's; error < 1 ulp) written with the four IEEE operations only, which
every CPU rounds the same way: :func:`arctan` for arrays (numpy), :func:`atan` for one
float (plain Python, compiled as is by numba kernels).
"""

from __future__ import annotations

import math

import numpy as np

#: atan of the range-reduction points 0.5, 1, 1.5 and infinity, split in high + low parts.
ATAN_HI = (4.63647609000806093515e-01, 7.85398163397448278999e-01,
           9.82793723247329054082e-01, 1.57079632679489655800e+00)
ATAN_LO = (2.26987774529616870924e-17, 3.06161699786838301793e-17,
           1.39033110312309984516e-17, 6.12323399573676603587e-17)
#: The odd polynomial's coefficients (fdlibm aT[0..10]).
AT = (3.33333333333329318027e-01, -1.99999999998764832476e-01, 1.42857142725034663711e-01,
      -1.11111104054623557880e-01, 9.09088713343650656196e-02, -7.69187620504482999495e-02,
      6.66107313738753120669e-02, -5.83357013379057348645e-02, 4.97687799461593236017e-02,
      -3.65315727442169155270e-02, 1.62858201153657823623e-02)
#: Below this |x|, atan(x) rounds to x; from this |x| on, to pi/2 (fdlibm's 2^-27, 2^66).
TINY, HUGE = 2.0 ** -27, 2.0 ** 66


def atan(x: float) -> float:
    """fdlibm's atan of one float (compiled unchanged by the numba kernels)."""
    ax = abs(x)
    if ax < TINY:
        return x
    if ax >= HUGE:
        return math.copysign(ATAN_HI[3] + ATAN_LO[3], x)
    if ax < 0.4375:
        r, k = ax, -1
    elif ax < 0.6875:
        r, k = (2.0 * ax - 1.0) / (2.0 + ax), 0
    elif ax < 1.1875:
        r, k = (ax - 1.0) / (ax + 1.0), 1
    elif ax < 2.4375:
        r, k = (ax - 1.5) / (1.0 + 1.5 * ax), 2
    else:
        r, k = -1.0 / ax, 3  # also NaN, which stays NaN
    # fdlibm's odd polynomial, written out: numba cannot call a plain Python helper
    z = r * r
    w = z * z
    s = (z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))))
         + w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9])))))
    if k < 0:
        return math.copysign(r - r * s, x)
    return math.copysign(ATAN_HI[k] - ((r * s - ATAN_LO[k]) - r), x)


def arctan(x) -> np.ndarray:
    """fdlibm's atan of every element: the bits :func:`atan` gives, element by element."""
    x = np.asarray(x, dtype=np.float64)
    ax = np.abs(x)
    k = np.select([ax < 0.4375, ax < 0.6875, ax < 1.1875, ax < 2.4375], [-1, 0, 1, 2], 3)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):  # unused branches
        r = np.select([k == -1, k == 0, k == 1, k == 2],
                      [ax, (2.0 * ax - 1.0) / (2.0 + ax), (ax - 1.0) / (ax + 1.0),
                       (ax - 1.5) / (1.0 + 1.5 * ax)], -1.0 / ax)
        z = r * r
        w = z * z
        s = (z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))))
             + w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9])))))
        hi, lo = np.asarray(ATAN_HI)[k.clip(0)], np.asarray(ATAN_LO)[k.clip(0)]
        out = np.where(k < 0, r - r * s, hi - ((r * s - lo) - r))
    out = np.where(ax >= HUGE, ATAN_HI[3] + ATAN_LO[3], out)
    out = np.copysign(out, x)
    return np.where(ax < TINY, x, out)
