"""numba, loaded once with its on-disk cache in a directory keyed by the kernels' sources,
and the decorators every compiled stage uses.

Every hot stage is written once, as numba kernels (numba is a required dependency).
``NUMBA_DISABLE_JIT=1`` runs them as plain Python, slowly, for debugging with pdb.
Functions are compiled with ``cache=True`` (numba's on-disk cache), so only the first run on
a machine compiles.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba

_parallel = True
#: The files whose functions the kernels compile (their cache depends on all of them).
KERNEL_SOURCES = ("accel.py", "step.py", "world.py", "recording.py", "neighbours.py",
                  "portable_math.py", "geometry.py",
                  "sense/**/*.py", "act/*.py", "task/*.py", "controllers/*.py",
                  "learn/features.py", "learn/actions.py")


def parallel_enabled() -> bool:
    """Whether large batches may use numba's threads (see :func:`use_parallel`)."""
    return _parallel


def use_parallel(enabled: bool) -> None:
    """Allow or forbid numba's threads in this process. Pool workers forbid them: the pool
    already keeps every core busy, and a forked process must not enter an OpenMP
    parallel region its parent may have started (GNU OpenMP is not fork-safe)."""
    global _parallel
    _parallel = enabled


def threads() -> int:
    """numba threads a parallel kernel may use here (1 when threads are forbidden)."""
    return numba.get_num_threads() if _parallel else 1


def kernel_sources_digest(package: Path) -> str:
    """A short hash of the package's sources (``KERNEL_SOURCES``) under ``package``."""
    digest = hashlib.sha1()
    for pattern in KERNEL_SOURCES:
        for path in sorted(package.glob(pattern)):
            digest.update(path.relative_to(package).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _cache_dir() -> str:
    """numba's cache directory for this version of the sources.

    numba keys a cached function by its own file only: a kernel calling functions of other
    files (the step calls the camera's, the act stage's, the controllers') would keep their
    old machine code after one of them changed, e.g. after ``git pull`` on an editable
    install, and crash on a changed buffer layout. One directory per version of the
    package's sources (under ``NUMBA_CACHE_DIR`` if set, else the user's cache folder)
    makes every change a fresh compile."""
    base = (Path(numba.config.CACHE_DIR) if numba.config.CACHE_DIR else
            Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
            / "swarmforage" / "numba")
    return str(base / kernel_sources_digest(Path(__file__).parent))


numba.config.CACHE_DIR = _cache_dir()


#: The decorator of every compiled function: cached, numpy's error model (a division by
#: zero gives inf or nan, as the equations' numpy forms did, instead of raising).
jit = numba.njit(cache=True, error_model="numpy")
#: The same, inlined into its callers by numba (no call: no reference counting of the
#: arrays it is handed, which costs more than the work of a small stage function).
jit_inline = numba.njit(cache=True, error_model="numpy", inline="always")
#: The same, for the few kernels with a parallel loop (``numba.prange``).
jit_parallel = numba.njit(cache=True, error_model="numpy", parallel=True)
#: The same, releasing the GIL while it runs: the loop that Python threads run side by
#: side on shares of a batch's trials (``step.run_serial``; numba compiles a ``prange``
#: loop's whole call tree a second and third time, a thread pool needs no extra compile).
jit_nogil = numba.njit(cache=True, error_model="numpy", nogil=True)
