"""Playback tab: the fused global + local simulations (filled in when planners.dwa lands)."""

from __future__ import annotations

from typing import Any


class PlaybackPanel:
    def __init__(self, dash: Any):
        self.dash = dash
        self.md = dash.server.gui.add_markdown("Local planning (planners.dwa) is not available yet.")

    def close(self) -> None:
        pass
