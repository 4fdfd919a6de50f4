"""Traditional grid planners: Dijkstra and A* (Eq. 1 of the paper: F = G + H).

8-connected, moves cost 1 (orthogonal) and √2 (diagonal). `heuristic` picks H (Euclidean by default, as the
paper's baseline; Manhattan overestimates diagonal moves, so A* with it is not optimal). `corner` is `allow`
(a diagonal step needs only its target cell free: the paper's baseline, which can graze obstacle vertices)
or `nocut` (both orthogonal neighbours must be free too: MovingAI's rule). The search itself is the shared
numba kernel in `search_kernel.py`; the final path of these planners is the raw cell path (no smoothing).

Steps (convex obstacles with a height) are obstacles when higher than the robot's h_max, and otherwise
traversable at the crossing cost of `planners.crossing` (see `planning_grid.py`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from .grid import GridMap
from .metrics import path_metrics
from .params import param
from .planning_grid import PlanningGrid, crossings_along, planning_grid
from .registry import register
from .result import PlanResult, PlanStatus
from .search_kernel import run_search
from .warmup import ensure_for

REGISTERS_PLANNERS = True  # planners.registry imports this module to find its planners

_HEUR = ("euclidean", "manhattan", "chebyshev", "octile")
_CORNER = ("allow", "nocut")


@dataclass(frozen=True)
class AStarConfig:
    heuristic: str = param(
        "euclidean",
        choices=_HEUR,
        source="paper §2.2: Euclidean, Manhattan or Chebyshev",
        help="heuristic H(n) of Eq. 1",
    )
    corner: str = param(
        "allow",
        choices=_CORNER,
        source="paper's baseline allows diagonal steps past obstacle vertices",
        help="allow: diagonal needs its target free; nocut: both orthogonal neighbours free",
    )


@dataclass(frozen=True)
class DijkstraConfig:
    corner: str = param(
        "allow",
        choices=_CORNER,
        source="same rule as the A* baseline",
        help="allow: diagonal needs its target free; nocut: both orthogonal neighbours free",
    )


def grid_search_plan(
    name: str,
    gm: GridMap,
    start: tuple[int, int] | None,
    goal: tuple[int, int] | None,
    heuristic: str,
    corner: str,
) -> PlanResult:
    ensure_for(name)
    t0 = time.perf_counter()
    pg = planning_grid(gm, start, goal)
    found, cells, cost, expanded, generated, closed = run_search(
        pg.blocked,
        pg.start,
        pg.goal,
        heuristic=heuristic,
        corner_nocut=(corner == "nocut"),
        level=pg.level,
        enter=pg.enter,
    )
    elapsed = (time.perf_counter() - t0) * 1e3
    return finish(name, gm, pg, found, cells, cells.astype(float), cost, expanded, generated, closed, elapsed)


def finish(
    name: str,
    gm: GridMap,
    pg: PlanningGrid,
    found: bool,
    cells,
    path,
    cost: float,
    expanded: int,
    generated: int,
    closed,
    elapsed_ms: float,
    status: PlanStatus | None = None,
) -> PlanResult:
    """Assemble a PlanResult with the metrics of `planners.metrics`; `status` defaults to FOUND / NO_PATH."""
    metrics = {
        "expanded": expanded,
        "generated": generated,
        "time_ms": elapsed_ms,
        "cost": cost if found else None,
    }
    if found:
        metrics.update(path_metrics(path, pg.blocked, gm.resolution))
    else:
        metrics.update(
            {
                "length": None,
                "length_m": None,
                "turns": None,
                "turn_deg": None,
                "min_clearance": None,
                "min_clearance_m": None,
            }
        )
    return PlanResult(
        planner=name,
        found=found,
        path=path,
        raw_path=cells,
        metrics=metrics,
        expanded_mask=closed,
        crossings=crossings_along(gm, pg, cells) if found else [],
        cost=cost,
        status=status,
    )


@register("astar", AStarConfig, "traditional A* (Eq. 1), 8-connected")
class AStar:
    def __init__(self, config: AStarConfig | None = None):
        self.config = config or AStarConfig()

    def plan(self, gm: GridMap, start=None, goal=None) -> PlanResult:
        c = self.config
        return grid_search_plan(self.name, gm, start, goal, c.heuristic, c.corner)


@register("dijkstra", DijkstraConfig, "Dijkstra (A* with H = 0), 8-connected")
class Dijkstra:
    def __init__(self, config: DijkstraConfig | None = None):
        self.config = config or DijkstraConfig()

    def plan(self, gm: GridMap, start=None, goal=None) -> PlanResult:
        return grid_search_plan(self.name, gm, start, goal, "zero", self.config.corner)
