"""What every planner returns: `PlanResult`, its `PlanStatus` and the `Crossing`s along its path.

This module imports nothing of the planners (numpy and the standard library only), so anything — planners,
the registry, the dashboard, the benches — can use the result types without importing a planner.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

import numpy as np


class PlanStatus(StrEnum):
    """How a planning call ended.

    - ``FOUND``: a path from start to goal (``PlanResult.found`` is True).
    - ``NO_PATH``: a complete search found none (the goal is unreachable; not an error).
    - ``BUDGET_EXHAUSTED``: the planner stopped on its budget without a path: the iterations of a stochastic
      planner (RRT, RRT*, ACO, SSA, ...) or a wall-time budget (``time_budget_ms``); a path may still exist.
    """

    FOUND = "found"
    NO_PATH = "no_path"
    BUDGET_EXHAUSTED = "budget_exhausted"


@dataclass
class Crossing:
    """A step the path crosses: the cell, its height in metres and the crossing strategy (issue 4)."""

    cell: tuple[int, int]
    height: float
    strategy: str


@dataclass
class PlanResult:
    """What every planner returns.

    - `found`: a path exists (a valid search that finds none is not an error).
    - `path`: the final waypoints, float (x, y) in map coordinates, shape (k, 2).
    - `raw_path`: the cell sequence before any smoothing, int (x, y), shape (m, 2).
    - `metrics`: see `planners.metrics` for the one definition of each number.
    - `expanded_mask`: optional bool [H, W], the cells taken off the open list (the search heatmap).
    - `status`: a `PlanStatus`; when not given, FOUND if `found` else NO_PATH. It must agree with `found`.
    """

    planner: str
    found: bool
    path: np.ndarray
    raw_path: np.ndarray
    metrics: dict[str, Any]
    expanded_mask: np.ndarray | None = None
    crossings: list[Crossing] = field(default_factory=list)
    cost: float = float("nan")
    status: PlanStatus | None = None

    def __post_init__(self) -> None:
        if self.status is None:
            self.status = PlanStatus.FOUND if self.found else PlanStatus.NO_PATH
        self.status = PlanStatus(self.status)
        if (self.status is PlanStatus.FOUND) != bool(self.found):
            raise ValueError(f"status {self.status.value!r} contradicts found={self.found}")

    def to_json(self) -> dict[str, Any]:
        return {
            "planner": self.planner,
            "found": self.found,
            "status": self.status.value,
            "path": [[float(x), float(y)] for x, y in self.path],
            "raw_path": [[int(x), int(y)] for x, y in self.raw_path],
            "metrics": self.metrics,
            "crossings": [
                {"cell": list(c.cell), "height": c.height, "strategy": c.strategy} for c in self.crossings
            ],
        }
