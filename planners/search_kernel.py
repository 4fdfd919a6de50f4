"""The grid best-first search kernel shared by Dijkstra, traditional A* and the improved A*.

This is the hot loop, compiled with numba (pure Python reaches ~0.2 M expansions/s; this reaches millions).
It is one readable function: a binary heap of (f, -g, sequence) keys over flat cell indices, a closed set,
and a parent array. The planner modules (`astar.py`, `improved.py`) build its inputs; nothing here knows
about maps, files or configs.

Search semantics
----------------
- Moves: the 8 neighbours (costs 1 and √2) and, where the adaptive neighbourhood allows it (Eq. 2 of the
  paper, see `improved.py`), the "ring" moves of a 5×5 / 7×7 neighbourhood, each with Euclidean cost. A ring
  move is allowed only if none of the cells whose closed square its segment touches is in `jump_block`
  (a precomputed per-move list of cell offsets), so a long move never cuts or grazes an obstacle.
- `corner`: 0 = allow (a diagonal step needs only its target free), 1 = nocut (both orthogonal neighbours
  free too: MovingAI's rule and the paper's "no diagonal corner-crossing").
- Cost of a move = its Euclidean length + `extra[target]` (the repulsive field of the improved A*; 0
  elsewhere) + `enter[target]` when the move enters another region (`level`): the crossing cost of a step,
  paid once when the robot climbs onto it, not for every cell of its top.
- F = G + w·H, where w = 1 (traditional) or w = 1 − ln P (Eq. 3), P = N / ((|Δx|+1)(|Δy|+1)) (Eq. 2) over the
  rectangle spanned by the node and the goal, counted in O(1) from a summed-area table, floored at `p_floor`.
- "expanded" counts nodes taken off the open list (the paper's "number of nodes"); "generated" counts pushes.
- Ties on F break toward larger G, then toward the earlier push: deterministic.
- Closed nodes are never reopened (with w > 1 the result is then not guaranteed optimal; with an admissible,
  consistent heuristic and w = 1 it is optimal).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

HEUR_EUCLIDEAN, HEUR_MANHATTAN, HEUR_CHEBYSHEV, HEUR_OCTILE, HEUR_ZERO = 0, 1, 2, 3, 4
HEURISTICS = {
    "euclidean": HEUR_EUCLIDEAN,
    "manhattan": HEUR_MANHATTAN,
    "chebyshev": HEUR_CHEBYSHEV,
    "octile": HEUR_OCTILE,
    "zero": HEUR_ZERO,
}

SQRT2 = math.sqrt(2.0)
TIE_EPS = 1e-9

# The 8-neighbourhood, in a fixed order (E, N, W, S, NE, NW, SW, SE) so results are deterministic.
N8_DX = np.array([1, 0, -1, 0, 1, -1, -1, 1], dtype=np.int64)
N8_DY = np.array([0, 1, 0, -1, 1, 1, -1, -1], dtype=np.int64)


@njit(cache=True, inline="always")
def _heuristic(kind: int, dx: float, dy: float) -> float:
    dx = abs(dx)
    dy = abs(dy)
    if kind == 0:
        return math.sqrt(dx * dx + dy * dy)
    if kind == 1:
        return dx + dy
    if kind == 2:
        return max(dx, dy)
    if kind == 3:
        return max(dx, dy) + (SQRT2 - 1.0) * min(dx, dy)
    return 0.0


@njit(cache=True, inline="always")
def _before(f1, g1, s1, f2, g2, s2) -> bool:
    """Heap order: smaller F first; on equal F, larger G (deeper) first; then the earlier push.

    "Equal" allows TIE_EPS: sums of 1 and √2 taken in different orders differ in their last bits, and
    without the tolerance those float ties would be broken at random, which makes A* wander over whole
    plateaus of equal-cost paths (distinct true costs a + b√2 on maps below 10⁴ cells a side differ by
    more than 1e-5, far above TIE_EPS)."""
    if f1 < f2 - TIE_EPS:
        return True
    if f1 > f2 + TIE_EPS:
        return False
    if g1 > g2 + TIE_EPS:
        return True
    if g1 < g2 - TIE_EPS:
        return False
    return s1 < s2


@njit(cache=True)
def _sift_up(hf, hg, hs, hn, i):
    # "hole" insertion: parents move down until the new entry's place is found, then it is written once
    f, g, s, nd = hf[i], hg[i], hs[i], hn[i]
    while i > 0:
        p = (i - 1) >> 1
        if _before(f, g, s, hf[p], hg[p], hs[p]):
            hf[i] = hf[p]
            hg[i] = hg[p]
            hs[i] = hs[p]
            hn[i] = hn[p]
            i = p
        else:
            break
    hf[i] = f
    hg[i] = g
    hs[i] = s
    hn[i] = nd


@njit(cache=True)
def _sift_down(hf, hg, hs, hn, i, n):
    f, g, s, nd = hf[i], hg[i], hs[i], hn[i]
    while True:
        l = 2 * i + 1
        if l >= n:
            break
        m = l
        r = l + 1
        if r < n and _before(hf[r], hg[r], hs[r], hf[l], hg[l], hs[l]):
            m = r
        if _before(hf[m], hg[m], hs[m], f, g, s):
            hf[i] = hf[m]
            hg[i] = hg[m]
            hs[i] = hs[m]
            hn[i] = hn[m]
            i = m
        else:
            break
    hf[i] = f
    hg[i] = g
    hs[i] = s
    hn[i] = nd


@njit(cache=True)
def _p_weight(sat, W, x, y, gx, gy, p_floor):
    """Eq. 3's weight 1 − ln P, with P of Eq. 2 from the summed-area table `sat` ((H+1) x (W+1), flat)."""
    x0 = min(x, gx)
    x1 = max(x, gx) + 1
    y0 = min(y, gy)
    y1 = max(y, gy) + 1
    W1 = W + 1
    n = sat[y1 * W1 + x1] - sat[y0 * W1 + x1] - sat[y1 * W1 + x0] + sat[y0 * W1 + x0]
    p = n / ((x1 - x0) * (y1 - y0))
    if p < p_floor:
        p = p_floor
    return 1.0 - math.log(p), p


