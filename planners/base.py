"""The planner base: the frame every global planner shares, so that a planner writes only its search.

`GridPlanner.plan(gm, start, goal)`:

1. warms up once (`planners.warmup.ensure_for(name)`: numba compiles before the clock starts);
2. builds the planning grid (`planning_grid.planning_grid` with the given layers: a bad start or goal is its
   one-line `MapError`);
3. calls the subclass's ``search(pg, t0)`` and times steps 2–3 (`metrics["time_ms"]`);
4. builds the `PlanResult` (`build_result`): the common metrics of `planners.metrics`, the crossings along
   the path and the `PlanStatus`.

A subclass sets ``config_cls`` (its Config dataclass), may override ``check(config)`` (cross-field rules,
run when the planner is built) and implements ``search``, which returns a `Search`. Stochastic planners
return `Search.sampled(...)`: not found means their budget ran out (status ``budget_exhausted``), and their
cost is the path length.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .costmap import Layer
from .grid import GridMap
from .metrics import path_length, path_metrics
from .planning_grid import PlanningGrid, crossings_along, planning_grid
from .result import PlanResult, PlanStatus
from .search_memo import SearchMemo
from .warmup import ensure_for

#: The path metrics of a result without a path (`planners.metrics`).
NO_PATH_METRICS = ("length", "length_m", "turns", "turn_deg", "min_clearance", "min_clearance_m")


@dataclass
class Search:
    """What a planner's search found, in the planning grid's cells.

    - `cells`: int (m, 2), the cell path (raw_path); `path`: float (k, 2), the final waypoints (default: the
      cells' centres); `cost`: the search's own cost of the path (G(goal)).
    - `expanded`, `generated`: the planner's counts (`planners.metrics`); `closed`: the heatmap mask or None.
    - `status`: None = FOUND / NO_PATH from `found`; `extra_metrics`: planner-specific keys (e.g. visgraph's
      ``budget_exhausted``).
    """

    found: bool
    cells: np.ndarray
    cost: float
    expanded: int
    generated: int
    closed: np.ndarray | None = None
    path: np.ndarray | None = None
    status: PlanStatus | None = None
    extra_metrics: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def sampled(
        cls,
        found: bool,
        path: np.ndarray | None,
        cells: np.ndarray | None,
        expanded: int,
        generated: int,
        closed: np.ndarray | None,
    ) -> Search:
        """A stochastic planner's search: cost = length; empty paths and BUDGET_EXHAUSTED if not found."""
        if not found or path is None or cells is None:
            path = np.zeros((0, 2), np.float64)
            cells = np.zeros((0, 2), np.int64)
            found = False
        path = np.asarray(path, dtype=np.float64)
        cells = np.asarray(cells, dtype=np.int64)
        return cls(
            found=found,
            cells=cells,
            path=path,
            cost=path_length(path) if found else float("nan"),
            expanded=int(expanded),
            generated=int(generated),
            closed=closed,
            status=PlanStatus.FOUND if found else PlanStatus.BUDGET_EXHAUSTED,
        )


def build_result(name: str, gm: GridMap, pg: PlanningGrid, s: Search, elapsed_ms: float) -> PlanResult:
    """Assemble a PlanResult with the metrics of `planners.metrics`."""
    path = s.cells.astype(float) if s.path is None else s.path
    metrics: dict[str, Any] = {
        "expanded": s.expanded,
        "generated": s.generated,
        "time_ms": elapsed_ms,
        "cost": s.cost if s.found else None,
    }
    if s.found:
        metrics.update(path_metrics(path, pg.blocked if pg.walls is None else pg.walls, gm.resolution))
    else:
        metrics.update(dict.fromkeys(NO_PATH_METRICS))
    metrics.update(s.extra_metrics)
    return PlanResult(
        planner=name,
        found=s.found,
        path=path,
        raw_path=s.cells,
        metrics=metrics,
        expanded_mask=s.closed,
        crossings=crossings_along(gm, pg, s.cells) if s.found else [],
        cost=s.cost,
        status=s.status,
    )


class GridPlanner:
    """Base class of the global planners (see the module docstring). ``name`` is set by `register`."""

    name: ClassVar[str]
    config_cls: ClassVar[type]
    #: The Chebyshev radius (cells) of what `search` reads around each cell it expands, if that is all it
    #: reads (traditional A* and Dijkstra: 1, the 8 neighbours); None when it reads farther (a summed-area
    #: table, lines of sight, random samples). With a radius a `SearchMemo` can prove an edit left the
    #: search unchanged (`planners.search_memo`).
    reads_radius: ClassVar[int | None] = None

    def __init__(self, config: Any | None = None):
        self.config = config if config is not None else self.config_cls()
        self.check(self.config)

    def check(self, config: Any) -> None:
        """Cross-field rules of the config (a `ParamError` naming the field); none by default."""

    def search(self, pg: PlanningGrid, t0: float) -> Search:
        """The planner's own work on the planning grid; `t0` is the `time.perf_counter()` of the plan's
        start (for a planner with a wall-time budget)."""
        raise NotImplementedError

    def plan(
        self,
        gm: GridMap,
        start=None,
        goal=None,
        layers: Sequence[Layer] | None = None,
        memo: SearchMemo | None = None,
    ) -> PlanResult:
        """Plan on the planning grid `layers` build (default: `planners.costmap.default_layers()`; add
        `planners.costmap.InflationLayer` last to plan for the robot's size).

        With a `memo` (a planner with `reads_radius` only), a search that an edit provably left unchanged is
        reused instead of run again: the result is then the same, bit for bit, except its metric
        ``search_reused`` (True) and its ``time_ms``, which stays that of the search it reuses (the planner's
        time on this map, so that Table II's time row still compares the planners)."""
        ensure_for(self.name)
        t0 = time.perf_counter()
        pg = planning_grid(gm, start, goal, layers)
        key = (self.name, self.config, layers is None, tuple(repr(x) for x in layers or ()))
        hit = memo.lookup(key, pg, self.reads_radius) if memo is not None and self.reads_radius else None
        if hit is not None:
            s, elapsed = hit
        else:
            s = self.search(pg, t0)
            elapsed = (time.perf_counter() - t0) * 1e3
            if memo is not None and self.reads_radius:
                memo.store(key, pg, s, elapsed)
        res = build_result(self.name, gm, pg, s, elapsed)
        res.metrics["search_reused"] = hit is not None
        return res
