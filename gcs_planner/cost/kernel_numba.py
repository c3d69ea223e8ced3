"""The cost model fused into one numba kernel: every term of every path in a single pass.

Why it exists: the numpy reference (`cost.CostModel.numpy_terms`) runs ~60 array operations per
call, each writing a (B, L, K) or (B, L) temporary; at the population sizes the optimisers use
(30-500 paths) the per-operation overhead dominates (cProfile: `segment_distances` alone is
half the time), and the leg terrain check materialises every sample of every leg (~2,000 per
map-4 path). Here each path is one loop over its legs with no temporaries; threat/leg pairs
that provably lie beyond the danger band skip the projection and the square root, and turns
and climbs that provably stay under the limit skip the atan2 in SPSO's mode; leg samples are generated on the fly, and runs of
them that the DEM's max pyramid proves cannot come below the clearance are not sampled at all.
Large batches are split over numba's threads.

The arithmetic is written in the same order as the numpy reference (`terrain.Terrain.height`,
`geometry.path_geometry`, `geometry.segment_distances`, `geometry.leg_terrain_margin`) and
without fastmath, so the two agree to rounding (sums are accumulated in a different order);
`tests/test_kernels.py` holds them to that. Importing this module requires numba; use it only
through `kernels`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

RAD2DEG = 180.0 / math.pi  # numpy's degrees(): x * (180 / pi)

# columns of the (B, TERMS) result; `cost.PathTerms` names them
F1, F2, INTRUSION, THREAT_HIT, F3, BAND_OUT, BAND_HIT, F4, EXCESS, MARGIN = range(10)
TERMS = 10


@njit(cache=True, inline="always")
def _index(H, x, y, pixel, dx, dy):
    """`Terrain.to_index`: fractional (col, row) of a planning-frame point."""
    if pixel:
        return x - 1.0, y - 1.0
    return x / dx - 0.5, (H.shape[0] - 0.5) - y / dy


@njit(cache=True, inline="always")
def _height(H, x, y, pixel, dx, dy, nearest):
    """`Terrain.height` for one point (planning frame -> clamped index -> nearest/bilinear)."""
    rows, cols = H.shape
    col, row = _index(H, x, y, pixel, dx, dy)
    if nearest:
        c = min(max(math.floor(col + 0.5), 0.0), cols - 1.0)
        r = min(max(math.floor(row + 0.5), 0.0), rows - 1.0)
        return H[int(r), int(c)]
    col = min(max(col, 0.0), cols - 1.0)
    row = min(max(row, 0.0), rows - 1.0)
    c0 = min(int(math.floor(col)), cols - 2)
    r0 = min(int(math.floor(row)), rows - 2)
    fc = col - c0
    fr = row - r0
    top = H[r0, c0] * (1.0 - fc) + H[r0, c0 + 1] * fc
    bottom = H[r0 + 1, c0] * (1.0 - fc) + H[r0 + 1, c0 + 1] * fc
    return top * (1.0 - fr) + bottom * fr


DIRECT = 16  # sample runs at most this long are sampled outright: a bound would cost as much


@njit(cache=True)
def _tile_max(H, pyramid, offsets, cols, x0, y0, x1, y1, pixel, dx, dy):
    """Highest cell any lookup between planning-frame points (x0, y0) and (x1, y1) can touch.

    Read from the max pyramid (`kernels.max_pyramid`): level l holds the maximum of each
    2^l x 2^l block of cells; the level whose blocks are at least as wide as the cell range
    answers with at most 2 x 2 reads. The range is padded by a cell on each side for the
    neighbour a bilinear or rounded lookup reads, and for rounding along the leg.
    """
    rows_n, cols_n = H.shape
    c0, r0 = _index(H, x0, y0, pixel, dx, dy)
    c1, r1 = _index(H, x1, y1, pixel, dx, dy)
    # clamp in floating point before converting, so far-away points cannot overflow an int
    c_lo = int(min(max(math.floor(min(c0, c1)) - 1.0, 0.0), cols_n - 1.0))
    c_hi = int(min(max(math.floor(max(c0, c1)) + 2.0, 0.0), cols_n - 1.0))
    r_lo = int(min(max(math.floor(min(r0, r1)) - 1.0, 0.0), rows_n - 1.0))
    r_hi = int(min(max(math.floor(max(r0, r1)) + 2.0, 0.0), rows_n - 1.0))
    level = 0
    while (c_hi >> level) - (c_lo >> level) > 1 or (r_hi >> level) - (r_lo >> level) > 1:
        level += 1
    base, width = offsets[level], cols[level]
    top = -np.inf
    for r in range(r_lo >> level, (r_hi >> level) + 1):
        for c in range(c_lo >> level, (c_hi >> level) + 1):
            v = pyramid[base + r * width + c]
            if not v <= top:  # NaN wins, so NaN terrain is never skipped
                top = v
    return top


@njit(cache=True)
def _leg_margin(H, pyramid, offsets, cols, ax, ay, az, bx, by, bz, hor, step, pixel, dx, dy, nearest, floor_, stack):
    """Lowest height above terrain along one leg, sampled as `geometry.leg_terrain_margin`.

    Exact wherever it is below `floor_` (pass +inf for the exact margin); otherwise some value
    >= floor_. Runs of samples are bounded from the max pyramid (the leg is linear, so its
    lowest point on a run is an end of the run) and skipped when they cannot go below both
    `floor_` and the lowest margin found so far; the others are halved until they are short
    enough to sample. `stack` (64, 2) is the caller's work space.
    """
    count = max(int(math.ceil(hor / step)) + 1, 2)
    last = count - 1
    lowest = np.inf
    stack[0, 0], stack[0, 1] = 0, last
    depth = 1
    while depth > 0:
        depth -= 1
        k0, k1 = stack[depth, 0], stack[depth, 1]
        if k1 - k0 >= DIRECT:
            t0, t1 = k0 / last, k1 / last
            x0, y0, z0 = ax + t0 * (bx - ax), ay + t0 * (by - ay), az + t0 * (bz - az)
            x1, y1, z1 = ax + t1 * (bx - ax), ay + t1 * (by - ay), az + t1 * (bz - az)
            top = _tile_max(H, pyramid, offsets, cols, x0, y0, x1, y1, pixel, dx, dy)
            low_z = min(z0, z1)
            bound = low_z - top - 1e-9 * (abs(low_z) + abs(top) + 1.0)  # slack for rounding
            if bound >= min(lowest, floor_):
                continue
            mid = (k0 + k1) // 2
            stack[depth, 0], stack[depth, 1] = mid + 1, k1
            stack[depth + 1, 0], stack[depth + 1, 1] = k0, mid
            depth += 2
            continue
        for k in range(k0, k1 + 1):
            t = k / last
            x = ax + t * (bx - ax)
            y = ay + t * (by - ay)
            z = az + t * (bz - az)
            m = z - _height(H, x, y, pixel, dx, dy, nearest)
            if not m >= lowest:  # NaN terrain propagates, as numpy's minimum
                lowest = m
    return lowest


@njit(cache=True, inline="always")
def _inside(value, guarded, limit):
    """`model._inside`: how far `value` lies inside the margin band [limit, guarded]."""
    return max(guarded - value, 0.0) - max(limit - value, 0.0)


@njit(cache=True, inline="always")
def _point_segment(px, py, x0, y0, x1, y1):
    """`keepout._point_segment` for one point and one segment."""
    sx, sy = x1 - x0, y1 - y0
    den = sx * sx + sy * sy
    t = ((px - x0) * sx + (py - y0) * sy) / den if den > 0 else 0.0
    t = min(max(t, 0.0), 1.0)
    return math.hypot(px - x0 - t * sx, py - y0 - t * sy)


@njit(cache=True)
def _polygon_terms(ax, ay, bx, by, edges, lo, hi, drone, guard, ts):
    """`keepout.polygon_intrusion` for one leg and one polygon (edges lo .. hi - 1): (intrusion, hit,
    margin), margin being how far the leg lies within `guard` more than D (`CostModel.numpy_terms`).

    ts (>= hi - lo,) is the caller's work space for the crossings along the leg.
    """
    rx, ry = bx - ax, by - ay
    d = np.inf
    n = 0
    count = 0
    for k in range(lo, hi):
        cx, cy, dx, dy = edges[k, 0], edges[k, 1], edges[k, 2], edges[k, 3]
        sx, sy = dx - cx, dy - cy
        qx, qy = cx - ax, cy - ay
        den = rx * sy - ry * sx
        crosses = False
        if den != 0:
            t = (qx * sy - qy * sx) / den
            u = (qx * ry - qy * rx) / den
            if t >= 0 and t <= 1 and u >= 0 and u <= 1:
                crosses = True
                ts[n] = t
                n += 1
        if crosses:
            dist = 0.0
        else:
            dist = min(min(_point_segment(ax, ay, cx, cy, dx, dy), _point_segment(bx, by, cx, cy, dx, dy)),
                       min(_point_segment(cx, cy, ax, ay, bx, by), _point_segment(dx, dy, ax, ay, bx, by)))
        if dist < d:
            d = dist
        if (cy > ay) != (dy > ay):
            if ax < cx + (ay - cy) * sx / sy:
                count += 1
    for i in range(1, n):  # insertion sort: a leg crosses a polygon's boundary a handful of times
        v = ts[i]
        j = i - 1
        while j >= 0 and ts[j] > v:
            ts[j + 1] = ts[j]
            j -= 1
        ts[j + 1] = v
    inside = count % 2 == 1
    frac = 0.0
    prev = 0.0
    for i in range(n + 1):
        nxt = min(ts[i], 1.0) if i < n else 1.0
        if (i % 2 == 1) != inside:
            frac += nxt - prev
        prev = nxt
    inside_len = frac * math.hypot(rx, ry)
    if inside_len > 0:
        return drone + inside_len, True, guard
    return max(drone - d, 0.0), d <= drone, _inside(d, drone + guard, drone)


@njit(cache=True, inline="always")
def _climb(climb, dz, hor, i, s):
    """Climb angle (deg) of leg i over leg s's horizontal length: the cached one where s is i."""
    if s == i and not math.isnan(climb[i]):
        return climb[i]
    return math.atan2(dz[i], hor[s]) * RAD2DEG