@njit(cache=True)
def search(
    blocked,  # uint8 [H*W]: 1 = cannot be entered
    extra,  # float64 [H*W]: extra cost paid on entering a cell
    level,  # int64 [H*W]: region label (0 = ground, k = k-th step region)
    enter,  # float64 [H*W]: cost paid on entering a cell from a cell of another region (a crossing)
    jump_block,  # uint8 [H*W]: cells a ring move may not touch
    W,
    H,
    start,
    goal,
    heur,
    corner_nocut,
    use_p_weight,
    sat,  # int64 [(H+1)*(W+1)] summed-area table of the obstacle mask used for P
    p_floor,
    adaptive,
    th2,  # P below this -> 5x5 ring moves allowed
    th3,  # P below this -> 7x7 ring moves allowed
    ring_dx,
    ring_dy,
    ring_cost,
    ring_radius,  # 2 or 3 for each ring move
    ring_ptr,  # ring move m touches offsets ring_off[ring_ptr[m]:ring_ptr[m+1]]
    ring_offx,
    ring_offy,
    parent,  # int64 [H*W] out
    gcost,  # float64 [H*W] out
    closed,  # uint8 [H*W] out (expanded mask)
):
    N = W * H
    use_extra = extra.shape[0] == N
    use_levels = level.shape[0] == N
    for i in range(N):
        parent[i] = -1
        gcost[i] = np.inf
        closed[i] = 0
    cap = 1024
    hf = np.empty(cap, np.float64)
    hg = np.empty(cap, np.float64)
    hs = np.empty(cap, np.int64)
    hn = np.empty(cap, np.int64)
    n = 0
    seq = 0
    gx = goal % W
    gy = goal // W
    sx = start % W
    sy = start // W
    gcost[start] = 0.0
    w0 = 1.0
    if use_p_weight:
        w0, _ = _p_weight(sat, W, sx, sy, gx, gy, p_floor)
    hf[0] = w0 * _heuristic(heur, sx - gx, sy - gy)
    hg[0] = 0.0
    hs[0] = 0
    hn[0] = start
    n = 1
    seq = 1
    generated = 1
    expanded = 0
    found = False
    nring = ring_dx.shape[0]
    while n > 0:
        node = hn[0]
        g_node = hg[0]
        n -= 1
        if n > 0:
            hf[0] = hf[n]
            hg[0] = hg[n]
            hs[0] = hs[n]
            hn[0] = hn[n]
            _sift_down(hf, hg, hs, hn, 0, n)
        if closed[node] == 1 or g_node > gcost[node]:
            continue
        closed[node] = 1
        expanded += 1
        if node == goal:
            found = True
            break
        x = node % W
        y = node // W
        p_here = 1.0
        if use_p_weight or adaptive:
            _, p_here = _p_weight(sat, W, x, y, gx, gy, 0.0)
        radius = 1
        if adaptive:
            if p_here < th3:
                radius = 3
            elif p_here < th2:
                radius = 2
        n_moves = 8
        if radius > 1:
            n_moves = 8 + nring
        for k in range(n_moves):
            if k < 8:
                dx = N8_DX[k]
                dy = N8_DY[k]
                nx = x + dx
                ny = y + dy
                if nx < 0 or ny < 0 or nx >= W or ny >= H:
                    continue
                nb = ny * W + nx
                if blocked[nb] == 1:
                    continue
                if dx != 0 and dy != 0:
                    if corner_nocut and (blocked[y * W + nx] == 1 or blocked[ny * W + x] == 1):
                        continue
                    step = SQRT2
                else:
                    step = 1.0
            else:
                m = k - 8
                if ring_radius[m] > radius:
                    continue
                dx = ring_dx[m]
                dy = ring_dy[m]
                nx = x + dx
                ny = y + dy
                if nx < 0 or ny < 0 or nx >= W or ny >= H:
                    continue
                nb = ny * W + nx
                if blocked[nb] == 1:
                    continue
                ok = True
                for q in range(ring_ptr[m], ring_ptr[m + 1]):
                    cx = x + ring_offx[q]
                    cy = y + ring_offy[q]
                    if cx < 0 or cy < 0 or cx >= W or cy >= H:
                        continue
                    if jump_block[cy * W + cx] == 1:
                        ok = False
                        break
                if not ok:
                    continue
                step = ring_cost[m]
            if closed[nb] == 1:
                continue
            ng = g_node + step
            if use_extra:
                ng += extra[nb]
            if use_levels and level[nb] != level[node]:
                ng += enter[nb]
            if ng < gcost[nb]:
                gcost[nb] = ng
                parent[nb] = node
                w = 1.0
                if use_p_weight:
                    w, _ = _p_weight(sat, W, nx, ny, gx, gy, p_floor)
                f = ng + w * _heuristic(heur, nx - gx, ny - gy)
                if n == cap:
                    cap *= 2
                    hf2 = np.empty(cap, np.float64)
                    hg2 = np.empty(cap, np.float64)
                    hs2 = np.empty(cap, np.int64)
                    hn2 = np.empty(cap, np.int64)
                    hf2[:n] = hf[:n]
                    hg2[:n] = hg[:n]
                    hs2[:n] = hs[:n]
                    hn2[:n] = hn[:n]
                    hf, hg, hs, hn = hf2, hg2, hs2, hn2
                hf[n] = f
                hg[n] = ng
                hs[n] = seq
                hn[n] = nb
                seq += 1
                _sift_up(hf, hg, hs, hn, n)
                n += 1
                generated += 1
    return found, expanded, generated


