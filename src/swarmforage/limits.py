"""The memory a run will need, estimated from its plan before anything is written, so
that a run too large for the machine is refused at once rather than swapping, or being
killed, hours later."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Protocol

from .errors import ConfigError
from .recording import RecordSpec
from .scenario import Scenario


class Batch(Protocol):
    """What the estimate reads of a planned batch (:class:`swarmforage.experiment.Batch`,
    or a sweep task's): its scenario, its trials and what of them is recorded."""

    @property
    def scenario(self) -> Scenario: ...

    @property
    def trials(self) -> range: ...

    @property
    def record(self) -> RecordSpec | None: ...

#: The counts table, one row a trial and step: 46 bytes a row as a data frame
#: (scenario, round, trial, time, collected), twice while the batches' tables are joined.
COUNT_ROW_BYTES = 92
#: Each further time series (a metric's column of the counts table, e.g. delivered): an
#: 8-byte value, twice.
SERIES_COLUMN_BYTES = 16
#: The robots table, one row a trial and robot: ids (scenario, round, trial, seed, robot)
#: and a few 8-byte values, twice while joined.
ROBOT_ROW_BYTES = 2 * (46 + 8 + 8 * 4)
#: A recorded robot and step without its blobs: pose, wheels, state, proximity.
RECORD_ROBOT_BYTES = 24 + 8 + 1 + 32
#: One camera blob slot of a recorded robot and step: valid, 6 float32, colour, source.
RECORD_BLOB_BYTES = 1 + 24 + 1 + 4


def _steps(batch: Batch) -> int:
    """Steps of one trial of ``batch`` (what ``Simulation.run`` simulates)."""
    return round(batch.scenario.run.duration / batch.scenario.physics.dt)


def recording_bytes(batch: Batch) -> int:
    """A batch's recording, twice: its blocks, then joined (``Recorder.finish``)."""
    if batch.record is None:
        return 0
    sc = batch.scenario
    trials = len(batch.trials) if batch.record.trials is None else len(batch.record.trials)
    frames = math.ceil(_steps(batch) / batch.record.every)
    per_robot = RECORD_ROBOT_BYTES + RECORD_BLOB_BYTES * sc.camera.max_blobs
    return 2 * trials * frames * sc.robots.count * per_robot


def run_memory(batches: Sequence[Batch]) -> int:
    """Estimated peak bytes of a run of ``batches``: every trial's counts table (a column
    per reported metric's time series) and robots table, joined at the end, plus the
    largest batch's recording (each is saved and dropped in turn). The events table is
    left out: a few items' events a trial, unless items respawn quickly."""
    from .metrics import has_series, metric_classes
    series = {}
    for b in batches:
        if b.scenario.name not in series:
            series[b.scenario.name] = sum(map(has_series, metric_classes(b.scenario)))
    counts = sum(len(b.trials) * (_steps(b) + 1) * (
        COUNT_ROW_BYTES + SERIES_COLUMN_BYTES * max(series[b.scenario.name] - 1, 0))
        for b in batches)
    robots = sum(len(b.trials) * b.scenario.robots.count for b in batches) * ROBOT_ROW_BYTES
    return counts + robots + max((recording_bytes(b) for b in batches), default=0)


def available_memory() -> int:
    """Bytes the machine can give without swapping (``psutil``)."""
    import psutil
    return psutil.virtual_memory().available


def check_memory(batches: Sequence[Batch]) -> None:
    """Refuse (:class:`ConfigError`) a run whose estimated memory exceeds what is available."""
    need, have = run_memory(batches), available_memory()
    if need <= have:
        return
    names = ", ".join(dict.fromkeys(b.scenario.name for b in batches))
    raise ConfigError("run", f"needs about {need / 1e9:.3g} GB of memory (the metrics' "
                      f"time series of every trial and step, and recordings), but {have / 1e9:.3g} GB "
                      "are available", source=names,
                      allowed="a shorter run.duration, a larger physics.dt, fewer trials "
                      "or rounds, or fewer recorded trials or a larger --record-every")
