"""Optional compiled kernels: numba when it is installed and not switched off.

The hot path has two implementations of its heaviest stages: numpy (always there, the
reference) and numba kernels (``pip install swarmforage[fast]``) that compute the same
numbers, bit for bit, many times faster. Which one runs is decided here, once per process:

- ``SWARMFORAGE_NO_NUMBA=1`` in the environment forces numpy;
- otherwise numba is used when it imports.

Tests switch paths in-process with :func:`use_numba`. Kernel modules (``*_kernel.py``)
import numba at their top and are themselves imported only when a kernel is about to run,
so ``import swarmforage`` never pays for loading numba; their functions are compiled with
``cache=True`` (numba's on-disk cache), so only the first run on a machine compiles.
"""

from __future__ import annotations

import importlib.util
import os

_enabled: bool | None = None
_parallel = True


def numba_enabled() -> bool:
    """Whether the numba kernels run (installed, and not switched off)."""
    global _enabled
    if _enabled is None:
        _enabled = (os.environ.get("SWARMFORAGE_NO_NUMBA", "") in ("", "0")
                    and importlib.util.find_spec("numba") is not None)
    return _enabled


def use_numba(enabled: bool) -> bool:
    """Switch the kernels on or off for this process (tests); returns the previous setting.
    Switching on without numba installed raises ImportError."""
    global _enabled
    previous = numba_enabled()
    if enabled and importlib.util.find_spec("numba") is None:
        raise ImportError("numba is not installed: pip install swarmforage[fast]")
    _enabled = enabled
    return previous


def parallel_enabled() -> bool:
    """Whether large batches may use numba's threads (see :func:`use_parallel`)."""
    return _parallel


def use_parallel(enabled: bool) -> None:
    """Allow or forbid numba's threads in this process. Pool workers forbid them: the pool
    already keeps every core busy, and a forked process must not enter an OpenMP
    parallel region its parent may have started (GNU OpenMP is not fork-safe)."""
    global _parallel
    _parallel = enabled
