"""Where a step's time goes: an optional per-stage timer for :class:`~swarmforage.engine.Simulation`.

Set ``sim.timer = StageTimer()`` and every step adds the wall time of its stages (sense:
proximity, sense: camera, decide, act, record) to the timer's totals; with ``timer`` left
at None the engine only tests ``is not None`` per stage. The benchmark suite prints these
totals (``python -m benchmarks --profile``) so that the next optimisation is chosen from
data, not guessed.
"""

from __future__ import annotations

import time
from collections import defaultdict
from collections.abc import Callable

#: The stages of a step, in the order they run.
STAGES = ("sense: proximity", "sense: camera", "decide", "act", "record")


class StageTimer:
    """Accumulates time per stage between :meth:`start` and successive :meth:`lap`, read
    from ``clock`` (wall time by default; ``time.process_time`` for CPU time, which a
    shared machine does not inflate)."""

    def __init__(self, clock: Callable[[], float] = time.perf_counter) -> None:
        self.totals: dict[str, float] = defaultdict(float)
        self.steps = 0
        self._clock = clock
        self._last = 0.0

    def start(self) -> None:
        """A step begins: laps are measured from now."""
        self.steps += 1
        self._last = self._clock()

    def lap(self, stage: str) -> None:
        """The stage ``stage`` just ended: add the time since the previous lap to it."""
        now = self._clock()
        self.totals[stage] += now - self._last
        self._last = now

    def per_step(self) -> dict[str, float]:
        """Mean seconds per step of each stage, in :data:`STAGES` order."""
        steps = max(self.steps, 1)
        return {stage: self.totals.get(stage, 0.0) / steps for stage in STAGES}
