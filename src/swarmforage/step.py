"""One step, composed once: decide -> record -> act -> sense, for every trial of a batch.

A batch always holds the observation of its current state (sensed at reset, then at the
end of every step), so a step is: the controller decides on that observation, the step is
recorded, the robots act (motors, motion, contacts, collection), the collected disks are
counted, and the new state is sensed. The camera runs once per step.

Two loops compose the same stage functions in that order:

- :func:`run_trial` (and the loops over a batch below it) takes many steps in one
  compiled call when the controller is compiled and every stage is (kinematic contacts,
  the fast camera): a batch's trials in shares, one Python thread each (the loop runs
  without the GIL), or for a few large trials their robots on numba's threads;
- :class:`Stepper` takes one step from Python, for a vectorised controller (numpy, Lua),
  an action given from outside (``Simulation.step(action)``), rigid contacts, the
  reference camera or a stage timer: each stage over the whole batch.

Both give the same bits (``tests/test_step.py``).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor

import numba
import numpy as np

from . import sense
from .accel import jit, jit_inline, jit_nogil, jit_parallel, parallel_enabled
from .act import LED_FIRST, PAYLOAD_FIRST, act_batch, act_params, act_trial, command_width
from .controllers.compiled import CompiledController, clear_payload, decide, specialised
from .neighbours import DENSE_LIMIT
from .recording import DeviceSlots, record_block, record_trial, recorded_frames
from .sense import ground, proximity, range_bearing
from .sense.camera.fast import driver as camera
from .task.items import MAX_EVENTS, event_bound, item_params

#: Steps per compiled call: progress is reported between calls (10 s of simulated time at
#: dt = 50 ms).
CHUNK_STEPS = 200
#: Most sensor-noise draws made ahead of one call (8 MB of floats).
NOISE_FLOATS = 1 << 20


# -- the compiled loop -------------------------------------------------------------------

@jit_inline
def decide_trial(b, step, dt, ctl, obs, memory, keys, command, state):
    """Every robot of trial ``b`` decides on the observation (``controllers.compiled``)."""
    for i in range(command.shape[1]):
        clear_payload(command, b, i)
        state[b, i] = decide(ctl, obs, b, i, step, step * dt, memory, keys[b], command)


@jit_inline
def conclude_trial(b, k, step, world, obs, blob_floats, state, command, act_prm, items,
                   wkeys, events, evcount, newly, record, counts):
    """The rest of trial ``b``'s step once every robot has decided: record, act (motors,
    motion, contacts, items), count: touch collections so far into ``counts[0, b, k]``,
    deliveries into ``counts[1, b, k]``."""
    record_trial(b, step, record, world, obs, blob_floats, state)
    act_trial(b, world, command, step, act_prm, items, wkeys, newly, events, evcount)
    counts[0, b, k] = world.tally[b, 0]
    counts[1, b, k] = world.tally[b, 1]


@jit_inline
def trial_scratch(b, world, cam):
    """What sensing trial ``b`` keeps between its steps: the neighbour indices, the
    camera's buffers and image rows, whether its culling grids stay, and the grids."""
    robots, n_disks = world.poses.shape[1], world.disks_xy.shape[1]
    near = np.empty(max(robots, 1), np.int64)
    bufs, rows = camera.new_scratch(cam, n_disks, robots)
    steady = camera.steady_grids(world.poses, world.disks_xy)
    return near, bufs, rows, steady, camera.first_grids(b, world.poses, world.disks_xy, cam)


@jit_inline
def run_trial(b, first, steps, dt, world, obs, blob_floats, prox, noise, cam, ctl,
              memory, keys, state, command, act_prm, items, wkeys, events, evcount, newly,
              record, counts, gnd, rab):
    """Steps ``first .. first + steps - 1`` of trial ``b``. Every array is the whole
    batch's; the trial reads and writes its own rows. ``noise[k]``: the sensor noise of
    the state sensed after step ``first + k``; ``keys``: the controllers' stream keys,
    ``wkeys`` the world's (respawns); ``events[b, :evcount[b]]``: the trial's item
    events of the call (``task.items``)."""
    near, bufs, rows, steady, grids = trial_scratch(b, world, cam)
    for k in range(steps):
        step = first + k
        decide_trial(b, step, dt, ctl, obs, memory, keys, command, state)
        conclude_trial(b, k, step, world, obs, blob_floats, state, command, act_prm, items,
                       wkeys, events, evcount, newly, record, counts)
        bufs, grids = sense.sense_trial(b, world, obs, blob_floats, prox, noise[k], cam,
                                        near, bufs, rows, grids, steady, gnd, rab,
                                        step + 1, wkeys)


