"""`run_planners` plans a request's planners concurrently (on threads); its outcome must be the serial one's.

The oracle is the serial loop (`run_planners(..., concurrent=False)`, the code before issue 13's threads) on
the same request, with fresh field caches (`planners.map_cache`) for both: every result (paths, counts,
expanded masks, crossings, costs, statuses; all metrics but the wall time) and every error message, in the
same order. Bad input is covered per planner, as is a planner bug; the crossing cost config (a context
variable) must reach the planners that run in the pool's threads.
"""

from __future__ import annotations

import threading

import numpy as np
import pytest

from app.dashboard.planning import PlanOutcome, PlanRequest, run_planners
from app.paths import MAPS_DIR
from planners import io
from planners.crossing.cost import active_cost_config
from planners.grid import Cell, GridMap, random_map
from planners.map_cache import CACHE
from planners.registry import make_planner
from planners.result import PlanResult
from planners.search_kernel import _astar

MAIN = ("astar", "improved")


@pytest.fixture(autouse=True)
def _two_cpus(monkeypatch: pytest.MonkeyPatch) -> None:
    """The threads run on a one-CPU runner too (`run_planners` plans serially on one CPU)."""
    import app.dashboard.planning as planning

    monkeypatch.setattr(planning, "_cpus", lambda: 2)


def _same_result(a: PlanResult, b: PlanResult) -> None:
    assert a.planner == b.planner and a.found == b.found and a.status == b.status
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.raw_path, b.raw_path)
    if a.expanded_mask is None:
        assert b.expanded_mask is None
    else:
        np.testing.assert_array_equal(a.expanded_mask, b.expanded_mask)
    assert a.cost == b.cost or (np.isnan(a.cost) and np.isnan(b.cost))
    assert a.crossings == b.crossings
    ma = {k: v for k, v in a.metrics.items() if k != "time_ms"}
    mb = {k: v for k, v in b.metrics.items() if k != "time_ms"}
    assert ma == mb


def _same_outcome(con: PlanOutcome, ser: PlanOutcome) -> None:
    assert list(con.errors.items()) == list(ser.errors.items())
    assert list(con.results) == list(ser.results)
    for name in ser.results:
        _same_result(con.results[name], ser.results[name])


def _both(req: PlanRequest) -> tuple[PlanOutcome, PlanOutcome]:
    CACHE.clear()
    ser = run_planners(req, concurrent=False)
    CACHE.clear()
    con = run_planners(req)
    CACHE.clear()
    return con, ser


def _stepped(seed: int) -> GridMap:
    """A random map with a row of low steps across it (crossable at a cost) and one too high to cross."""
    gm = random_map(80, 60, 0.2, seed)
    gm.cells[30, 5:75] = Cell.STEP
    gm.heights[30, 5:75] = 0.05
    gm.heights[30, 40] = 0.9
    gm.cells[30, 0:5] = Cell.OBSTACLE
    gm.cells[30, 75:] = Cell.OBSTACLE
    return gm


@pytest.mark.parametrize(
    "gm",
    [
        random_map(96, 96, 0.25, 3),
        random_map(120, 70, 0.1, 8),
        _stepped(5),
        io.load_map(MAPS_DIR / "map2.yaml"),
    ],
    ids=["random-dense", "random-sparse", "steps", "map2"],
)
def test_concurrent_outcome_equals_the_serial_one(gm: GridMap) -> None:
    req = PlanRequest(gm, (*MAIN, "dijkstra", "theta"))
    con, ser = _both(req)
    assert not ser.errors and set(ser.results) == set(req.planners)
    assert all(r.found for r in ser.results.values())
    _same_outcome(con, ser)


def test_no_path_is_the_same_concurrently() -> None:
    gm = random_map(40, 40, 0.1, 1)
    gm.cells[:, 20] = Cell.OBSTACLE  # a full wall
    con, ser = _both(PlanRequest(gm, MAIN))
    assert not ser.errors and not any(r.found for r in ser.results.values())
    _same_outcome(con, ser)