@njit(cache=True)
def trace_path(parent, goal):
    """The node sequence start..goal from the parent array (flat indices)."""
    length = 1
    cur = goal
    while parent[cur] != -1:
        cur = parent[cur]
        length += 1
    out = np.empty(length, np.int64)
    cur = goal
    for i in range(length - 1, -1, -1):
        out[i] = cur
        cur = parent[cur]
    return out


# ------------------------------------------------------------------------------------------ ring moves
def _touched_offsets(dx: int, dy: int) -> list[tuple[int, int]]:
    """Cells (offsets from the start cell) whose closed unit square the segment (0,0)->(dx,dy) touches,
    excluding the start and target cells. Exact, in integer arithmetic: the segment touches the closed
    square of cell (cx, cy) iff its distance to that square is 0, which we test on a fine rational grid of
    the segment's own crossing points (the segment is piecewise inside a finite set of squares)."""
    from fractions import Fraction

    touched: set[tuple[int, int]] = set()
    ts = {Fraction(0), Fraction(1)}
    for k in range(min(0, dx) - 1, max(0, dx) + 2):
        if dx != 0:
            t = (Fraction(2 * k + 1, 2)) / dx
            if 0 <= t <= 1:
                ts.add(t)
    for k in range(min(0, dy) - 1, max(0, dy) + 2):
        if dy != 0:
            t = (Fraction(2 * k + 1, 2)) / dy
            if 0 <= t <= 1:
                ts.add(t)
    tl = sorted(ts)
    pts = list(tl) + [(a + b) / 2 for a, b in zip(tl, tl[1:])]
    for t in pts:
        px, py = t * dx, t * dy
        # every cell whose closed square contains (px, py)
        xs = {int((px + Fraction(1, 2)).__floor__()), int((px - Fraction(1, 2)).__ceil__())}
        ys = {int((py + Fraction(1, 2)).__floor__()), int((py - Fraction(1, 2)).__ceil__())}
        for cx in xs:
            for cy in ys:
                if abs(px - cx) <= Fraction(1, 2) and abs(py - cy) <= Fraction(1, 2):
                    touched.add((cx, cy))
    touched.discard((0, 0))
    touched.discard((dx, dy))
    return sorted(touched)