@njit(cache=True, inline="always")
def _threat_terms(k, centers, inner, outer, far, reach_r, g_dist, ax, ay, abx, aby, denom, mx, my, half, f2, intrusion,
                  hit, margin):
    """Threat k's part of one leg's terms, added to (f2, intrusion, hit, margin) and returned."""
    # the leg lies within `half` of its midpoint: farther than reach + half from the
    # midpoint means beyond the danger band and the gate margin (1e-9 margin for rounding),
    # no projection needed
    ex = centers[k, 0] - mx
    ey = centers[k, 1] - my
    reach = reach_r[k] + half
    if ex * ex + ey * ey > reach * reach * (1.0 + 1e-9):
        return f2, intrusion, hit, margin
    acx = centers[k, 0] - ax
    acy = centers[k, 1] - ay
    t = (acx * abx + acy * aby) / denom if denom > 0 else 0.0
    t = min(max(t, 0.0), 1.0)
    px = acx - t * abx
    py = acy - t * aby
    if px * px + py * py > far[k]:  # certainly beyond the danger band and margin: no term, no hypot
        return f2, intrusion, hit, margin
    d = math.hypot(px, py)
    if not d > outer[k]:  # as np.where(d > outer, 0, outer - d)
        f2 += outer[k] - d
    intrusion += max(inner[k] - d, 0.0)
    margin += _inside(d, inner[k] + g_dist, inner[k])
    if d <= inner[k]:
        hit = 1.0
    return f2, intrusion, hit, margin


