"""The planning grid's cost layers (Nav2's costmap layers, in numpy).

`planners.planning_grid.planning_grid` starts from an empty `GridState` and lets each layer of
`default_layers()` update it in order:

1. `ObstacleLayer`: known obstacles are blocked;
2. `UnknownLayer`: unknown static obstacles are *not* blocked (the global planner does not know them);
3. `StepCrossingLayer`: steps above h_max (or refused by the simulator) are blocked, the others are
   passable at a crossing cost paid on entering a step region.

A layer is one module here plus its test (docs/architecture.md, "Recipe: add a cost layer").
"""

from __future__ import annotations

from .base import GridState, Layer
from .obstacles import ObstacleLayer
from .steps import StepCrossingLayer
from .unknown import UnknownLayer


def default_layers() -> tuple[Layer, ...]:
    """The layers a global planner's grid is built from, in the order they apply."""
    return (ObstacleLayer(), UnknownLayer(), StepCrossingLayer())


__all__ = ["GridState", "Layer", "ObstacleLayer", "StepCrossingLayer", "UnknownLayer", "default_layers"]
