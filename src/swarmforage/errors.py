"""The exceptions for problems a user can fix: in their input (``ConfigError``) or in a
controller that fails mid-run (``ControllerError``); reading a file the user named so that
its problems are ``ConfigError`` too; and how the CLI words an ``OSError`` in one line."""

from __future__ import annotations

import errno
from pathlib import Path


class ConfigError(ValueError):
    """A scenario, sweep or option value that is not acceptable.

    Carries where the value came from (``source``: a file path or ``"<python>"``), the dotted
    ``key``, the offending ``value`` and what would have been ``allowed``, so that the CLI can
    print one line that says what to change, and exit with status 2.
    """

    def __init__(self, key: str, problem: str, *, allowed: str | None = None,
                 value: object = None, source: str | None = None) -> None:
        self.key = key
        self.problem = problem
        self.allowed = allowed
        self.value = value
        self.source = source
        super().__init__(self._message())

    def _message(self) -> str:
        where = f"{self.source}: " if self.source else ""
        text = f"{where}{self.key}: {self.problem}"
        if self.allowed:
            text += f" (allowed: {self.allowed})"
        return text

    def with_source(self, source: str) -> "ConfigError":
        """Return the same error, now naming the file it came from."""
        return ConfigError(self.key, self.problem, allowed=self.allowed, value=self.value,
                           source=source)


class ControllerError(RuntimeError):
    """A controller failed mid-run: a Lua script raised (``lua.errors.LuaScriptError``) or
    it returned non-finite wheel speeds. ``trial``: the failing trial's index in its batch
    (None: not known), so that the experiment runner can name its id and seed."""

    def __init__(self, message: str, trial: int | None = None) -> None:
        self.trial = trial
        super().__init__(message)

    def __reduce__(self):
        """Picklable with its trial, to cross from a worker process to the runner."""
        return type(self), (str(self), self.trial)


def read_user_text(path: str | Path, key: str) -> str:
    """The text of a file the user named (a scenario, a sweep): a folder, unreadable or
    non-UTF-8 bytes become a ``ConfigError`` naming the file, not a decoder traceback."""
    try:
        return Path(path).read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        problem = f"not UTF-8 text (byte {err.start} is 0x{err.object[err.start]:02x})"
        allowed = "a TOML text file"
    except IsADirectoryError:
        problem, allowed = "is a folder", "a TOML file"
    except OSError as err:
        problem, allowed = f"cannot be read: {err.strerror or err}", None
    raise ConfigError(key, problem, allowed=allowed, source=str(path))


#: OS errors that come from the machine, not from the path a user chose: a run-time failure.
_RUNTIME_ERRNOS = frozenset({errno.ENOSPC, errno.EIO, errno.ENOMEM, errno.EDQUOT,
                             errno.EMFILE, errno.ENFILE})


def os_error_status(err: OSError) -> int:
    """Exit status of an ``OSError``: 1 when the machine failed mid-run (disk full, I/O
    error), 2 when the path given cannot be used (missing, a file, not writable)."""
    return 1 if err.errno in _RUNTIME_ERRNOS else 2


def os_error_message(err: OSError) -> str:
    """One line for an ``OSError``: the path(s) and the system's reason."""
    reason = err.strerror or str(err)
    paths = [str(p) for p in (err.filename, err.filename2) if p is not None]
    return f"{' -> '.join(paths)}: {reason}" if paths else reason
