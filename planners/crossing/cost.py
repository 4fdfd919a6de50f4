"""Crossing costs for the global planner: the paper's "unavoidable obstacles", priced so A* can choose.

A STEP cell of height h is an obstacle when h > h_max (Table I: unable to pass through) or when the
simulated crossing is refused (`plan_crossing`). Otherwise the planner may enter it at an extra cost: the
crossing sequence takes T seconds, time in which the robot could have driven ``T * equivalent_speed``
metres, so entering the cell costs ``T * equivalent_speed / resolution`` grid units more than a free cell.
The planner therefore goes around a step when the detour is shorter than that equivalent length, and
crosses it when crossing is the only way or the cheaper one.

Simulating a crossing takes a fraction of a second, and a map has few distinct step heights, so the
duration is computed once per distinct height (rounded to `HEIGHT_QUANTUM` m) and memoised; the memo is a
cache of a pure function of the height and the geometry file, not state.

`CrossingCostConfig` is the parameter group ``crossing_cost``: `trenchnav plan --set crossing_cost.KEY=V`
and the dashboard's Parameters tab set it; the planning grid reads it with `active_cost_config()` inside
``with use_cost_config(cfg):`` (a context variable, so concurrent plans in other threads keep theirs).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from planners.params import ParamError, param, with_overrides

from .classify import IMPASSABLE, check_height, classify
from .geometry import load_geometry
from .simulator import plan_crossing

#: Heights are rounded to this many metres before simulating (0.1 mm: far below any map's precision).
HEIGHT_QUANTUM = 1e-4

_H_MAX = load_geometry().h_max


@dataclass(frozen=True)
class CrossingCostConfig:
    """How steps enter the global planner's cost."""

    h_max: float = param(
        _H_MAX,
        lo=0.0,
        hi=1.0,
        unit="m",
        source="paper, section 2.4 / Table I (300 mm), read from assets/robot.yaml",
        help="steps higher than this are obstacles",
    )
    equivalent_speed: float = param(
        1.0,
        lo=0.01,
        hi=10.0,
        unit="m/s",
        source="the paper's DWA v_max = 1.0 m/s "
        "(section 3.2): crossing time is time not spent driving at full speed",
        help="turns a crossing's duration into an equivalent path length",
    )


#: The name of `CrossingCostConfig` as a parameter group (CLI ``--set crossing_cost.KEY=V``, the dashboard).
COST_GROUP = "crossing_cost"

_ACTIVE: contextvars.ContextVar[CrossingCostConfig | None] = contextvars.ContextVar(COST_GROUP, default=None)


def cost_config(overrides: Mapping[str, Any] | None = None) -> CrossingCostConfig:
    """`CrossingCostConfig` with `overrides` applied; a bad key or value names ``crossing_cost.KEY``."""
    try:
        return with_overrides(CrossingCostConfig(), dict(overrides or {}))
    except ParamError as e:
        raise ParamError(f"{COST_GROUP}.{e.key}", str(e).removeprefix(f"{e.key}: ")) from None


def active_cost_config() -> CrossingCostConfig:
    """The crossing cost config the current plan uses (the defaults outside `use_cost_config`)."""
    return _ACTIVE.get() or CrossingCostConfig()


@contextlib.contextmanager
def use_cost_config(cfg: CrossingCostConfig) -> Iterator[CrossingCostConfig]:
    """Plan with `cfg` as the crossing cost config inside the block (this thread / context only)."""
    token = _ACTIVE.set(cfg)
    try:
        yield cfg
    finally:
        _ACTIVE.reset(token)


@functools.lru_cache(maxsize=256)
def _crossing(h_q: float) -> tuple[str, float]:
    """(strategy or "impassable", duration in s) for a quantised height, from the simulator."""
    plan = plan_crossing(h_q)
    if not plan.passable or plan.strategy is None:
        return IMPASSABLE, math.inf
    return plan.strategy, plan.duration


def _quantise(h: float) -> float:
    return round(round(h / HEIGHT_QUANTUM) * HEIGHT_QUANTUM, 6)


def strategy_for(h: float, cfg: CrossingCostConfig | None = None) -> str:
    """ "strategy-1" | "strategy-2" | "impassable" for a step of height h (Table I, then the simulator)."""
    cfg = cfg or CrossingCostConfig()
    h = check_height(h)
    if classify(h, cfg.h_max) == IMPASSABLE:
        return IMPASSABLE
    return _crossing(_quantise(h))[0]


def crossing_duration(h: float) -> float:
    """Seconds the chosen crossing sequence takes for a step of height h (inf when refused)."""
    return _crossing(_quantise(check_height(h)))[1]


def step_cost_grid(
    heights: np.ndarray, step_mask: np.ndarray, resolution: float, cfg: CrossingCostConfig | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """(impassable_mask bool [H,W], extra_cost float64 [H,W] in grid units, 0 off steps) for a map's steps."""
    cfg = cfg or CrossingCostConfig()
    heights = np.asarray(heights, dtype=np.float64)
    step_mask = np.asarray(step_mask, dtype=bool)
    if heights.shape != step_mask.shape:
        raise ParamError("heights", f"shape {heights.shape} differs from the step mask's {step_mask.shape}")
    if not (isinstance(resolution, int | float) and math.isfinite(resolution) and resolution > 0):
        raise ParamError("resolution", f"must be a positive number of metres per cell, got {resolution!r}")
    blocked = np.zeros(heights.shape, dtype=bool)
    extra = np.zeros(heights.shape, dtype=np.float64)
    if not step_mask.any():
        return blocked, extra
    hs = heights[step_mask]
    for h in np.unique(hs):
        h = float(h)
        cells = step_mask & (heights == h)
        if strategy_for(h, cfg) == IMPASSABLE:
            blocked |= cells
        else:
            extra[cells] = crossing_duration(h) * cfg.equivalent_speed / resolution
    return blocked, extra
