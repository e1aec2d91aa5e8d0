"""The one progress bar on stderr that a run and a sweep show: what is simulated, the bar,
how much is done in words, the rate, elapsed time and ETA. Off (drawing nothing) when not
enabled, so callers never branch on it."""

from __future__ import annotations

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

    def advance(self, amount: int, status: str | None = None) -> None:
        """``amount`` more units done (and the new status text, if given)."""
        fields = {} if status is None else {"status": status}
        self.progress.update(self.task, advance=amount, **fields)

    def __enter__(self) -> "ProgressBar":
        self.progress.start()
        return self

    def __exit__(self, *exc) -> None:
        self.progress.stop()