@njit(cache=True, inline="always")
def _leg_energy(dx, dy, hor, dz, energy):
    """`energy_term.EnergyTerm.path_terms` for one leg (`world.performance`'s physics), held to it
    by tests/test_energy_objective.py: (metres of level still-air cruise, wind excess)."""
    climb_rate, descent_rate, cruise_w, hover_w, climb_w = energy[0], energy[1], energy[2], energy[3], energy[4]
    wind_e, wind_n, metres_per_joule, crawl = energy[5], energy[6], energy[7], energy[8]
    airspeed, ground_cap = energy[9], energy[10]  # the wind triangle's airspeed; a copter's cruise over the ground
    t_h = 0.0
    excess = 0.0
    if hor > 0:
        tx, ty = dx / hor, dy / hor
        along = wind_e * tx + wind_n * ty
        across = wind_e * ty - wind_n * tx
        g = along + math.sqrt(max(airspeed * airspeed - across * across, 0.0))
        if abs(across) < airspeed and g > 0:
            t_h = hor / min(g, ground_cap)
        else:  # the wind forbids it: priced at the crawl, counted as over a limit
            t_h = hor / crawl
            needed = abs(across) if along >= 0 else math.hypot(along, across)
            excess = 1.0 + max(needed - airspeed, 0.0)
    t_v = dz / climb_rate if dz >= 0 else -dz / descent_rate
    t = max(t_h, t_v)
    joules = cruise_w * t_h + hover_w * (t - t_h) + climb_w * max(dz, 0.0)
    return joules * metres_per_joule, excess


