"""Many steps of the paper's controller in one compiled call: sense, decide, record and act
of every trial, with no return to Python between steps.

``engine.Simulation.run`` uses it when numba is enabled and the batch runs the paper's
controller (``marconi2019``) with the fast camera and no stage timer: the per-step kernels
(``proximity_kernel``, the camera's ``fast.driver``, ``controllers.marconi_kernel``,
``physics_kernel``) are called trial by trial, step by step, in the engine's order, so
every number, recordings included, is the one the step-by-step path computes
(``tests/test_run_kernel.py`` compares whole runs bit for bit). What it saves is the
engine's per-step Python (about 40 us a step) and most parallel regions: trials are
independent, so a batch of at least as many trials as threads runs them on numba's
threads with one parallel region per call (``run_parallel``); fewer, large trials get
one region per step over their robots (``run_robots_parallel``).
"""

from __future__ import annotations

import functools

import numpy as np

from .accel import load_numba, parallel_enabled
from .sense.camera.fast import driver as camera
from .sense.camera.fast.params import CameraInputs
from .controllers.marconi_kernel import decide_robot
from .act.physics_kernel import act_trial
from .sense.proximity_kernel import read_robot, read_trial, trial_grid

nb = load_numba()

_jit = nb.njit(cache=True, error_model="numpy")
_INT32_MIN = np.iinfo(np.int32).min


@_jit
def _record(b, step, record, poses, wheels, state, prox, blobs):
    """Trial ``b``'s step into the record arrays if it is recorded (``recording.Recorder``:
    the state before the step, with the sensing and the decision made from it)."""
    slot_of, every, first_recorded = record[0], record[1], record[2]
    r = slot_of[b]
    if r < 0 or step % every != 0:
        return
    t = (step - first_recorded) // every
    r_poses, r_wheels, r_state, r_prox, r_valid, r_floats, r_colour, r_source = record[3:]
    floats, colour, source, valid = blobs[0], blobs[1], blobs[2], blobs[3]
    for i in range(poses.shape[1]):
        for c in range(3):
            r_poses[r, t, i, c] = poses[b, i, c]
        r_wheels[r, t, i, 0], r_wheels[r, t, i, 1] = wheels[b, i, 0], wheels[b, i, 1]
        r_state[r, t, i] = state[b, i]
        for c in range(prox.shape[2]):
            r_prox[r, t, i, c] = prox[b, i, c]
        for k in range(valid.shape[2]):
            r_valid[r, t, i, k] = valid[b, i, k]
            for f in range(6):
                r_floats[f, r, t, i, k] = floats[f, b, i, k]
            r_colour[r, t, i, k] = colour[b, i, k]
            r_source[r, t, i, k] = source[b, i, k]


@_jit
def _end_step(b, k, step, world, command, k_prm, newly, prox, blobs, record, counts):
    """The rest of trial ``b``'s step once every robot has decided: record, act (motors,
    contacts, collection), count the disks collected (``counts[b, k]``)."""
    poses, wheels, disks, collected_by, collected_step, state = world
    _record(b, step, record, poses, wheels, state, prox, blobs)
    act_trial(b, poses, wheels, command, disks, collected_by, collected_step, step, k_prm,
              newly)
    total = 0
    for d in range(disks.shape[1]):
        total += collected_by[b, d] >= 0
    counts[b, k] = total


@_jit
def _run_trial(b, first, steps, world, sensing, control, q_noise, scratch, blobs, counts,
               record):
    """Steps ``first .. first + steps - 1`` of trial ``b``: sense, decide, record, act,
    count. Every array is the whole batch's; the trial reads and writes its own rows."""
    poses, _, disks, collected_by, _, state = world
    angles, q_prm, c_prm, parts, tables = sensing
    cam = CameraInputs(c_prm, parts, tables)
    dt, keys, flag, switch_time, phases, weights, w_stream, front_stream, k_prm = control
    prox, command, newly, collected = scratch
    floats, colour, valid = blobs[0], blobs[1], blobs[3]
    size, orient, xs, ys = floats[0], floats[1], floats[2], floats[3]  # views made once
    robots, n_disks = poses.shape[1], disks.shape[1]
    near = np.empty(max(robots, 1), np.int64)
    bufs, rows = camera.new_scratch(cam, n_disks, robots)
    steady = camera.steady_grids(poses, disks)
    grids = camera.first_grids(b, poses, disks, cam)
    for k in range(steps):
        step = first + k
        read_trial(b, poses, angles, q_prm, q_noise[k], prox, near)
        for d in range(n_disks):
            collected[b, d] = collected_by[b, d] >= 0
        bufs, grids = camera.observe_trial(b, poses, disks, collected, cam, blobs, bufs,
                                           rows, grids, steady)
        phase = 0 if step * dt <= switch_time else 1  # Behaviour state (lines 127-129)
        weight, option = weights[phase], phases[phase]
        for i in range(robots):
            decide_robot(b, i, prox, valid, size, orient, xs, ys, colour, weight, keys[b],
                         step, w_stream, front_stream, option, flag, state, command)
        _end_step(b, k, step, world, command, k_prm, newly, prox, blobs, record, counts)


