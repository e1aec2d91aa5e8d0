"""The metric protocol: what a trial measured, computed from a batch's result outside the
controller (ARGoS's loop functions).

A metric is a class with a ``name`` (its column in the results' tables), an ``Options``
dataclass of :func:`~swarmforage.schema.option` fields (validated from
``metrics.options.<name>``), a ``unit``, a ``source`` and its docstring as help text. It is
built once per batch with its options and the scenario, and gives per trial one value
(:meth:`Metric.trial`, a column of the trials table), optionally per robot one value
(:meth:`Metric.robots`, a column of the robots table) and optionally a time series on the
counts grid (:meth:`Metric.series`, a column of the counts table).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..results import BatchResult
from ..scenario import Scenario


@dataclass(frozen=True)
class NoOptions:
    """A metric without options."""


class Metric(ABC):
    """Base class of every metric. Subclasses set ``name`` (a column name), ``Options``,
    ``unit`` and ``source``, and implement :meth:`trial`; the class docstring's first line
    is its help text (``swarmforage metrics``)."""

    name: ClassVar[str]
    Options: ClassVar[type] = NoOptions
    unit: ClassVar[str] = ""
    #: Where the metric's definition comes from (a paper, a script, "issue #15").
    source: ClassVar[str] = ""

    def __init__(self, options: Any, scenario: Scenario) -> None:
        self.options = options
        self.scenario = scenario

    @abstractmethod
    def trial(self, result: BatchResult) -> np.ndarray:
        """``(B,)`` one value per trial of the batch."""

    def robots(self, result: BatchResult) -> np.ndarray | None:
        """``(B, N)`` one value per robot and trial, or None (no per-robot values)."""
        return None

    def series(self, result: BatchResult) -> np.ndarray | None:
        """``(B, T + 1)`` the value at every point of the counts grid (``result.times``),
        or None (no time series)."""
        return None

    def label(self) -> tuple[str, float | None]:
        """What the reports' title says the metric counts, and the time [s] it is read
        at (None: no single time)."""
        return help_text(type(self)), None

    def bounds(self) -> tuple[float, float] | None:
        """The values the metric can take (reports clip mean ± std to them), or None."""
        return None

    def summarised(self) -> bool:
        """Whether ``swarmforage report`` shows the metric's per-round statistics."""
        return True


def help_text(cls: type) -> str:
    """The first paragraph of a class's docstring, on one line."""
    doc = (cls.__doc__ or "").strip().split("\n\n")[0]
    return " ".join(doc.split())


def has_series(cls: type[Metric]) -> bool:
    """Whether metric class ``cls`` gives a time series (it defines :meth:`Metric.series`)."""
    return cls.series is not Metric.series


def has_robots(cls: type[Metric]) -> bool:
    """Whether metric class ``cls`` gives per-robot values."""
    return cls.robots is not Metric.robots
