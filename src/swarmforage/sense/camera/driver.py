"""The fast camera as the step's sense stage sees it: a trial's views, or one view, into
the batch's blob arrays.

``cam`` is the camera's kernel inputs (``FastCamera.kernel_inputs``), handed through
whole; ``blobs`` the batch's blob arrays ``(floats (6, B, N, K), colour, source, valid,
count)``. The step (``swarmforage.step``) calls only these functions.
"""

from __future__ import annotations

import numpy as np

from ...accel import load_numba
from . import fast_kernel as fk

nb = load_numba()

_jit = nb.njit(cache=True, error_model="numpy")
_INT32_MIN = np.iinfo(np.int32).min
#: Views per step from which a few, large trials spread their robots over threads.
PARALLEL_VIEWS = fk.PARALLEL_VIEWS


@_jit
def clear_views(b, blobs):
    """Trial ``b``'s blob slots as ``BlobObservation.empty`` leaves them."""
    floats, colour, source, valid, count = blobs
    floats[:, b] = 0.0
    colour[b] = 0
    source[b] = _INT32_MIN
    valid[b] = False
    count[b] = 0


@_jit
def new_scratch(cam, n_disks, robots):
    """A view's working buffers (grown on demand by :func:`observe_view`) and the image
    rows' table."""
    c_prm = cam[0]
    return fk.buffers(256, 512, n_disks, robots, int(c_prm[fk.P_RES])), fk.rows_of(c_prm)


@_jit
def observe_view(v, p, d, c, cam, normals, rows, grids, bufs, out):
    """View ``v`` of the one-trial slices ``p, d, c`` into ``out``; returns the camera
    buffers, grown (and the view redone) when the view needed more room."""
    c_prm, parts, angles = cam
    while not fk.one_view(v, p, d, c, c_prm, parts, normals, rows, angles, grids, bufs, out):
        bufs = fk.buffers(2 * bufs[0].shape[0], 2 * bufs[2].shape[0], d.shape[1],
                          p.shape[1], int(c_prm[fk.P_RES]))
    return bufs


@_jit
def trial_slices(b, poses, disks, collected, blobs):
    """Trial ``b``'s arrays as one-trial batches (the camera kernel's view of a trial),
    its blob slots cleared."""
    clear_views(b, blobs)
    floats, colour, source, valid, count = blobs
    out = (floats[:, b:b + 1], colour[b:b + 1], source[b:b + 1], valid[b:b + 1],
           count[b:b + 1])
    return poses[b:b + 1], disks[b:b + 1], collected[b:b + 1], out


@_jit
def steady_grids(poses, disks):
    """Whether the camera's culling grids stay the same whatever the positions."""
    return poses.shape[1] <= fk.GRID_MIN and disks.shape[1] <= fk.GRID_MIN


@_jit
def first_grids(b, poses, disks, cam):
    """Trial ``b``'s culling grids (kept across steps when :func:`steady_grids`)."""
    return fk.grids_of(poses[b:b + 1], disks[b:b + 1], cam[0])


@_jit
def observe_trial(b, poses, disks, collected, cam, blobs, bufs, rows, grids, steady):
    """Every view of trial ``b`` into ``blobs`` (the camera kernel on the trial alone);
    returns the camera buffers and the culling grids (kept when ``steady``: see
    ``fast_kernel.grids_of``)."""
    p, d, c, out = trial_slices(b, poses, disks, collected, blobs)
    if not steady:
        grids = fk.grids_of(p, d, cam[0])
    normals = fk.normals_of(p, cam[1])
    for v in range(poses.shape[1]):
        bufs = observe_view(v, p, d, c, cam, normals, rows, grids, bufs, out)
    return bufs, grids


@_jit
def trial_views(b, poses, disks, collected, cam, blobs, kept_grids, keep):
    """What the views of trial ``b`` share when its robots are observed one by one (on
    threads): the one-trial slices, the culling grids (``kept_grids`` with the robots
    refreshed when ``keep``), and an array for every robot's part normals, to be filled
    by :func:`robot_normals`."""
    p, d, c, out = trial_slices(b, poses, disks, collected, blobs)
    grids = fk.with_robots(kept_grids, p, cam[0]) if keep else fk.grids_of(p, d, cam[0])
    normals = np.empty((1, poses.shape[1], cam[1].shape[0], 2))
    return p, d, c, out, grids, normals


@_jit
def robot_normals(normals, p, cam, i):
    """Robot ``i``'s part normals into ``normals`` (every view reads every robot's)."""
    fk.robot_normals(normals, p, cam[1], 0, i)
