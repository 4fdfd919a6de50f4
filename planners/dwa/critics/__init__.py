"""The DWA's scoring terms as critics that own their weight (Nav2 DWB style), and their normalisation (Eqs.
4-7 of the paper).

Each critic maps every sampled (v, ω) trajectory to a raw score (higher is better); normalisation is a
separate step applied over the *admissible* samples only, and the planner adds the weighted normalised
scores. Each critic is a small frozen dataclass (`base.Critic`) in its own module of this package: its name,
its weight, its own parameters and its normalisation; the package finds them by itself (`CRITICS`), and
`build_critics` is the one place that reads the user-facing weights α..δ (and ``dist_cap``) of a DWAConfig:

    G(v, ω) = α·heading + β·dist + γ·velocity              (Eq. 4, traditional DWA, "dwa")
    G(v, ω) = α·heading + β·dist + γ·velocity + δ·DIST     (Eq. 7, improved DWA, "improved-dwa")

(the paper's overall factor σ scales every score alike and cannot change the choice, so it is left out).

- ``heading`` = 180° − |θ_da|, θ_da the angle between the robot's heading at the end of the predicted
  trajectory and the line from that point to the current sub-goal (Eq. 4's text), in degrees, in [0, 180].
- ``dist`` = the clearance of the predicted trajectory: the smallest distance (m) from any of its points to
  a static obstacle boundary or a moving obstacle's disc the robot can see, capped at ``dist_cap`` (`clearance.Dist`). (The paper
  words it as the distance from the trajectory's end point; the minimum over the trajectory is the issue's
  definition and is never larger, so it is the safe reading.)
- ``velocity`` = v, the linear velocity of the sample.
- ``DIST`` = Eq. 6: ‖p_pred − p_start‖ − ‖p_cur − p_start‖, the path-length progress away from the episode's
  start point made by the predicted trajectory. It is negative for trajectories that come back toward the
  start.

Normalisation (Eq. 5): ``sum`` divides each score by its sum over the admissible set, so each normalised
term sums to 1 there. It needs non-negative scores: heading, dist and velocity are. DIST can be negative, so
it is first made non-negative by a *constant* shift, the largest value |DIST| can take: by the triangle
inequality |DIST| <= ‖p_pred − p_cur‖ <= v_max·predict_time, so DIST + v_max·predict_time lies in
[0, 2·v_max·predict_time] and is then sum-normalised (``bound-sum``). This is the paper's own construction for
heading (180° − |θ_da| is −|θ_da| shifted by its bound, 180°). A data-dependent shift (subtracting the
minimum over the admissible set) would also be well defined, but it stretches DIST's spread to the whole
[0, 2/n] range while the other terms vary by a few per cent around 1/n, so it would silently multiply δ by an
order of magnitude; `base.shift_sum_normalise` is kept for comparison (see docs/dwa.md). When every admissible
score is 0 the term cannot tell the samples apart and is set to 1/n on each, which still sums to 1 and does
not change the choice.
"""

from __future__ import annotations

import importlib
import pkgutil
from typing import Any

from ..config import CRITIC_NAMES
from .base import Critic, CriticInput, bound_sum_normalise, shift_sum_normalise, sum_normalise


def _discover() -> dict[str, type[Critic]]:
    """Every `Critic` subclass defined in a module of this package, by name."""
    found: dict[str, type[Critic]] = {}
    for mod in pkgutil.iter_modules(__path__):
        if mod.name == "base":
            continue
        module = importlib.import_module(f"{__name__}.{mod.name}")
        for obj in vars(module).values():
            mine = isinstance(obj, type) and issubclass(obj, Critic) and obj.__module__ == module.__name__
            if mine:
                if obj.name in found:
                    raise RuntimeError(f"two critics named {obj.name!r}: {found[obj.name]} and {obj}")
                found[obj.name] = obj
    return found


#: Every critic class by name (the names used in DWAConfig.critics), in the order of CRITIC_NAMES.
_FOUND = _discover()
if set(_FOUND) != set(CRITIC_NAMES):
    raise RuntimeError(
        f"the critic modules define {sorted(_FOUND)} but DWAConfig accepts {sorted(CRITIC_NAMES)} "
        "(planners/dwa/config.py CRITIC_NAMES): add the new name and its weight there"
    )
CRITICS: dict[str, type[Critic]] = {n: _FOUND[n] for n in CRITIC_NAMES}


def build_critics(config: Any, robot: Any, n_pred: int) -> tuple[Critic, ...]:
    """The critics a DWAConfig lists, in its order, each with its weight (the config's α, β, γ or δ: the one
    place those keys are read) and its parameters."""
    out = []
    for name in config.critic_names():
        cls = CRITICS[name]
        out.append(cls(weight=float(getattr(config, cls.weight_key)), **cls.params(config, robot, n_pred)))
    return tuple(out)


__all__ = [
    "CRITICS",
    "Critic",
    "CriticInput",
    "bound_sum_normalise",
    "build_critics",
    "shift_sum_normalise",
    "sum_normalise",
]
