"""The benchmark cases and how each is measured: median of repeats after a warm-up.

A case builds its work untimed (``prepare``), then the suite times ``repeat`` runs of it
(wall and CPU time; the machine may be shared, CPU time is the steadier figure) and
reports the median, plus the peak memory one more run allocates (tracemalloc: numpy
arrays and Python objects, which is the simulator's state and temporaries).
"""

from __future__ import annotations

import statistics
import time
import tracemalloc
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

from swarmforage import Simulation
from swarmforage.scenario import Scenario

from . import scenes


@dataclass
class Case:
    """One row of the table. ``prepare()`` returns the timed callable (fresh state each
    time); ``robot_steps`` and ``simulated_s`` describe one call of it."""

    group: str
    scenario: str
    robots: int
    batch: int
    simulated_s: float
    robot_steps: int
    prepare: Callable[[], Callable[[], object]]
    note: str = ""


@dataclass
class Row:
    group: str
    scenario: str
    robots: int
    batch: int
    simulated_s: float
    wall_s: float
    cpu_s: float
    realtime: float
    robot_steps_per_s: float
    peak_mb: float
    note: str = ""
    walls: list[float] = field(default_factory=list)

    def as_dict(self) -> dict:
        return asdict(self)


def measure(case: Case, repeat: int) -> Row:
    """Warm up once, time ``repeat`` runs, report medians and the peak memory."""
    case.prepare()()  # warm-up: compiles or loads kernels, fills caches
    walls, cpus = [], []
    for _ in range(repeat):
        work = case.prepare()
        wall, cpu = time.perf_counter(), time.process_time()
        work()
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
    tracemalloc.start()
    case.prepare()()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    wall, cpu = statistics.median(walls), statistics.median(cpus)
    return Row(case.group, case.scenario, case.robots, case.batch, case.simulated_s, wall,
               cpu, case.simulated_s / wall if case.simulated_s else 0.0,
               case.robot_steps / wall, peak / 2**20, case.note, walls)


def simulation_case(group: str, scenario: Scenario, batch: int, duration: float,
                    note: str = "") -> Case:
    """``batch`` trials of round 1 of ``scenario`` run for ``duration`` simulated s, as the
    product runs them (``Simulation.run``: the compiled loop where it applies)."""
    steps = round(duration / scenario.physics.dt)

    def prepare() -> Callable[[], object]:
        sim = Simulation(scenario, 1, list(range(batch)))
        return lambda: sim.run(duration)

    return Case(group, scenario.name, scenario.robots.count, batch, duration,
                batch * scenario.robots.count * steps, prepare, note)


def cases(quick: bool) -> list[Case]:
    """Every case of the suite (``quick``: shorter runs and fewer sizes). Durations give
    each timed run at least tens of milliseconds."""
    scale = 0.5 if quick else 1.0
    paper = scenes.paper()
    trial = paper.run.duration  # one whole trial of the paper scene: 120 s
    out = [simulation_case("batch", paper, batch, duration * scale)
           for batch, duration in ((1, trial), (40, 10.0), (1000, 1.0))]
    robots = ((5, 60.0), (100, 10.0), (1000, 2.0))
    if not quick:
        robots += ((10000, 0.5),)
    out += [simulation_case("robots", scenes.scaled(n), 1, duration * scale)
            for n, duration in robots]
    disks = (40, 400) if quick else (40, 400, 4000)
    out += [simulation_case("disks", scenes.scaled(5, d), 1, 20.0 * scale) for d in disks]
    return out
