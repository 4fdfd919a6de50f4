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

from dataclasses import dataclass

from .base import GridPlanner, Search
from .params import param
from .planning_grid import PlanningGrid
from .registry import register
from .search_kernel import run_search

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


def grid_search(pg: PlanningGrid, heuristic: str, corner: str) -> Search:
    """The shared A* kernel on the planning grid (Dijkstra: heuristic "zero"); the path is the cell path."""
    found, cells, cost, expanded, generated, closed = run_search(
        pg.blocked,
        pg.start,
        pg.goal,
        heuristic=heuristic,
        corner_nocut=(corner == "nocut"),
        extra=pg.cost,
        level=pg.level,
        enter=pg.enter,
    )
    return Search(found, cells, cost, expanded, generated, closed)


@register("astar", AStarConfig, "traditional A* (Eq. 1), 8-connected")
class AStar(GridPlanner):
    reads_radius = 1  # the kernel reads the 8 neighbours of each expanded cell, nothing else

    def search(self, pg: PlanningGrid, t0: float) -> Search:
        return grid_search(pg, self.config.heuristic, self.config.corner)


@register("dijkstra", DijkstraConfig, "Dijkstra (A* with H = 0), 8-connected")
class Dijkstra(GridPlanner):
    reads_radius = 1

    def search(self, pg: PlanningGrid, t0: float) -> Search:
        return grid_search(pg, "zero", self.config.corner)
