"""A shortest 2-D route on a grid around the keep-outs: the seed when RRT* found none in time.

Why: RRT* samples the whole area, so a narrow channel through no-fly barriers (300 m in 28 km)
or the one gap in a wall of threats is found only by luck, and at a short budget not at all;
the straight line through the barrier is then no start for a local search. A grid of about
GRID_CELLS cells along the area's longer side, blocked where a cell centre is within R + D of a
threat's centre or D of a no-fly polygon, plus CLEAR_M and a quarter cell (or outside an inclusion
fence), finds the shortest way through any passage a cell centre fits in (scipy's Dijkstra on the
8-neighbour graph, 0.2-0.7 s on the loaded machine; measured on the suite's chicane of 300 m
channels and its walls with 600 m gaps). Its cell path is pulled straight (each vertex joined to the farthest
one it sees) and spread over the interior waypoints, corners first, at mid-band and at the
band's top. Turns and terrain are left to the search that follows: the seed only has to be on
the right side of every keep-out.
"""

from __future__ import annotations

import math

import numpy as np

from ..cost import kernels
from ..cost.choices import Kernel
from ..cost.margin import GATE_MARGIN
from .problem import PathProblem

GRID_CELLS = 300  # cells along the area's longer side
CLEAR_M = 1.0  # kept from keep-outs beyond R + D (threats) or D (polygons), in planning units
SPLIT_DEG = 40.0  # corners of the grid route turning more are rounded (`round_corners`)
# the graph's moves (row, column), each one way (the graph is undirected): the 8 neighbours and the
# 8 knight's moves, so that a grid path's length is within 2.7 % of the straight line's in any
# direction (8 % with neighbours only, which chose the wrong way round on long routes)
ELLIPSE = 1.5  # the first graph's cells: sum of distances to start and goal within this times theirs
MOVES = ((0, 1), (1, 0), (1, 1), (1, -1), (1, 2), (2, 1), (1, -2), (2, -1))


def _free_cells(problem: PathProblem, xs: np.ndarray, ys: np.ndarray, extra: float) -> np.ndarray:
    """(len(ys), len(xs)) mask of grid centres farther than R + D + extra from every threat centre
    and D + extra from every no-fly polygon, and inside every inclusion fence. Each threat marks
    only the cells of its bounding box; polygons are widened once and tested with shapely."""
    s = problem.scenario
    free = np.ones((len(ys), len(xs)), dtype=bool)
    for (cx, cy), r in zip(s.threats.centers, s.threats.radii + s.limits.drone_size_m + extra):
        c0, c1 = np.searchsorted(xs, [cx - r, cx + r])
        r0, r1 = np.searchsorted(ys, [cy - r, cy + r])
        if c0 < c1 and r0 < r1:
            dx, dy = xs[c0:c1] - cx, ys[r0:r1] - cy
            free[r0:r1, c0:c1] &= dy[:, None] ** 2 + dx[None, :] ** 2 > r * r
    if problem._zones is not None:
        import shapely

        wide, fences = _zones(problem, extra)
        gx, gy = np.meshgrid(xs, ys)
        for zone in wide:
            free &= ~shapely.intersects_xy(zone, gx, gy)
        for fence in fences:
            free &= shapely.contains_xy(fence, gx, gy)
    return free


def _zones(problem: PathProblem, extra: float) -> tuple[list, list]:
    """The no-fly polygons widened by D + extra (prepared) and the inclusion fences."""
    import shapely

    keep_outs, inclusions = problem._zones
    wide = [zone.buffer(problem.scenario.limits.drone_size_m + extra) for zone in keep_outs]
    for zone in wide:
        shapely.prepare(zone)
    return wide, list(inclusions)


def _chord_test(problem: PathProblem, extra: float):
    """Whether the straight chord a -> b keeps R + D + extra from every threat centre, D + extra
    from every no-fly polygon and inside every fence: exactly, the clearance a free cell's centre has."""
    s = problem.scenario
    centers = np.asarray(s.threats.centers, dtype=float)
    reach2 = (s.threats.radii + s.limits.drone_size_m + extra) ** 2
    wide, fences = _zones(problem, extra) if problem._zones is not None else ([], [])

    def clear(a: np.ndarray, b: np.ndarray) -> bool:
        ab = b - a
        seg2 = float(ab @ ab)
        if len(centers):
            t = np.clip(((centers - a) @ ab) / seg2, 0.0, 1.0) if seg2 > 0 else np.zeros(len(centers))
            if (((a + t[:, None] * ab - centers) ** 2).sum(axis=1) <= reach2).any():
                return False
        if wide or fences:
            from shapely.geometry import LineString

            line = LineString([a, b]) if seg2 > 0 else LineString([a, a + 1e-9])
            return not any(z.intersects(line) for z in wide) and all(f.contains(line) for f in fences)
        return True

    return clear


