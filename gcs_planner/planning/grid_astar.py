"""A* over a grid's free cells, compiled by numba: the grid seed's shortest path (`grid_seed`).

Why: building scipy's sparse graph of ~90,000 cells and 16 moves each, then Dijkstra over all of
it, took 50-100 ms on an idle machine and 0.2-0.5 s on the loaded one: most of a 0.5 s budget.
A* walks the grid itself (no graph), from start toward goal, guided by the straight-line
distance (a lower bound of every move's length, so the path found is a shortest one, as
Dijkstra's), and stops at the goal: a few milliseconds. `grid_seed` uses scipy's Dijkstra where
numba is not available; `tests/test_route_fit.py` holds the two to the same length.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ..cost import kernels
from ..cost.choices import Kernel


def shortest_cells(free: np.ndarray, start: tuple[int, int], goal: tuple[int, int],
                   moves: np.ndarray) -> np.ndarray | None:
    """(k, 2) (row, column) cells of a shortest path start -> goal over `free` (R, C) with the
    `moves` (M, 2) in both directions (a knight's move only between two free cells, as
    `grid_seed._passed_cells`), or None where none exists."""
    kernels.warm_up()  # numba's configuration (cache folder, threads) before the first compile
    both = np.concatenate([moves, -moves]).astype(np.int64)
    cells = _compiled()(np.ascontiguousarray(free, dtype=np.bool_), start[0], start[1], goal[0], goal[1], both)
    return None if cells.shape[0] == 0 else cells


@functools.cache
def warm_up() -> None:
    """Load the compiled A* once per process (a 2 x 2 grid): numba's load of its machine code,
    tens of milliseconds on a loaded machine, which `planning.pipeline.plan_path` makes before a
    wall-time budget's clock starts, as it does the cost kernel's (`cost.kernels.warm_up`)."""
    if kernels.resolve(Kernel.AUTO) is Kernel.NUMBA:
        shortest_cells(np.ones((2, 2), dtype=bool), (0, 0), (1, 1), np.array([[0, 1], [1, 0], [1, 1]]))


@functools.cache
def _compiled():
    """`_astar` compiled (numba caches the machine code), on first use: importing this module needs no numba."""
    import numba

    return numba.njit(cache=True)(_astar)


def _astar(free, r0, c0, r1, c1, moves):
    """A* from cell (r0, c0) to (r1, c1): the path's cells (k, 2), or (0, 2) where none joins them."""
    R, C = free.shape
    n = R * C
    g = np.full(n, np.inf)
    pred = np.full(n, -1, dtype=np.int64)
    done = np.zeros(n, dtype=np.bool_)
    M = moves.shape[0]
    length = np.empty(M)
    for m in range(M):
        length[m] = math.hypot(moves[m, 0], moves[m, 1])
    cap = n * M + 1
    keys = np.empty(cap)
    items = np.empty(cap, dtype=np.int64)
    size = 0
    s, t = r0 * C + c0, r1 * C + c1
    g[s] = 0.0
    keys[0], items[0], size = math.hypot(r1 - r0, c1 - c0), s, 1
    while size > 0:
        u = items[0]  # pop the least key (a binary heap)
        size -= 1
        k, it = keys[size], items[size]
        i = 0
        while True:
            j = 2 * i + 1
            if j >= size:
                break
            if j + 1 < size and keys[j + 1] < keys[j]:
                j += 1
            if keys[j] >= k:
                break
            keys[i], items[i] = keys[j], items[j]
            i = j
        if size > 0:
            keys[i], items[i] = k, it
        if done[u]:
            continue
        done[u] = True
        if u == t:
            break
        ur, uc = u // C, u % C
        for m in range(M):
            dr, dc = moves[m, 0], moves[m, 1]
            vr, vc = ur + dr, uc + dc
            if vr < 0 or vr >= R or vc < 0 or vc >= C or not free[vr, vc]:
                continue
            if abs(dr) + abs(dc) == 3:  # a knight's move: the two cells it passes between
                if abs(dc) == 2:
                    if not (free[ur, uc + dc // 2] and free[vr, uc + dc // 2]):
                        continue
                elif not (free[ur + dr // 2, uc] and free[ur + dr // 2, vc]):
                    continue
            v = vr * C + vc
            cost = g[u] + length[m]
            if cost < g[v] and not done[v]:
                g[v] = cost
                pred[v] = u
                key = cost + math.hypot(r1 - vr, c1 - vc)
                i = size  # push: sift up
                size += 1
                while i > 0:
                    p = (i - 1) // 2
                    if keys[p] <= key:
                        break
                    keys[i], items[i] = keys[p], items[p]
                    i = p
                keys[i], items[i] = key, v
    if not done[t]:
        return np.empty((0, 2), dtype=np.int64)
    count = 1
    v = t
    while v != s:
        v = pred[v]
        count += 1
    out = np.empty((count, 2), dtype=np.int64)
    v = t
    for q in range(count - 1, -1, -1):
        out[q, 0], out[q, 1] = v // C, v % C
        v = pred[v]
    return out

