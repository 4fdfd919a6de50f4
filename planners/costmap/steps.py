"""Step-crossing layer: steps the robot cannot climb are blocked, the others cost their crossing.

With the crossing model (`planners.crossing.cost`), a step higher than h_max (or one whose simulated
crossing is refused) is blocked; the others are passable at a crossing cost (the sequence's duration as an
equivalent length), paid on entering a step region: one region per connected step top of one height, so
climbing on costs once and driving along it costs its length only. Without the crossing model (its import
fails) every step is blocked.

The `CrossingCostConfig` is the layer's ``cost``; with ``cost=None`` (the default layers) it is read when
the layer applies, from `planners.crossing.cost.active_cost_config()` (what ``with use_cost_config(cfg):``
sets for a plan: `trenchnav plan --set crossing_cost.KEY=V`, the dashboard's Parameters tab).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from planners.grid import Cell, GridMap

from .base import GridState, Layer

if TYPE_CHECKING:
    from planners.crossing.cost import CrossingCostConfig


class StepCrossingLayer(Layer):
    name = "steps"

    def __init__(self, cost: CrossingCostConfig | None = None) -> None:
        self.cost = cost

    def apply(self, gm: GridMap, state: GridState) -> None:
        if int(gm.cells.max()) < Cell.STEP:  # one cheap pass; most maps have no steps
            return
        steps = gm.steps()
        if not steps.any():
            return
        try:
            from planners.crossing.cost import active_cost_config, step_cost_grid
        except ImportError:
            state.blocked |= steps
            return
        from scipy.ndimage import label

        cfg = self.cost if self.cost is not None else active_cost_config()
        impassable, step_extra = step_cost_grid(gm.heights, steps, gm.resolution, cfg)
        state.blocked |= impassable
        passable = steps & ~impassable
        state.passable_steps |= passable
        state.enter = np.where(passable, step_extra, 0.0)
        level = np.zeros(gm.cells.shape, dtype=np.int64)
        for h in np.unique(gm.heights[passable]):
            lab, _ = label(passable & (gm.heights == h))
            level = np.where(lab > 0, lab + level.max(), level)
        state.level = level
        state.cost_config = cfg