def _build_ring_tables():
    moves = []
    for r in (2, 3):
        for dy in range(-r, r + 1):
            for dx in range(-r, r + 1):
                if max(abs(dx), abs(dy)) == r:
                    moves.append((r, dx, dy))
    # deterministic order: by radius, then angle
    moves.sort(key=lambda m: (m[0], math.atan2(m[2], m[1]) % (2 * math.pi)))
    rdx, rdy, rcost, rrad, ptr, offx, offy = [], [], [], [], [0], [], []
    for r, dx, dy in moves:
        offs = _touched_offsets(dx, dy)
        rdx.append(dx)
        rdy.append(dy)
        rcost.append(math.hypot(dx, dy))
        rrad.append(r)
        for ox, oy in offs:
            offx.append(ox)
            offy.append(oy)
        ptr.append(len(offx))
    i64 = np.int64
    return (
        np.array(rdx, i64),
        np.array(rdy, i64),
        np.array(rcost, np.float64),
        np.array(rrad, i64),
        np.array(ptr, i64),
        np.array(offx, i64),
        np.array(offy, i64),
    )


RING = _build_ring_tables()
_E = np.zeros(0, np.int64)
NO_RING = (_E, _E, np.zeros(0, np.float64), _E, np.zeros(1, np.int64), _E, _E)


def summed_area_table(mask: np.ndarray) -> np.ndarray:
    """(H+1) x (W+1) int64 summed-area table, flattened: sat[y, x] = count of mask[:y, :x]."""
    H, W = mask.shape
    sat = np.zeros((H + 1, W + 1), dtype=np.int64)
    sat[1:, 1:] = np.cumsum(np.cumsum(mask.astype(np.int64), axis=0), axis=1)
    return sat.ravel()


