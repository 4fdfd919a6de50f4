"""`jps`: Jump Point Search (Harabor & Grastien 2011), the variant without corner cutting.

Idea
----
On a uniform-cost 8-connected grid most optimal paths are interchangeable: they differ only in the order of
their straight and diagonal moves. JPS keeps one canonical order (diagonal moves first, then straight ones)
and prunes every neighbour that some other path from the parent reaches at most as cheaply. A node then has
at most one "natural" successor straight on (three after a diagonal move), so instead of pushing each cell the
search *jumps*: it scans along a direction without touching the open list until it meets the goal, a blocked
cell, or a *jump point* — a cell with a *forced* neighbour, which only a path through that cell reaches
optimally. Only jump points enter the open list; the result is an optimal path of the same cost as A*.

Grid rule (MovingAI's, = `astar --set corner=nocut`): moves cost 1 and √2, and a diagonal move needs both
orthogonal neighbours free. With that rule a diagonal move has no forced neighbours; a straight move in
direction d, arriving at x from p = x − d, has a forced neighbour on a side s (perpendicular to d) when the cell
x + s is free but p + s is blocked: then x + s, and x + d + s if its diagonal move is allowed, are reached
optimally only through x.

- Scan straight: step until blocked (no jump point), the goal, or a cell with a forced neighbour.
- Scan diagonally: at each cell, first scan straight along both components of the direction; if either finds
  a jump point, this cell is one; else take the next diagonal step if allowed.
- Successors of a jump point: from the start all 8 directions; after a diagonal move its two components and
  the diagonal; after a straight move straight on plus the forced neighbours' directions.

Heuristic: octile (exact for an empty grid, consistent), F ties broken toward larger G, closed nodes never
reopened. `expanded` = jump points taken off the open list (the `expanded_mask` cells); `generated` = pushes,
decrease-keys included. `raw_path` = `path` = the full 8-connected cell path (jump points filled in with their
straight or diagonal runs), so length, turns and clearance compare directly with `astar`; `cost` = the octile
cost G(goal), which equals `astar`'s (heuristic=octile, corner=nocut) optimum.
Steps: impassable steps are obstacles (`planning_grid`); passable ones are free with no crossing cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import GridPlanner, Search
from .open_list import new_open_list, pop, push
from .planning_grid import PlanningGrid
from .registry import register
from .search_kernel import N8_DX, N8_DY

REGISTERS_PLANNERS = True  # planners.registry imports this module to find its planners

OPEN, CLOSED = 1, 2
SQRT2 = math.sqrt(2.0)


@dataclass(frozen=True)
class JPSConfig:
    """JPS has no parameters (octile heuristic, no corner cutting)."""


@njit(cache=True, inline="always")
def _free(blocked, W, H, x, y) -> bool:
    return 0 <= x < W and 0 <= y < H and not blocked[y, x]


@njit(cache=True, inline="always")
def _forced(blocked, W, H, x, y, dx, dy, side) -> bool:
    """After a straight move (dx, dy) into (x, y): the neighbour on `side` (+1 / -1, perpendicular to the
    move) is forced — free, with the cell beside the previous one on that side blocked."""
    if dx != 0:
        return _free(blocked, W, H, x, y + side) and not _free(blocked, W, H, x - dx, y + side)
    return _free(blocked, W, H, x + side, y) and not _free(blocked, W, H, x + side, y - dy)


@njit(cache=True, inline="always")
def _diagonal_ok(blocked, W, H, x, y, dx, dy) -> bool:
    """The diagonal move (dx, dy) from (x, y): its target and both orthogonal neighbours are free."""
    return (
        _free(blocked, W, H, x + dx, y + dy)
        and _free(blocked, W, H, x + dx, y)
        and _free(blocked, W, H, x, y + dy)
    )


@njit(cache=True)
def _jump_straight(blocked, W, H, x, y, dx, dy, gx, gy):
    """Scan from (x, y) along the straight direction (dx, dy). Returns (found, jx, jy)."""
    while True:
        x += dx
        y += dy
        if not _free(blocked, W, H, x, y):
            return False, x, y
        if (
            (x == gx and y == gy)
            or _forced(blocked, W, H, x, y, dx, dy, 1)
            or _forced(blocked, W, H, x, y, dx, dy, -1)
        ):
            return True, x, y


@njit(cache=True)
def _jump_diagonal(blocked, W, H, x, y, dx, dy, gx, gy):
    """Scan from (x, y) along the diagonal direction (dx, dy). Returns (found, jx, jy)."""
    zero = np.int64(0)  # not the literal 0: one compiled signature of _jump_straight, not three
    while _diagonal_ok(blocked, W, H, x, y, dx, dy):
        x += dx
        y += dy
        if x == gx and y == gy:
            return True, x, y
        if _jump_straight(blocked, W, H, x, y, dx, zero, gx, gy)[0]:
            return True, x, y
        if _jump_straight(blocked, W, H, x, y, zero, dy, gx, gy)[0]:
            return True, x, y
    return False, x, y


@njit(cache=True, inline="always")
def _octile(dx, dy) -> float:
    dx = abs(dx)
    dy = abs(dy)
    return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)


@njit(cache=True)
def _jps(blocked, sx, sy, gx, gy):
    """JPS from (sx, sy) to (gx, gy). Returns (found, parent jump point, g, state, expanded, generated)."""
    H, W = blocked.shape
    N = H * W
    state = np.zeros(N, np.uint8)
    g = np.empty(N, np.float64)
    parent = np.empty(N, np.int64)
    h, hk, pos, shift = new_open_list(N)
    s = sy * W + sx
    goal = gy * W + gx
    g[s] = 0.0
    parent[s] = -1
    state[s] = OPEN
    size = push(h, hk, pos, shift, 0, 0, s, _octile(sx - gx, sy - gy), 0.0, False)
    seq = 1
    generated = 1
    expanded = 0
    found = False
    dirs = np.empty((8, 2), np.int64)  # the directions to scan from the current jump point
    while size > 0:
        u, gu, size = pop(h, hk, pos, shift, size)
        state[u] |= CLOSED
        expanded += 1
        if u == goal:
            found = True
            break
        x = u % W
        y = u // W
        nd = 0
        if parent[u] < 0:  # the start: every direction
            for k in range(8):
                dirs[nd, 0] = N8_DX[k]
                dirs[nd, 1] = N8_DY[k]
                nd += 1
        else:
            px = parent[u] % W
            py = parent[u] // W
            dx = (x > px) - (x < px)
            dy = (y > py) - (y < py)
            if dx != 0 and dy != 0:  # diagonal: its two components and the diagonal itself
                dirs[0, 0], dirs[0, 1] = dx, 0
                dirs[1, 0], dirs[1, 1] = 0, dy
                dirs[2, 0], dirs[2, 1] = dx, dy
                nd = 3
            else:  # straight: straight on, and towards each forced neighbour
                dirs[0, 0], dirs[0, 1] = dx, dy
                nd = 1
                for side in (1, -1):
                    if _forced(blocked, W, H, x, y, dx, dy, side):
                        sx_, sy_ = (0, side) if dx != 0 else (side, 0)
                        dirs[nd, 0], dirs[nd, 1] = sx_, sy_
                        dirs[nd + 1, 0], dirs[nd + 1, 1] = dx + sx_, dy + sy_
                        nd += 2
        for i in range(nd):
            ddx = dirs[i, 0]
            ddy = dirs[i, 1]
            if ddx != 0 and ddy != 0:
                ok, jx, jy = _jump_diagonal(blocked, W, H, x, y, ddx, ddy, gx, gy)
            else:
                ok, jx, jy = _jump_straight(blocked, W, H, x, y, ddx, ddy, gx, gy)
            if not ok:
                continue
            v = jy * W + jx
            sv = state[v]
            if (sv & CLOSED) != 0:
                continue
            n = max(abs(jx - x), abs(jy - y))
            ng = gu + (n * SQRT2 if (ddx != 0 and ddy != 0) else float(n))
            if (sv & OPEN) != 0 and ng >= g[v]:
                continue
            g[v] = ng
            parent[v] = u
            size = push(h, hk, pos, shift, size, seq, v, ng + _octile(jx - gx, jy - gy), ng, (sv & OPEN) != 0)
            state[v] = sv | OPEN
            seq += 1
            generated += 1
    return found, parent, g, state, expanded, generated


def jps_path(blocked: np.ndarray, start, goal):
    """(found, full cell path int (m, 2), octile cost, expanded, generated, closed mask [H, W])."""
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    H, W = b.shape
    sx, sy, gx, gy = int(start[0]), int(start[1]), int(goal[0]), int(goal[1])
    found, parent, g, state, expanded, generated = _jps(b, sx, sy, gx, gy)
    closed = ((state & CLOSED) != 0).reshape(H, W)
    if not found:
        return False, np.zeros((0, 2), np.int64), math.inf, int(expanded), int(generated), closed
    jumps = [gy * W + gx]
    while parent[jumps[-1]] >= 0:
        jumps.append(int(parent[jumps[-1]]))
    jumps.reverse()
    cells = [(sx, sy)]
    for a, c in zip(jumps[:-1], jumps[1:]):  # fill in each straight or diagonal run
        x, y, tx, ty = a % W, a // W, c % W, c // W
        ddx, ddy = (tx > x) - (tx < x), (ty > y) - (ty < y)
        while (x, y) != (tx, ty):
            x, y = x + ddx, y + ddy
            cells.append((x, y))
    return True, np.array(cells, dtype=np.int64), float(g[gy * W + gx]), int(expanded), int(generated), closed


def warm_up() -> None:
    """Compile (or load from numba's cache) the jump point search on a tiny map; see `planners.warmup`."""
    b = np.zeros((4, 4), dtype=bool)
    b[1, 1] = True
    jps_path(b, (0, 0), (3, 3))


@register("jps", JPSConfig, "Jump Point Search (Harabor & Grastien 2011), no corner cutting: optimal like A*")
class JumpPointSearch(GridPlanner):
    def search(self, pg: PlanningGrid, t0: float) -> Search:
        return Search(*jps_path(pg.blocked, pg.start, pg.goal))
