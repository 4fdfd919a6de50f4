"""Unknown-cell layer: what the global planner makes of unknown static obstacles (`Cell.UNKNOWN`).

They exist but the robot has not seen them, so by default (``allow_unknown=True``, Nav2's name for the
same choice) the global planner may plan through them and they stay unblocked; the local planner (DWA)
meets them as it drives. ``allow_unknown=False`` blocks them, as a planner that knew the map would.
A start or goal on an unknown cell is refused either way (`planning_grid`'s endpoint check).
"""

from __future__ import annotations

from planners.grid import Cell, GridMap

from .base import GridState, Layer


class UnknownLayer(Layer):
    name = "unknown"

    def __init__(self, allow_unknown: bool = True) -> None:
        self.allow_unknown = bool(allow_unknown)

    def apply(self, gm: GridMap, state: GridState) -> None:
        if not self.allow_unknown:
            state.blocked |= gm.cells == Cell.UNKNOWN
