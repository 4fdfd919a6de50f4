"""What a global planner sees of a `GridMap`.

- Known obstacles are blocked; unknown static obstacles are *not* (the global planner does not know them).
- Step cells: with the crossing model (issue 4), steps higher than h_max are blocked and the others are
  traversable at a crossing cost (the chosen sequence's duration turned into an equivalent length, see
  `planners.crossing.cost`), paid on entering the cell. Without a crossing model every step is blocked.
- Start and goal are checked here, so every planner reports the same one-line errors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .grid import Cell, GridMap, MapError
from .result import Crossing


@dataclass
class PlanningGrid:
    blocked: np.ndarray  # bool [H, W]
    level: np.ndarray | None  # int64 [H, W]: 0 = ground, k = k-th region of passable steps (None: no steps)
    enter: np.ndarray | None  # float64 [H, W]: crossing cost, paid when a move enters a step region
    passable_steps: np.ndarray  # bool [H, W]
    start: tuple[int, int]
    goal: tuple[int, int]


def _crossing_costs(gm: GridMap) -> tuple[np.ndarray, np.ndarray] | None:
    try:
        from .crossing.cost import active_cost_config, step_cost_grid
    except ImportError:
        return None
    return step_cost_grid(gm.heights, gm.steps(), gm.resolution, active_cost_config())


def planning_grid(
    gm: GridMap, start: tuple[int, int] | None = None, goal: tuple[int, int] | None = None
) -> PlanningGrid:
    blocked = gm.known_obstacles()
    enter = level = None
    has_steps = int(gm.cells.max()) >= Cell.STEP  # one cheap pass; most maps have no steps
    steps = gm.steps() if has_steps else None
    passable = np.zeros(gm.cells.shape, dtype=bool)
    if has_steps and steps.any():
        costs = _crossing_costs(gm)
        if costs is None:
            blocked = blocked | steps
        else:
            from scipy.ndimage import label

            impassable, step_extra = costs
            blocked = blocked | impassable
            passable = steps & ~impassable
            enter = np.where(passable, step_extra, 0.0)
            level = np.zeros(gm.cells.shape, dtype=np.int64)
            # one region per connected step top of one height: climbing on costs once, driving along it
            # costs its length only
            for h in np.unique(gm.heights[passable]):
                lab, _ = label(passable & (gm.heights == h))
                level = np.where(lab > 0, lab + level.max(), level)
    s = tuple(int(v) for v in (start if start is not None else gm.start))
    g = tuple(int(v) for v in (goal if goal is not None else gm.goal))
    for field, (x, y) in (("start", s), ("goal", g)):
        if not gm.in_bounds(x, y):
            raise MapError(
                f"({x}, {y}) is outside the {gm.width}x{gm.height} map", source=gm.name, field=field
            )
        if blocked[y, x] or gm.cells[y, x] == Cell.UNKNOWN:
            what = "an unknown static obstacle" if gm.cells[y, x] == Cell.UNKNOWN else "an obstacle"
            raise MapError(f"({x}, {y}) is on {what}", source=gm.name, field=field)
    return PlanningGrid(blocked=blocked, level=level, enter=enter, passable_steps=passable, start=s, goal=g)


def crossings_along(gm: GridMap, pg: PlanningGrid, cells: np.ndarray) -> list[Crossing]:
    """The steps a cell path climbs onto, in order: the first cell of each step region it enters, its height
    and the crossing strategy."""
    if not pg.passable_steps.any() or len(cells) == 0:
        return []
    from .crossing.cost import active_cost_config, strategy_for

    cfg = active_cost_config()
    out = []
    prev = 0
    for x, y in cells:
        lv = int(pg.level[y, x])
        if lv != prev and pg.passable_steps[y, x]:
            h = float(gm.heights[y, x])
            out.append(Crossing(cell=(int(x), int(y)), height=h, strategy=strategy_for(h, cfg)))
        prev = lv
    return out