@njit(cache=True, inline="always")
def _cell(v, origin, inverse, count):
    """The grid column (or row) of coordinate v, clamped to the grid: `kernels.threat_grid`'s rule."""
    return int(min(max(math.floor((v - origin) * inverse), 0.0), count - 1.0))


@njit(cache=True)
def _grid_candidates(x0, y0, inv_x, inv_y, gx, gy, starts, items, x_lo, x_hi, y_lo, y_hi, stamp, out):
    """Threats whose reach box shares a grid cell with the box [x_lo, x_hi] x [y_lo, y_hi], in
    increasing index order (so sums run in the order of the plain loop), into out; their count.

    Every threat that can add a term to a leg is among them: its reach disk meets the leg, so its
    reach box meets the leg's box, and both boxes cover the cell of a common point. The others
    would add exactly 0.0. `stamp` (K,) marks threats already taken; stamp[K] is the leg counter.
    """
    c0, c1 = _cell(x_lo, x0, inv_x, gx), _cell(x_hi, x0, inv_x, gx)
    r0, r1 = _cell(y_lo, y0, inv_y, gy), _cell(y_hi, y0, inv_y, gy)
    if c0 == c1 and r0 == r1:  # one cell: its list is already sorted and without repeats
        cell = r0 * gx + c0
        n = starts[cell + 1] - starts[cell]
        for q in range(n):
            out[q] = items[starts[cell] + q]
        return n
    token = stamp[stamp.shape[0] - 1] + 1
    stamp[stamp.shape[0] - 1] = token
    n = 0
    for r in range(r0, r1 + 1):
        for c in range(c0, c1 + 1):
            cell = r * gx + c
            for q in range(starts[cell], starts[cell + 1]):
                k = items[q]
                if stamp[k] != token:
                    stamp[k] = token
                    out[n] = k
                    n += 1
    for i in range(1, n):  # insertion sort: a leg meets a handful of threats
        v = out[i]
        j = i - 1
        while j >= 0 and out[j] > v:
            out[j + 1] = out[j]
            j -= 1
        out[j + 1] = v
    return n


