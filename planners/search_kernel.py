"""The grid best-first search kernel shared by Dijkstra, traditional A* and the improved A*.

This is the hot loop, compiled with numba (pure Python reaches ~0.2 M expansions/s; this reaches millions).
It is one function (`_astar`, driven by `run_search`): an indexed 4-ary heap of (f, g, push
number) entries over flat cell indices, one state byte per cell (blocked / open / closed) and a parent
array. The planner modules (`astar.py`, `improved.py`) build its inputs; nothing here knows about maps,
files or configs.

Speed notes (each measured against the C++ `pyastar2d` on MovingAI maps): no O(cells) initialisation of
`gcost` / `parent` per call (the state byte says where they are valid); a cell's G, parent and heap slot in
one 16-byte record (`run_search` passes strided views of it), so a relaxation touches one cache line, not
three (4-10 % faster per expansion in an interleaved A/B, issue 16); decrease-key instead of lazy
duplicates (no stale entries to pop); Floyd's bottom-up pop with branch-free comparisons; 32-byte heap
records aligned so a node's 4 children share two cache lines; unsigned indices in the hot loop (no
wrap-around fix-ups); bounds checks only for nodes on the grid's border.

Compile-time notes (issue 16: the first view waits for this kernel on a cold cache): no slice assignment
(numba compiles a shape-mismatch message, with `str` of the shapes, for each), no `np.sort`, no string
formatting; the heap helpers are ordinary kernels compiled once each and inlined by LLVM, not
``inline="always"`` (numba's IR inlining re-typed them at every call site); one specialisation of each:
`run_search` passes every array read-only and every scalar as a plain Python int / float / bool (a read-only
summed-area table from the map cache beside a writable dummy one had compiled the whole kernel twice), and
heap slots are always uint64 (a literal 0, an int32 and an int64 slot had compiled `_get` three extra
times).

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
- "expanded" counts nodes taken off the open list (the paper's "number of nodes"); "generated" counts pushes
  (an open cell's entry replaced with a lower G counts as a push, as it did with lazy duplicates).
- Ties on F break toward larger G, then toward the earlier push: deterministic.
- Closed nodes are never reopened (with w > 1 the result is then not guaranteed optimal; with an admissible,
  consistent heuristic and w = 1 it is optimal).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .map_cache import CACHE, FieldSpec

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


@njit(cache=True)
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


# Per-cell search state, one byte per cell: `blocked` bit set by the caller, the others by the search.
# A cell's `gcost` / `parent` are only meaningful once OPEN is set, so those arrays need no per-call init.
BLOCKED, CLOSED, OPEN = 1, 2, 4
# For the diagonal move k (4..7), the bits (in a mask of blocked orthogonal moves 0..3) of the two
# orthogonal neighbours it passes between: NE = E|N, NW = W|N, SW = W|S, SE = E|S.
N8_CORNER = np.array([0, 0, 0, 0, 0b0011, 0b0110, 0b1100, 0b1001], dtype=np.int64)


@njit(cache=True)
def _before(f1, g1, k1, f2, g2, k2):
    """Heap order: smaller F first; on equal F, larger G (deeper) first; then the earlier push (`k` is
    the push sequence number in the high bits, the cell in the low bits, so comparing `k` compares pushes).

    "Equal" allows TIE_EPS: sums of 1 and √2 taken in different orders differ in their last bits, and
    without the tolerance those float ties would be broken at random, which makes A* wander over whole
    plateaus of equal-cost paths (distinct true costs a + b√2 on maps below 10⁴ cells a side differ by
    more than 1e-5, far above TIE_EPS).

    Written without short-circuits (`&`, `|` on booleans), so it compiles to flag arithmetic instead of
    branches: in the heap's sift loops the outcome is a coin flip, and mispredicted branches were the
    largest cost of an expansion. Same truth table as the chain of `if`s it replaces."""
    f_less = f1 < f2 - TIE_EPS
    f_tie = not (f1 > f2 + TIE_EPS)
    g_more = g1 > g2 + TIE_EPS
    g_tie = not (g1 < g2 - TIE_EPS)
    return f_less | (f_tie & (g_more | (g_tie & (k1 < k2))))


# The open list is an indexed 4-ary heap. Entry i is the 32-byte record (f, g, key, unused) at float64
# offset 12 + 4i of one buffer `h`, `hk` being the same memory viewed as int64 (key = seq << shift | cell,
# so comparing keys compares push numbers); records 0..2 are unused so that the 4 children 4i+1..4i+4 of
# an entry fill two whole cache lines (the buffer starts on a 64-byte boundary). `pos[cell]` is the slot
# of an open cell's entry. Slots are unsigned integers: numba then knows they are not negative and drops
# the wrap-around fix-up (a[-1] = last) of every access, about a third of the instructions of a sift step.
_U0 = np.uint64(0)
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
_U4 = np.uint64(4)
_OFF = np.uint64(12)


@njit(cache=True)
def _get(h, hk, i):
    """The (f, g, key) of heap slot i."""
    r = _OFF + _U4 * np.uint64(i)
    return h[r], h[r + _U1], hk[r + _U2]


@njit(cache=True)
def _place(h, hk, pos, cell_mask, i, f, g, k):
    """Write the entry (f, g, k) at heap slot i."""
    i = np.uint64(i)
    r = _OFF + _U4 * i
    h[r] = f
    h[r + _U1] = g
    hk[r + _U2] = k
    pos[np.uint64(k & cell_mask)] = i


@njit(cache=True)
def _better(h, hk, i, j):
    """Slot i's entry comes before slot j's."""
    fi, gi, ki = _get(h, hk, i)
    fj, gj, kj = _get(h, hk, j)
    return _before(fi, gi, ki, fj, gj, kj)


@njit(cache=True)
def _best_child(h, hk, c):
    """The slot among the 4 children c..c+3 whose entry comes first (branch-free tournament; missing
    children are +inf sentinels, see `_sentinels`)."""
    a = c + np.uint64(_better(h, hk, c + _U1, c))
    b = c + _U2 + np.uint64(_better(h, hk, c + _U3, c + _U2))
    return b if _better(h, hk, b, a) else a


@njit(cache=True)
def _sentinels(h, n):
    """f = +inf in the 3 slots after the last of n entries, so the missing children of a slot are never
    chosen (the heap keeps room for them)."""
    r = _OFF + _U4 * np.uint64(n)
    h[r] = np.inf
    h[r + _U4] = np.inf
    h[r + _U4 + _U4] = np.inf


@njit(cache=True)
def _sift_up(h, hk, pos, cell_mask, i, f, g, k):
    """Place the entry (f, g, k) at hole i, moving parents down until its place is found."""
    i = np.uint64(i)
    while i > 0:
        p = (i - _U1) >> _U2
        fp, gp, kp = _get(h, hk, p)
        if _before(f, g, k, fp, gp, kp):
            _place(h, hk, pos, cell_mask, i, fp, gp, kp)
            i = p
        else:
            break
    _place(h, hk, pos, cell_mask, i, f, g, k)


@njit(cache=True)
def _sift_down(h, hk, pos, cell_mask, i, n, f, g, k):
    """Place the entry (f, g, k) at hole i of a heap of n entries, moving better children up."""
    i = np.uint64(i)
    n = np.uint64(n)
    _sentinels(h, n)
    while True:
        c = _U4 * i + _U1
        if c >= n:
            break
        c = _best_child(h, hk, c)
        fc, gc, kc = _get(h, hk, c)
        if _before(fc, gc, kc, f, g, k):
            _place(h, hk, pos, cell_mask, i, fc, gc, kc)
            i = c
        else:
            break
    _place(h, hk, pos, cell_mask, i, f, g, k)


@njit(cache=True)
def _pop_fill(h, hk, pos, cell_mask, n):
    """Refill the root after a pop; the heap now holds n entries and its former last entry sits at slot n.

    Floyd's bottom-up variant: the hole sinks to a leaf along the best child (branch-free comparisons,
    no test against the entry being placed), then that entry is sifted up from the leaf; it came from the
    bottom, so it rarely climbs far."""
    n = np.uint64(n)
    f, g, k = _get(h, hk, n)
    _sentinels(h, n)
    i = _U0
    c = _U1
    while c < n:
        c = _best_child(h, hk, c)
        fc, gc, kc = _get(h, hk, c)
        _place(h, hk, pos, cell_mask, i, fc, gc, kc)
        i = c
        c = _U4 * i + _U1
    _sift_up(h, hk, pos, cell_mask, i, f, g, k)


@njit(cache=True)
def _heap_buffer(cap):
    """A heap buffer for cap entries (plus the 3 unused records), starting on a 64-byte boundary."""
    size = 12 + 4 * cap
    raw = np.empty(size + 8, np.float64)
    skip = ((64 - raw.ctypes.data % 64) % 64) // 8
    return raw[skip : skip + size]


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


@njit(cache=True, error_model="numpy", nogil=True)
def _astar(
    state,  # uint8 [H*W] in/out: BLOCKED bits on entry; CLOSED / OPEN bits added by the search
    extra,  # float64 [H*W] (or empty: none): extra cost paid on entering a cell
    level,  # int64 [H*W] (or empty): region label, 0 = ground, k = k-th step region
    enter,  # float64 [H*W] (or empty): cost paid on entering a cell from another region (a crossing)
    jump_block,  # uint8 [H*W]: cells a ring move may not touch
    W,
    H,
    start,  # flat index
    goal,  # flat index
    heur,  # one of HEURISTICS' values
    corner_nocut,
    use_p_weight,  # Eq. 3's weight instead of 1
    sat,  # int64 [(H+1)*(W+1)] summed-area table of the obstacle mask used for P (Eq. 2)
    p_floor,
    adaptive,  # allow the ring moves where P is small
    th2,  # P below this -> 5x5 ring moves allowed
    th3,  # P below this -> 7x7 ring moves allowed
    ring_dx,
    ring_dy,
    ring_cost,
    ring_radius,  # 2 or 3 for each ring move
    ring_ptr,  # ring move m touches offsets ring_off[ring_ptr[m]:ring_ptr[m+1]]
    ring_offx,
    ring_offy,
    parent,  # int [H*W] out, valid where OPEN (no initialisation needed)
    gcost,  # float64 [H*W] out, valid where OPEN (no initialisation needed)
    pos,  # int32 [H*W] scratch: heap slot of each open cell (valid while OPEN and not CLOSED)
):
    """The search itself (arguments above; semantics in the module docstring).

    A cell reached again with a lower G has its heap entry replaced in place (decrease-key) rather than
    pushed again; the replacement takes a new push number, so the order of the pops, and the counts, are
    those of a heap of lazy duplicates (whose stale entries were skipped when popped)."""
    N = W * H
    use_extra = extra.shape[0] == N
    use_levels = level.shape[0] == N
    shift = 1
    while (1 << shift) < N:
        shift += 1
    cell_mask = (1 << shift) - 1
    cap = np.int64(4096)
    h = _heap_buffer(cap)
    hk = h.view(np.int64)
    gx = goal % W
    gy = goal // W
    sx = start % W
    sy = start // W
    gcost[start] = 0.0
    parent[start] = -1
    state[start] |= OPEN
    w0 = 1.0
    if use_p_weight:
        w0, _ = _p_weight(sat, W, sx, sy, gx, gy, p_floor)
    _place(
        h, hk, pos, cell_mask, _U0, w0 * _heuristic(heur, sx - gx, sy - gy), 0.0, np.int64(start)
    )  # push 0
    n = 1
    seq = 1
    generated = 1
    expanded = 0
    found = False
    nring = ring_dx.shape[0]
    uW = np.uint64(W)
    while n > 0:
        _, g_node, key = _get(h, hk, _U0)
        node = key & cell_mask
        n -= 1
        if n > 0:
            _pop_fill(h, hk, pos, cell_mask, n)
        unode = np.uint64(node)  # unsigned cell indices, as for heap slots: no wrap-around fix-ups
        state[unode] |= CLOSED
        expanded += 1
        if node == goal:
            found = True
            break
        x = np.int64(unode % uW)
        y = np.int64(unode // uW)
        interior = x > 0 and y > 0 and x < W - 1 and y < H - 1  # all 8 neighbours inside the grid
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
        blocked_orth = 0  # bit k set: the orthogonal neighbour k (E, N, W, S) is blocked or outside
        for k in range(n_moves):
            if k < 8:
                if k >= 4 and corner_nocut and (blocked_orth & N8_CORNER[k]) != 0:
                    continue  # the diagonal would cut a blocked corner (or leave the grid)
                dx = N8_DX[k]
                dy = N8_DY[k]
                nx = x + dx
                ny = y + dy
                if not interior and (nx < 0 or ny < 0 or nx >= W or ny >= H):
                    if k < 4:
                        blocked_orth |= 1 << k
                    continue
                nb = node + dy * W + dx
                ub = np.uint64(nb)
                s = state[ub]
                if k < 4:
                    step = 1.0
                    if (s & BLOCKED) != 0:
                        blocked_orth |= 1 << k
                else:
                    step = SQRT2
                if (s & (BLOCKED | CLOSED)) != 0:
                    continue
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
                ub = np.uint64(nb)
                s = state[ub]
                if (s & BLOCKED) != 0:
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
                if (s & CLOSED) != 0:
                    continue
                step = ring_cost[m]
            ng = g_node + step
            if use_extra:
                ng += extra[ub]
            if use_levels and level[ub] != level[unode]:
                ng += enter[ub]
            g_old = gcost[ub] if (s & OPEN) != 0 else np.inf
            if ng < g_old:
                state[ub] = s | OPEN
                gcost[ub] = ng
                parent[ub] = node
                w = 1.0
                if use_p_weight:
                    w, _ = _p_weight(sat, W, nx, ny, gx, gy, p_floor)
                f = ng + w * _heuristic(heur, nx - gx, ny - gy)
                if n + 4 >= cap:  # room for one more entry and the sentinels
                    cap *= 2
                    h2 = _heap_buffer(cap)
                    for q in range(12 + 4 * n):  # a loop, not a slice assignment: that one compiles a
                        h2[q] = h[q]  # shape-mismatch error message (1.7 s of numba's time, issue 16)
                    h = h2
                    hk = h2.view(np.int64)
                key = (seq << shift) | nb
                if (s & OPEN) == 0:
                    _sift_up(h, hk, pos, cell_mask, np.uint64(n), f, ng, key)
                    n += 1
                else:  # already in the heap: replace its entry (as if pushed anew) and restore the order
                    i = np.uint64(pos[ub])
                    fi, gi, ki = _get(h, hk, i)
                    if _before(f, ng, key, fi, gi, ki):
                        _sift_up(h, hk, pos, cell_mask, i, f, ng, key)
                    else:  # a G lower only by rounding: same F and G classes, later push, so it sinks
                        _sift_down(h, hk, pos, cell_mask, i, n, f, ng, key)
                seq += 1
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
    return summed_area_table_2d(mask).ravel()


def summed_area_table_2d(mask: np.ndarray) -> np.ndarray:
    """The (H+1) x (W+1) summed-area table of `mask`, not flattened."""
    H, W = mask.shape
    sat = np.zeros((H + 1, W + 1), dtype=np.int64)
    np.cumsum(mask, axis=0, dtype=np.int64, out=sat[1:, 1:])
    np.cumsum(sat[1:, 1:], axis=1, out=sat[1:, 1:])
    return sat


def update_summed_area_table(
    sat: np.ndarray, old: np.ndarray, new: np.ndarray, window: tuple[int, int, int, int]
) -> None:
    """Patch the 2-D summed-area table `sat` of `old` in place into that of `new`, where the two masks differ
    only inside `window` (y0, y1, x0, x1): with P the 2-D prefix sum of the change D in the window, every entry
    below and right of the window's corner gains P at its clamped position (O(the area below-right of the
    edit), no pass over the whole map)."""
    y0, y1, x0, x1 = window
    d = new[y0:y1, x0:x1].astype(np.int64) - old[y0:y1, x0:x1].astype(np.int64)
    P = np.cumsum(np.cumsum(d, axis=0), axis=1)
    sat[y0 + 1 : y1 + 1, x0 + 1 : x1 + 1] += P
    sat[y1 + 1 :, x0 + 1 : x1 + 1] += P[-1, :]
    sat[y0 + 1 : y1 + 1, x1 + 1 :] += P[:, -1:]
    sat[y1 + 1 :, x1 + 1 :] += P[-1, -1]


#: The summed-area table as a map-derived field (`planners.map_cache`): cached per map version.
SAT_FIELD = FieldSpec("summed_area_table", (), summed_area_table_2d, update=update_summed_area_table)


def _read_only(a: np.ndarray) -> np.ndarray:
    v = a.view()
    v.flags.writeable = False
    return v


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
    if H * W >= 1 << 30:
        raise ValueError("grid too large for the kernel's packed heap keys (at most 2**30 cells)")
    # the per-cell state starts as the blocked mask (a fresh copy: the search marks it up)
    if blocked.dtype == np.bool_:
        state = np.array(blocked, dtype=np.uint8, order="C").ravel()
    else:
        state = (np.ascontiguousarray(blocked, dtype=np.uint8) == 1).astype(np.uint8).ravel()
    # arrays that are absent (or all zero) are passed empty, and the kernel skips reading them
    ex = np.zeros(0) if extra is None else np.ascontiguousarray(extra, dtype=np.float64).ravel()
    if level is None or enter is None or not level.any():
        lv, en = np.zeros(0, np.int64), np.zeros(0)
    else:
        lv = np.ascontiguousarray(level, dtype=np.int64).ravel()
        en = np.ascontiguousarray(enter, dtype=np.float64).ravel()
    if not adaptive:
        jb = np.zeros(0, np.uint8)  # only ring moves read it
    elif jump_block is None:
        jb = (state & BLOCKED).astype(np.uint8)
    else:
        jb = np.ascontiguousarray(jump_block, dtype=np.uint8).ravel()
    need_sat = use_p_weight or adaptive
    if need_sat:
        mask = blocked if p_mask is None else p_mask
        sat = CACHE.get(SAT_FIELD, np.ascontiguousarray(mask, dtype=bool)).ravel()
    else:
        sat = np.zeros(1, np.int64)
    ring = RING if adaptive else NO_RING
    # read-only views of every input array: numba types a read-only array (the map cache's summed-area
    # table, a cached cost field) apart from a writable one, and each mix compiled a whole new kernel
    ex, lv, en, jb, sat = map(_read_only, (ex, lv, en, jb, sat))
    # valid only where the search reached (OPEN), which is all `trace_path` and the goal's cost read
    # one 16-byte record per cell (G, parent, heap slot), so relaxing a neighbour touches one cache line
    rec = np.empty(2 * H * W, np.float64)
    gcost = rec[0::2]
    parent = rec.view(np.int32)[2::4]
    pos = rec.view(np.int32)[3::4]
    # plain Python scalars of fixed types (a numpy int32 coordinate or an int flag would type, and compile,
    # another specialisation of the whole kernel)
    s = int(start[1]) * W + int(start[0])
    g = int(goal[1]) * W + int(goal[0])
    found, expanded, generated = _astar(
        state,
        ex,
        lv,
        en,
        jb,
        int(W),
        int(H),
        s,
        g,
        int(HEURISTICS[heuristic]),
        bool(corner_nocut),
        bool(use_p_weight),
        sat,
        float(p_floor),
        bool(adaptive),
        float(th2),
        float(th3),
        *ring,
        parent,
        gcost,
        pos,
    )
    if found:
        nodes = trace_path(parent, g)
        cells = np.stack([nodes % W, nodes // W], axis=1)
        cost = float(gcost[g])
    else:
        cells = np.zeros((0, 2), np.int64)
        cost = float("inf")
    closed = (state & CLOSED).astype(bool).reshape(H, W)
    return found, cells, cost, int(expanded), int(generated), closed


def warm_up() -> None:
    """Compile (or load from numba's cache) the search kernel with the argument types `run_search` passes
    (both the plain and the adaptive variant); see `planners.warmup`."""
    b = np.zeros((4, 4), bool)
    b[1, 1] = True
    level = np.zeros((4, 4), np.int64)
    level[3, 0] = 1
    for adaptive in (False, True):
        run_search(
            b,
            (0, 0),
            (3, 3),
            heuristic="euclidean",
            corner_nocut=True,
            extra=np.zeros((4, 4)),
            level=level,
            enter=np.where(level > 0, 0.5, 0.0),
            use_p_weight=adaptive,
            p_floor=0.1,
            adaptive=adaptive,
            th2=0.5,
            th3=0.1,
        )
