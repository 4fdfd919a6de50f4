"""`theta` (Theta*, Nash, Daniel, Koenig & Felner 2007) and `lazy-theta` (Lazy Theta*, Nash, Koenig & Tovey
2010): any-angle A* on the 8-connected grid of cell centres.

Idea
----
A* whose nodes are cell centres, with one change: a node s' reached from s may take s's *parent* as its own
parent when the two see each other, so paths are polylines between cell centres at any angle, not chains of
45° moves. Line of sight is `planners.geometry.los_exact` (no entering obstacles, no running along an edge
shared by two obstacles, no squeezing between diagonal obstacles; touching a single vertex is allowed).

- Theta*: on generating each neighbour s' of the expanded node s, test LOS(parent(s), s'); if visible, s' is
  offered g(parent(s)) + |parent(s) s'| with parent(s) as its parent, otherwise g(s) + |s s'| with parent s.
- Lazy Theta*: assume the line of sight when generating (offer parent(s) at once) and test it only when s' is
  expanded; if it fails, s' takes the best closed neighbour as its parent instead (`SetVertex`). One LOS test
  per expansion instead of one per generated neighbour; paths are slightly longer on average.

Both use the Euclidean heuristic (consistent), never reopen closed nodes and are not guaranteed optimal (the
parent is always a node of the same search tree; typically within 1-2 % of the exact `visgraph` optimum).
Moves: the 8 neighbours whose centres are free and which `los_exact` allows (a diagonal move is refused only
when both cells beside it are blocked: moving past a single obstacle vertex is touching it).

Metrics: `expanded` = nodes taken off the open list (the `expanded_mask` cells); `generated` = pushes,
decrease-keys included; `cost` = `length` = the Euclidean length of the polyline. `path` is the vertex list
(cell centres); `raw_path` the cells the polyline passes through (`geometry.polyline_cells`).
Steps: impassable steps are obstacles (`planning_grid`); passable ones are free with no crossing cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from numba import njit

from .base import GridPlanner, Search
from .geometry import los_exact, polyline_cells
from .open_list import new_open_list, pop, push
from .planning_grid import PlanningGrid
from .registry import register
from .search_kernel import N8_DX, N8_DY

REGISTERS_PLANNERS = True  # planners.registry imports this module to find its planners

OPEN, CLOSED = 1, 2


@dataclass(frozen=True)
class ThetaConfig:
    """Theta* has no parameters (Euclidean heuristic, `los_exact` line of sight)."""


@dataclass(frozen=True)
class LazyThetaConfig:
    """Lazy Theta* has no parameters (Euclidean heuristic, `los_exact` line of sight)."""


@njit(cache=True, inline="always")
def _move_ok(blocked, W, H, x, y, k) -> bool:
    """The move k (0..7, the kernel's order) from free cell (x, y) stays on the map, ends on a free cell
    and, if diagonal, does not squeeze between two blocked cells (what `los_exact` says of that segment)."""
    nx = x + N8_DX[k]
    ny = y + N8_DY[k]
    if nx < 0 or ny < 0 or nx >= W or ny >= H or blocked[ny, nx]:
        return False
    return not (k >= 4 and blocked[y, nx] and blocked[ny, x])


@njit(cache=True)
def _theta_star(blocked, sx, sy, gx, gy, lazy):
    """Theta* (lazy = False) or Lazy Theta* (lazy = True) from (sx, sy) to (gx, gy).
    Returns (found, parent, closed state, expanded, generated); parent[start] = start."""
    H, W = blocked.shape
    N = H * W
    state = np.zeros(N, np.uint8)
    g = np.empty(N, np.float64)
    parent = np.empty(N, np.int64)
    h, hk, pos, shift = new_open_list(N)
    s = sy * W + sx
    goal = gy * W + gx
    g[s] = 0.0
    parent[s] = s
    state[s] = OPEN
    size = push(h, hk, pos, shift, 0, 0, s, math.hypot(sx - gx, sy - gy), 0.0, False)
    seq = 1
    generated = 1
    expanded = 0
    found = False
    while size > 0:
        u, gu, size = pop(h, hk, pos, shift, size)
        state[u] |= CLOSED
        expanded += 1
        ux = u % W
        uy = u // W
        if lazy:  # SetVertex: check the assumed line of sight from the parent now
            p = parent[u]
            if p != u and not los_exact(blocked, float(p % W), float(p // W), float(ux), float(uy)):
                best = np.inf
                for k in range(8):
                    if _move_ok(blocked, W, H, ux, uy, k):
                        nb = (uy + N8_DY[k]) * W + ux + N8_DX[k]
                        if (state[nb] & CLOSED) != 0:
                            c = g[nb] + (1.0 if k < 4 else math.sqrt(2.0))
                            if c < best:
                                best = c
                                parent[u] = nb
                g[u] = best
                gu = best
        if u == goal:
            found = True
            break
        p = parent[u]
        px = p % W
        py = p // W
        for k in range(8):
            if not _move_ok(blocked, W, H, ux, uy, k):
                continue
            vx = ux + N8_DX[k]
            vy = uy + N8_DY[k]
            v = vy * W + vx
            sv = state[v]
            if (sv & CLOSED) != 0:
                continue
            # path 2 (through u's parent) if it sees v -- assumed by Lazy Theta*, tested by Theta*
            if p != u and (lazy or los_exact(blocked, float(px), float(py), float(vx), float(vy))):
                par = p
                ng = g[p] + math.hypot(vx - px, vy - py)
            else:  # path 1: the grid move itself
                par = u
                ng = gu + (1.0 if k < 4 else math.sqrt(2.0))
            if (sv & OPEN) != 0 and ng >= g[v]:
                continue
            g[v] = ng
            parent[v] = par
            size = push(
                h, hk, pos, shift, size, seq, v, ng + math.hypot(vx - gx, vy - gy), ng, (sv & OPEN) != 0
            )
            state[v] = sv | OPEN
            seq += 1
            generated += 1
    return found, parent, state, expanded, generated


def theta_path(blocked: np.ndarray, start, goal, lazy: bool):
    """(found, vertices float (k, 2), length, expanded, generated, closed mask [H, W])."""
    b = np.ascontiguousarray(blocked, dtype=np.bool_)
    H, W = b.shape
    found, parent, state, expanded, generated = _theta_star(
        b, int(start[0]), int(start[1]), int(goal[0]), int(goal[1]), bool(lazy)
    )
    closed = ((state & CLOSED) != 0).reshape(H, W)
    if not found:
        return False, np.zeros((0, 2)), math.inf, int(expanded), int(generated), closed
    node = int(goal[1]) * W + int(goal[0])
    nodes = [node]
    while parent[node] != node:
        node = int(parent[node])
        nodes.append(node)
    nodes.reverse()
    verts = np.array([[n % W, n // W] for n in nodes], dtype=np.float64)
    length = float(np.hypot(*np.diff(verts, axis=0).T).sum()) if len(verts) > 1 else 0.0
    return True, verts, length, int(expanded), int(generated), closed


def warm_up() -> None:
    """Compile (or load from numba's cache) Theta* and Lazy Theta* on a tiny map; see `planners.warmup`."""
    for lazy in (False, True):
        theta_path(np.zeros((2, 2), dtype=bool), (0, 0), (1, 1), lazy)


class _Theta(GridPlanner):
    lazy: ClassVar[bool] = False

    def search(self, pg: PlanningGrid, t0: float) -> Search:
        found, path, cost, expanded, generated, closed = theta_path(pg.blocked, pg.start, pg.goal, self.lazy)
        cells = polyline_cells(pg.blocked, path) if found else np.zeros((0, 2), np.int64)
        return Search(found, cells, cost, expanded, generated, closed, path=path)


@register("theta", ThetaConfig, "Theta* (Nash et al. 2007): any-angle A*, parent line of sight per neighbour")
class ThetaStar(_Theta):
    lazy = False


@register(
    "lazy-theta",
    LazyThetaConfig,
    "Lazy Theta* (Nash, Koenig & Tovey 2010): line of sight checked on expansion",
)
class LazyThetaStar(_Theta):
    lazy = True