@_jit
def run_serial(first, steps, world, sensing, control, q_noise, scratch, blobs, counts,
               record):
    """:func:`_run_trial` for every trial, one after the other."""
    for b in range(world[0].shape[0]):
        _run_trial(b, first, steps, world, sensing, control, q_noise, scratch, blobs, counts,
                   record)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def run_parallel(first, steps, world, sensing, control, q_noise, scratch, blobs, counts,
                 record):
    """:func:`_run_trial` for every trial, trials spread over numba's threads."""
    for b in nb.prange(world[0].shape[0]):
        _run_trial(b, first, steps, world, sensing, control, q_noise, scratch, blobs, counts,
                   record)


@nb.njit(cache=True, error_model="numpy", parallel=True)
def run_robots_parallel(first, steps, world, sensing, control, q_noise, scratch, blobs,
                        counts, record, chunks):
    """:func:`_run_trial`'s steps for a batch of few, large trials: each step's sensing
    and decisions of every robot, in ``chunks`` shares, spread over numba's threads (a
    robot's sensing and decision read the state only), its act stage on one (contacts
    couple the robots)."""
    poses, _, disks, collected_by, _, state = world
    angles, q_prm, c_prm, parts, tables = sensing
    cam = CameraInputs(c_prm, parts, tables)
    dt, keys, flag, switch_time, phases, weights, w_stream, front_stream, k_prm = control
    prox, command, newly, collected = scratch
    floats, colour, valid = blobs[0], blobs[1], blobs[3]
    size, orient, xs, ys = floats[0], floats[1], floats[2], floats[3]
    batch, robots, n_disks = poses.shape[0], poses.shape[1], disks.shape[1]
    chunks = min(robots, chunks)
    kept_grids = camera.first_grids(0, poses, disks, cam)  # one trial: disks kept
    for k in range(steps):
        step = first + k
        phase = 0 if step * dt <= switch_time else 1  # Behaviour state (lines 127-129)
        weight, option = weights[phase], phases[phase]
        for b in range(batch):
            for d in range(n_disks):
                collected[b, d] = collected_by[b, d] >= 0
            xy, grid = trial_grid(b, poses, q_prm)
            p, d_, c, out, grids, normals = camera.trial_views(b, poses, disks, collected,
                                                               cam, blobs, kept_grids,
                                                               batch == 1)
            for chunk in nb.prange(chunks):  # every view reads every robot's normals
                for i in range(chunk * robots // chunks, (chunk + 1) * robots // chunks):
                    camera.robot_normals(normals, p, cam, i)
            for chunk in nb.prange(chunks):
                near = np.empty(robots, np.int64)
                trig = np.empty((angles.shape[0], 6))
                bufs, rows = camera.new_scratch(cam, n_disks, robots)
                for i in range(chunk * robots // chunks, (chunk + 1) * robots // chunks):
                    read_robot(b, i, poses, angles, q_prm, q_noise[k], prox, near, xy, grid,
                               trig)
                    bufs = camera.observe_view(i, p, d_, c, cam, normals, rows, grids,
                                               bufs, out)
                    decide_robot(b, i, prox, valid, size, orient, xs, ys, colour, weight,
                                 keys[b], step, w_stream, front_stream, option, flag, state,
                                 command)
            _end_step(b, k, step, world, command, k_prm, newly, prox, blobs, record,
                      counts)


# -- the Python side: when the kernel can run a simulation, and handing it the arrays ------

#: Steps per kernel call: progress is reported between calls; each call is one parallel
#: region (10 s of simulated time at dt = 50 ms).
CHUNK_STEPS = 200
#: Most sensor-noise draws made ahead of one call (8 MB of floats).
NOISE_FLOATS = 1 << 20


def supports_scenario(scenario) -> bool:
    """Whether batches of ``scenario`` run here: the paper's controller, the fast camera
    and kinematic contacts (rigid ones are a Python stage, ``contacts_rigid``)."""
    return (scenario.controller.name == "marconi2019" and scenario.camera.model == "fast"
            and scenario.physics.contacts == "kinematic")


def supports(sim) -> bool:
    """Whether :func:`advance` can run ``sim``: :func:`supports_scenario`, with the paper's
    controller itself (not a subclass or another factory's) and no stage timer."""
    from .controllers.marconi import Marconi2019
    return (type(sim.controller) is Marconi2019 and sim.timer is None
            and supports_scenario(sim.scenario))


def advance(sim, steps: int, progress=None) -> None:
    """Advance ``sim`` (a ``Simulation`` that :func:`supports` accepts) by ``steps`` steps,
    exactly as that many ``sim.step()`` calls would."""
    from .act import physics_kernel
    from .sense.proximity import kernel_params, sensor_noise
    sc, s, ctrl = sim.scenario, sim.state, sim.controller
    batch, robots = s.poses.shape[:2]
    noisy = sc.proximity.noise_std > 0
    no_detection = sc.proximity.no_detection
    sensing = (*kernel_params(sc.proximity, sc.arena.half, sc.robots.radius, noisy),
               *sim.camera.kernel_inputs(sc.disks.radius, sc.disks.height, sc.robots.radius))
    control = (sim.dt, *ctrl.run_kernel_inputs(no_detection),
               physics_kernel.params(sc.physics, sc.robots.radius, sc.arena.half,
                                     sc.disks.collect_radius))
    for name in ("poses", "wheels", "disks_xy"):
        setattr(s, name, np.ascontiguousarray(getattr(s, name), dtype=np.float64))
    s.controller_state = np.ascontiguousarray(s.controller_state, dtype=np.int8)
    world = (s.poses, s.wheels, s.disks_xy, s.collected_by, s.collected_step,
             s.controller_state)
    n_disks = s.disks_xy.shape[1]
    scratch = (np.empty((batch, robots, 8)), np.empty((batch, robots, 2)),
               np.empty((batch, n_disks), np.int64), np.empty((batch, n_disks), np.bool_))
    slots = (batch, robots, sc.camera.max_blobs)
    blobs = (np.zeros((6, *slots)), np.zeros(slots, np.int8), np.zeros(slots, np.int32),
             np.zeros(slots, np.bool_), np.zeros(slots[:2], np.int32))
    run = _pick_loop(batch, robots)
    # sensor noise is drawn ahead for a whole call: at most NOISE_FLOATS of it
    per_call = max(1, NOISE_FLOATS // (batch * robots * 8)) if noisy else CHUNK_STEPS
    done = 0
    while done < steps:
        chunk = min(CHUNK_STEPS, per_call, steps - done)
        first = s.step
        noise = (np.stack([sensor_noise(sc.proximity, sim.rng, step, robots)
                           for step in range(first, first + chunk)]) if noisy
                 else np.zeros((chunk, 0, 0, 0)))
        counts = np.empty((batch, chunk), sim._counts.dtype)
        record, times = _record_block(sim.recorder, batch, first, chunk, slots)
        run(first, chunk, world, sensing, control, noise, scratch, blobs, counts, record)
        if sim.recorder is not None:
            sim.recorder.add_block([step * sim.dt for step in times],
                                   _recorded_frames(record))
        s.step += chunk
        sim._counts.extend(counts)
        done += chunk
        if progress is not None:
            progress(chunk)


def _pick_loop(batch: int, robots: int):
    """Trials on threads when there are at least as many as threads; the robots of each
    step on threads for fewer, large trials (from ``camera.PARALLEL_VIEWS`` views a
    step, enough work to pay for a parallel region per step); else one thread."""
    threads = nb.get_num_threads() if parallel_enabled() else 1
    if threads > 1 and batch >= threads:
        return run_parallel
    if threads > 1 and batch * robots >= camera.PARALLEL_VIEWS:
        return functools.partial(run_robots_parallel, chunks=8 * threads)
    return run_serial


def _record_block(recorder, batch: int, first: int, steps: int, slots: tuple[int, ...]):
    """The kernel's ``record`` arrays for steps ``first .. first + steps - 1`` and the
    steps they will hold (empty arrays when nothing is recorded)."""
    slot_of = np.full(batch, -1, np.int64)
    every = 1 if recorder is None else recorder.every
    start = -(-first // every) * every
    steps_kept = list(range(start, first + steps, every)) if recorder is not None else []
    rows = 0
    if recorder is not None:
        rows = recorder.index.size
        slot_of[recorder.index] = np.arange(rows)
    shape = (rows, len(steps_kept), slots[1])
    record = (slot_of, every, start, np.empty((*shape, 3)), np.empty((*shape, 2), np.float32),
              np.empty(shape, np.int8), np.empty((*shape, 8), np.float32),
              np.empty((*shape, slots[2]), np.bool_), np.empty((6, *shape, slots[2]),
                                                             np.float32),
              np.empty((*shape, slots[2]), np.int8), np.empty((*shape, slots[2]), np.int32))
    return record, steps_kept


def _recorded_frames(record) -> dict[str, np.ndarray]:
    """The record arrays under ``Recorder``'s field names."""
    poses, wheels, state, prox, valid, floats, colour, source = record[3:]
    frames = {"poses": poses, "wheels": wheels, "state": state, "proximity": prox,
              "blob_valid": valid, "blob_colour": colour, "blob_source": source}
    for f, name in enumerate(("size", "orientation", "x", "y", "width", "height")):
        frames[f"blob_{name}"] = floats[f]
    return frames
