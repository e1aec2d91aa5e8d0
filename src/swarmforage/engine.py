"""The simulation of a batch of trials: reset, step (controller-driven or action-in), run.

One :class:`Simulation` runs ``B`` trials of one scenario round. ``reset(seed=...)``
returns to t = 0 and gives the first observation; ``step()`` advances one step with the
scenario's own controller and ``step(action)`` with the wheel speeds given, each returning
the next observation (no reward: the learning interfaces of :mod:`swarmforage.envs` add
those, from ``step_events``, the step's item events); ``truncated`` says when the trial's
duration is reached. :meth:`Simulation.run` plays a whole trial duration
and returns a :class:`~swarmforage.results.BatchResult`. The stages and their order are
``step.py``'s.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from . import sense
from .act import PAYLOAD_FIRST, make_contacts
from .controllers import Action, ControllerContext, Observation, build_swarm_controller
from .errors import ControllerError
from .recording import Recorder, RecordSpec, scene_meta
from .results import BatchResult, ItemEvents
from .rng import TrialRandom, trial_seeds
from .scenario import Scenario
from .sense.camera import make_camera
from .step import Stepper, compiled_controller, runs_compiled
from .timing import StageTimer
from .world import World, WorldState, initial_state

_NO_EVENTS = np.zeros((0, 5), np.int64)
#: Tag that separates the controller's random streams from the world's.
_CONTROLLER_STREAMS = 0xC0_17_00


class CountSeries:
    """A ``(B, T + 1)`` count series of a batch (collected, delivered), in one array that
    grows by doubling (or is reserved whole by :meth:`Simulation.run`): 2 bytes a trial and
    step, where a list of per-step arrays costs a hundred bytes of Python object a step.
    int16, or int32 when the count can pass ``most`` and int16's range (it would wrap)."""

    def __init__(self, first: np.ndarray, most: int) -> None:
        self.dtype = np.int16 if most <= np.iinfo(np.int16).max else np.int32
        self._data = np.empty((first.shape[0], 1), self.dtype)
        self._data[:, 0] = first
        self._size = 1

    def reserve(self, columns: int) -> None:
        """Room for ``columns`` steps in all (counting those held)."""
        if columns > self._data.shape[1]:
            grown = np.empty((self._data.shape[0], columns), self.dtype)
            grown[:, :self._size] = self._data[:, :self._size]
            self._data = grown

    def extend(self, block: np.ndarray) -> None:
        """Append ``(B, k)`` counts, the next ``k`` steps."""
        k = block.shape[1]
        if self._size + k > self._data.shape[1]:
            self.reserve(max(self._size + k, 2 * self._data.shape[1]))
        self._data[:, self._size:self._size + k] = block
        self._size += k

    def array(self) -> np.ndarray:
        """A copy of the series so far, ``(B, T + 1)``."""
        return self._data[:, :self._size].copy()


