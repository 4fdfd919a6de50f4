"""Exact reuse of a grid search across map edits: `SearchMemo`.

A search whose planner reads nothing but the cells within a fixed Chebyshev radius of the cells it expands
(traditional A* and Dijkstra: each expansion reads its 8 neighbours' state, cost, level and crossing cost,
`GridPlanner.reads_radius` = 1) runs exactly as before when an edit changes no cell of that read set: the
kernel is deterministic, its every input read is the same, so its expansions, counts, costs and path are the
same, bit for bit. The memo keeps, per planner and configuration, the planning grid the last search ran on
and the cells it expanded; on the next plan it compares the new planning grid with the old one and, when
every changed cell is farther than the radius from every expanded cell, returns the old `Search` instead of
searching again. Everything else about the result (its metrics, which read the whole map, such as the
clearance of the path) is rebuilt on the new map by the caller.

Why: on a 2048 x 2048 site map the dashboard's traditional A* expands ~0.6 M cells (0.3-0.4 s) after every
edit, while an operator's edit far from the searched region cannot change its answer (docs/dashboard.md).

The improved A* is not memoised: its heuristic weight (Eq. 3) reads the obstacle count over the rectangle
from each node to the goal, so almost any edit can change it (its search is ~15 ms at 2048² anyway). Nothing
here knows about the dashboard; the memo is an object its owner passes to `GridPlanner.plan(memo=...)`, not
global state.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

from .planning_grid import PlanningGrid

Search = Any  # planners.base.Search (not imported: planners.base imports this module)

#: Searches kept (one per planner and configuration; the dashboard plans two to four planners per map).
MEMO_ENTRIES = 8
#: An edit that changes more than this share of the cells is searched again without checking the cells
#: one by one (the check would cost about as much as the search it saves).
MAX_CHANGED_SHARE = 0.05


def _copy(a: np.ndarray | None) -> np.ndarray | None:
    return None if a is None else np.array(a, copy=True)


def _changed(old: np.ndarray | None, new: np.ndarray | None) -> np.ndarray | None:
    """Flat indices where two optional layer arrays differ; None when one is absent and the other is not
    (every cell may then read differently)."""
    if old is None and new is None:
        return np.zeros(0, np.intp)
    if old is None or new is None or old.shape != new.shape or old.dtype != new.dtype:
        return None
    return np.flatnonzero(old != new)


@dataclass
class _Entry:
    blocked: np.ndarray
    cost: np.ndarray | None
    level: np.ndarray | None
    enter: np.ndarray | None
    start: tuple[int, int]
    goal: tuple[int, int]
    search: Search
    elapsed_ms: float


@dataclass
class MemoStats:
    """How the memo's lookups ended (for the benches and the dashboard's status line)."""

    reused: int = 0
    searched: int = 0


class SearchMemo:
    """Thread-safe: the dashboard's planners plan on threads of their own and share one memo."""

    def __init__(self, entries: int = MEMO_ENTRIES) -> None:
        if entries < 1:
            raise ValueError(f"entries: must be >= 1, got {entries}")
        self._entries: OrderedDict[Any, _Entry] = OrderedDict()
        self._max = int(entries)
        self._lock = threading.Lock()
        self.stats = MemoStats()

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()

    def lookup(self, key: Any, pg: PlanningGrid, radius: int) -> tuple[Search, float] | None:
        """The memoised (search, its elapsed ms) for `key` if it provably equals a new search on `pg`."""
        with self._lock:
            e = self._entries.get(key)
            if e is not None:
                self._entries.move_to_end(key)
        if e is None or e.start != pg.start or e.goal != pg.goal or e.blocked.shape != pg.blocked.shape:
            return self._miss()
        if e.search.closed is None:
            return self._miss()
        parts = [
            _changed(e.blocked, pg.blocked),
            _changed(e.cost, pg.cost),
            _changed(e.level, pg.level),
            _changed(e.enter, pg.enter),
        ]
        if any(p is None for p in parts):
            return self._miss()
        changed = np.unique(np.concatenate(parts))
        if changed.size > MAX_CHANGED_SHARE * pg.blocked.size:
            return self._miss()
        if changed.size and _touches(e.search.closed, changed, radius):
            return self._miss()
        with self._lock:
            self.stats.reused += 1
        return e.search, e.elapsed_ms

    def store(self, key: Any, pg: PlanningGrid, search: Search, elapsed_ms: float) -> None:
        if search.closed is None:
            return
        e = _Entry(
            blocked=np.array(pg.blocked, dtype=bool, copy=True),
            cost=_copy(pg.cost),
            level=_copy(pg.level),
            enter=_copy(pg.enter),
            start=tuple(pg.start),
            goal=tuple(pg.goal),
            search=search,
            elapsed_ms=float(elapsed_ms),
        )
        with self._lock:
            self._entries[key] = e
            self._entries.move_to_end(key)
            while len(self._entries) > self._max:
                self._entries.popitem(last=False)

    def _miss(self) -> None:
        with self._lock:
            self.stats.searched += 1
        return None


def _touches(closed: np.ndarray, changed: np.ndarray, radius: int) -> bool:
    """Whether any flat cell index in `changed` lies within Chebyshev `radius` of an expanded cell."""
    H, W = closed.shape
    ys, xs = np.divmod(changed, W)
    for dy in range(-radius, radius + 1):
        for dx in range(-radius, radius + 1):
            y = ys + dy
            x = xs + dx
            ok = (y >= 0) & (y < H) & (x >= 0) & (x < W)
            if closed[y[ok], x[ok]].any():
                return True
    return False
