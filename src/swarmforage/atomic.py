"""Atomic file writes, and the one name pattern their temporary files have.

Every file the package writes goes to a hidden temporary file next to its final name and is
renamed into place, so a reader (or a resume) never sees half a file. The temporary names are
distinctive (``.<name>.swarmforage-tmp-<12 hex digits><suffix>``) so that the leftovers of a
killed run can be found and removed without touching anyone else's hidden files. They are
created with mode 0o666, so the umask gives them the mode of any new file (``mkstemp``'s
0o600 would make results unreadable to the group that shares them).
"""

from __future__ import annotations

import os
import re
import secrets
from collections.abc import Callable
from pathlib import Path
from typing import Any

_MARK = ".swarmforage-tmp-"
_TEMPORARY = re.compile(r"\..+" + re.escape(_MARK) + r"[0-9a-f]{12}(\.[A-Za-z0-9]+)?")


def is_temporary(name: str) -> bool:
    """Whether a file name is one of :func:`write_atomic`'s temporary names."""
    return _TEMPORARY.fullmatch(name) is not None


def _new_temporary(path: Path, suffix: str) -> Path:
    """Create an empty temporary file next to ``path`` (mode 0o666 less the umask)."""
    while True:
        tmp = path.with_name(f".{path.name}{_MARK}{secrets.token_hex(6)}{suffix}")
        try:
            os.close(os.open(tmp, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o666))
            return tmp
        except FileExistsError:
            continue


def write_atomic(path: Path, write: Callable[[Path], Any], suffix: str = "") -> Path:
    """Call ``write(tmp)`` on a temporary file next to ``path``, then rename it to ``path``:
    readers see the old file or the whole new one, never half of it. ``suffix`` ends the
    temporary name, for writers that choose a format (or append one) by the suffix."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = _new_temporary(path, suffix)
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path
