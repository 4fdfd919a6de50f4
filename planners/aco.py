"""Ant colony optimisation on the 8-connected grid: `aco` and the hybrid `aco-ga`.

`aco` is the Ant System of Dorigo, Maniezzo & Colorni (1996), "Ant system: optimization by a colony of
cooperating agents" (IEEE SMC-B 26(1)), in the form most grid path-planning papers use:

- each of `ants` ants walks from the start cell; from cell i it moves to a free neighbour j that is not on
  its tabu list (the cells it has visited) with probability ∝ τ_ij^α · η_j^β, where τ_ij is the pheromone
  on the move i → j and η_j = 1 / d(j, goal) (Euclidean distance from j's centre to the goal centre,
  floored at `_ETA_FLOOR` = 0.01 so the goal itself gets η = 100);
- dead ends: with `dead_end = die` (the common form) an ant with no admissible move is discarded; with
  `backtrack` it steps back to the previous cell, which stays tabu, and carries on (a depth-first walk);
  an ant also stops after `max_steps` moves;
- after all ants of an iteration have walked: evaporation τ ← (1 − ρ) τ on every move, then every ant that
  reached the goal deposits Q / L_k on each move of its path (L_k its length; Ant System: all ants deposit,
  no elitism, no τ bounds). The initial pheromone is τ0 on every move.
- the answer is the shortest path any ant found in `iterations` iterations.

`aco-ga` is ACO whose ant paths a genetic algorithm refines each iteration before they deposit pheromone,
the usual structure of the ACO+GA hybrids in grid path planning (ants build paths, the GA recombines and
mutates them, the refined paths feed the pheromone back). The operators are our composition of the common
ones. The population is the iteration's successful ant paths plus the best path so far; each of
`ga_generations` generations breeds as many children as there are members:

- selection: binary tournaments on path length;
- crossover (probability `crossover_rate`): at a cell common to both parents (start and goal excluded),
  chosen uniformly: child = parent A up to that cell + parent B from it; loops are cut out;
- mutation (probability `mutation_rate`): two cells of the child chosen uniformly; the sub-path between them
  is replaced by the 8-connected straight line (Bresenham) when every move of the line is allowed and it is
  shorter (a shortcut); loops are cut out;
- (μ + λ) survival: the best of parents ∪ children, as many as there were members, go on (elitism).

By default (`ga_feedback = false`) the ants lay their own pheromone and the GA draws from its own random
stream (spawned from the seed), so the colony walks exactly as `aco` with the same seed and the hybrid's
answer is never longer than `aco`'s. With `ga_feedback = true` the refined population — the best path so
far included, so the deposit is elitist — lays the pheromone instead (the GA's work feeds back into the
colony); on random maps that converged earlier and gave longer paths (docs/global_planning.md).

Moves obey `los_exact` between adjacent cell centres (`stochastic_common.move_table`; `corner = nocut`
forbids passing an obstacle vertex diagonally too). Passable steps are free cells (no crossing cost).
Every random number comes from `np.random.default_rng(seed)`: the Generator itself is handed to the numba
kernels (numba shares its state), so runs are reproducible.

Reported: `path` = `raw_path` (as floats) = the best cell sequence; `expanded` = ant moves (backtracking
steps included) over all ants and iterations, <= ants × iterations × max_steps; `generated` = candidate
moves weighed by the ants (admissible non-tabu neighbours summed over their decisions); the GA's work is
counted in neither (only in `time_ms`); `expanded_mask` = the cells some ant visited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import GridPlanner, Search
from .params import param
from .planning_grid import PlanningGrid
from .registry import register
from .stochastic_common import DIRS, move_table

REGISTERS_PLANNERS = True  # planners.registry imports this module to find its planners

_ETA_FLOOR = 0.01  # distance floor of η = 1/d: the goal cell gets η = 100
_DIR_INDEX = np.full((3, 3), -1, np.int64)
for _d, (_dx, _dy) in enumerate(DIRS):
    _DIR_INDEX[_dy + 1, _dx + 1] = _d


def _seed_param():
    return param(0, lo=0, hi=2**32 - 1, source="our choice", help="seed of np.random.default_rng")


@dataclass(frozen=True)
class ACOConfig:
    seed: int = _seed_param()
    ants: int = param(
        50, lo=1, hi=10_000, source="our choice (grid ACO papers use 20–100)", help="ants per iteration"
    )
    iterations: int = param(
        100, lo=1, hi=100_000, source="our choice (grid ACO papers use 50–200)", help="iterations"
    )
    alpha: float = param(
        1.0,
        lo=0.0,
        hi=10.0,
        step=0.1,
        source="Dorigo et al. (1996): α = 1",
        help="pheromone exponent α",
    )
    beta: float = param(
        7.0,
        lo=0.0,
        hi=20.0,
        step=0.5,
        source="our choice: grid ACO papers use β = 5–7 (Dorigo et al. 1996: 5 for the TSP)",
        help="heuristic exponent β of η = 1/d(j, goal)",
    )
    rho: float = param(
        0.3,
        lo=0.0,
        hi=1.0,
        step=0.05,
        source="our choice (grid ACO papers use 0.1–0.5)",
        help="evaporation rate ρ",
    )
    q: float = param(
        1.0,
        lo=0.0,
        hi=1e6,
        unit="grid units",
        source="our choice: Q = 1 with τ0 = 1",
        help="deposit constant Q (an ant deposits Q/L on each move of its path)",
    )
    tau0: float = param(1.0, lo=1e-12, hi=1e6, source="our choice", help="initial pheromone τ0 on every move")
    dead_end: str = param(
        "backtrack",
        choices=("backtrack", "die"),
        source="our choice: with `die`, 3 of 10 connected 30×30 random maps at density 0.35 got no path",
        help="an ant with no admissible move steps back (backtrack) or is discarded (die)",
    )
    max_steps: int = param(
        0,
        lo=0,
        hi=100_000_000,
        unit="moves",
        source="our choice: 0 = 2 × free cells, enough for a full depth-first walk",
        help="moves per ant (0: automatic)",
    )
    corner: str = param(
        "exact",
        choices=("exact", "nocut"),
        source="the issue's rule (los_exact between centres)",
        help="exact: diagonal moves may pass one obstacle vertex, never squeeze; nocut: no vertex at all",
    )


@dataclass(frozen=True)
class ACOGAConfig(ACOConfig):
    ga_generations: int = param(
        10, lo=0, hi=10_000, source="our choice", help="GA generations run on each iteration's ant paths"
    )
    crossover_rate: float = param(
        0.8, lo=0.0, hi=1.0, step=0.05, source="our choice (common: 0.6–0.9)", help="crossover probability"
    )
    mutation_rate: float = param(
        0.3,
        lo=0.0,
        hi=1.0,
        step=0.05,
        source="our choice",
        help="probability that a child gets a shortcut mutation",
    )
    ga_feedback: bool = param(
        False,
        source="our choice: on 20 random 24×24 maps (density 0.2) length/optimum 1.040 without, 1.049 with",
        help="the GA-refined paths (with the best so far) lay the pheromone instead of the ants' own",
    )


# --------------------------------------------------------------------------------------------- kernels
@njit(cache=True)
def _walk(
    valid,
    dirs,
    tau,
    eta_b,
    alpha,
    s,
    g,
    rng,
    n_ants,
    max_steps,
    backtrack,
    paths,
    plen,
    lengths,
    stamp,
    stamp_base,
    visit_mask,
):
    """One iteration's ants (random numbers from the Generator `rng`). Returns (moves, candidates)."""
    W = valid.shape[1]
    moves = 0
    cands = 0
    cand_d = np.empty(8, np.int64)
    cand_w = np.empty(8, np.float64)
    for a in range(n_ants):
        sid = stamp_base + a + 1
        cur = s
        paths[a, 0] = s
        m = 1
        stamp[s] = sid
        visit_mask[s] = True
        steps = 0
        alive = True
        while cur != g:
            if steps >= max_steps:
                alive = False
                break
            cx = cur % W
            cy = cur // W
            k = 0
            tot = 0.0
            for d in range(8):
                if not valid[cy, cx, d]:
                    continue
                nb = (cy + dirs[d, 1]) * W + cx + dirs[d, 0]
                if stamp[nb] == sid:
                    continue
                t = tau[cur, d]
                w = (t if alpha == 1.0 else t**alpha) * eta_b[nb]
                cand_d[k] = d
                cand_w[k] = w
                tot += w
                k += 1
            cands += k
            if k == 0:
                if backtrack and m > 1:
                    m -= 1
                    cur = paths[a, m - 1]
                    steps += 1
                    moves += 1
                    continue
                alive = False
                break
            pick = cand_d[k - 1]
            if tot > 0.0:
                r = rng.random() * tot
                acc = 0.0
                for i in range(k):
                    acc += cand_w[i]
                    if r < acc:
                        pick = cand_d[i]
                        break
            else:  # every weight underflowed: uniform choice
                pick = cand_d[min(int(rng.random() * k), k - 1)]
            cur = (cy + dirs[pick, 1]) * W + cx + dirs[pick, 0]
            stamp[cur] = sid
            visit_mask[cur] = True
            paths[a, m] = cur
            m += 1
            steps += 1
            moves += 1
        plen[a] = m
        if alive:
            L = 0.0
            for i in range(m - 1):
                dx = paths[a, i + 1] % W - paths[a, i] % W
                dy = paths[a, i + 1] // W - paths[a, i] // W
                L += math.sqrt(dx * dx + dy * dy)
            lengths[a] = L
        else:
            lengths[a] = math.inf
    return moves, cands


