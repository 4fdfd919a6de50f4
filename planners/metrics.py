"""One definition for every number a user sees about a global path.

- ``expanded``: nodes taken off the open list and expanded (the paper's "number of nodes", Table II).
- ``generated``: nodes ever pushed onto the open list (including re-pushes with a better cost).
- ``length``: the Euclidean length of the final path, in grid units; ``length_m`` = length x resolution.
- ``turns``: interior vertices of the final path where the heading changes by more than 1e-9 rad.
- ``turn_deg``: the sum of the absolute heading changes at those vertices, in degrees.
- ``min_clearance``: the smallest Euclidean distance from the final path to the boundary of a blocked cell
  (known obstacle or impassable step), in grid units; ``None`` when the map has no obstacle.
  ``min_clearance_m`` is the same in metres.
- ``time_ms``: wall time of search plus smoothing, in milliseconds (not including JIT compilation). A
  search reused by a `planners.search_memo.SearchMemo` (``search_reused`` True) keeps the ``time_ms`` of the
  search it reuses: the same search, so the planner's time on this map.
- ``search_reused``: True when the search was not run again because the map edit since the memoised search
  changed no cell it read (`planners.search_memo`; the dashboard's traditional A* and Dijkstra); the path,
  counts and costs are then those of that search, bit for bit, and the path's metrics are recomputed.
- ``budget_exhausted`` (``visgraph``): present, and True, only when its ``time_budget_ms`` ran out before
  the search finished, so ``found`` is False without proving there is no path.
- ``above_optimum_pct`` (shown in the dashboard's Planning tab as "Above the shortest possible path"):
  ``(length / optimum - 1) x 100``, where ``optimum`` is the ``length`` of the exact any-angle shortest path
  (``visgraph``) between the same start and goal on the same planning grid; ``None`` when either is missing
  or the optimum is 0 (`above_optimum_pct`).
- ``cost``: the search's own cost G(goal) (equals ``length`` of the raw path for plain A*/Dijkstra; includes
  repulsion and crossing costs for the improved A*).
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import path_clearance

TURN_EPS_RAD = 1e-9


def above_optimum_pct(length: float | None, optimum: float | None) -> float | None:
    """How far a path's length is above the exact any-angle optimum, in percent (module docstring)."""
    if length is None or optimum is None:
        return None
    L, o = float(length), float(optimum)
    if not (math.isfinite(L) and math.isfinite(o)) or o <= 0.0:
        return None
    return (L / o - 1.0) * 100.0


def path_length(path: np.ndarray) -> float:
    p = np.asarray(path, dtype=np.float64)
    if len(p) < 2:
        return 0.0
    return float(np.hypot(*np.diff(p, axis=0).T).sum())


def turn_angles(path: np.ndarray) -> np.ndarray:
    """Absolute heading change (rad) at each interior vertex; zero-length segments are skipped."""
    p = np.asarray(path, dtype=np.float64)
    if len(p) >= 2:
        d = np.diff(p, axis=0)
        d = d[np.hypot(d[:, 0], d[:, 1]) > 1e-12]
    else:
        d = np.zeros((0, 2))
    if len(d) < 2:
        return np.zeros(0)
    h = np.arctan2(d[:, 1], d[:, 0])
    dh = np.diff(h)
    dh = (dh + math.pi) % (2 * math.pi) - math.pi
    # a reversal is a turn of pi (the wrap maps +pi to -pi; keep its magnitude)
    return np.abs(dh)


def path_metrics(path: np.ndarray, blocked: np.ndarray, resolution: float) -> dict:
    """The geometric metrics of a final path (length, turns, turn_deg, min_clearance)."""
    ang = turn_angles(path)
    turns = ang[ang > TURN_EPS_RAD]
    L = path_length(path)
    c = path_clearance(blocked, path)
    return {
        "length": L,
        "length_m": L * resolution,
        "turns": len(turns),
        "turn_deg": float(np.degrees(turns).sum()),
        "min_clearance": None if math.isinf(c) else c,
        "min_clearance_m": None if math.isinf(c) else c * resolution,
    }
