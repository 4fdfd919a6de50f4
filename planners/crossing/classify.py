"""Obstacle classification (the paper's Table I).

Table I writes the classes with strict inequalities, ``h < h_max/2``, ``h_max/2 < h < h_max`` and
``h > h_max``, which leaves ``h == h_max/2`` and ``h == h_max`` unassigned. We close the gaps as issue 4
asks, so that every height has exactly one class:

- ``0 <= h < h_max/2``          -> ``"strategy-1"``
- ``h_max/2 <= h <= h_max``     -> ``"strategy-2"`` (h_max itself is still passable: it *is* the limit)
- ``h > h_max``                 -> ``"impassable"``

Heights are in metres. A negative or NaN height is an error, and so is a height above `PLAUSIBLE_MAX_M`:
no step in a cable trench is that tall, so it is almost certainly millimetres or centimetres given by
mistake (say 200 for 0.2 m).
"""

from __future__ import annotations

import math

from planners.params import ParamError

STRATEGY_1 = "strategy-1"
STRATEGY_2 = "strategy-2"
IMPASSABLE = "impassable"

#: Heights above this many metres are rejected as a unit mistake (mm or cm given for m).
PLAUSIBLE_MAX_M = 5.0


def check_height(h: float, key: str = "height") -> float:
    """Return `h` as a float in metres, or raise `ParamError(key, ...)` for a negative, NaN or mis-scaled one."""
    if isinstance(h, bool):
        raise ParamError(key, f"expected a height in metres, got {h!r}")
    try:
        v = float(h)
    except (TypeError, ValueError):
        raise ParamError(key, f"expected a height in metres, got {h!r}") from None
    if math.isnan(v):
        raise ParamError(key, "is NaN; expected a height in metres")
    if v < 0:
        raise ParamError(key, f"must be >= 0 m, got {v:g}")
    if v > PLAUSIBLE_MAX_M:
        raise ParamError(
            key,
            f"{v:g} m is not a plausible step height; heights are in metres "
            f"(did you mean {v / 1000:g} m = {v:g} mm, or {v / 100:g} m = {v:g} cm?)",
        )
    return v


def classify(h: float, h_max: float = 0.30) -> str:
    """Table I: ``"strategy-1"`` | ``"strategy-2"`` | ``"impassable"`` (boundaries in the module docstring)."""
    v = check_height(h)
    hm = check_height(h_max, "h_max")
    if hm <= 0:
        raise ParamError("h_max", f"must be > 0 m, got {hm:g}")
    if v < hm / 2:
        return STRATEGY_1
    if v <= hm:
        return STRATEGY_2
    return IMPASSABLE
