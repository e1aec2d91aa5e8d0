"""The one progress bar on stderr that a run and a sweep show: what is simulated, the bar,
how much is done in words, the rate, elapsed time and ETA. Off (drawing nothing) when not
enabled, so callers never branch on it. While numba compiles (a cache miss: the first run
on a machine, or after the kernels' sources changed) its status says so, since the bar
does not move for that long."""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator

from numba.core import event
from rich.console import Console
from rich.progress import (BarColumn, Progress, ProgressColumn, TaskProgressColumn,
                           TextColumn, TimeElapsedColumn, TimeRemainingColumn)
from rich.text import Text


class _RateColumn(ProgressColumn):
    """Units per second, from rich's recent-progress speed estimate (``unit``: their name)."""

    def __init__(self, unit: str) -> None:
        super().__init__()
        self.unit = unit

    def render(self, task) -> Text:
        return Text("" if task.speed is None else f"{task.speed:.2f} {self.unit}/s")


#: What the bar says while numba compiles.
COMPILING = "compiling the simulation kernels (first run on this machine, cached afterwards)…"


class _CompileListener(event.Listener):
    """Calls ``notice`` when numba starts compiling a function (not on a cache load)."""

    def __init__(self, notice: Callable[[], None]) -> None:
        self.notice = notice

    def on_start(self, ev) -> None:
        self.notice()

    def on_end(self, ev) -> None:
        pass


@contextlib.contextmanager
def on_compile(notice: Callable[[], None]) -> Iterator[None]:
    """``notice()`` each time numba starts compiling a function within the block (numba's
    ``numba:compile`` event fires on a cache miss only)."""
    listener = _CompileListener(notice)
    event.register("numba:compile", listener)
    try:
        yield
    finally:
        event.unregister("numba:compile", listener)


class ProgressBar:
    """A rich progress bar over ``total`` units of work (``completed`` of them already
    done), labelled ``label``, with a ``status`` text the caller keeps up to date and, if
    ``rate`` names the unit, the rate of work. ``console``: where it draws (default
    stderr); ``enabled=False`` draws nothing."""

    def __init__(self, label: str, total: int, *, completed: int = 0, status: str = "",
                 rate: str | None = None, console: Console | None = None,
                 enabled: bool = True) -> None:
        self.console = console or Console(stderr=True)
        columns = [TextColumn(label), BarColumn(), TaskProgressColumn(),
                   TextColumn("{task.fields[status]}")]
        columns += [_RateColumn(rate)] if rate else []
        columns += [TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn()]
        self.progress = Progress(*columns, console=self.console, disable=not enabled)
        self.task = self.progress.add_task("", total=total, completed=completed,
                                           status=status)
        self.enabled = enabled
        self._status = status
        self._compiling = False
        self._listening: contextlib.ExitStack | None = None

    def _compile_started(self) -> None:
        if not self._compiling:
            self._compiling = True
            self.progress.update(self.task, status=COMPILING)

    def advance(self, amount: int, status: str | None = None) -> None:
        """``amount`` more units done (and the new status text, if given)."""
        if status is not None:
            self._status = status
        fields = ({"status": self._status} if status is not None or self._compiling else {})
        self._compiling = False
        self.progress.update(self.task, advance=amount, **fields)

    def __enter__(self) -> "ProgressBar":
        if self.enabled:
            self._listening = contextlib.ExitStack()
            self._listening.enter_context(on_compile(self._compile_started))
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.stop()
        if self._listening is not None:
            self._listening.close()
            self._listening = None