@jit_nogil
def run_serial(lo, hi, first, steps, dt, world, obs, blob_floats, prox, noise, cam, ctl,
               memory, keys, state, command, act_prm, items, wkeys, events, evcount, newly,
               record, counts, gnd, rab):
    """:func:`run_trial` for trials ``lo .. hi - 1``, one after the other (without the
    GIL: :func:`run_shares` runs shares of a batch on threads)."""
    for b in range(lo, hi):
        run_trial(b, first, steps, dt, world, obs, blob_floats, prox, noise, cam,
                  ctl, memory, keys, state, command, act_prm, items, wkeys, events, evcount,
                  newly, record, counts, gnd, rab)


@jit_parallel
def run_robots_parallel(first, steps, dt, world, obs, blob_floats, prox, noise, cam,
                        ctl, memory, keys, state, command, act_prm, items, wkeys, events,
                        evcount, newly, record, counts, gnd, rab, chunks):
    """:func:`run_trial`'s steps for a batch of few, large trials: each robot's sensing and
    its next decision, in ``chunks`` shares, spread over numba's threads (they read the
    state only and write the robot's own rows), the act stage on one (contacts couple the
    robots)."""
    poses, disks = world.poses, world.disks_xy
    item_colour, carried, leds = world.item_colour, world.carried, world.leds
    batch, robots, n_disks = poses.shape[0], poses.shape[1], disks.shape[1]
    chunks = min(robots, chunks)
    blobs = (blob_floats, obs.blob_colour, obs.blob_source, obs.blob_valid, obs.blob_count)
    kept_grids = camera.first_grids(0, poses, disks, cam)  # one trial: disks kept
    for b in range(batch):
        for chunk in numba.prange(chunks):
            for i in range(chunk * robots // chunks, (chunk + 1) * robots // chunks):
                clear_payload(command, b, i)
                state[b, i] = decide(ctl, obs, b, i, first, first * dt, memory, keys[b],
                                     command)
    for k in range(steps):
        step = first + k
        for b in range(batch):
            conclude_trial(b, k, step, world, obs, blob_floats, state, command, act_prm,
                           items, wkeys, events, evcount, newly, record, counts)
            xy, grid = proximity.trial_grid(b, poses, prox)
            rab_xy, rab_grid = range_bearing.trial_grid(  # (a stand-in without the board)
                b, poses, rab, robots <= DENSE_LIMIT or obs.rab_range.shape[2] == 0)
            p, d_, c, k_, l_, out, grids, normals = camera.trial_views(
                b, poses, disks, item_colour, carried, leds, cam, blobs, kept_grids,
                batch == 1)
            for chunk in numba.prange(chunks):  # every view reads every robot's normals
                for i in range(chunk * robots // chunks, (chunk + 1) * robots // chunks):
                    camera.robot_normals(normals, p, cam, i)
            for chunk in numba.prange(chunks):
                near = np.empty(robots, np.int64)
                trig = np.empty((prox.angles.shape[0], 6))
                bufs, rows = camera.new_scratch(cam, n_disks, robots)
                for i in range(chunk * robots // chunks, (chunk + 1) * robots // chunks):
                    proximity.read_robot(b, i, poses, prox, noise[k], obs.proximity, near,
                                         xy, grid, trig)
                    sense.read_devices_robot(b, i, world, obs, gnd, rab, step + 1, wkeys,
                                             near, rab_xy, rab_grid)
                    bufs = camera.observe_view(i, p, d_, c, k_, l_, cam, normals, rows,
                                               grids, bufs, out)
                    if k + 1 < steps:
                        clear_payload(command, b, i)
                        state[b, i] = decide(ctl, obs, b, i, step + 1, (step + 1) * dt,
                                             memory, keys[b], command)


@jit
def sense_trials(world, obs, blob_floats, prox, noise, cam, gnd, rab, step, wkeys):
    """Every trial's readings of the state sensed at ``step`` by the loop's own
    :func:`sense.sense_trial`: the reset state of a batch the loop will run, so that a
    first run compiles the loop's sensing only, not also the step-by-step path's."""
    for b in range(world.poses.shape[0]):
        near, bufs, rows, steady, grids = trial_scratch(b, world, cam)
        sense.sense_trial(b, world, obs, blob_floats, prox, noise, cam, near, bufs, rows,
                          grids, steady, gnd, rab, step, wkeys)


@jit
def record_batch(step, record, world, obs, blob_floats, state):
    """The record stage of every trial (the step-by-step path)."""
    for b in range(world.poses.shape[0]):
        record_trial(b, step, record, world, obs, blob_floats, state)


# -- the Python side ---------------------------------------------------------------------

def runs_compiled(scenario) -> bool:
    """Whether batches of ``scenario`` take many steps per compiled call: a compiled
    controller for every group of robots and only compiled stages (rigid contacts and the reference camera are
    Python stages)."""
    from .controllers import get_controller
    return all(compiled_controller(get_controller(g.controller.name))
               for g in scenario.robot_groups) and (
        scenario.camera.model == "fast" and scenario.physics.contacts == "kinematic")


def compiled_controller(cls: type) -> bool:
    """Whether a controller class decides by its compiled function."""
    return issubclass(cls, CompiledController) and cls.runs_compiled()


#: The kernels that take a controller's ``params`` (copied per controller from outside the
#: package: ``controllers.compiled.specialised``).
CONTROLLER_KERNELS = (decide_trial, run_trial, run_serial, run_robots_parallel)


def run_shares(loop: Callable, shares: int, first, steps, dt, world, *args) -> None:
    """``loop`` (:func:`run_serial`) over a batch's trials in ``shares`` equal shares, one
    thread each, side by side (each trial writes its own rows only)."""
    batch = world.poses.shape[0]
    bounds = [batch * k // shares for k in range(shares + 1)]
    if shares == 1:
        loop(0, batch, first, steps, dt, world, *args)
        return
    with ThreadPoolExecutor(shares) as pool:
        for done in [pool.submit(loop, lo, hi, first, steps, dt, world, *args)
                     for lo, hi in zip(bounds, bounds[1:])]:
            done.result()


def _pick_loop(batch: int, robots: int, controller: type = CompiledController) -> Callable:
    """Trials on threads when there are at least as many as threads; the robots of each
    step on threads for fewer, large trials (from ``camera.PARALLEL_VIEWS`` views a step,
    enough work to pay for a parallel region per step); else one thread. The loops of
    ``controller``'s class (see ``controllers.compiled.specialised``)."""
    loops = specialised(controller, CONTROLLER_KERNELS)
    threads = numba.get_num_threads() if parallel_enabled() else 1
    if threads > 1 and batch >= threads:
        return functools.partial(run_shares, loops["run_serial"], threads)
    if threads > 1 and batch * robots >= camera.PARALLEL_VIEWS:
        return functools.partial(loops["run_robots_parallel"], chunks=8 * threads)
    return functools.partial(run_shares, loops["run_serial"], 1)


class Stepper:
    """The stages of one batch, with everything they keep between steps: the sensors'
    inputs, the observation record, the act stage's parameters and the count series.

    ``sim`` is the :class:`~swarmforage.engine.Simulation` whose state it advances."""

    def __init__(self, sim) -> None:
        sc = sim.scenario
        self.sim = sim
        self.proximity = proximity.proximity_params(sc.proximity, sc.arena.half,
                                                    sc.robots.radius, sc.arena,
                                                    sc.obstacles)
        self.act_prm = act_params(sc.physics, sc.robots.radius, sc.arena.half,
                                  sc.disks.collect_radius, sc.arena, sc.obstacles,
                                  sc.carries("leds").tobytes() if sc.robots.leds.enabled
                                  else b"")
        self.ground = ground.ground_params(sc)
        self.rab = range_bearing.range_bearing_params(sc, sim.rng.keys)
        #: Floats of a command row (``act.LED_FIRST``).
        self.command_width = command_width(range_bearing.sizes(sc)[1])
        self.items = item_params(sc)
        #: Items a recording keeps per frame: all when they move, else none.
        self.recorded_items = self.items.group.size if sc.items_move else 0
        #: The item events drained so far, ``(E, 5)`` int64 blocks: trial (batch index),
        #: item, robot, step, kind (``results.EVENT_KINDS``), in order per trial.
        self.events: list[np.ndarray] = []

    def _event_buffers(self, steps: int) -> tuple[np.ndarray, np.ndarray]:
        """An event buffer ``(B, E, 4)`` int32 that ``steps`` steps cannot overflow
        (``task.items.event_bound``) and its per-trial counts ``(B,)``."""
        batch = self.sim.state.poses.shape[0]
        return (np.empty((batch, event_bound(self.items, steps), 4), np.int32),
                np.zeros(batch, np.int64))

    def _drain(self, events: np.ndarray, count: np.ndarray) -> None:
        """A call's events into :attr:`events`."""
        if not count.any():
            return
        trial = np.repeat(np.arange(count.size), count)
        rows = np.concatenate([events[b, :c] for b, c in enumerate(count.tolist())])
        self.events.append(np.column_stack([trial, rows]).astype(np.int64))

    def event_table(self) -> np.ndarray:
        """``(E, 5)`` every event so far (see :attr:`events`), sorted by trial, each
        trial's in the order they happened."""
        if not self.events:
            return np.zeros((0, 5), np.int64)
        table = np.concatenate(self.events)
        return table[np.argsort(table[:, 0], kind="stable")]

    def recorded_devices(self) -> DeviceSlots:
        """The devices a recording keeps per frame: those the scenario enables, with the
        observation's message and ground slots."""
        obs = self.sim.readings.observation
        return DeviceSlots.of(self.sim.scenario, obs.rab_sender.shape[2], obs.ground.shape[2])

    # one step from Python ------------------------------------------------------------
    def sense(self, timer=None, compiled: bool = False) -> None:
        """The current state's observation into the record; ``compiled``: by the compiled
        loop's sensing (:func:`sense_trials`; the same bits, no stage timer)."""
        sim = self.sim
        if compiled:
            sense_trials(sim.world, sim.readings.observation, sim.readings.blob_floats,
                         self.proximity, self.noise(sim.state.step),
                         sense.camera_inputs(sim.camera, sim.scenario), self.ground,
                         self.rab, sim.state.step, sim.rng.keys)
            return
        sense.sense_batch(sim.readings, sim.world, sim.scenario, self.proximity,
                          self.noise(sim.state.step), sim.camera, self.ground, self.rab,
                          sim.state.step, sim.rng.keys, timer)

    def commands(self, wheels: np.ndarray, leds: np.ndarray | None = None,
                 payload: np.ndarray | None = None) -> np.ndarray:
        """``(B, N, W)`` command rows (``act.LED_FIRST``) of wheel speeds ``(B, N, 2)``,
        LED colours ``(B, N, 3)`` and payloads ``(B, N, P)``; those not given keep the
        world's."""
        world = self.sim.world
        out = np.empty((*world.wheels.shape[:2], self.command_width))
        out[..., :LED_FIRST] = wheels
        self.fill_devices(out)
        if leds is not None:
            out[..., LED_FIRST:PAYLOAD_FIRST] = leds
        if payload is not None:
            out[..., PAYLOAD_FIRST:] = payload
        return out

    def fill_devices(self, command: np.ndarray) -> None:
        """The LED and payload slots of ``command`` from the world's current values."""
        world = self.sim.world
        command[..., LED_FIRST:PAYLOAD_FIRST] = world.leds
        command[..., PAYLOAD_FIRST:] = world.payload

    def step(self, command: np.ndarray, state: np.ndarray, timer=None) -> None:
        """Record, act on ``command`` ``(B, N, W)`` (:meth:`commands`; ``state``: the
        controller's states, for the record), count, sense: the step after a decision
        made in Python."""
        sim = self.sim
        s = sim.state
        world, readings = sim.world, sim.readings
        s.controller_state = state
        record, times = record_block(sim.recorder, world.poses.shape[0], s.step, 1,
                                     readings.observation.blob_valid.shape[1:],
                                     self.recorded_items, self.recorded_devices())
        record_batch(s.step, record, world, readings.observation, readings.blob_floats, state)
        if sim.recorder is not None:
            sim.recorder.add_block([t * sim.dt for t in times], recorded_frames(record))
        if timer is not None:
            timer.lap("record")
        self.act(command)
        if timer is not None:
            timer.lap("act")
        s.step += 1
        sim.counts.extend(s.collected_count[:, None])
        sim.delivered.extend(s.delivered_count[:, None])
        self.sense(timer)

    def act(self, command: np.ndarray) -> np.ndarray:
        """The act stage on ``command`` (wheel speeds ``(B, N, 2)``, or whole rows:
        :meth:`commands`); returns ``(B, D)`` the robot collecting or picking up each item
        this step (-1 for none)."""
        sim = self.sim
        world = sim.world
        if command.shape[-1] != self.command_width:
            command = self.commands(command)
        newly = np.empty(world.collected_by.shape, np.int64)
        events, count = self._event_buffers(1)
        act_batch(world, np.ascontiguousarray(command, dtype=np.float64), sim.state.step,
                  self.act_prm, self.items, sim.rng.keys, newly, events, count,
                  sim.contacts)
        self._drain(events, count)
        return newly

    # many steps in compiled calls -------------------------------------------------------
    def advance(self, steps: int, progress=None) -> None:
        """``steps`` steps of a compiled controller, in compiled calls of at most
        :data:`CHUNK_STEPS`: the numbers as many :meth:`step` calls would give."""
        sim = self.sim
        s, ctl, world, readings = sim.state, sim.controller, sim.world, sim.readings
        batch, robots = world.poses.shape[:2]
        obs = readings.observation
        slots = obs.blob_valid.shape[1:]
        cam = sense.camera_inputs(sim.camera, sim.scenario)
        prox = self.proximity
        command = np.empty((batch, robots, self.command_width))
        newly = np.empty(world.collected_by.shape, np.int64)
        state = np.ascontiguousarray(s.controller_state, dtype=np.int8)
        s.controller_state = state
        run = _pick_loop(batch, robots, type(ctl))
        # sensor noise is drawn ahead for a whole call: at most NOISE_FLOATS of it
        per_call = (max(1, NOISE_FLOATS // (batch * robots * prox.angles.size)) if prox.noisy
                    else CHUNK_STEPS)
        # and a call's item events fit a buffer of at most MAX_EVENTS a trial, where
        # shorter calls make it smaller (respawning items)
        while (per_call > 1 and event_bound(self.items, per_call) > MAX_EVENTS
               and event_bound(self.items, per_call // 2) < event_bound(self.items, per_call)):
            per_call //= 2
        done = 0
        while done < steps:
            chunk = min(CHUNK_STEPS, per_call, steps - done)
            first = s.step
            noise = (np.stack([self.noise(step) for step in range(first + 1,
                                                                  first + chunk + 1)])
                     if prox.noisy else np.zeros((chunk, 0, 0, 0)))
            counts = np.empty((2, batch, chunk), sim.counts.dtype)
            events, evcount = self._event_buffers(chunk)
            record, times = record_block(sim.recorder, batch, first, chunk, slots,
                                         self.recorded_items, self.recorded_devices())
            self.fill_devices(command)
            run(first, chunk, sim.dt, world, obs, readings.blob_floats, prox, noise, cam,
                ctl.params(), ctl.memory, ctl.context.rng.keys, state, command, self.act_prm,
                self.items, sim.rng.keys, events, evcount, newly, record, counts,
                self.ground, self.rab)
            if sim.recorder is not None:
                sim.recorder.add_block([step * sim.dt for step in times],
                                       recorded_frames(record))
            self._drain(events, evcount)
            s.step += chunk
            sim.counts.extend(counts[0])
            sim.delivered.extend(counts[1])
            done += chunk
            if progress is not None:
                progress(chunk)

    def noise(self, step: int) -> np.ndarray:
        """The proximity noise of the state sensed at ``step`` (empty when noiseless)."""
        sim = self.sim
        if not self.proximity.noisy:
            return _NO_NOISE
        return proximity.sensor_noise(sim.scenario.proximity, sim.rng, step,
                                      sim.world.poses.shape[1])


_NO_NOISE = np.zeros((0, 0, 0))
