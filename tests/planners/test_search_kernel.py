"""The grid search kernel is one compiled specialisation for every way the planners call it, and the heap
helpers one for the grid kernel and the open list of the reference planners alike (issue 16.1: each extra
specialisation recompiled the whole kernel, or the helpers, on a cold cache)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from planners import search_kernel as sk
from planners.io import load_map, load_movingai
from planners.registry import make_planner

ROOT = Path(__file__).resolve().parents[2]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.flags.writeable = False
    return a


def test_every_caller_shares_one_kernel_specialisation():
    gm = load_map(ROOT / "maps" / "map1.yaml")
    for name, sets in (
        ("astar", {}),
        ("astar", {"heuristic": "octile", "corner": "nocut"}),
        ("dijkstra", {}),
        ("improved", {}),  # Eq. 2-3 weights from the map cache's read-only summed-area table
        ("jps", {}),  # the reference planners share the heap helpers through planners.open_list
        ("theta", {}),
    ):
        assert make_planner(name, sets).plan(gm).found, name
    room = load_movingai(ROOT / "maps" / "movingai" / "64room_005.map")
    blocked = room.planning_blocked()
    free = np.argwhere(~blocked)
    a, b = free[0][::-1], free[-1][::-1]  # numpy int64 coordinates, [x, y]
    H, W = blocked.shape
    level = np.zeros((H, W), np.int64)
    level[: H // 2] = 1
    variants = [
        dict(heuristic="octile", corner_nocut=1),  # an int flag
        dict(heuristic="euclidean", corner_nocut=np.bool_(False), extra=_frozen(np.full((H, W), 0.25))),
        dict(heuristic="zero", corner_nocut=True, level=level, enter=np.full((H, W), 2.0, np.float32)),
        dict(
            heuristic="manhattan",
            corner_nocut=False,
            use_p_weight=True,
            p_floor=1,
            adaptive=True,
            th2=1,
            th3=0,
        ),
    ]
    for kw in variants:
        found, *_ = sk.run_search(blocked, (a[0].astype(np.int32), a[1]), tuple(b), **kw)
        assert found, kw
    sigs = sk._astar.signatures
    assert len(sigs) == 1, f"{len(sigs)} specialisations of _astar: {sigs}"
    # the heap helpers too (when compiled in this process; loaded from the cache they are part of _astar's code)
    for helper in (
        sk._get,
        sk._place,
        sk._sift_up,
        sk._sift_down,
        sk._pop_fill,
        sk._heap_buffer,
        sk._p_weight,
    ):
        assert len(helper.signatures) <= 1, (helper.py_func.__name__, helper.signatures)


def test_open_list_growth_keeps_the_search_exact():
    """Dijkstra from the centre of an open 1501 x 1501 grid holds up to 6000 open cells, past the heap's first
    4096 entries, so the open list grows (between expansions, see `_astar`) at least once, with the 8 moves
    and with the 48 of the adaptive neighbourhood. The cost to a corner is the exact straight diagonal,
    750·√2, and every cell but one (the goal is the last at its distance, tied with the three other
    corners) is expanded first."""
    side = 1501
    c = side // 2
    blocked = np.zeros((side, side), bool)
    for kw in (
        dict(corner_nocut=True),
        dict(corner_nocut=False, adaptive=True, th2=1.0, th3=1.0),  # P = 0 < th3: the 7x7 ring everywhere
    ):
        found, cells, cost, expanded, _, closed = sk.run_search(
            blocked, (c, c), (0, 0), heuristic="zero", **kw
        )
        assert found, kw
        assert cost == pytest.approx(c * np.sqrt(2.0), abs=1e-6), kw
        assert expanded == int(closed.sum()) and side * side - 4 <= expanded <= side * side, kw
        steps = np.abs(np.diff(cells, axis=0))
        assert tuple(cells[0]) == (c, c) and tuple(cells[-1]) == (0, 0)
        assert (steps.max(axis=1) <= (3 if kw.get("adaptive") else 1)).all(), kw
