"""Blobs in the compiled camera: V-REP's blob rules on one view's runs, without drawing any
pixel (the rules themselves, on images, are ``vrep_blob``'s).

Runs touch when they are in the same row and adjacent, or in neighbouring rows and overlap
once widened by one column: their 8-connected components are the blobs (touching disks and
robot parts merge, whatever their colours). Per blob: its pixel count, V-REP's
minimum-area rectangle search over the runs' end pixels (the same convex hull as V-REP's
boundary pixels, hence the same result) for orientation / position / box, the colour of
the pixel at the reported position, and the dominant source; blobs are numbered in the
raster order of their first run and packed largest first, as ``vrep_blob.pack_blobs``
packs them.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir

from ..spec import OBSTACLE_SOURCE, REGION_SOURCE, WALL_SOURCE
from .scalar import INF, borrow, lower, maxf, minf, upper

cgutils, types = numba.core.cgutils, numba.types


@borrow
def _stable_order(key, order):
    """``order`` = the stable argsort of ``key`` (insertion sort: runs come mostly in
    order already, and there are few of them)."""
    for i in range(key.shape[0]):
        v = key[i]
        k = i - 1
        while k >= 0 and key[order[k]] > v:
            order[k + 1] = order[k]
            k -= 1
        order[k + 1] = i


@borrow
def _find(parent, i):
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@borrow
def _union(parent, a, b):
    ra, rb = _find(parent, a), _find(parent, b)
    if ra != rb:
        if ra < rb:
            parent[rb] = ra
        else:
            parent[ra] = rb


@numba.extending.intrinsic
def _boxes_vector(typingctx, px, py, m, c, s):
    """The bounding boxes of the points ``px, py[:m]`` rotated by 4 angles (cos ``c``,
    sin ``s``, 4-tuples): per angle its x min, x max, y min, y max, as 16 floats.

    The 4 angles are the lanes of one ``<4 x double>`` vector: LLVM does not vectorise
    the scalar form. Each lane computes ``x * c - y * s``, ``x * s + y * c`` and keeps
    ``lower`` / ``upper`` of them, the same IEEE operations in the same order (no
    fused multiply-add: the function has no fast-math flags), so the same bits."""
    sig = types.UniTuple(types.float64, 16)(px, py, m, c, s)

    def codegen(context, builder, sig, args):
        vec = ir.VectorType(ir.DoubleType(), 4)
        lane = [ir.Constant(ir.IntType(32), j) for j in range(4)]

        def from_tuple(tup):
            v = ir.Constant(vec, ir.Undefined)
            for j in range(4):
                v = builder.insert_element(v, builder.extract_value(tup, j), lane[j])
            return v

        def splat(x):
            v = builder.insert_element(ir.Constant(vec, ir.Undefined), x, lane[0])
            return builder.shuffle_vector(v, v, ir.Constant(ir.VectorType(ir.IntType(32), 4),
                                                            [0] * 4))

        def point(k, q):
            ary = context.make_array(sig.args[k])(context, builder, args[k])
            return splat(builder.load(cgutils.get_item_pointer(context, builder, sig.args[k],
                                                               ary, [q])))

        vc, vs = from_tuple(args[3]), from_tuple(args[4])
        inf, ninf = ir.Constant(vec, [np.inf] * 4), ir.Constant(vec, [-np.inf] * 4)
        acc = [cgutils.alloca_once_value(builder, v) for v in (inf, ninf, inf, ninf)]
        with cgutils.for_range(builder, args[2]) as loop:
            vx, vy = point(0, loop.index), point(1, loop.index)
            x = builder.fsub(builder.fmul(vx, vc), builder.fmul(vy, vs))
            y = builder.fadd(builder.fmul(vx, vs), builder.fmul(vy, vc))
            for a, val, op in zip(acc, (x, x, y, y), ("<", ">", "<", ">")):
                old = builder.load(a)  # lower / upper: val if val < old else old
                builder.store(builder.select(builder.fcmp_ordered(op, val, old), val, old), a)
        ends = [builder.load(a) for a in acc]
        return context.make_tuple(builder, sig.return_type,
                                  [builder.extract_element(ends[k], lane[j])
                                   for j in range(4) for k in range(4)])
    return sig, codegen


def _boxes_python(px, py, m, c, s):
    """:func:`_boxes_vector` lane by lane in plain Python: with numba's JIT switched off
    (``NUMBA_DISABLE_JIT=1``) an intrinsic cannot run."""
    out = []
    for lane in range(4):
        x0, x1, y0, y1 = INF, -INF, INF, -INF
        for q in range(m):
            x = px[q] * c[lane] - py[q] * s[lane]
            y = px[q] * s[lane] + py[q] * c[lane]
            x0, x1, y0, y1 = lower(x0, x), upper(x1, x), lower(y0, y), upper(y1, y)
        out += [x0, x1, y0, y1]
    return tuple(out)


_boxes = _boxes_python if numba.config.DISABLE_JIT else _boxes_vector


@borrow
def _rectangle_search(px, py, m, table):
    """``vrep_blob.rectangle_search`` for one blob's run end points ``px, py[:m]``:
    orientation, cx, cy, w, h [px].

    ``table`` ``(500, 5)``: every angle the search can try, row ``((k * 5 + o1) * 5 + o2)
    * 5 + o3`` for coarse angle ``k`` and refinements ``o`` (0 = stayed, 1-4 = offset -2,
    -1, +1, +2), as ``(cos, sin, cos(-a), sin(-a), a)`` computed by numpy with the search's
    own arithmetic (``angle_table``), so no sine is evaluated here. The 4 candidates of a
    stage (the coarse angles, then the best so far plus 1-4 offsets) are measured in one
    pass over the points, side by side (``_boxes``); the first strictly smaller area
    wins, as in V-REP; the winner's box is kept, as the final re-measurement would give
    the same numbers."""
    x0, x1, y0, y1 = INF, -INF, INF, -INF
    for q in range(m):
        x0, x1 = lower(x0, px[q]), upper(x1, px[q])
        y0, y1 = lower(y0, py[q]), upper(y1, py[q])
    w, h = x1 - x0, y1 - y0
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    angle = 0.0
    if w > 0 and h > 0:
        best, best_s = 0, INF
        bx0, bx1, by0, by1 = 0.0, 0.0, 0.0, 0.0
        scale = 125
        for stage in range(4):
            r0 = best if stage == 0 else best + scale
            r1, r2, r3 = r0 + scale, r0 + 2 * scale, r0 + 3 * scale
            boxes = _boxes(px, py, m, (table[r0, 0], table[r1, 0], table[r2, 0], table[r3, 0]),
                           (table[r0, 1], table[r1, 1], table[r2, 1], table[r3, 1]))
            moved = best
            for lane in range(4):  # the candidates in order: the first smaller area wins
                a, e, b, f = (boxes[4 * lane], boxes[4 * lane + 1], boxes[4 * lane + 2],
                              boxes[4 * lane + 3])
                area = (e - a) * (f - b)
                if area < best_s:
                    moved, best_s, bx0, bx1, by0, by1 = r0 + lane * scale, area, a, e, b, f
            best = moved
            scale //= 5
        mx, my = (bx0 + bx1) / 2, (by0 + by1) / 2
        cb, sb = table[best, 2], table[best, 3]
        angle, w, h = table[best, 4], bx1 - bx0, by1 - by0
        cx, cy = mx * cb - my * sb, mx * sb + my * cb
    return -angle, cx + 0.5, cy + 0.5, w, h


@borrow
def _slot(item, counts):
    """The index of source ``item`` among a view's sources (``counts``: disks, robots,
    obstacles, regions): disks, robots, obstacles, regions, then the walls, in order."""
    n_disks, n_robots, n_prisms, n_regions = counts
    if item >= 0:
        return item
    if item > OBSTACLE_SOURCE:
        return n_disks + (-item - 1)
    if item > REGION_SOURCE:
        return n_disks + n_robots + (OBSTACLE_SOURCE - item)
    if item > WALL_SOURCE:
        return n_disks + n_robots + n_prisms + (REGION_SOURCE - item)
    return n_disks + n_robots + n_prisms + n_regions


@borrow
def _source(index, counts):
    """The source at ``index`` (:func:`_slot`'s inverse)."""
    n_disks, n_robots, n_prisms, n_regions = counts
    if index < n_disks:
        return index
    index -= n_disks
    if index < n_robots:
        return -(index + 1)
    index -= n_robots
    if index < n_prisms:
        return OBSTACLE_SOURCE - index
    index -= n_prisms
    if index < n_regions:
        return REGION_SOURCE - index
    return WALL_SOURCE


@borrow
def _dominant(ri, order, nxt, first, counts, weights):
    """The source of a blob of several items (its runs: ``first``, then ``nxt``): the
    one of most pixels, ties to the first in :func:`_slot`'s order (disks before robots,
    the lowest index). Pixel counts are summed per object in ``weights``, zero again
    afterwards."""
    i = first
    while i >= 0:
        run = order[i]
        weights[_slot(ri[run, 3], counts)] += float(ri[run, 2] - ri[run, 1] + 1)
        i = nxt[i]
    best_index, best_weight = -1, -1.0
    i = first
    while i >= 0:
        index = _slot(ri[order[i], 3], counts)
        weight = weights[index]
        if weight > best_weight or (weight == best_weight and index < best_index):
            best_index, best_weight = index, weight
        i = nxt[i]
    i = first
    while i >= 0:
        weights[_slot(ri[order[i], 3], counts)] = 0.0
        i = nxt[i]
    return _source(best_index, counts)


@borrow
def view_blobs(ri, n_runs, prm, angles, counts, b, n, out, work, fwork, row_runs, weights):
    """The blobs of one view's runs ``ri[:n_runs]`` (``occlusion.RUN_I`` columns): write
    them, largest first, into the output slots of view (b, n), as
    ``vrep_blob.pack_blobs`` would (``counts``: disks, robots, obstacles and regions of
    the trial, to number sources: :func:`_slot`)."""
    out_f, out_colour, out_source, out_valid, out_count = out
    res = prm.res
    ires = int(res)
    slots = out_valid.shape[2]
    if n_runs == 0:
        return
    key, order, parent, label, nxt = (work[0, :n_runs], work[1, :n_runs], work[2, :n_runs],
                                      work[3, :n_runs], work[4, :n_runs])
    head, rank, count = work[5], work[6], work[7]
    size, px, py = fwork[0], fwork[1], fwork[2]
    for i in range(n_runs):
        key[i] = ri[i, 0] * (ires + 2) + ri[i, 1]
        parent[i] = i
    _stable_order(key, order)
    # one sweep in (row, c0) order: each run joins the touching runs left of it in its row
    # and in the row below, which is complete by then (8-connected)
    row_start, row_end = row_runs[0], row_runs[1]
    row_start[:] = -1
    reach = 0
    for i in range(n_runs):
        run = order[i]
        row, c0, c1 = ri[run, 0], ri[run, 1], ri[run, 2]
        if row_start[row] < 0:
            row_start[row] = i
            reach = c1
        else:
            if c0 <= reach + 1:
                _union(parent, i - 1, i)
            reach = max(reach, c1)
        row_end[row] = i + 1
        if row > 0 and row_start[row - 1] >= 0:
            for j in range(row_start[row - 1], row_end[row - 1]):
                below = order[j]
                if ri[below, 1] > c1 + 1:
                    break
                if ri[below, 2] >= c0 - 1:
                    _union(parent, i, j)
    # blobs numbered in the order of their first run, with their sizes
    label[:] = -1
    n_blobs = 0
    for i in range(n_runs):
        root = _find(parent, i)
        if label[root] < 0:
            label[root] = n_blobs
            size[n_blobs], count[n_blobs] = 0.0, 0
            n_blobs += 1
        k = label[root]
        label[i] = k
        run = order[i]
        size[k] += float(ri[run, 2] - ri[run, 1] + 1)
        count[k] += 1
    # each blob's runs as a list in sorted order: ``head[k]``, then ``nxt[i]`` (-1 ends)
    head[:n_blobs] = -1
    for i in range(n_runs - 1, -1, -1):
        nxt[i] = head[label[i]]
        head[label[i]] = i
    for k in range(n_blobs):
        px[k] = -size[k]
    _stable_order(px[:n_blobs], rank)
    out_count[b, n] = n_blobs
    for slot in range(min(n_blobs, slots)):
        k = rank[slot]
        m = count[k]
        item = ri[order[head[k]], 3]
        mixed = upright = False
        a, i = 0, head[k]
        while i >= 0:
            run = order[i]
            px[a], px[m + a] = float(ri[run, 1]), float(ri[run, 2])
            py[a] = py[m + a] = float(ri[run, 0])
            mixed = mixed or ri[run, 3] != item
            src = ri[run, 3]  # a robot, obstacle or wall pixel: not flat on the floor
            upright = upright or (src < 0 and not (REGION_SOURCE >= src > WALL_SOURCE))
            a += 1
            i = nxt[i]
        orient, cx, cy, w, h = _rectangle_search(px, py, 2 * m, angles)
        # colour of the pixel the script reads: the last run at or left of it in its row
        pi = int(minf(maxf(np.trunc(cx), 0.0), res - 1.0))
        pj = int(minf(maxf(np.trunc(cy), 0.0), res - 1.0))
        colour = 0
        if row_start[pj] >= 0:
            pos = -1
            for j in range(row_start[pj], row_end[pj]):
                if ri[order[j], 1] <= pi:
                    pos = j
            if pos >= 0 and ri[order[pos], 2] >= pi:
                colour = ri[order[pos], 4]
        # dominant source: the blob's one item, or that of most pixels (``_dominant``)
        source = _dominant(ri, order, nxt, head[k], counts, weights) if mixed else item
        if prm.paper_rule and not upright:
            orient = 0.0
        out_valid[b, n, slot] = True
        out_f[0, b, n, slot] = size[k] / (res * res)
        out_f[1, b, n, slot] = orient
        out_f[2, b, n, slot] = cx / res
        out_f[3, b, n, slot] = cy / res
        out_f[4, b, n, slot] = w / res
        out_f[5, b, n, slot] = h / res
        out_colour[b, n, slot] = colour
        out_source[b, n, slot] = source
