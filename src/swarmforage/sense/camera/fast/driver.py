"""The compiled camera's driver: one view, its buffers, a batch's views serially or on
threads, and the functions the simulation step calls.

A view goes through the stages in order: culling (``culling``: the disks and robots it may
see), row segments (``segments``), occlusion and runs (``occlusion``), blobs (``blobs``).
What makes it fast, besides running compiled and in parallel over views: the culling
before any row is expanded, and keeping numba's overheads out of the inner loops: the
per-view functions are compiled without reference counting (``scalar.borrow``), and
per-item work (parts, disks, rectangle stages, occluder pre-tests) runs in loops inside
one call rather than in a call per item, as a call passes every array argument as a
struct of several words.

The step's functions (from :func:`clear_views` on) take ``cam``, the camera's
``params.CameraInputs`` (``FastCamera.kernel_inputs``), handed through whole, and
``blobs``, the batch's blob arrays ``(floats (6, B, N, K), colour, source, valid,
count)``. The step (``swarmforage.step``) calls only those.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from .blobs import view_blobs
from .culling import GRID_MIN, candidates, grids_of, with_robots
from .occlusion import RUN_I, visible_runs
from ....accel import jit_inline, jit_parallel
from .scalar import borrow, jit
from .segments import (SEG_F, SEG_I, disk_segments, normals_of, robot_segments, rows_of,
                       stale_normals)
from .statics import CLIP_ROOM, region_segments, static_segments
from .segments import robot_normals as _robot_normals

#: Views in a call from which they are processed on several threads.
PARALLEL_VIEWS = 1000
_INT32_MIN = np.iinfo(np.int32).min


@borrow
def one_view(v, poses, disks, items, carried, leds, prm, parts, look, normals, rows, angles,
             grids, bufs, out):
    """One view's blobs; returns False when a buffer was too small (caller grows them)."""
    r = _view_runs(v, poses, disks, items, carried, leds, prm, parts, look, normals, rows,
                   grids, bufs, True)
    if r < 0:
        return False
    robots = poses.shape[1]
    ri, work, fwork, row_runs, weights = bufs[2], bufs[7], bufs[8], bufs[9], bufs[10]
    view_blobs(ri, r, prm, angles, (disks.shape[1], robots, look[1].shape[0],
                                    look[4].shape[0]),
               v // robots, v % robots, out, work, fwork, row_runs, weights)
    return True


@borrow
def _view_runs(v, poses, disks, items, carried, leds, prm, parts, look, normals, rows,
               grids, bufs, occlude):
    """View ``v``'s runs into ``bufs``' run array, occluded by robot bodies when
    ``occlude``; returns their number, -1 when a buffer was too small. ``items``: the
    palette row each disk shows, ``carried``: each robot's cargo, ``leds``: each robot's
    LED colour (read only by a part table with ``params.LED_COLOUR`` rows), ``look``: the
    palette rows' colour codes and the static tables (:func:`_look`)."""
    sf, si, ri, cand_d, cand_r, lo, hi, _, _, _, _, bodies, _, _ = bufs
    d_start, d_index, r_start, r_index, half, d_cells, r_cells = grids
    robots = poses.shape[1]
    b, n = v // robots, v % robots
    x, y, th = poses[b, n, 0], poses[b, n, 1], poses[b, n, 2]
    c, s = math.cos(th), math.sin(th)
    ct, st = prm.ct, prm.st
    ox, oy = x + prm.offset * c, y + prm.offset * s
    frame = (ox, oy, prm.height, s, -c, 0.0,  # origin, right (camera_frames)
             ct * c - st * 0.0, ct * s - st * 0.0, ct * 0.0 - st * 1.0,  # axis
             st * c + ct * 0.0, st * s + ct * 0.0, st * 0.0 + ct * 1.0)  # up
    tan_w = prm.tan_wedge
    n_d = candidates(cand_d, b, disks, d_start, d_index, d_cells, half, ox,
                     oy, c, s, s, -c, prm.disk_r, prm.floor_range, tan_w)
    if n_d < 0:
        return -1
    codes, prisms, vertices, walls, regions = look
    m = disk_segments(sf, si, prm, rows, cand_d, n_d, disks, items, codes, b, ox, oy, c, s,
                      s, -c)
    if m < 0:
        return -1
    n_r = 0
    if robots > 1:
        n_r = candidates(cand_r, b, poses, r_start, r_index, r_cells, half,
                         ox, oy, c, s, s, -c, prm.reach, prm.robot_range, tan_w)
        if n_r < 0:
            return -1
        for a in range(n_r):
            k = cand_r[a]
            if k == n:
                continue
            m = robot_segments(sf, si, m, prm, rows, parts, codes, carried, leds, b, k,
                               poses, normals, frame)
            if m < 0:
                return -1
    m = static_segments(sf, si, m, prm, rows, prisms, vertices, walls, frame)
    if m < 0:
        return -1
    m = region_segments(sf, si, m, prm, rows, regions, frame)
    if m < 0:
        return -1
    return visible_runs(sf, si, m, ri, prm, n, cand_r, n_r if occlude else 0, poses[b],
                        frame, lo, hi, bodies, prisms, vertices, occlude, cand_d, n_d,
                        disks[b], items[b], regions, rows, bufs[12], bufs[13])


@jit
def buffers(segments, runs, disks, robots, res, statics):
    """A view's scratch arrays (:func:`one_view`'s ``bufs``) for up to ``segments`` row
    segments and ``runs`` runs, ``statics`` static sources (obstacles, regions, the walls:
    :func:`n_statics`); one set per thread, grown when a view needs more."""
    return (np.empty((segments, SEG_F)), np.empty((segments, SEG_I), np.int64),
            np.empty((runs, RUN_I), np.int64), np.empty(disks, np.int64),
            np.empty(robots, np.int64), np.empty(robots + statics + disks + 1),
            np.empty(robots + statics + disks + 1), np.empty((8, runs + 1), np.int64),
            np.empty((3, 2 * runs)), np.empty((2, res + 1), np.int64),
            np.zeros(disks + robots + statics), np.empty((robots, 6)),
            np.empty((CLIP_ROOM, 2)), np.empty((CLIP_ROOM, 2)))


@jit
def n_statics(look):
    """Static sources of :func:`_look`'s tables: obstacles, regions and the walls."""
    return look[1].shape[0] + look[4].shape[0] + 1


@jit
def _look(cam):
    """What the per-view functions read of ``cam`` besides its scalars and parts: the
    palette rows' colour codes, the obstacle prisms, their vertices, the wall faces and
    the floor regions."""
    return cam.codes, cam.prisms, cam.vertices, cam.walls, cam.regions


@jit
def _chunk(chunk, chunks, poses, disks, items, carried, leds, params, parts, look, normals,
           rows, angles, grids, out):
    """Views ``[chunk * V / chunks, (chunk + 1) * V / chunks)``, with their own buffers
    (grown and the view redone when one is too small)."""
    prm = params[0]
    robots = poses.shape[1]
    n_views = poses.shape[0] * robots
    segments, runs = 256, 512
    bufs = buffers(segments, runs, disks.shape[1], robots, int(prm.res), n_statics(look))
    v = chunk * n_views // chunks
    stop = (chunk + 1) * n_views // chunks
    while v < stop:
        if one_view(v, poses, disks, items, carried, leds, prm, parts, look, normals, rows,
                    angles, grids, bufs, out):
            v += 1
        else:
            segments, runs = 2 * segments, 2 * runs
            bufs = buffers(segments, runs, disks.shape[1], robots, int(prm.res), n_statics(look))


@jit
def _prepare(poses, disks, prm, parts):
    """What every view shares: the grids of disks and robots, the world directions of
    every robot part and the image rows' geometry."""
    return grids_of(poses, disks, prm), normals_of(poses, parts), rows_of(prm)


@jit
def all_runs(poses, disks, items, carried, leds, cam, occlude):
    """Every view's runs, ``(R, 1 + RUN_I)`` integers: view, then ``occlusion.RUN_I``
    (the filtered images, e.g. to draw them; the blobs come from :func:`observe`)."""
    prm, parts = cam.params[0], cam.parts
    grids, normals, rows = _prepare(poses, disks, prm, parts)
    segments, runs = 256, 512
    bufs = buffers(segments, runs, disks.shape[1], poses.shape[1], int(prm.res),
                   n_statics(_look(cam)))
    out = np.empty((runs, 1 + RUN_I), np.int64)
    total = 0
    v = 0
    while v < poses.shape[0] * poses.shape[1]:
        r = _view_runs(v, poses, disks, items, carried, leds, prm, parts, _look(cam), normals,
                       rows, grids, bufs, occlude)
        if r < 0:
            segments, runs = 2 * segments, 2 * runs
            bufs = buffers(segments, runs, disks.shape[1], poses.shape[1], int(prm.res),
                   n_statics(_look(cam)))
            continue
        if total + r > out.shape[0]:
            grown = np.empty((2 * (total + r), 1 + RUN_I), np.int64)
            grown[:total] = out[:total]
            out = grown
        out[total:total + r, 0] = v
        out[total:total + r, 1:] = bufs[2][:r]
        total += r
        v += 1
    return out[:total]


@jit
def _observe_serial(poses, disks, items, carried, leds, params, parts, angles, look, out):
    grids, normals, rows = _prepare(poses, disks, params[0], parts)
    _chunk(0, 1, poses, disks, items, carried, leds, params, parts, look, normals, rows,
           angles, grids, out)


@jit_parallel
def _observe_parallel(poses, disks, items, carried, leds, params, parts, angles, look, out,
                      chunks):
    grids, normals, rows = _prepare(poses, disks, params[0], parts)
    for chunk in numba.prange(chunks):
        _chunk(chunk, chunks, poses, disks, items, carried, leds, params, parts, look,
               normals, rows, angles, grids, out)


def observe(poses, disks, items, carried, leds, cam, out, threads):
    """Every view's blobs into the output arrays ``out`` (``leds``: ``(B, N, 3)`` each
    robot's LED colour, the world's): ``(6, B, N, K)`` floats (size,
    orientation, x, y, width, height), ``(B, N, K)`` colour (int8), source (int32) and
    valid, and ``(B, N)`` count; they start as ``BlobObservation.empty``. Views are split
    over ``threads`` numba threads when there are enough of them (``PARALLEL_VIEWS``): on
    a busy machine a parallel region waits for every thread to be scheduled."""
    params, parts, angles = cam.params, cam.parts, cam.angles
    look = (cam.codes, cam.prisms, cam.vertices, cam.walls, cam.regions)  # as _look
    views = poses.shape[0] * poses.shape[1]
    if threads > 1 and views >= PARALLEL_VIEWS:
        _observe_parallel(poses, disks, items, carried, leds, params, parts, angles, look,
                          out, min(views, 4 * threads))
    else:
        _observe_serial(poses, disks, items, carried, leds, params, parts, angles, look, out)


# -- the simulation step's functions ----------------------------------------------------


@jit
def clear_views(b, blobs):
    """Trial ``b``'s blob slots as ``BlobObservation.empty`` leaves them."""
    floats, colour, source, valid, count = blobs
    floats[:, b] = 0.0
    colour[b] = 0
    source[b] = _INT32_MIN
    valid[b] = False
    count[b] = 0


@jit
def new_scratch(cam, n_disks, robots):
    """A view's working buffers (grown on demand by :func:`observe_view`) and the image
    rows' table."""
    prm = cam.params[0]
    return (buffers(256, 512, n_disks, robots, int(prm.res), n_statics(_look(cam))),
            rows_of(prm))


@jit
def observe_view(v, p, d, c, k, l, cam, normals, rows, grids, bufs, out):
    """View ``v`` of the one-trial slices ``p, d, c, k, l`` (poses, disks, item colours,
    cargo, LED colours) into ``out``; returns the camera buffers, grown (and the view
    redone) when the view needed more room."""
    prm, parts, angles = cam.params[0], cam.parts, cam.angles
    while not one_view(v, p, d, c, k, l, prm, parts, _look(cam), normals, rows, angles,
                       grids, bufs, out):
        bufs = grown(bufs, cam, d.shape[1], p.shape[1])
    return bufs


@jit
def grown(bufs, cam, n_disks, robots):
    """A view's buffers (:func:`buffers`) with room for twice their segments and runs."""
    return buffers(2 * bufs[0].shape[0], 2 * bufs[2].shape[0], n_disks, robots,
                   int(cam.params[0].res), n_statics(_look(cam)))


@jit
def trial_slices(b, poses, disks, items, carried, leds, blobs):
    """Trial ``b``'s arrays as one-trial batches (the camera kernel's view of a trial),
    its blob slots cleared."""
    clear_views(b, blobs)
    floats, colour, source, valid, count = blobs
    out = (floats[:, b:b + 1], colour[b:b + 1], source[b:b + 1], valid[b:b + 1],
           count[b:b + 1])
    return (poses[b:b + 1], disks[b:b + 1], items[b:b + 1], carried[b:b + 1],
            leds[b:b + 1], out)


@jit
def steady_grids(poses, disks):
    """Whether the camera's culling grids stay the same whatever the positions."""
    return poses.shape[1] <= GRID_MIN and disks.shape[1] <= GRID_MIN


@jit
def first_grids(b, poses, disks, cam):
    """Trial ``b``'s culling grids (kept across steps when :func:`steady_grids`)."""
    return grids_of(poses[b:b + 1], disks[b:b + 1], cam.params[0])


@jit_inline
def observe_trial(b, poses, disks, items, carried, leds, cam, blobs, bufs, rows, grids,
                  steady):
    """Every view of trial ``b`` into ``blobs`` (the camera kernel on the trial alone);
    returns the camera buffers and the culling grids (kept when ``steady``: see
    ``culling.grids_of``)."""
    p, d, c, k, l, out = trial_slices(b, poses, disks, items, carried, leds, blobs)
    if not steady:
        grids = grids_of(p, d, cam.params[0])
    normals = stale_normals(p, cam.parts)
    prm, parts, angles, look = cam.params[0], cam.parts, cam.angles, _look(cam)
    for v in range(poses.shape[1]):  # one_view directly: no reference counting per view
        while not one_view(v, p, d, c, k, l, prm, parts, look, normals, rows, angles,
                           grids, bufs, out):
            bufs = grown(bufs, cam, d.shape[1], p.shape[1])
    return bufs, grids


@jit
def trial_views(b, poses, disks, items, carried, leds, cam, blobs, kept_grids, keep):
    """What the views of trial ``b`` share when its robots are observed one by one (on
    threads): the one-trial slices, the culling grids (``kept_grids`` with the robots
    refreshed when ``keep``), and an array for every robot's part normals, to be filled
    by :func:`robot_normals`. The disks' grid is not kept when items move
    (``CameraParams.items_move``)."""
    p, d, c, k, l, out = trial_slices(b, poses, disks, items, carried, leds, blobs)
    grids = (with_robots(kept_grids, p, cam.params[0]) if keep and not cam.params[0].items_move
             else grids_of(p, d, cam.params[0]))
    normals = np.empty((1, poses.shape[1], cam.parts.shape[0], 2))
    return p, d, c, k, l, out, grids, normals


@jit
def robot_normals(normals, p, cam, i):
    """Robot ``i``'s part normals into ``normals`` (every view reads every robot's)."""
    _robot_normals(normals, p, cam.parts, 0, i)