def test_bad_input_per_planner_is_the_same_concurrently() -> None:
    gm = random_map(40, 40, 0.1, 2)
    bad = {
        "astar": {"heuristic": "bogus"},
        "improved": {"sparse_threshold": 0.1, "open_threshold": 0.5},  # check(): open above sparse
        "theta": {"no_such_key": 1},
    }
    req = PlanRequest(gm, ("astar", "improved", "dijkstra", "theta"), bad)
    con, ser = _both(req)
    assert set(ser.errors) == {"astar", "improved", "theta"} and list(ser.results) == ["dijkstra"]
    assert "heuristic" in ser.errors["astar"] and "open_threshold" in ser.errors["improved"]
    assert "no_such_key" in ser.errors["theta"]
    _same_outcome(con, ser)

    # a start on an obstacle: each planner's own one-line MapError (not the map's: validate() passes)
    blocked_start = random_map(40, 40, 0.1, 2)
    blocked_start.cells[0, 0] = Cell.OBSTACLE
    con, ser = _both(PlanRequest(blocked_start, MAIN))
    assert set(ser.errors) in ({"map"}, set(MAIN)) and not ser.results
    _same_outcome(con, ser)

    # a bad crossing cost group stops the request before any planner, in both
    con, ser = _both(PlanRequest(gm, MAIN, {"crossing_cost": {"equivalent_speed": -1.0}}))
    assert "crossing_cost.equivalent_speed" in ser.errors["params"]
    _same_outcome(con, ser)


def test_a_planner_bug_is_one_line_in_its_column(monkeypatch: pytest.MonkeyPatch) -> None:
    from planners.improved import ImprovedAStar

    def broken(self, pg, t0):
        raise RuntimeError("boom")

    monkeypatch.setattr(ImprovedAStar, "search", broken)
    con, ser = _both(PlanRequest(random_map(30, 30, 0.1, 4), MAIN))
    assert ser.errors == {"improved": "improved failed: RuntimeError: boom"} and list(ser.results) == [
        "astar"
    ]
    _same_outcome(con, ser)


def test_the_crossing_cost_config_reaches_every_planners_thread(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each planner sees the request's `crossing_cost` group, whichever thread plans it; and it changes the
    plan (the oracle: a planner run directly under `use_cost_config` with the same config)."""
    from planners.base import GridPlanner
    from planners.crossing.cost import cost_config, use_cost_config

    seen: dict[str, tuple[str, float]] = {}
    plan = GridPlanner.plan

    def spy(self, gm, *a, **k):
        seen[self.name] = (threading.current_thread().name, active_cost_config().equivalent_speed)
        return plan(self, gm, *a, **k)

    monkeypatch.setattr(GridPlanner, "plan", spy)
    gm = _stepped(6)
    over = {"crossing_cost": {"equivalent_speed": 0.05}}  # crossings 20x dearer than the default
    con, ser = _both(PlanRequest(gm, MAIN, over))
    _same_outcome(con, ser)
    assert {s for _, s in seen.values()} == {0.05}
    assert seen["astar"][0] != seen["improved"][0]  # the last run (concurrent) planned on two threads
    with use_cost_config(cost_config(over["crossing_cost"])):
        direct = make_planner("improved").plan(gm)
    _same_result(con.results["improved"], direct)
    default = run_planners(PlanRequest(gm, MAIN))
    assert default.results["improved"].cost != con.results["improved"].cost


def test_the_search_kernel_releases_the_gil() -> None:
    """What lets the planners overlap: `_astar` is compiled with nogil (it touches no Python object)."""
    assert _astar.targetoptions.get("nogil") is True


def test_at_most_one_planner_per_cpu_plans_at_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each planner holds its own search arrays (~0.1 GB at 2048²): a long "Compare also" list plans at most
    `_cpus()` (here 2) at once, and the outcome is still the serial one's."""
    import time

    from planners.base import GridPlanner

    running, most = [0], [0]
    lock = threading.Lock()
    plan = GridPlanner.plan

    def counting(self, gm, *a, **k):
        with lock:
            running[0] += 1
            most[0] = max(most[0], running[0])
        try:
            time.sleep(0.02)  # so that planners allowed to overlap do
            return plan(self, gm, *a, **k)
        finally:
            with lock:
                running[0] -= 1

    monkeypatch.setattr(GridPlanner, "plan", counting)
    names = (*MAIN, "dijkstra", "theta", "lazy-theta", "jps")
    con, ser = _both(PlanRequest(random_map(50, 50, 0.15, 9), names))
    assert not ser.errors and list(ser.results) == list(names)
    _same_outcome(con, ser)
    assert most[0] == 2
