"""Obstacle crossing (section 2.4 of the paper): robot geometry, Table I, strategy 1/2 sequences, a
quasi-static side-view simulator and the crossing costs used by the global planner. See docs/crossing.md."""

from .classify import IMPASSABLE, STRATEGY_1, STRATEGY_2, check_height, classify
from .cost import CrossingCostConfig, crossing_duration, step_cost_grid, strategy_for
from .geometry import RobotGeometry, load_geometry
from .simulator import CrossingPlan, SimResult, Timeline, plan_crossing, simulate
from .strategies import CrossingConfig, Scene, Step, strategy_steps
from .urdf import base_pose_matrix, build_urdf, flipper_joint_config, joint_names

__all__ = [
    "IMPASSABLE",
    "STRATEGY_1",
    "STRATEGY_2",
    "CrossingConfig",
    "CrossingCostConfig",
    "CrossingPlan",
    "RobotGeometry",
    "Scene",
    "SimResult",
    "Step",
    "Timeline",
    "base_pose_matrix",
    "build_urdf",
    "check_height",
    "classify",
    "crossing_duration",
    "flipper_joint_config",
    "joint_names",
    "load_geometry",
    "plan_crossing",
    "simulate",
    "step_cost_grid",
    "strategy_for",
    "strategy_steps",
]
