"""The exceptions for problems a user can fix: in their input (``ConfigError``) or in a
controller that fails mid-run (``ControllerError``)."""

from __future__ import annotations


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
