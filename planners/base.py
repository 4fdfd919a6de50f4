"""The planner interface and registry (after OMPL's and Nav2's planner plugins).

A planner is a class with a `Config` dataclass (see `planners.params`) and a `plan` method. The registry
lets the CLI, the benchmarks and the dashboard list and build planners without special cases:

    planner = make_planner("improved", {"adaptive": "false"})
    result = planner.plan(grid_map)            # start/goal default to the map's own
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

from .grid import GridMap
from .params import ParamError, with_overrides
from .result import PlanResult


class Planner(Protocol):
    name: ClassVar[str]
    config: Any

    def plan(
        self, gm: GridMap, start: tuple[int, int] | None = None, goal: tuple[int, int] | None = None
    ) -> PlanResult: ...


@dataclass(frozen=True)
class PlannerInfo:
    name: str
    factory: Callable[[Any], Planner]
    config_cls: type
    summary: str


_REGISTRY: dict[str, PlannerInfo] = {}


def register(name: str, config_cls: type, summary: str) -> Callable[[type], type]:
    """Class decorator: register a planner under `name` with its config dataclass."""

    def deco(cls: type) -> type:
        cls.name = name
        _REGISTRY[name] = PlannerInfo(name=name, factory=cls, config_cls=config_cls, summary=summary)
        return cls

    return deco


def _ensure_loaded() -> None:
    # Importing the modules registers their planners.
    from . import aco, astar, improved, jps, rrt, ssa, theta, visgraph  # noqa: F401


def planner_names() -> list[str]:
    _ensure_loaded()
    return list(_REGISTRY)


def planner_info(name: str) -> PlannerInfo:
    _ensure_loaded()
    if name not in _REGISTRY:
        raise ParamError("planner", f"unknown planner {name!r}; known: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def make_planner(name: str, overrides: dict[str, Any] | None = None, config: Any | None = None) -> Planner:
    """Build a registered planner; `overrides` are ``key=value`` settings validated against its Config."""
    info = planner_info(name)
    cfg = config if config is not None else info.config_cls()
    if overrides:
        cfg = with_overrides(cfg, overrides)
    return info.factory(cfg)
