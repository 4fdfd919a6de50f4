"""Local planning: the traditional and the improved DWA (section 2.3 of the paper), fused with a global
planner in a simulated world with unknown and moving obstacles (section 3.2).

- `config`: RobotLimits, DWAConfig, SimConfig (every tunable, with its source).
- `window`: the unicycle's exact kinematics and the dynamic window.
- `critics`: heading, dist, velocity, DIST (Eqs. 4-7), each owning its weight, and Eq. 5's normalisation.
- `planner`: one vectorised DWA step; the registry of local planners ("dwa", "improved-dwa").
- `world`: boundary distance field, moving obstacles, sensing.
- `simulate`: the episode loop, a state machine (sub-goals, replanning, stuck recovery) -> `Episode`.
- `filters`: the safety mechanisms as filters over the samples (masks, and which filter rejected each).
"""

from .config import DWAConfig, RobotLimits, SimConfig, split_overrides
from .planner import (
    DWAPlanner,
    Obstacles,
    StepResult,
    default_config,
    local_planner_names,
    make_local_planner,
)
from .simulate import Episode, simulate

__all__ = [
    "DWAConfig",
    "DWAPlanner",
    "Episode",
    "Obstacles",
    "RobotLimits",
    "SimConfig",
    "StepResult",
    "default_config",
    "local_planner_names",
    "make_local_planner",
    "simulate",
    "split_overrides",
]
