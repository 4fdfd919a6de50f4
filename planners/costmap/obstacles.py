"""Obstacle layer: known static obstacles are blocked."""

from __future__ import annotations

from planners.grid import GridMap

from .base import GridState, Layer


class ObstacleLayer(Layer):
    name = "obstacles"

    def apply(self, gm: GridMap, state: GridState) -> None:
        state.blocked |= gm.known_obstacles()
