"""Crossing tab (filled in when planners.crossing lands)."""

from __future__ import annotations

from typing import Any


class CrossingPanel:
    def __init__(self, dash: Any):
        self.dash = dash
        self.md = dash.server.gui.add_markdown("Obstacle crossing (planners.crossing) is not available yet.")

    def close(self) -> None:
        pass