def run_search(
    blocked: np.ndarray,
    start: tuple[int, int],
    goal: tuple[int, int],
    *,
    heuristic: str,
    corner_nocut: bool,
    extra: np.ndarray | None = None,
    level: np.ndarray | None = None,
    enter: np.ndarray | None = None,
    p_mask: np.ndarray | None = None,
    p_floor: float = 1.0,
    use_p_weight: bool = False,
    adaptive: bool = False,
    th2: float = 0.0,
    th3: float = 0.0,
    jump_block: np.ndarray | None = None,
):
    """Run the kernel on a blocked mask ([H, W] bool, indexed [y, x]). Returns
    (found, cells (m, 2) int [x, y], cost, expanded, generated, closed mask [H, W] bool)."""
    H, W = blocked.shape
    b = np.ascontiguousarray(blocked, dtype=np.uint8).ravel()
    # arrays that are absent (or all zero) are passed empty, and the kernel skips reading them
    ex = np.zeros(0) if extra is None else np.ascontiguousarray(extra, dtype=np.float64).ravel()
    if level is None or enter is None or not level.any():
        lv, en = np.zeros(0, np.int64), np.zeros(0)
    else:
        lv = np.ascontiguousarray(level, dtype=np.int64).ravel()
        en = np.ascontiguousarray(enter, dtype=np.float64).ravel()
    jb = b if jump_block is None else np.ascontiguousarray(jump_block, dtype=np.uint8).ravel()
    need_sat = use_p_weight or adaptive
    sat = summed_area_table(blocked if p_mask is None else p_mask) if need_sat else np.zeros(1, np.int64)
    ring = RING if adaptive else NO_RING
    parent = np.empty(H * W, np.int64)
    gcost = np.empty(H * W, np.float64)
    closed = np.empty(H * W, np.uint8)
    s = start[1] * W + start[0]
    g = goal[1] * W + goal[0]
    found, expanded, generated = search(
        b,
        ex,
        lv,
        en,
        jb,
        W,
        H,
        s,
        g,
        HEURISTICS[heuristic],
        corner_nocut,
        use_p_weight,
        sat,
        p_floor,
        adaptive,
        th2,
        th3,
        *ring,
        parent,
        gcost,
        closed,
    )
    if found:
        nodes = trace_path(parent, g)
        cells = np.stack([nodes % W, nodes // W], axis=1)
        cost = float(gcost[g])
    else:
        cells = np.zeros((0, 2), np.int64)
        cost = float("inf")
    return found, cells, cost, int(expanded), int(generated), closed.reshape(H, W).astype(bool)


_COMPILED = False


def ensure_compiled() -> None:
    """Compile (or load from numba's cache) every kernel variant once, so planners' `time_ms` measures the
    search and not the JIT. Cheap after the first call in a process; the dashboard runs it in a thread."""
    global _COMPILED
    if _COMPILED:
        return
    from .geometry import los_clear, los_exact, path_clearance

    b = np.zeros((4, 4), bool)
    b[1, 1] = True
    for adaptive in (False, True):
        run_search(
            b,
            (0, 0),
            (3, 3),
            heuristic="euclidean",
            corner_nocut=True,
            extra=np.zeros((4, 4)),
            use_p_weight=adaptive,
            p_floor=0.1,
            adaptive=adaptive,
            th2=0.5,
            th3=0.1,
        )
    los_exact(b, 0.0, 0.0, 3.0, 3.0)
    los_clear(b, 0.0, 0.0, 3.0, 3.0, 0.0)
    path_clearance(b, np.array([[0.0, 0.0], [3.0, 3.0]]))
    from .smoothing import smooth

    cells = np.array([[0, 0], [0, 1], [0, 2], [1, 3], [2, 3], [3, 3]])
    for clearance in (0.0, 0.05):
        smooth(cells, b, clearance=clearance, refine_passes=1, corridor=2)
    _COMPILED = True
