"""The batched step loop: sense -> decide -> act -> record, for every trial of a batch at once.

One :class:`Simulation` runs ``B`` trials of one scenario round. ``reset(seeds=...)``
returns to t = 0 and ``step()`` advances one step with the scenario's own controller (it
takes no action and returns the observation decided on, with no reward: this is not a
Gymnasium environment); ``sense()`` and ``act(command)`` split a step for code that drives
the wheels itself. :meth:`Simulation.run` plays a whole trial duration and returns a
:class:`~swarmforage.results.BatchResult`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from .accel import numba_enabled
from .sense.camera import make_camera
from .sense.camera.spec import CameraScene
from .controllers import ControllerContext, Observation, build_controller
from .errors import ControllerError
from .act import act_batch, act_params, make_contacts
from .sense.proximity import read_proximity
from .recording import Recorder, RecordSpec, scene_meta
from .results import BatchResult
from .rng import TrialRandom, trial_seeds
from .scenario import Scenario
from .timing import StageTimer
from .world import WorldState, initial_state

#: Tag that separates the controller's random streams from the world's.
_CONTROLLER_STREAMS = 0xC0_17_00


class CountSeries:
    """The ``(B, T + 1)`` collected-count series of a batch, in one array that grows by
    doubling (or is reserved whole by :meth:`Simulation.run`): 2 bytes a trial and step,
    where a list of per-step arrays costs a hundred bytes of Python object a step. int16,
    or int32 when there are more disks than int16 counts (whose counts would wrap)."""

    def __init__(self, first: np.ndarray, disks: int) -> None:
        self.dtype = np.int16 if disks <= np.iinfo(np.int16).max else np.int32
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
        if seeds is None:
            seeds = trial_seeds(scenario.run.seed, scenario.seed_name, round_number,
                                scenario.run.trials)
        self.seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
        self.trial_ids = (np.arange(self.seeds.size) if trial_ids is None
                          else np.asarray(trial_ids))
        self.record_spec = record
        #: Optional per-stage timer (:class:`~swarmforage.timing.StageTimer`); None: off.
        self.timer: StageTimer | None = None
        self.dt = scenario.physics.dt
        self.camera = make_camera(scenario.camera)
        self._controller_factory = controller_factory
        self.reset()

    # -- stepping -----------------------------------------------------------------------
    def reset(self, seeds: Sequence[int] | None = None) -> None:
        """Back to t = 0 (optionally with new seeds): initial poses, no disk collected."""
        if seeds is not None:
            self.seeds = np.asarray(seeds, dtype=np.int64).reshape(-1)
            self.trial_ids = np.arange(self.seeds.size)
        batch = self.seeds.size
        self.state: WorldState = initial_state(self.scenario, self.round_number, batch)
        self.contacts = make_contacts(self.scenario.physics, self.state.poses,
                                      self.scenario.robots.radius, self.scenario.arena.half)
        self.rng = TrialRandom(self.seeds.astype(np.uint64))
        n = self.state.poses.shape[1]
        context = ControllerContext(batch=batch, robots=n, dt=self.dt,
                                    rng=TrialRandom(self.seeds.astype(np.uint64)
                                                    ^ np.uint64(_CONTROLLER_STREAMS)),
                                    camera=self.scenario.camera)
        self.controller = (self._controller_factory(context) if self._controller_factory
                           else build_controller(self.scenario.controller, context))
        self._counts = CountSeries(self.state.collected_count, self.state.disks_xy.shape[1])
        self.recorder = (Recorder(self.record_spec, batch) if self.record_spec is not None
                         else None)

    @property
    def time(self) -> float:
        return self.state.step * self.dt

    def sense(self) -> Observation:
        """Every robot's proximity readings and camera blobs in the current state."""
        sc, s = self.scenario, self.state
        timer = self.timer
        proximity = read_proximity(s.poses, sc.proximity, sc.arena.half, sc.robots.radius,
                                   self.rng, s.step)
        if timer is not None:
            timer.lap("sense: proximity")
        blobs = self.camera.observe(CameraScene(
            poses=s.poses, disks_xy=s.disks_xy, collected=s.collected,
            disk_radius=sc.disks.radius, disk_height=sc.disks.height,
            robot_radius=sc.robots.radius))
        if timer is not None:
            timer.lap("sense: camera")
        return Observation(time=self.time, step=s.step, proximity=proximity,
                           no_detection=sc.proximity.no_detection, blobs=blobs,
                           wheels=s.wheels)

    def act(self, command: np.ndarray) -> np.ndarray:
        """Drive the wheels for one step; returns ``(B, D)`` the robot collecting each disk
        this step (-1 for none). Commands are clamped to the e-puck's +-6.24 rad/s.
        New pose and wheel arrays: an observation keeps the ones it was made from."""
        sc, s = self.scenario, self.state
        prm = act_params(sc.physics, sc.robots.radius, sc.arena.half,
                         sc.disks.collect_radius)
        s.poses, s.wheels = s.poses.copy(), s.wheels.copy()
        newly = np.empty(s.collected_by.shape, dtype=np.int64)
        act_batch(s.arrays(), np.ascontiguousarray(command, dtype=np.float64), s.step, prm,
                  newly, self.contacts)
        return newly

    def step(self) -> Observation:
        """One control step for the whole batch: sense -> decide -> act -> record.
        Returns the observation the controller decided on."""
        timer = self.timer
        if timer is not None:
            timer.start()
        obs = self.sense()
        action = self.controller.act(obs)
        expected = self.state.wheels.shape
        if np.shape(action.wheels) != expected:  # numpy would fail later, deep in physics
            raise ControllerError(f"controller {self.controller.name!r} returned wheel "
                                  f"speeds of shape {np.shape(action.wheels)} at t = "
                                  f"{self.time:g} s: expected (trials, robots, 2) = {expected}")
        finite = np.isfinite(action.wheels).all(axis=(1, 2))
        if not finite.all():  # NaN poses would corrupt the cell lists
            raise ControllerError(f"controller {self.controller.name!r} returned non-finite "
                                  f"wheel speeds at t = {self.time:g} s: check its "
                                  "arithmetic (a division by zero?)",
                                  trial=int(np.argmin(finite)))
        if timer is not None:
            timer.lap("decide")
        if self.recorder is not None:
            self.recorder.add(self.time, self.state.step, self.state.poses, self.state.wheels,
                              action.state, obs.proximity, obs.blobs)
        if timer is not None:
            timer.lap("record")
        self.state.controller_state = action.state
        self.act(action.wheels)
        if timer is not None:
            timer.lap("act")
        self.state.step += 1
        self._counts.extend(self.state.collected_count[:, None])
        if timer is not None:
            timer.lap("record")
        return obs

    # -- whole trials ----------------------------------------------------------------------
    def run(self, duration: float | None = None,
            progress: Callable[[int], None] | None = None) -> BatchResult:
        """Step until ``duration`` [s] (default: the scenario's) and return the results.
        ``progress`` is called with the number of steps just done (for progress bars).
        With numba, the paper's controller runs many steps per compiled call
        (``run_kernel``, kinematic contacts only): the numbers :meth:`step` would give,
        faster."""
        duration = self.scenario.run.duration if duration is None else duration
        steps = int(round(duration / self.dt)) - self.state.step
        self._counts.reserve(self.state.step + 1 + max(steps, 0))
        if steps > 0 and numba_enabled():
            from . import run_kernel
            if run_kernel.supports(self):
                run_kernel.advance(self, steps, progress)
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
        if self.recorder is not None:
            recording = self.recorder.finish(
                self.seeds, s.disks_xy, s.collected_step,
                meta=scene_meta(self.scenario, self.round_number,
                                self.controller.state_names)
                | {"trials": self.trial_ids[self.recorder.index].tolist(),
                   "every": self.recorder.every})
        return BatchResult(
            scenario=self.scenario.name, round_number=self.round_number, seeds=self.seeds,
            trial_ids=self.trial_ids, dt=self.dt, counts=self._counts.array(),
            disks_xy=s.disks_xy.copy(), collected_by=s.collected_by.copy(),
            collected_step=s.collected_step.copy(), final_poses=s.poses.copy(),
            final_state=s.controller_state.copy(),
            state_names=tuple(self.controller.state_names), recording=recording)


def simulate(scenario: Scenario, round_number: int = 1,
             seeds: Sequence[int] | None = None, *, duration: float | None = None,
             record: RecordSpec | None = None) -> BatchResult:
    """Run a batch of trials of one round to the end: the one-call Python API."""
    return Simulation(scenario, round_number, seeds, record=record).run(duration)