def _passed_cells(dr: int, dc: int) -> tuple[tuple[int, int], ...]:
    """The cells a move of (dr, dc) cells passes between, as offsets from its first cell: none for
    a step to a neighbour, two for a knight's move (1, ±2) or (2, ±1)."""
    if abs(dc) == 2:
        return (0, dc // 2), (dr, dc // 2)
    if dr == 2:
        return (1, 0), (1, dc)
    return ()


def grid_route(problem: PathProblem, cells: int = GRID_CELLS) -> np.ndarray | None:
    """The pulled-straight shortest grid route start -> goal as (k, 2) vertices, or None.

    The graph first holds only the cells of an ellipse round start and goal (a way at most
    ELLIPSE times the straight line's length: half the cells or fewer on the suite, half the
    time), and the whole area only if that finds no way."""
    s = problem.scenario
    x_min, x_max, y_min, y_max = s.area
    step = max(x_max - x_min, y_max - y_min) / cells
    xs = np.arange(x_min + step / 2, x_max, step)
    ys = np.arange(y_min + step / 2, y_max, step)
    free = _free_cells(problem, xs, ys, CLEAR_M + step / 4)  # a quarter cell: diagonal moves clip little
    gx, gy = np.meshgrid(xs, ys)
    reach = np.hypot(gx - s.start[0], gy - s.start[1]) + np.hypot(gx - s.goal[0], gy - s.goal[1])
    near = reach <= ELLIPSE * float(np.hypot(*(s.goal[:2] - s.start[:2]))) + 2 * step
    route = _shortest(free & near, gx, gy, s.start[:2], s.goal[:2], step)
    if route is None and not near.all():
        route = _shortest(free, gx, gy, s.start[:2], s.goal[:2], step)
    if route is None:
        return None
    return round_corners(_pull_straight(route, _chord_test(problem, CLEAR_M + step / 4)), step / 4)


def _shortest(free: np.ndarray, gx: np.ndarray, gy: np.ndarray, start: np.ndarray, goal: np.ndarray,
              step: float) -> np.ndarray | None:
    """The shortest path start -> goal over the free cells (`MOVES`), as start, the cell centres
    in order, goal; None where no path joins them. A* compiled by numba (`grid_astar`), or where
    numba is not available scipy's Dijkstra on the cells' graph (`_dijkstra_cells`)."""
    rows, cols = np.nonzero(free)
    if rows.size == 0:
        return None
    ends = []
    for p in (start, goal):
        k = int(np.argmin((gx[rows, cols] - p[0]) ** 2 + (gy[rows, cols] - p[1]) ** 2))
        ends.append((int(rows[k]), int(cols[k])))
    if kernels.resolve(Kernel.AUTO) is Kernel.NUMBA:
        from .grid_astar import shortest_cells

        cells = shortest_cells(free, ends[0], ends[1], np.array(MOVES))
    else:
        cells = _dijkstra_cells(free, ends[0], ends[1], step)
    if cells is None:
        return None
    return np.vstack([start, np.column_stack([gx[cells[:, 0], cells[:, 1]], gy[cells[:, 0], cells[:, 1]]]), goal])


def _dijkstra_cells(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int], step: float) -> np.ndarray | None:
    """`grid_astar.shortest_cells` by scipy's Dijkstra on the free cells' graph (no numba)."""
    n = int(free.sum())
    index = np.full(free.shape, -1, dtype=np.int64)
    index[free] = np.arange(n)
    rows, cols, weights = [], [], []
    R, C = free.shape
    for dr, dc in MOVES:
        rows_a, cols_a = slice(0, R - dr), slice(max(0, -dc), C - max(0, dc))
        a = index[rows_a, cols_a]
        b = index[dr: R, max(0, dc): C - max(0, -dc)]
        both = (a >= 0) & (b >= 0)
        for o_r, o_c in _passed_cells(dr, dc):  # a knight's move: the two cells it passes between free too
            both &= free[o_r: R - dr + o_r, cols_a.start + o_c: cols_a.stop + o_c]
        rows.append(a[both])
        cols.append(b[both])
        weights.append(np.full(int(both.sum()), step * math.hypot(dr, dc)))
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    graph = coo_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))), shape=(n, n)).tocsr()
    ends = [int(index[c]) for c in (start, goal)]
    dist, pred = dijkstra(graph, directed=False, indices=ends[0], return_predecessors=True)
    if not math.isfinite(dist[ends[1]]):
        return None
    chain = [ends[1]]
    while chain[-1] != ends[0]:
        chain.append(int(pred[chain[-1]]))
    cells = np.column_stack(np.nonzero(free))  # (n, 2) in index order
    return cells[chain[::-1]]