class Simulation:
    """A batch of trials of one round of ``scenario``, advanced together.

    ``round_number`` may also give each trial its own round (a sequence, one per seed,
    which must then be given): trials are independent, so a batch mixing rounds gives
    every trial exactly the result it has in a batch of its round alone, and a study
    runs in fewer, larger batches (``experiment.group_batches``).

    >>> from swarmforage import load_scenario
    >>> sim = Simulation(load_scenario("paper-1robot"), round_number=1, seeds=[1, 2])
    >>> sim.run(duration=1.0).counts.shape
    (2, 21)
    """

    def __init__(self, scenario: Scenario, round_number: int | Sequence[int] = 1,
                 seeds: Sequence[int] | np.ndarray | None = None, *,
                 record: RecordSpec | None = None, trial_ids: Sequence[int] | None = None,
                 controller_factory: Callable | None = None) -> None:
        self.scenario = scenario
        self.round_number = round_number
        self.record_spec = record
        #: Optional per-stage timer (:class:`~swarmforage.timing.StageTimer`); None: off.
        self.timer: StageTimer | None = None
        self.dt = scenario.physics.dt
        self.camera = make_camera(scenario.camera)
        self._controller_factory = controller_factory
        self.reset(seeds, trial_ids=trial_ids)

    # -- stepping -----------------------------------------------------------------------
    def reset(self, seed: int | Sequence[int] | np.ndarray | None = None, *,
              trial_ids: Sequence[int] | None = None) -> Observation:
        """Back to t = 0 and the first observation: initial poses, no disk collected.

        ``seed``: the trials' seeds (one per trial), or one int from which the batch's
        seeds are derived as a study derives a round's (``rng.trial_seeds``), or None to
        keep the seeds (at first: the scenario's ``run.seed`` and trials)."""
        if seed is not None or not hasattr(self, "seeds"):
            self.seeds = self._seeds(seed)
            self.trial_ids = (np.arange(self.seeds.size) if trial_ids is None
                              else np.asarray(trial_ids))
        sc, batch = self.scenario, self.seeds.size
        self.state: WorldState = initial_state(sc, self.round_number, batch, self.seeds)
        self.contacts = make_contacts(sc.physics, self.state.poses, sc.robots.radius,
                                      sc.arena.half)
        self.rng = TrialRandom(self.seeds.astype(np.uint64))
        n = self.state.poses.shape[1]
        context = ControllerContext(batch=batch, robots=n, dt=self.dt,
                                    rng=TrialRandom(self.seeds.astype(np.uint64)
                                                    ^ np.uint64(_CONTROLLER_STREAMS)),
                                    no_detection=sc.proximity.no_detection, camera=sc.camera,
                                    rab_range=sc.robots.range_and_bearing.range)
        self.controller = (self._controller_factory(context) if self._controller_factory
                           else build_swarm_controller(sc, context))
        # a respawned item counts again: no bound but int32's
        most = (np.iinfo(np.int32).max if any(g.respawn_delay is not None
                                              for g in sc.item_groups)
                else self.state.disks_xy.shape[1])
        #: Touch collections and deliveries so far, on the counts grid.
        self.counts = CountSeries(self.state.collected_count, most)
        self.delivered = CountSeries(self.state.delivered_count, most)
        self.recorder = (Recorder(self.record_spec, batch) if self.record_spec is not None
                         else None)
        self._stepper = Stepper(self)
        #: ``(E, 5)`` the item events of the last :meth:`step`: trial (batch index), item,
        #: robot, step, kind (``results.EVENT_KINDS``); what the learning rewards read.
        self.step_events = _NO_EVENTS
        world = self.world
        self._readings = sense.allocate(
            batch, n, sense.sizes(sc, self._stepper.proximity.angles.size), world)
        # a batch the compiled loop runs is sensed by the loop's kernels (one call tree
        # to compile on a first run)
        self._stepper.sense(self.timer, self._compiled_run() and self.timer is None)
        return self.observation

    def _seeds(self, seed) -> np.ndarray:
        """The trials' seeds from ``reset``'s ``seed`` (see there)."""
        sc = self.scenario
        if seed is None:
            seed = trial_seeds(sc.run.seed, sc.seed_name, self.round_number, sc.run.trials)
        elif np.ndim(seed) == 0:
            trials = (np.size(self.round_number) if np.ndim(self.round_number)
                      else self.seeds.size if hasattr(self, "seeds") else sc.run.trials)
            seed = trial_seeds(int(seed), sc.seed_name, self.round_number, trials)
        return np.asarray(seed, dtype=np.int64).reshape(-1)

    @property
    def time(self) -> float:
        return self.state.step * self.dt

    @property
    def truncated(self) -> bool:
        """Whether the trials have reached the scenario's duration (``run.duration``)."""
        return self.state.step >= int(round(self.scenario.run.duration / self.dt))

    @property
    def world(self) -> World:
        """The state's arrays as the compiled stages take them."""
        return self.state.arrays()

    @property
    def readings(self) -> sense.Readings:
        """The observation record of the current state (the stages' own arrays)."""
        s, obs = self.state, self._readings.observation
        if (obs.wheels is not s.wheels or obs.carrying is not s.carrying
                or obs.leds is not s.leds):  # state replaced
            world = self.world
            self._readings = self._readings._replace(observation=obs._replace(
                wheels=world.wheels, carrying=world.carrying, leds=world.leds))
        return self._readings

    @property
    def observation(self) -> Observation:
        """What every robot senses in the current state (a copy)."""
        return Observation.of(self.readings.observation, self.time, self.state.step,
                              self.scenario.proximity.no_detection)

    def sense(self) -> Observation:
        """Sense the current state again (after changing ``state`` by hand) and return it."""
        self._stepper.sense(self.timer)
        return self.observation

    def act(self, command: np.ndarray) -> np.ndarray:
        """Only the act stage: drive the wheels for one step (commands clamped to the
        e-puck's +-6.24 rad/s), without recording, counting or sensing; returns ``(B, D)``
        the robot collecting or picking up each item this step (-1 for none)."""
        return self._stepper.act(command)

    def step(self, action: np.ndarray | Action | None = None) -> Observation:
        """One step for the whole batch; returns the next observation.

        ``action``: wheel speeds ``(B, N, 2)`` [rad/s] (or an :class:`Action`, whose states
        are recorded) to drive instead of the controller; None: the controller decides
        (compiled controllers in the compiled step, the same numbers)."""
        timer = self.timer
        if timer is not None:
            timer.start()
        drained = len(self._stepper.events)
        if action is None and self._compiled_run() and timer is None:
            self._stepper.advance(1)
            self.step_events = self._events_since(drained)
            return self.observation
        if action is None:
            action = self.controller.act(self.observation)
            self._check(action, f"controller {self.controller.name!r} returned", ControllerError)
        elif not isinstance(action, Action):
            action = Action(wheels=np.asarray(action, dtype=np.float64),
                            state=np.zeros(self.state.wheels.shape[:2], np.int8))
            self._check(action, "step(action) was given", ValueError)
        if timer is not None:
            timer.lap("decide")
        self._stepper.step(self._stepper.commands(action.wheels, action.leds, action.payload),
                           np.ascontiguousarray(action.state, np.int8), timer)
        self.step_events = self._events_since(drained)
        return self.observation

    def _events_since(self, drained: int) -> np.ndarray:
        """The events drained after the first ``drained`` blocks of the stepper's."""
        blocks = self._stepper.events[drained:]
        return np.concatenate(blocks) if blocks else _NO_EVENTS

    def _check(self, action: Action, who: str, error: type) -> None:
        """Wheel speeds of the batch's shape, all finite (NaN poses would corrupt the cell
        lists, and numpy would fail later, deep in the act stage)."""
        expected = self.state.wheels.shape
        if np.shape(action.wheels) != expected:
            raise error(f"{who} wheel speeds of shape {np.shape(action.wheels)} at t = "
                        f"{self.time:g} s: expected (trials, robots, 2) = {expected}")
        devices = {"leds": (*expected[:2], 3),
                   "payload": (*expected[:2], self._stepper.command_width - PAYLOAD_FIRST)}
        for name, shape in devices.items():
            value = getattr(action, name)
            if value is not None and np.shape(value) != shape:
                raise error(f"{who} {name} of shape {np.shape(value)} at t = "
                            f"{self.time:g} s: expected {shape}")
        finite = np.isfinite(action.wheels).all(axis=(1, 2))
        if not finite.all():
            message = (f"{who} non-finite wheel speeds at t = {self.time:g} s: check its "
                       "arithmetic (a division by zero?)")
            if error is ControllerError:
                raise ControllerError(message, trial=int(np.argmin(finite)))
            raise error(message)

    def _compiled_run(self) -> bool:
        """Whether the compiled step can run this batch: a compiled controller and
        compiled stages only (kinematic contacts, the fast camera)."""
        return compiled_controller(type(self.controller)) and runs_compiled(self.scenario)

    # -- whole trials ----------------------------------------------------------------------
    def run(self, duration: float | None = None,
            progress: Callable[[int], None] | None = None) -> BatchResult:
        """Step until ``duration`` [s] (default: the scenario's) and return the results.
        ``progress`` is called with the number of steps just done (for progress bars).
        A compiled controller with compiled stages runs many steps per compiled call."""
        duration = self.scenario.run.duration if duration is None else duration
        steps = int(round(duration / self.dt)) - self.state.step
        self.counts.reserve(self.state.step + 1 + max(steps, 0))
        self.delivered.reserve(self.state.step + 1 + max(steps, 0))
        if steps > 0 and self._compiled_run() and self.timer is None:
            self._stepper.advance(steps, progress)
            steps = 0
        for _ in range(steps):
            self.step()
            if progress is not None:
                progress(1)
        self.controller.finish()
        return self.result()

    def result(self) -> BatchResult:
        """The results so far."""
        s = self.state
        recording = None
        counts = self.counts.array()
        delivered = self.delivered.array()
        if self.recorder is not None:
            recording = self.recorder.finish(
                self.seeds, s.disks_xy, s.collected_step,
                meta=scene_meta(self.scenario, self.round_number,
                                self.controller.state_names)
                | {"trials": self.trial_ids[self.recorder.index].tolist(),
                   "every": self.recorder.every},
                score=counts + delivered, dt=self.dt)
        return BatchResult(
            scenario=self.scenario.name, round_number=self.round_number, seeds=self.seeds,
            trial_ids=self.trial_ids, dt=self.dt, counts=counts,
            disks_xy=s.disks_xy.copy(), collected_by=s.collected_by.copy(),
            collected_step=s.collected_step.copy(), final_poses=s.poses.copy(),
            final_state=s.controller_state.copy(),
            state_names=tuple(self.controller.state_names), recording=recording,
            delivered=delivered, item_group=self._stepper.items.group.copy(),
            events=ItemEvents.of(self._stepper.event_table(), self._stepper.items.group),
            group_names=tuple(g.name for g in self.scenario.item_groups),
            robot_group=self.scenario.robot_group_index(),
            robot_group_names=tuple(g.name for g in self.scenario.robot_groups))


def simulate(scenario: Scenario, round_number: int = 1,
             seeds: Sequence[int] | None = None, *, duration: float | None = None,
             record: RecordSpec | None = None) -> BatchResult:
    """Run a batch of trials of one round to the end: the one-call Python API."""
    return Simulation(scenario, round_number, seeds, record=record).run(duration)
