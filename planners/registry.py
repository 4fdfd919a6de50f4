"""The planner registry (after OMPL's and Nav2's planner plugins): no central list.

A planner registers itself where it is defined, with its `Config` dataclass (see `planners.params`) and its
traits, declared rather than guessed:

    REGISTERS_PLANNERS = True          # module level: discovery imports this module

    @register("astar", AStarConfig, "traditional A* (Eq. 1), 8-connected")
    class AStar: ...

    @register("rrt", RRTConfig, "...", stochastic=True, budget_fields=("iterations",))
    class RRT: ...

- `kind`: ``"global"`` (plans a path on a `GridMap`: ``factory(config).plan(gm, start, goal)``) or
  ``"local"`` (a DWA variant: ``factory(config)`` is a `planners.dwa.DWAPlanner`).
- `stochastic`: its result depends on a ``seed`` field of its Config (same config and seed: same path).
- `budget_fields`: the integer Config fields that set how much work it does (`planners.kinds.small_budget`).
- `defaults`: field values of its default Config, when they differ from the dataclass's (the DWA variants).

Discovery: the first question to the registry walks the ``planners`` package with `pkgutil` (like
`app/cli.py` finds its commands) and imports every module whose source sets ``REGISTERS_PLANNERS = True`` at
module level; nothing else is imported. This module imports none of the planners, so nothing here forms an
import cycle with them.

    planner = make_planner("improved", {"adaptive": "false"})
    result = planner.plan(grid_map)            # start/goal default to the map's own
"""

from __future__ import annotations

import dataclasses
import importlib
import pkgutil
import re
import threading
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Literal, Protocol

from .grid import GridMap
from .params import ParamError, with_overrides
from .result import PlanResult

Kind = Literal["global", "local"]
KINDS: tuple[str, ...] = ("global", "local")

#: The marker a module sets (``REGISTERS_PLANNERS = True``, at module level) so that discovery imports it.
MARKER = "REGISTERS_PLANNERS"
_MARKER_RE = re.compile(rf"^{MARKER}\s*(?::\s*\w+\s*)?=\s*True\b", re.MULTILINE)
_PACKAGE = Path(__file__).resolve().parent  # the ``planners`` package


class Planner(Protocol):
    name: ClassVar[str]
    config: Any

    def plan(
        self,
        gm: GridMap,
        start: tuple[int, int] | None = None,
        goal: tuple[int, int] | None = None,
        layers: Any = None,  # the planning grid's layers (planners.costmap); None: the default ones
    ) -> PlanResult: ...


@dataclass(frozen=True)
class PlannerInfo:
    name: str
    factory: Callable[[Any], Any]
    config_cls: type
    summary: str
    kind: str = "global"
    stochastic: bool = False
    budget_fields: tuple[str, ...] = ()
    defaults: Mapping[str, Any] = field(default_factory=dict)
    module: str = ""

    def default_config(self) -> Any:
        cfg = self.config_cls()
        return dataclasses.replace(cfg, **self.defaults) if self.defaults else cfg


_REGISTRY: dict[str, PlannerInfo] = {}
_discovered: list[str] | None = None  # the marked modules, once imported
_lock = threading.RLock()


def _check_traits(name: str, config_cls: type, kind: str, stochastic: bool, budget: tuple[str, ...]) -> None:
    if kind not in KINDS:
        raise ValueError(f"planner {name!r}: kind must be one of {', '.join(KINDS)}, not {kind!r}")
    fields = getattr(config_cls, "__dataclass_fields__", None)
    if fields is None:
        raise ValueError(f"planner {name!r}: its config {config_cls.__name__} is not a dataclass")
    if stochastic and "seed" not in fields:
        raise ValueError(
            f"planner {name!r}: declared stochastic, but {config_cls.__name__} has no seed field"
        )
    missing = [b for b in budget if b not in fields]
    if missing:
        raise ValueError(f"planner {name!r}: budget fields {missing} are not fields of {config_cls.__name__}")


def register(
    name: str,
    config_cls: type,
    summary: str,
    *,
    kind: Kind = "global",
    stochastic: bool = False,
    budget_fields: tuple[str, ...] = (),
    defaults: Mapping[str, Any] | None = None,
) -> Callable[[Any], Any]:
    """Decorator of a planner class (or a factory ``config -> planner``): register it under `name` with its
    config dataclass and its declared traits (see the module docstring). Sets ``name`` and ``config_cls`` on
    what it decorates.
    A declaration that contradicts the config (a stochastic planner without ``seed``, a budget field that is
    not a field) is refused at once."""
    budget = tuple(budget_fields)
    _check_traits(name, config_cls, kind, stochastic, budget)

    def deco(obj: Any) -> Any:
        obj.name = name
        obj.config_cls = config_cls
        _REGISTRY[name] = PlannerInfo(
            name=name,
            factory=obj,
            config_cls=config_cls,
            summary=summary,
            kind=kind,
            stochastic=bool(stochastic),
            budget_fields=budget,
            defaults=dict(defaults or {}),
            module=getattr(obj, "__module__", ""),
        )
        return obj

    return deco


def _marked_modules(path: Path, prefix: str) -> Iterator[str]:
    """The dotted names of the modules under `path` (recursively, sorted) whose source sets the marker."""
    for info in sorted(pkgutil.iter_modules([str(path)]), key=lambda m: m.name):
        sub = path / info.name
        if info.ispkg:
            init = sub / "__init__.py"
            if init.is_file() and _MARKER_RE.search(init.read_text(encoding="utf-8")):
                yield prefix + info.name
            yield from _marked_modules(sub, f"{prefix}{info.name}.")
        else:
            src = path / f"{info.name}.py"
            if src.is_file() and _MARKER_RE.search(src.read_text(encoding="utf-8")):
                yield prefix + info.name


def discover() -> list[str]:
    """Import every module of the planners package that registers planners (once); their names, in order."""
    global _discovered
    with _lock:
        if _discovered is None:
            mods = list(_marked_modules(_PACKAGE, f"{__package__}."))
            for m in mods:
                importlib.import_module(m)
            _discovered = mods
        return list(_discovered)


def planner_names(kind: str | None = "global") -> list[str]:
    """The registered planners of `kind` ("global" by default, "local" for the DWA variants, None for all), in
    the order of their modules (sorted) and, within a module, of registration."""
    mods = discover()
    if kind is not None and kind not in KINDS:
        raise ParamError("kind", f"must be one of {', '.join(KINDS)}, not {kind!r}")
    rank = {m: i for i, m in enumerate(mods)}  # planners registered elsewhere (tests' fakes) come last
    order = sorted(enumerate(_REGISTRY.values()), key=lambda p: (rank.get(p[1].module, len(rank)), p[0]))
    return [i.name for _, i in order if kind is None or i.kind == kind]


def planner_info(name: str) -> PlannerInfo:
    discover()
    if name not in _REGISTRY:
        raise ParamError("planner", f"unknown planner {name!r}; known: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def unregister(name: str) -> None:
    """Remove a planner (tests that register fakes clean up with this)."""
    _REGISTRY.pop(name, None)


def make_planner(name: str, overrides: dict[str, Any] | None = None, config: Any | None = None) -> Any:
    """Build a registered planner; `overrides` are ``key=value`` settings validated against its Config."""
    info = planner_info(name)
    cfg = config if config is not None else info.default_config()
    if overrides:
        cfg = with_overrides(cfg, overrides)
    return info.factory(cfg)