@njit(cache=True)
def _path_terms(W, b, grid, threats, band, angles, spso, leg_check, clearance, guards, energy, scratch, near, stack, ts,
                stamp, candidates, out):
    """All terms of path W[b] (N, 3) into out[b] (TERMS,); the arguments are `cost_terms`'s.

    scratch (6, N), near (2, N), stack (64, 2), stamp (K + 1,) and candidates (K,) are the
    caller's work space, reused across paths because an allocation per path would cost as much as
    the path itself.
    """
    H, pyramid, offsets, cols, pixel, dx, dy, nearest, step = grid
    centers, inner, outer, far, poly_edges, poly_starts, drone, reach_r = threats[:8]
    gx0, gy0, inv_x, inv_y, grid_x, grid_y, cell_starts, cell_items = threats[8:]
    x_min, x_max, y_min, y_max = guards[0], guards[1], guards[2], guards[3]
    g_dist, g_angle, g_height, g_clear = guards[4], guards[5], guards[6], guards[7]
    P = W[b]
    N = P.shape[0]
    L = N - 1
    K = centers.shape[0]
    h_min, h_max, h_mid = band[0], band[1], band[2]
    turn_max, climb_max, turn_w, climb_w = angles[0], angles[1], angles[2], angles[3]
    turn_tan, climb_tan, half_tan = angles[4], angles[5], angles[6]

    z, lx, ly, dz, hor, climb = scratch[0], scratch[1], scratch[2], scratch[3], scratch[4], scratch[5]
    for j in range(N):
        z[j] = P[j, 2] + _height(H, P[j, 0], P[j, 1], pixel, dx, dy, nearest)
    f1 = 0.0
    f2 = 0.0
    intrusion = 0.0
    hit = 0.0
    excess = 0.0
    margin = 0.0
    for i in range(L):
        ax, ay = P[i, 0], P[i, 1]
        abx = P[i + 1, 0] - ax
        aby = P[i + 1, 1] - ay
        lx[i], ly[i] = abx, aby
        dz[i] = z[i + 1] - z[i]
        hor[i] = math.hypot(abx, aby)
        if energy.shape[0] == 0:  # the paper's F1: the path's length
            f1 += math.hypot(hor[i], dz[i])
        else:  # [cost] objective = "energy"
            metres, unflyable = _leg_energy(abx, aby, hor[i], dz[i], energy)
            f1 += metres
            excess += unflyable
        if spso and abs(dz[i]) < climb_tan * hor[i]:
            climb[i] = np.nan  # certainly under the limit: no excess; its atan2 only if a change needs it
        else:
            climb[i] = math.atan2(dz[i], hor[i]) * RAD2DEG
            excess += max(abs(climb[i]) - climb_max, 0.0)
            margin += _inside(-abs(climb[i]), g_angle - climb_max, -climb_max)
        denom = abx * abx + aby * aby
        half = 0.5 * hor[i]
        mx = ax + 0.5 * abx
        my = ay + 0.5 * aby
        if grid_x == 0:
            for k in range(K):
                f2, intrusion, hit, margin = _threat_terms(k, centers, inner, outer, far, reach_r, g_dist, ax, ay, abx,
                                                           aby, denom, mx, my, half, f2, intrusion, hit, margin)
        else:
            n = _grid_candidates(gx0, gy0, inv_x, inv_y, grid_x, grid_y, cell_starts, cell_items, min(ax, ax + abx),
                                 max(ax, ax + abx), min(ay, ay + aby), max(ay, ay + aby), stamp, candidates)
            for q in range(n):
                f2, intrusion, hit, margin = _threat_terms(candidates[q], centers, inner, outer, far, reach_r, g_dist, ax,
                                                           ay, abx, aby, denom, mx, my, half, f2, intrusion, hit, margin)
        for p in range(poly_starts.shape[0] - 1):  # no-fly polygons: hard zones (keepout.py)
            pin, phit, pmargin = _polygon_terms(ax, ay, P[i + 1, 0], P[i + 1, 1], poly_edges, poly_starts[p],
                                                poly_starts[p + 1], drone, g_dist, ts)
            intrusion += pin
            margin += pmargin
            if phit:
                hit = 1.0
        if leg_check:
            lowest = _leg_margin(H, pyramid, offsets, cols, ax, ay, z[i], P[i + 1, 0], P[i + 1, 1], z[i + 1], hor[i],
                                 step, pixel, dx, dy, nearest, clearance + g_clear, stack)
            # exact: the margin is exact wherever it is below clearance + its gate margin
            excess += max(clearance - lowest, 0.0)
            margin += _inside(lowest, clearance + g_clear, clearance)

    # nearest non-zero leg at or before / at or after each leg (itself when there is none)
    before, after = near[0], near[1]
    last = -1
    for i in range(L):
        if lx[i] != 0 or ly[i] != 0:
            last = i
        before[i] = last if last >= 0 else i
    nxt = L
    for i in range(L - 1, -1, -1):
        if lx[i] != 0 or ly[i] != 0:
            nxt = i
        after[i] = nxt if nxt < L else i

    f3 = 0.0
    band_out = 0.0
    turns = 0.0
    climbs = 0.0
    for j in range(1, N - 1):
        h = P[j, 2]
        f3 += abs(h - h_mid)
        band_out += max(h_min - h, 0.0) + max(h - h_max, 0.0)
        margin += _inside(h, h_min + g_height, h_min) + _inside(-h, g_height - h_max, -h_max)
        margin += _inside(P[j, 0], x_min + g_dist, x_min) + _inside(-P[j, 0], g_dist - x_max, -x_max)
        margin += _inside(P[j, 1], y_min + g_dist, y_min) + _inside(-P[j, 1], g_dist - y_max, -y_max)
        s1, s2 = before[j - 1], after[j]
        cross = lx[s1] * ly[s2] - ly[s1] * lx[s2]
        dot = lx[s1] * lx[s2] + ly[s1] * ly[s2]
        if spso and dot > 0 and abs(cross) < turn_tan * dot:
            turn = 0.0  # certainly under the limit: counts nowhere in SPSO's mode, skip the atan2
        else:
            turn = math.atan2(abs(cross), dot) * RAD2DEG
            excess += max(turn - turn_max, 0.0)
            margin += _inside(-turn, g_angle - turn_max, -turn_max)
        if spso and abs(dz[j - 1]) < half_tan * hor[s1] and abs(dz[j]) < half_tan * hor[s2]:
            change = 0.0  # both climbs under half the limit: their change is under it, counts nowhere
        else:
            # a leg's own climb angle unless a zero-length leg borrows its neighbour's horizontal length
            climb_in = _climb(climb, dz, hor, j - 1, s1)
            climb_out = _climb(climb, dz, hor, j, s2)
            change = abs(climb_out - climb_in)
        if spso:
            turn = turn if turn > turn_max else 0.0
            change = change if change > climb_max else 0.0
        turns += turn
        climbs += change

    out[b, F1] = f1
    out[b, F2] = f2
    out[b, INTRUSION] = intrusion
    out[b, THREAT_HIT] = hit
    out[b, F3] = f3
    out[b, BAND_OUT] = band_out
    out[b, BAND_HIT] = 1.0 if band_out > 0 else 0.0
    out[b, F4] = turn_w * turns + climb_w * climbs
    out[b, EXCESS] = excess
    out[b, MARGIN] = margin


