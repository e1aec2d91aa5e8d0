"""Optional compiled kernels: numba when it is installed and not switched off.

The hot path has two implementations of its heaviest stages: numpy (always there, the
reference) and numba kernels (``pip install swarmforage[fast]``) that compute the same
numbers, bit for bit, many times faster. Which one runs is decided here, once per process:

- ``SWARMFORAGE_NO_NUMBA=1`` in the environment forces numpy;
- otherwise numba is used when it imports.

Tests switch paths in-process with :func:`use_numba`. Kernel modules (``*_kernel.py``)
load numba at their top (:func:`load_numba`) and are themselves imported only when a
kernel is about to run, so ``import swarmforage`` never pays for loading numba; their
functions are compiled with ``cache=True`` (numba's on-disk cache, in a directory per
version of the kernels' sources), so only the first run on a machine compiles.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
from pathlib import Path
from types import ModuleType

_enabled: bool | None = None
_parallel = True
_cache_dir: str | None = None
#: The files whose functions the kernels compile (their cache depends on all of them).
KERNEL_SOURCES = ("*_kernel.py", "portable_math.py", "camera/fast/*.py")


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


def load_numba() -> ModuleType:
    """numba, with its on-disk cache in a directory keyed by the kernels' sources.

    numba keys a cached function by its own file only: a kernel calling functions of other
    files (``run_kernel`` calls the camera's, the physics' and the proximity sensors')
    would keep their old machine code after one of them changed, e.g. after ``git pull``
    on an editable install, and crash on a changed buffer layout. One directory per
    version of the kernel sources (under ``NUMBA_CACHE_DIR`` if set, else the user's cache
    folder) makes every change a fresh compile. Kernel modules get numba from here."""
    import numba
    global _cache_dir
    if _cache_dir is None:
        base = (Path(numba.config.CACHE_DIR) if numba.config.CACHE_DIR else
                Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
                / "swarmforage" / "numba")
        _cache_dir = str(base / kernel_sources_digest(Path(__file__).parent))
        numba.config.CACHE_DIR = _cache_dir
    return numba


def kernel_sources_digest(package: Path) -> str:
    """A short hash of the kernel sources (``KERNEL_SOURCES``) under ``package``."""
    digest = hashlib.sha1()
    for pattern in KERNEL_SOURCES:
        for path in sorted(package.rglob(pattern)):
            digest.update(path.relative_to(package).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]
