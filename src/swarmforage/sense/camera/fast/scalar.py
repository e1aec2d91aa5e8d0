"""Scalar helpers every stage of the compiled camera shares, and its two ways to compile.

Every expression of the stages keeps the evaluation order of the camera's first (numpy)
implementation, as the study's pinned results (``tests/test_study_pin.py``) depend on its
bits: 3-vector dot products sum ``(a0 b0 + a2 b2) + a1 b1`` (the order of numpy's
``einsum``), and min / max / pixel spans break ties as written here.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ....accel import jit

INF = np.inf

#: The per-view functions only borrow arrays from their callers; they are compiled
#: without numba's reference counting (``_nrt=False``). With it, numba increments and
#: decrements every array argument and view and relies on a pruning pass to remove the
#: pairs, which fails in functions of this size and shape: dozens of atomic calls per
#: view were left in ``one_view``, ``view_blobs``, ``visible_runs``, ``candidates`` and
#: ``_rectangle_search``, about a quarter of a view's cost. They must allocate nothing
#: (numba refuses to compile an allocation without it, e.g. a slice copy between two
#: rows of one array, which may overlap).
borrow = numba.njit(cache=True, error_model="numpy", fastmath=False, _nrt=False)


@jit
def dot3(a0, a1, a2, b0, b1, b2):
    """``a . b`` summed as numpy's ``einsum`` sums 3 terms (see the module)."""
    return (a0 * b0 + a2 * b2) + a1 * b1


@jit
def maxf(a, b):
    """``max`` of two floats, ``a`` on ties and where ``b`` is NaN (as the stages need)."""
    return a if a >= b else b


@jit
def minf(a, b):
    """``min`` of two floats, ``a`` on ties and where ``b`` is NaN."""
    return a if a <= b else b


@jit
def lower(acc, x):
    """``minf(acc, x)`` for numbers that are not NaN, written as x86's ``minsd`` reads
    (``x < acc ? x : acc``) so that it compiles to one instruction, not a compare and a
    blend; ``_rectangle_search``'s points and projections are never NaN."""
    return x if x < acc else acc


@jit
def upper(acc, x):
    """``maxf(acc, x)`` for numbers that are not NaN, as ``maxsd`` (see ``lower``)."""
    return x if x > acc else acc


@jit
def pixel_span(lo, hi, res):
    """geometry.pixel_span for one interval: (first, last), empty when first > last."""
    if math.isnan(lo) or math.isnan(hi):
        return 1, 0
    first = maxf(np.ceil(lo - 0.5), 0.0)
    last = minf(np.floor(hi - 0.5), res - 1.0)
    if first > last:  # also keeps the int conversions below finite
        return 1, 0
    return int(first), int(last)