@njit(cache=True)
def _paths(W, lo, hi, grid, threats, band, angles, spso, leg_check, clearance, guards, energy, out):
    """Terms of paths lo .. hi - 1 of W into out; the work space is allocated once per call."""
    N = W.shape[1]
    scratch = np.empty((6, N))
    near = np.empty((2, N), dtype=np.int64)
    stack = np.empty((64, 2), dtype=np.int64)
    ts = np.empty(max(threats[4].shape[0], 1))
    K = threats[0].shape[0]
    stamp = np.full(K + 1, -1, dtype=np.int64)
    stamp[K] = 0
    candidates = np.empty(K, dtype=np.int64)
    for b in range(lo, hi):
        _path_terms(W, b, grid, threats, band, angles, spso, leg_check, clearance, guards, energy, scratch, near, stack, ts,
                    stamp, candidates, out)


@njit(cache=True)
def cost_terms(W, grid, threats, band, angles, spso, leg_check, clearance, guards, energy):
    """Terms of every path in W (B, N, 3) as a (B, TERMS) array, on the calling thread.

    grid = (heights, max pyramid, level offsets, level widths, pixel frame?, cell dx, cell dy,
    nearest sampling?, leg sample step), as `kernels.numba_cost_terms` builds it;
    threats = (centres (K, 2), D + R, D + R + S, reach^2 with a relative margin of 1e-9, reach
    being max(D + R + S, D + R + the gate margin): beyond it hypot(px, py) > reach for certain,
    so the square root is skipped; no-fly polygon edges (E, 4), their first-edge offsets (P + 1,),
    D, reach (K,), then the eight fields of the threat grid, `kernels.threat_grid`, whose column
    count is 0 for the plain loop);
    band = (h_min, h_max, h_mid); angles = (turn_max, climb_max, turn_weight, climb_weight,
    turn_tan, climb_tan, half_tan): tan(turn_max), tan(climb_max) and tan(climb_max / 2), each
    shrunk by 1e-9 (or -1 where the angle is not in (0, 90) deg). |cross| < turn_tan * dot
    proves a turn under the limit, |dz| < climb_tan * hor a climb under it, and two climbs
    under half_tan a change under it, each without an atan2 (SPSO's mode counts none of them);
    turn_tan and climb_tan are taken at the limits less the gate margin, so a skipped angle adds
    no margin term either. guards = (x_min, x_max, y_min, y_max, and the gate margins: distance,
    angle, height, clearance), `margin.GateMargin`; energy = `EnergyTerm.kernel_args` (empty: F1
    is the path's length).
    """
    out = np.empty((W.shape[0], TERMS))
    _paths(W, 0, W.shape[0], grid, threats, band, angles, spso, leg_check, clearance, guards, energy, out)
    return out


@njit(cache=True, parallel=True)
def cost_terms_threaded(W, grid, threats, band, angles, spso, leg_check, clearance, guards, energy, threads):
    """`cost_terms` with the batch cut into `threads` contiguous blocks run on numba's thread pool.

    The count is an argument, not numba.get_num_threads(), so that the function can be cached.
    """
    B = W.shape[0]
    out = np.empty((B, TERMS))
    blocks = max(min(B, threads), 1)
    for blk in prange(blocks):
        _paths(W, blk * B // blocks, (blk + 1) * B // blocks, grid, threats, band, angles, spso, leg_check, clearance, guards,
               energy, out)
    return out
