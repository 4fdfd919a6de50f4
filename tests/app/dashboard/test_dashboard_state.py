"""Server-side tests of the dashboard, without a browser: click-to-cell, tools, undo/redo, history limits,
stale-result dropping, the Table II layout."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from app.dashboard.geometry import (
    cell_colours,
    instance_positions,
    instance_to_cell,
    ray_to_cell,
)
from app.dashboard.planning import (
    OPTIMUM_MAX_CELLS,
    OPTIMUM_ROW,
    LatestWorker,
    PlanOutcome,
    metrics_rows,
    reduction_pct,
    shortest_possible,
)
from app.dashboard.state import AppState, DashboardConfig, Tool
from planners.grid import Cell, GridMap, empty_map
from planners.metrics import above_optimum_pct
from planners.result import PlanResult


def small_map() -> GridMap:
    return empty_map(10, 8, start=(0, 0), goal=(9, 7), resolution=0.5)


# ------------------------------------------------------------------------------------------ click to cell
def test_ray_straight_down_hits_the_cell_under_it():
    # resolution 0.5 m: cell (3, 2) is centred at (1.5, 1.0) m and covers [1.25, 1.75) x [0.75, 1.25).
    assert ray_to_cell((1.5, 1.0, 10.0), (0, 0, -1), 10, 8, 0.5) == (3, 2)
    assert ray_to_cell((1.74, 0.76, 3.0), (0, 0, -2), 10, 8, 0.5) == (3, 2)
    assert ray_to_cell((1.76, 0.76, 3.0), (0, 0, -2), 10, 8, 0.5) == (4, 2)


def test_oblique_ray_is_intersected_with_the_ground_plane():
    # From (0, 0, 4) towards (+1, +1, -1): meets z = 0 at (4, 4) m = grid (8, 8) at resolution 0.5 -> outside
    # an 8-row map, inside a 9x9 one.
    assert ray_to_cell((0, 0, 4), (1, 1, -1), 10, 8, 0.5) is None
    assert ray_to_cell((0, 0, 4), (1, 1, -1), 9, 9, 0.5) == (8, 8)
    # Unnormalised direction gives the same point.
    assert ray_to_cell((0, 0, 4), (3, 3, -3), 9, 9, 0.5) == (8, 8)


@pytest.mark.parametrize(
    "origin,direction",
    [
        ((1, 1, 5), (0, 1, 0)),  # parallel to the ground
        ((1, 1, 5), (0, 0, 1)),  # pointing away
        ((1, 1, 5), (math.nan, 0, -1)),  # not finite
        ((-3, 1, 5), (0, 0, -1)),  # left of the map (cell x = -6)
    ],
)
def test_rays_that_miss_give_none(origin, direction):
    assert ray_to_cell(origin, direction, 10, 8, 0.5) is None


def test_instances_are_row_major_and_match_the_ray_mapping():
    w, h, res = 7, 5, 0.25
    pos = instance_positions(w, h, res)
    for i in (0, 6, 7, 20, 34):
        x, y = instance_to_cell(i, w)
        assert ray_to_cell((pos[i, 0], pos[i, 1], 2.0), (0.0, 0.0, -1.0), w, h, res) == (x, y)
        assert i == y * w + x


def test_cell_colours_distinguish_kinds_and_shade_steps_by_height():
    gm = small_map()
    gm.set_cell(1, 0, Cell.OBSTACLE)
    gm.set_cell(2, 0, Cell.UNKNOWN)
    gm.set_cell(3, 0, Cell.STEP, 0.05)
    gm.set_cell(4, 0, Cell.STEP, 0.30)
    c = cell_colours(gm)
    kinds = [tuple(c[i]) for i in range(5)]
    assert len(set(kinds)) == 5
    # Higher step -> darker.
    assert c[4].astype(int).sum() < c[3].astype(int).sum()


# ------------------------------------------------------------------------------------------ tools
def test_painting_twice_is_painting_once_and_erase_clears():
    # The tools paint, never toggle: a click the browser delivers twice cannot flip the cell back.
    st = AppState(small_map())
    assert st.apply_tool(Tool.OBSTACLE, (4, 4)).changed
    assert st.gm.cells[4, 4] == Cell.OBSTACLE
    out = st.apply_tool(Tool.OBSTACLE, (4, 4))
    assert out.ok and not out.changed and st.gm.cells[4, 4] == Cell.OBSTACLE
    assert st.version == 1
    assert st.undo().ok and st.gm.cells[4, 4] == Cell.FREE and not st.can_undo  # the repeat: no undo step
    assert st.redo().ok
    assert st.apply_tool(Tool.ERASE, (4, 4)).changed and st.gm.cells[4, 4] == Cell.FREE
    assert not st.apply_tool(Tool.ERASE, (4, 4)).changed
    # Painting another kind over a cell replaces its kind.
    st.apply_tool(Tool.OBSTACLE, (4, 4))
    assert st.apply_tool(Tool.UNKNOWN, (4, 4)).changed and st.gm.cells[4, 4] == Cell.UNKNOWN
    assert st.version == 6


def test_each_cell_tool_sets_its_kind_and_erase_clears():
    st = AppState(small_map())
    st.apply_tool(Tool.UNKNOWN, (1, 1))
    st.apply_tool(Tool.STEP, (2, 1), step_height=0.2)
    assert st.gm.cells[1, 1] == Cell.UNKNOWN
    assert st.gm.cells[1, 2] == Cell.STEP and st.gm.heights[1, 2] == 0.2
    # A step of another height replaces the height; the same height again changes nothing.
    st.apply_tool(Tool.STEP, (2, 1), step_height=0.1)
    assert st.gm.cells[1, 2] == Cell.STEP and st.gm.heights[1, 2] == 0.1
    assert not st.apply_tool(Tool.STEP, (2, 1), step_height=0.1).changed
    assert st.gm.cells[1, 2] == Cell.STEP and st.gm.heights[1, 2] == 0.1
    st.apply_tool(Tool.ERASE, (2, 1))
    st.apply_tool(Tool.ERASE, (1, 1))
    assert (st.gm.cells == Cell.FREE).all() and (st.gm.heights == 0).all()


@pytest.mark.parametrize("h", [0.0, -0.1, math.nan, 2.0])
def test_bad_step_height_is_rejected(h):
    st = AppState(small_map())
    out = st.apply_tool(Tool.STEP, (2, 1), step_height=h)
    assert not out.ok and "step height" in out.message
    assert st.version == 0 and (st.gm.cells == Cell.FREE).all()


def test_start_on_an_obstacle_is_refused_and_nothing_changes():
    st = AppState(small_map())
    st.apply_tool(Tool.OBSTACLE, (5, 5))
    before = st.gm.copy()
    v = st.version
    out = st.apply_tool(Tool.START, (5, 5))
    assert not out.ok and "obstacle" in out.message and "start" in out.message
    assert st.gm == before and st.version == v
    out = st.apply_tool(Tool.GOAL, (0, 0))  # the start
    assert not out.ok and st.gm.goal == (9, 7)


def test_painting_over_start_is_refused():
    st = AppState(small_map())
    out = st.apply_tool(Tool.OBSTACLE, (0, 0))
    assert not out.ok and "start" in out.message
    assert st.gm.cells[0, 0] == Cell.FREE


def test_set_start_and_goal():
    st = AppState(small_map())
    assert st.apply_tool(Tool.START, (2, 3)).changed
    assert st.apply_tool(Tool.GOAL, (8, 1)).changed
    assert st.gm.start == (2, 3) and st.gm.goal == (8, 1)


def test_clicks_outside_or_without_a_cell_are_refused():
    st = AppState(small_map())
    assert not st.apply_tool(Tool.OBSTACLE, None).ok
    assert not st.apply_tool(Tool.OBSTACLE, (10, 0)).ok
    assert not st.apply_tool("bogus", (1, 1)).ok
    assert st.version == 0


def test_waypoint_tool_builds_a_dynamic_obstacle():
    st = AppState(small_map())
    out = st.apply_tool(Tool.WAYPOINT, (1, 1))
    assert out.ok and not out.changed and not st.gm.dynamic  # one point is not an obstacle yet
    assert st.apply_tool(Tool.WAYPOINT, (5, 1)).changed
    assert st.apply_tool(Tool.WAYPOINT, (5, 5)).changed
    assert len(st.gm.dynamic) == 1
    assert st.gm.dynamic[0].path == [(1.0, 1.0), (5.0, 1.0), (5.0, 5.0)]
    assert st.gm.dynamic[0].speed == DashboardConfig().dynamic_speed
    st.new_dynamic_obstacle()
    st.apply_tool(Tool.WAYPOINT, (8, 2))
    st.apply_tool(Tool.WAYPOINT, (8, 6))
    assert len(st.gm.dynamic) == 2 and st.gm.dynamic[1].path == [(8.0, 2.0), (8.0, 6.0)]
    st.gm.validate()


def test_a_drag_stroke_paints_one_kind_and_is_one_undo_step():
    st = AppState(small_map())
    st.apply_tool(Tool.OBSTACLE, (3, 3))  # already an obstacle: the stroke paints over it, no toggle
    st.begin_stroke()
    for x in (1, 2, 3, 3, 4, 5, 5):  # pointer updates may repeat a cell
        st.apply_tool(Tool.OBSTACLE, (x, 3))
    st.end_stroke()
    assert (st.gm.cells[3, 1:6] == Cell.OBSTACLE).all()  # (3, 3) was not toggled off mid-stroke
    st.undo()
    assert list(st.gm.cells[3, :6]) == [0, 0, 0, 1, 0, 0]
    # An erase stroke clears, also over cells that are already free.
    st.redo()
    st.begin_stroke()
    for x in (0, 2, 3, 4, 4, 6):
        st.apply_tool(Tool.ERASE, (x, 3))
    st.end_stroke()
    assert list(st.gm.cells[3, :7]) == [0, 1, 0, 0, 0, 1, 0]
    st.undo()
    assert (st.gm.cells[3, 1:6] == Cell.OBSTACLE).all()  # the erase stroke was one undo step


# ------------------------------------------------------------------------------------------ history
def test_undo_redo_round_trip_and_redo_cleared_by_a_new_edit():
    st = AppState(small_map())
    states = [st.gm.copy()]
    for i in range(5):
        st.apply_tool(Tool.OBSTACLE, (i + 1, 2))
        states.append(st.gm.copy())
    for i in range(5, 0, -1):
        assert st.undo().ok
        assert st.gm == states[i - 1]
    assert not st.undo().ok
    for i in range(1, 6):
        assert st.redo().ok
        assert st.gm == states[i]
    st.undo()
    st.apply_tool(Tool.UNKNOWN, (7, 7))
    assert not st.redo().ok


def test_history_holds_at_least_50_steps_and_is_bounded():
    cfg = DashboardConfig(history_steps=60)
    st = AppState(empty_map(80, 2, start=(0, 0), goal=(79, 1)), config=cfg)
    for x in range(1, 79):
        st.apply_tool(Tool.OBSTACLE, (x, 0))
    n = 0
    while st.undo().ok:
        n += 1
    assert n == 60
    # The 60 undone edits are the last 60: cells 1..18 stay obstacles.
    assert (st.gm.cells[0, 1:19] == Cell.OBSTACLE).all() and (st.gm.cells[0, 19:79] == Cell.FREE).all()


def test_clear_and_random_are_undoable():
    st = AppState(small_map())
    st.apply_tool(Tool.OBSTACLE, (4, 4))
    before = st.gm.copy()
    st.clear()
    assert (st.gm.cells == Cell.FREE).all()
    st.undo()
    assert st.gm == before
    assert st.randomize(0.3, 7).ok
    a = st.gm.copy()
    st.randomize(0.3, 7)
    assert st.gm == a  # same seed, same map
    st.randomize(0.3, 8)
    assert st.gm != a
    assert not st.randomize(1.5, 1).ok
    assert not st.randomize(math.nan, 1).ok


def test_upload_over_the_limit_or_empty_changes_nothing():
    st = AppState(small_map(), config=DashboardConfig(upload_limit_kb=1))
    before = st.gm.copy()
    out = st.upload("big.map", b"x" * 2048)
    assert not out.ok and "limit" in out.message and "big.map" in out.message
    assert not st.upload("empty.yaml", b"").ok
    assert st.gm == before and st.version == 0


# ------------------------------------------------------------------------------------------ concurrency
def test_concurrent_edits_from_many_threads_are_all_applied():
    st = AppState(empty_map(40, 40, start=(0, 0), goal=(39, 39)))
    seen = []
    st.subscribe(seen.append)
    cells = [(x, y) for x in range(1, 39) for y in range(1, 39, 3)]

    def work(part):
        for c in part:
            st.apply_tool(Tool.OBSTACLE, c)

    ts = [threading.Thread(target=work, args=(cells[i::4],)) for i in range(4)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    assert int((st.gm.cells == Cell.OBSTACLE).sum()) == len(cells)
    assert st.version == len(cells) == len(seen)


# ------------------------------------------------------------------------------------------ worker
def test_stale_result_is_dropped_and_latest_delivered():
    gate = threading.Event()
    started = threading.Event()
    delivered: list[tuple[int, str]] = []

    def compute(req: str) -> str:
        if req == "first":
            started.set()
            gate.wait(5)
        return req.upper()

    w = LatestWorker(compute, lambda k, r: delivered.append((k, r)), debounce_s=0.0)
    try:
        w.submit(1, "first")
        assert started.wait(5)
        w.submit(2, "second")  # arrives while "first" is computing
        w.submit(3, "third")  # replaces "second" before it starts
        gate.set()
        assert w.wait_idle(10)
        assert delivered == [(3, "THIRD")]
        assert w.dropped == 1 and w.is_stale(2) and not w.is_stale(3)
    finally:
        w.stop()


def test_debounce_merges_a_burst_into_one_computation():
    calls = []
    w = LatestWorker(lambda r: calls.append(r) or r, lambda k, r: None, debounce_s=0.2)
    try:
        for i in range(10):
            w.submit(i, i)
        assert w.wait_idle(10)
        assert calls == [9]
    finally:
        w.stop()


# ------------------------------------------------------------------------------------------ Table II
def _result(name: str, found: bool = True, **m) -> PlanResult:
    return PlanResult(
        planner=name, found=found, path=np.zeros((0, 2)), raw_path=np.zeros((0, 2), int), metrics=m
    )


def test_table2_layout_and_reductions_match_the_papers_arithmetic():
    # The paper's Table II: 202 -> 84 nodes is a 58.4% reduction, 30.3848 -> 28.5241 grids is 6.1%,
    # 4 -> 2 turns is 50%, 180 -> 81.0578 degrees is 55.0%.
    m_a = dict(
        expanded=202,
        length=30.3848,
        length_m=30.3848,
        turns=4,
        turn_deg=180.0,
        min_clearance=0.0,
        time_ms=1.0,
    )
    m_i = dict(
        expanded=84,
        length=28.5241,
        length_m=28.5241,
        turns=2,
        turn_deg=81.0578,
        min_clearance=0.5,
        time_ms=0.5,
    )
    out = PlanOutcome(
        {
            "astar": _result("astar", **m_a),
            "improved": _result("improved", **m_i),
            "dijkstra": _result("dijkstra", **m_a),
        },
        {},
    )
    header, rows = metrics_rows(out, extra=("dijkstra",))
    assert header == [
        "Comparison items",
        "A* algorithm",
        "The improved A* algorithm",
        "Percentage reduction",
        "Dijkstra",
    ]
    by = {r[0]: r for r in rows}
    assert by["The number of nodes (expanded)"][1:] == ["202", "84", "58.4%", "202"]
    assert by["The length of the path (grids)"][1:4] == ["30.3848", "28.5241", "6.1%"]
    assert by["The number of turns"][3] == "50.0%"
    assert by["Total degree of turns (°)"][3] == "55.0%"
    assert by["Minimum clearance (grids)"][3] == "—"  # base 0: a reduction is undefined
    assert len(rows) == 8
    # the optimum is not known yet (it comes with the extras' job): the row waits
    assert by[OPTIMUM_ROW][1:] == ["…", "…", "—", "…"]
    out.optimum = 28.0
    by = {r[0]: r for r in metrics_rows(out, extra=("dijkstra",))[1]}
    # by hand: 30.3848 / 28 - 1 = 8.517 %, 28.5241 / 28 - 1 = 1.872 %
    assert by[OPTIMUM_ROW][1:] == ["8.5%", "1.9%", "—", "8.5%"]
    out.optimum = math.nan  # computed, and there is none (no path, out of budget, map too large)
    by = {r[0]: r for r in metrics_rows(out, extra=("dijkstra",))[1]}
    assert by[OPTIMUM_ROW][1:] == ["—", "—", "—", "—"]


def test_above_optimum_pct_edge_cases():
    assert above_optimum_pct(11.0, 10.0) == pytest.approx(10.0)
    assert above_optimum_pct(10.0, 10.0) == 0.0
    assert above_optimum_pct(None, 10.0) is None and above_optimum_pct(5.0, None) is None
    assert above_optimum_pct(5.0, 0.0) is None and above_optimum_pct(math.inf, 3.0) is None


def test_shortest_possible_hand_worked():
    # open 10 x 10: the straight line (1, 1) -> (8, 8), 7√2; a wall x = 5 for y <= 7 (the square
    # [4.5, 5.5] x [-0.5, 7.5]) forces its top-left corner (4.5, 7.5), from which the goal clears the
    # top-right corner (5.5, 7.5): at x = 5.5 the line is at y = 7.5 + 0.5 / 3.5 > 7.5
    gm = empty_map(10, 10, start=(1, 1), goal=(8, 8))
    assert shortest_possible(gm) == pytest.approx(7 * math.sqrt(2), abs=1e-12)
    gm.cells[:8, 5] = Cell.OBSTACLE
    want = math.hypot(3.5, 6.5) + math.hypot(3.5, 0.5)
    assert shortest_possible(gm) == pytest.approx(want, abs=1e-12)
    gm.cells[:, 5] = Cell.OBSTACLE
    assert shortest_possible(gm) is None
    # above OPTIMUM_MAX_CELLS the dashboard does not try (an open map: the optimum would be the straight line)
    side = int(math.isqrt(OPTIMUM_MAX_CELLS)) + 1
    assert shortest_possible(empty_map(side, side, start=(0, 0), goal=(3, 4))) is None


def test_table2_says_no_path_and_errors():
    out = PlanOutcome({"astar": _result("astar", found=False, expanded=12)}, {"improved": "improved: boom"})
    _, rows = metrics_rows(out)
    assert rows[0][1:4] == ["12", "error", "—"]
    assert rows[1][1] == "no path"


def test_reduction_pct_edge_cases():
    assert reduction_pct(10, 5) == 50.0
    assert reduction_pct(0, 5) is None
    assert reduction_pct(None, 5) is None
    assert reduction_pct(4, 6) == -50.0


# ------------------------------------------------------------------------------------------ real planners
def test_run_planners_reports_no_path_and_bad_input_as_lines_not_exceptions():
    from app.dashboard.planning import PlanRequest, run_planners, status_lines

    gm = empty_map(10, 10, start=(1, 1), goal=(8, 8))
    gm.cells[:, 5] = Cell.OBSTACLE  # a full wall: no path
    out = run_planners(PlanRequest(gm, ("astar", "improved")))
    assert not out.errors
    assert not out.results["astar"].found and not out.results["improved"].found
    lines = status_lines(out, ("astar", "improved"))
    assert any("A* algorithm: no path" in ln for ln in lines)
    _, rows = metrics_rows(out)
    assert rows[1][1:3] == ["no path", "no path"]

    bad = empty_map(10, 10, start=(1, 1), goal=(8, 8))
    bad.cells[8, 8] = Cell.OBSTACLE  # goal on an obstacle
    out = run_planners(PlanRequest(bad, ("astar", "improved")))
    assert "goal" in out.errors["map"] and not out.results
    assert status_lines(out, ("astar",))[0].startswith("map: ")

    out = run_planners(
        PlanRequest(empty_map(6, 6, start=(0, 0), goal=(5, 5)), ("astar",), {"astar": {"heuristic": "bogus"}})
    )
    assert "heuristic" in out.errors["astar"]


def test_pct_text_never_shows_negative_zero():
    from app.dashboard.planning import pct_text

    assert pct_text(None) == "—"
    assert pct_text(-0.00001) == "0.0%"
    assert pct_text(58.4158) == "58.4%"
    assert pct_text(-3.46) == "-3.5%"


def test_two_users_strokes_do_not_mix():
    st = AppState(small_map())
    st.begin_stroke("a")
    st.apply_tool(Tool.OBSTACLE, (1, 1), who="a")
    st.apply_tool(Tool.UNKNOWN, (5, 5), who="b")  # a click of another user during a's stroke
    st.apply_tool(Tool.OBSTACLE, (2, 1), who="a")
    st.end_stroke("a")
    assert st.gm.cells[1, 1] == st.gm.cells[1, 2] == Cell.OBSTACLE and st.gm.cells[5, 5] == Cell.UNKNOWN
    # b's click did not join a's stroke, and a's later cell painted a's kind: a's stroke and b's click are two
    # undo steps (snapshots, so the first undo returns to the state before b's click).
    st.undo()
    st.undo()
    assert (st.gm.cells == Cell.FREE).all()
    assert not st.can_undo


def test_snapshots_of_one_version_share_one_copy_that_later_edits_never_change():
    """`AppState.snapshot` copies the map once per version: two snapshots of a version share its arrays
    (their own `GridMap` and obstacle list), while an edit, an undo and a new map each give a new copy and
    leave every earlier snapshot as it was (the invariant the workers rely on)."""
    st = AppState(small_map())
    v1, a = st.snapshot()
    _, b = st.snapshot()
    assert a is not b and a.cells is b.cells and a.heights is b.heights and a.dynamic is not b.dynamic
    assert a.cells is not st.gm.cells
    before = a.cells.copy()
    assert st.apply_tool(Tool.OBSTACLE, (4, 3)).changed
    v2, c = st.snapshot()
    assert v2 > v1 and c.cells is not a.cells
    assert c.cells[3, 4] == Cell.OBSTACLE
    np.testing.assert_array_equal(a.cells, before)  # the earlier snapshot did not see the edit
    st.undo()
    _, d = st.snapshot()
    assert d.cells[3, 4] == Cell.FREE and c.cells[3, 4] == Cell.OBSTACLE
    assert st.load_map(empty_map(10, 8, start=(1, 1), goal=(8, 6), resolution=0.5)).ok
    _, e = st.snapshot()
    assert e.start == (1, 1) and d.start == (0, 0)