@njit(cache=True)
def _deposit(tau, dir_index, paths, plen, lengths, q, rho, W):
    """Ant System update: evaporate every move, then each successful path deposits q / L on its moves."""
    tau *= 1.0 - rho
    for a in range(paths.shape[0]):
        L = lengths[a]
        if not math.isfinite(L) or L <= 0.0:
            continue
        dep = q / L
        for i in range(plen[a] - 1):
            c = paths[a, i]
            n = paths[a, i + 1]
            d = dir_index[n // W - c // W + 1, n % W - c % W + 1]
            tau[c, d] += dep


@njit(cache=True)
def _path_len(p, m, W) -> float:
    L = 0.0
    for i in range(m - 1):
        dx = p[i + 1] % W - p[i] % W
        dy = p[i + 1] // W - p[i] // W
        L += math.sqrt(dx * dx + dy * dy)
    return L


@njit(cache=True)
def _cut_loops(p, m, pos, stamp, sid):
    """Remove loops in place: when a cell recurs, drop everything after its first visit. Returns the new
    length. `stamp`/`pos` are scratch arrays; `sid` must not be in use in `stamp`."""
    out = 0
    for i in range(m):
        c = p[i]
        if stamp[c] == sid:
            k = pos[c]
            for t in range(k + 1, out):
                stamp[p[t]] = 0
            out = k + 1
            continue
        stamp[c] = sid
        pos[c] = out
        p[out] = c
        out += 1
    return out


@njit(cache=True)
def _shortcut(child, m, i, j, valid, dirs, dir_index, W, buf):
    """Replace child[i..j] by the Bresenham line between its ends if every move is allowed and it is shorter.
    Returns the new length of the child."""
    a = child[i]
    b = child[j]
    x0 = a % W
    y0 = a // W
    x1 = b % W
    y1 = b // W
    dx = abs(x1 - x0)
    dy = abs(y1 - y0)
    sx = 1 if x1 > x0 else -1
    sy = 1 if y1 > y0 else -1
    err = dx - dy
    x = x0
    y = y0
    k = 0
    buf[k] = a
    k += 1
    new_len = 0.0
    while x != x1 or y != y1:
        e2 = 2 * err
        mx = 0
        my = 0
        if e2 > -dy:
            err -= dy
            mx = sx
        if e2 < dx:
            err += dx
            my = sy
        d = dir_index[my + 1, mx + 1]
        if not valid[y, x, d]:
            return m
        x += mx
        y += my
        buf[k] = y * W + x
        k += 1
        new_len += math.sqrt(float(mx * mx + my * my))
    old_len = 0.0
    for t in range(i, j):
        ddx = child[t + 1] % W - child[t] % W
        ddy = child[t + 1] // W - child[t] // W
        old_len += math.sqrt(float(ddx * ddx + ddy * ddy))
    if new_len >= old_len - 1e-9:
        return m
    # splice child[:i] + buf[:k] + child[j+1:m]; k <= j - i + 1 (a line takes the fewest moves), so copying
    # forward never overwrites a cell still to be copied
    tail = m - (j + 1)
    for t in range(k):
        child[i + t] = buf[t]
    for t in range(tail):
        child[i + k + t] = child[j + 1 + t]
    return i + k + tail


@njit(cache=True)
def _ga(pop, plen, lengths, n_pop, valid, dirs, dir_index, W, rng, gens, pc, pm, stamp, pos, sid, buf):
    """(μ+λ) GA on the cell paths pop[:n_pop] (in place), `gens` generations, draws from the Generator `rng`.
    Returns the stamp id in use."""
    L = pop.shape[1]
    kids = np.empty(
        (n_pop, 2 * L), pop.dtype
    )  # a crossover child may hold two parents' worth before loops go
    klen = np.empty(n_pop, np.int64)
    kl = np.empty(n_pop, np.float64)
    for _ in range(gens):
        for c in range(n_pop):
            r = rng.random(9)
            i1 = min(int(r[0] * n_pop), n_pop - 1)
            i2 = min(int(r[1] * n_pop), n_pop - 1)
            pa = i1 if lengths[i1] <= lengths[i2] else i2
            i1 = min(int(r[2] * n_pop), n_pop - 1)
            i2 = min(int(r[3] * n_pop), n_pop - 1)
            pb = i1 if lengths[i1] <= lengths[i2] else i2
            ma = plen[pa]
            mb = plen[pb]
            child = kids[c]
            m = 0
            if r[4] < pc and pa != pb:
                # cells of A (interior) by position; common cells of B's interior
                sid += 1
                for t in range(1, ma - 1):
                    stamp[pop[pa, t]] = sid
                    pos[pop[pa, t]] = t
                n_common = 0
                for t in range(1, mb - 1):
                    if stamp[pop[pb, t]] == sid:
                        n_common += 1
                if n_common > 0:
                    pick = min(int(r[5] * n_common), n_common - 1)
                    jb = -1
                    for t in range(1, mb - 1):
                        if stamp[pop[pb, t]] == sid:
                            if pick == 0:
                                jb = t
                                break
                            pick -= 1
                    ia = pos[pop[pb, jb]]
                    for t in range(ia):
                        child[m] = pop[pa, t]
                        m += 1
                    for t in range(jb, mb):
                        child[m] = pop[pb, t]
                        m += 1
                    sid += 1
                    m = _cut_loops(child, m, pos, stamp, sid)
            if m == 0:
                for t in range(ma):
                    child[t] = pop[pa, t]
                m = ma
            if r[6] < pm and m > 2:
                i = min(int(r[7] * m), m - 1)
                j = min(int(r[8] * m), m - 1)
                if i > j:
                    i, j = j, i
                if j - i >= 2:
                    m = _shortcut(child, m, i, j, valid, dirs, dir_index, W, buf)
                    sid += 1
                    m = _cut_loops(child, m, pos, stamp, sid)
            klen[c] = m
            kl[c] = _path_len(child, m, W)
        # (mu + lambda): the best n_pop of parents and children
        allL = np.concatenate((lengths[:n_pop], kl))
        order = np.argsort(allL, kind="mergesort")[:n_pop]
        new = np.empty((n_pop, L), pop.dtype)
        nlen = np.empty(n_pop, np.int64)
        nl = np.empty(n_pop, np.float64)
        for t in range(n_pop):
            o = order[t]
            if o < n_pop:
                nlen[t] = plen[o]
                new[t, : nlen[t]] = pop[o, : nlen[t]]
                nl[t] = lengths[o]
            else:
                nlen[t] = klen[o - n_pop]
                new[t, : nlen[t]] = kids[o - n_pop, : nlen[t]]
                nl[t] = kl[o - n_pop]
        for t in range(n_pop):
            pop[t, : nlen[t]] = new[t, : nlen[t]]
            plen[t] = nlen[t]
            lengths[t] = nl[t]
    return sid


# --------------------------------------------------------------------------------------------- driver
def _colony(
    blocked: np.ndarray, start: tuple[int, int], goal: tuple[int, int], c: ACOConfig, ga: bool
) -> tuple[np.ndarray | None, int, int, np.ndarray]:
    """Run the colony; returns (best cell path (m, 2) or None, moves, candidates, visited mask)."""
    H, W = blocked.shape
    rng = np.random.default_rng(c.seed)
    valid = move_table(blocked, DIRS, c.corner == "nocut")
    s = start[1] * W + start[0]
    g = goal[1] * W + goal[0]
    ys, xs = np.mgrid[0:H, 0:W]
    d = np.maximum(np.hypot(xs - goal[0], ys - goal[1]), _ETA_FLOOR).ravel()
    eta_b = (1.0 / d) ** c.beta
    tau = np.full((H * W, 8), c.tau0, np.float64)
    free = int((~blocked).sum())
    backtrack = c.dead_end == "backtrack"
    max_steps = c.max_steps or (2 * free if backtrack else free)
    L = H * W + 1
    paths = np.zeros((c.ants, L), np.int32)
    plen = np.zeros(c.ants, np.int64)
    lengths = np.full(c.ants, np.inf)
    if ga:
        # the GA draws from its own stream (spawned from the seed), so the colony's walks are those of `aco`
        rng_ga = rng.spawn(1)[0]
        gpop = np.zeros((c.ants + 1, L), np.int32)
        glen_cells = np.zeros(c.ants + 1, np.int64)
        glen = np.full(c.ants + 1, np.inf)
    stamp = np.zeros(H * W, np.int64)
    pos = np.zeros(H * W, np.int64)
    buf = np.zeros(L, np.int32)
    visit = np.zeros(H * W, np.bool_)
    best: np.ndarray | None = None
    best_len = math.inf
    moves = cands = 0
    sid = 0
    for _ in range(c.iterations):
        mv, cd = _walk(
            valid,
            DIRS,
            tau,
            eta_b,
            c.alpha,
            s,
            g,
            rng,
            c.ants,
            max_steps,
            backtrack,
            paths,
            plen,
            lengths,
            stamp,
            sid,
            visit,
        )
        sid += c.ants + 1
        moves += mv
        cands += cd
        dep_paths, dep_plen, dep_len = paths, plen, lengths
        if ga and c.ga_generations > 0:
            # the GA population: this iteration's successful ants and the best path so far (elitism)
            ok = np.flatnonzero(np.isfinite(lengths))
            n_pop = len(ok)
            gpop[:n_pop] = paths[ok]
            glen_cells[:n_pop] = plen[ok]
            glen[:n_pop] = lengths[ok]
            if best is not None:
                gpop[n_pop, : len(best)] = best
                glen_cells[n_pop] = len(best)
                glen[n_pop] = best_len
                n_pop += 1
            glen[n_pop:] = np.inf
            if n_pop >= 2:
                sid = _ga(
                    gpop,
                    glen_cells,
                    glen,
                    n_pop,
                    valid,
                    DIRS,
                    _DIR_INDEX,
                    W,
                    rng_ga,
                    c.ga_generations,
                    c.crossover_rate,
                    c.mutation_rate,
                    stamp,
                    pos,
                    sid,
                    buf,
                )
            i = int(np.argmin(glen)) if n_pop else 0
            if n_pop and glen[i] < best_len - 1e-12:
                best_len = float(glen[i])
                best = gpop[i, : glen_cells[i]].copy()
            if c.ga_feedback:
                dep_paths, dep_plen, dep_len = gpop[:n_pop], glen_cells[:n_pop], glen[:n_pop]
        i = int(np.argmin(lengths))
        if lengths[i] < best_len - 1e-12:
            best_len = float(lengths[i])
            best = paths[i, : plen[i]].copy()
        _deposit(tau, _DIR_INDEX, dep_paths, dep_plen, dep_len, c.q, c.rho, W)
    mask = visit.reshape(H, W)
    if best is None:
        return None, moves, cands, mask
    cells = np.stack([best % W, best // W], axis=1).astype(np.int64)
    return cells, moves, cands, mask


def warm_up() -> None:
    """Compile (or load from numba's cache) the colony's kernels on a tiny map; see `planners.warmup`."""
    b = np.zeros((3, 3), np.bool_)
    b[1, 1] = True
    _colony(b, (0, 0), (2, 2), ACOGAConfig(ants=3, iterations=2, ga_generations=2, mutation_rate=1.0), True)


def _search(c: ACOConfig, ga: bool, pg: PlanningGrid) -> Search:
    blocked = np.ascontiguousarray(pg.blocked, dtype=np.bool_)
    if pg.start == pg.goal:
        cells = np.array([pg.start], np.int64)
        moves = cands = 0
        mask = np.zeros(blocked.shape, bool)
    else:
        cells, moves, cands, mask = _colony(blocked, pg.start, pg.goal, c, ga)
    found = cells is not None
    path = cells.astype(np.float64) if found else None
    return Search.sampled(found, path, cells, moves, cands, mask)


@register(
    "aco",
    ACOConfig,
    "ant colony optimisation (Ant System, Dorigo et al. 1996), 8-connected grid",
    stochastic=True,
    budget_fields=("ants", "iterations"),
)
class ACO(GridPlanner):
    def search(self, pg: PlanningGrid, t0: float) -> Search:
        return _search(self.config, False, pg)


@register(
    "aco-ga",
    ACOGAConfig,
    "ACO whose ant paths a genetic algorithm refines each iteration",
    stochastic=True,
    budget_fields=("ants", "iterations", "ga_generations"),
)
class ACOGA(GridPlanner):
    def search(self, pg: PlanningGrid, t0: float) -> Search:
        return _search(self.config, True, pg)