def _pull_straight(route: np.ndarray, sees) -> np.ndarray:
    """Vertices of `route` joined to the farthest later vertex they see (`sees(a, b)`: the chord
    keeps a free cell centre's clearance, `_chord_test`; tested exactly, not cell by cell, whose
    rounding of a diagonal's samples into its blocked neighbours left strings of collinear
    vertices along a keep-out's edge): the corners the route needs."""
    out = [route[0]]
    i = 0
    while i < len(route) - 1:
        j = i + 1
        while j + 1 < len(route) and sees(route[i], route[j + 1]):
            j += 1
        out.append(route[j])
        i = j
    return np.array(out)


def round_corners(vertices: np.ndarray, depth: float, most_deg: float = SPLIT_DEG) -> np.ndarray:
    """Each corner of the polyline turning by more than `most_deg` replaced by points on a circular
    arc tangent to both legs, `depth` inside the corner (the grid's clearance beyond a keep-out;
    its chords a sagitta more) and on at most 40 % of either leg, so that no point turns by more
    than `most_deg`:
    a grid route wraps round keep-outs with sharp corners, which the turn limit forbids and a
    local search splits only slowly (measured on the suite's walls and chicane)."""
    out = [vertices[0]]
    for a, c, b in zip(vertices[:-2], vertices[1:-1], vertices[2:]):
        u, v = c - a, b - c
        lu, lv = float(np.hypot(*u)), float(np.hypot(*v))
        turn = math.atan2(abs(u[0] * v[1] - u[1] * v[0]), float(u @ v))
        m = math.ceil(math.degrees(turn) / most_deg)
        if m <= 1 or lu == 0 or lv == 0:
            out.append(c)
            continue
        half = turn / 2
        radius = depth / (1 / math.cos(half) - 1) if half < math.pi / 2 - 1e-9 else 0.0
        tangent = min(radius * math.tan(half), 0.4 * lu, 0.4 * lv)
        start, heading = c - u / lu * tangent, math.atan2(u[1], u[0])
        side = 1.0 if u[0] * v[1] - u[1] * v[0] > 0 else -1.0  # left or right turn
        chord = 2 * (tangent / math.tan(half)) * math.sin(turn / (2 * m))  # arc radius from the tangent
        point = start
        out.append(point)
        for k in range(m):  # m equal chords, each turning turn / m from the last
            direction = heading + side * (k + 0.5) * turn / m
            point = point + chord * np.array([math.cos(direction), math.sin(direction)])
            out.append(point)
    out.append(vertices[-1])
    return np.array(out)


def spread(vertices: np.ndarray, n_interior: int) -> np.ndarray:
    """n_interior points along the polyline `vertices` (k, 2) plus its ends: its corners first (as
    many as fit), the rest shared out over the legs by length. Shape (n_interior + 2, 2)."""
    corners = vertices[1:-1]
    if len(corners) > n_interior:  # too few waypoints for every corner: by arc length
        cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(vertices, axis=0).T))])
        targets = np.linspace(0.0, cum[-1], n_interior + 2)
        return np.column_stack([np.interp(targets, cum, vertices[:, j]) for j in (0, 1)])
    lengths = np.hypot(*np.diff(vertices, axis=0).T)
    extra = n_interior - len(corners)
    share = np.floor(extra * lengths / lengths.sum()).astype(int)
    for k in np.argsort(-(extra * lengths / lengths.sum() - share))[: extra - share.sum()]:
        share[k] += 1
    points = [vertices[0]]
    for leg, m in enumerate(share):
        a, b = vertices[leg], vertices[leg + 1]
        points += [a + (b - a) * (q / (m + 1)) for q in range(1, m + 1)]
        points.append(b)
    return np.array(points)


def grid_candidates(problem: PathProblem) -> np.ndarray | None:
    """The grid route as decision vectors (2, d), fitted to the limits (`route_fit.fit_route`):
    at the heights fitted to the terrain, and with every interior waypoint at the band's top."""
    from .route_fit import fit_route

    route = grid_route(problem)
    if route is None:
        return None
    W = np.repeat(fit_route(problem, route)[None], 2, axis=0)
    W[1, 1:-1, 2] = problem.scenario.limits.h_max_m - GATE_MARGIN.height_m  # the top, inside the gate's margin
    return np.clip(problem.encoding.encode(W), problem.lower, problem.upper)
