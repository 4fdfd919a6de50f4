"""What the benchmarks and the registry-wide tests ask of any registered planner: its declared traits.

No planner is named here and nothing is guessed from field names: a planner declares at registration
(`planners.registry.register`) whether it is *stochastic* (its Config has a ``seed``: same config and seed,
same path) and which integer fields of its Config are its *budget fields* (``iterations``, ``ants``,
``population``, ...: the amount of work it does). `small_budget` scales those down, e.g. for a warm-up run
(numba compilation) or a quick test.
"""

from __future__ import annotations

import math
from typing import Any

from .params import ParamError, ParamSpec, specs, with_overrides
from .registry import PlannerInfo, planner_info


def _info(name: str | PlannerInfo) -> PlannerInfo:
    return planner_info(name) if isinstance(name, str) else name


def is_stochastic(name: str | PlannerInfo) -> bool:
    """True when the planner (a registered name, or its `PlannerInfo`) was registered ``stochastic=True``."""
    return _info(name).stochastic


def budget_fields(name: str | PlannerInfo) -> list[ParamSpec]:
    """The specs of the planner's declared budget fields, in the order declared."""
    info = _info(name)
    by_name = {s.name: s for s in specs(info.config_cls)}
    return [by_name[b] for b in info.budget_fields]


def small_budget(name: str | PlannerInfo, fraction: float = 0.1) -> dict[str, Any]:
    """Overrides that scale every budget field down to ``ceil(fraction x default)``, at least 1 and within
    the field's range, never above the default. Empty for a planner without budget fields. If the config's
    own checks reject the result (e.g. a population too small for its fractions), the fraction doubles
    until they accept it."""
    info = _info(name)
    while True:
        out: dict[str, Any] = {}
        for s in budget_fields(info):
            v = max(1, math.ceil(fraction * s.default))
            if s.lo is not None:
                v = max(v, int(math.ceil(s.lo)))
            v = min(v, s.default)
            if v != s.default:
                out[s.name] = v
        try:
            with_overrides(info.default_config(), out)
            return out
        except ParamError:
            if fraction >= 1.0:
                raise
            fraction = min(1.0, 2.0 * fraction)
