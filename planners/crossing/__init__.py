"""Obstacle crossing (section 2.4 of the paper): robot geometry, Table I, strategy 1/2 sequences, a
quasi-static side-view simulator and the crossing costs used by the global planner. See docs/crossing.md.

Modules, each importing only those before it: geometry (robot file) -> classify (Table I) -> contact
(terrain, parts, gaps, contacts) -> strategies (the sequences) -> simulator (the solver and `plan_crossing`,
the one entry point) -> cost (step costs of the global planners); urdf (the 3-D model) uses the geometry.

The names below are loaded lazily (importing the package stays cheap; the simulator pulls in numba):

    from planners.crossing import plan_crossing, step_cost_grid, flipper_joint_config
"""

from __future__ import annotations

import importlib
from typing import Any

_NAMES = {
    "classify": ("IMPASSABLE", "STRATEGY_1", "STRATEGY_2", "check_height", "classify"),
    "contact": ("Scene", "contacts", "min_gap", "part_gaps", "parts", "stability_margin"),
    "cost": (
        "COST_GROUP",
        "CrossingCostConfig",
        "active_cost_config",
        "cost_config",
        "crossing_duration",
        "step_cost_grid",
        "strategy_for",
        "use_cost_config",
    ),
    "geometry": ("RobotGeometry", "load_geometry"),
    "simulator": ("CrossingPlan", "SimResult", "Timeline", "plan_crossing", "simulate"),
    "strategies": ("CrossingConfig", "Step", "strategy_steps"),
    "urdf": ("animation_frames", "base_pose_matrix", "build_urdf", "flipper_joint_config", "joint_names"),
}
_WHERE = {name: module for module, names in _NAMES.items() for name in names}
__all__ = sorted(_WHERE)


def __getattr__(name: str) -> Any:
    if name not in _WHERE:
        raise AttributeError(f"module 'planners.crossing' has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_WHERE[name]}"), name)
