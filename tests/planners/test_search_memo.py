"""`planners.search_memo.SearchMemo`: a search reused after an edit equals a new search, bit for bit.

The oracle is the same planner without a memo on the edited map (a fresh search). The property runs random
edit sequences (obstacles painted and erased, passable steps, the start and goal moved) on random maps; the
hand-worked cases pin which edits are reused and that the path's metrics are recomputed on the new map.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from app.dashboard.planning import REUSED_MARK, PlanRequest, metrics_rows, run_planners
from planners.grid import Cell, empty_map, random_map
from planners.registry import make_planner
from planners.search_memo import SearchMemo

VOLATILE = ("time_ms", "search_reused")


def _same(a, b) -> None:
    """Two PlanResults are the same plan: path, cells, counts, cost, heatmap and every other metric."""
    assert a.found == b.found and a.status == b.status
    np.testing.assert_array_equal(a.raw_path, b.raw_path)
    np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.expanded_mask, b.expanded_mask)
    assert a.cost == b.cost or (np.isnan(a.cost) and np.isnan(b.cost))
    ma = {k: v for k, v in a.metrics.items() if k not in VOLATILE}
    mb = {k: v for k, v in b.metrics.items() if k not in VOLATILE}
    assert ma == mb
    assert [(c.cell, c.height, c.strategy) for c in a.crossings] == [
        (c.cell, c.height, c.strategy) for c in b.crossings
    ]


edit = st.tuples(
    st.sampled_from(["obstacle", "free", "step", "rect", "start", "goal"]),
    st.integers(0, 10_000),
    st.integers(0, 10_000),
    st.integers(1, 4),
)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    w=st.integers(6, 36),
    h=st.integers(6, 36),
    density=st.floats(0.0, 0.35),
    seed=st.integers(0, 10_000),
    planner=st.sampled_from(
        [
            ("astar", {}),
            ("astar", {"corner": "nocut", "heuristic": "octile"}),
            ("astar", {"heuristic": "manhattan"}),
            ("dijkstra", {}),
        ]
    ),
    edits=st.lists(edit, min_size=1, max_size=8),
)
def test_a_reused_search_equals_a_new_search_after_any_edit_sequence(w, h, density, seed, planner, edits):
    name, over = planner
    gm = random_map(w, h, density, seed)
    memo = SearchMemo()
    p = make_planner(name, over or None)
    p.plan(gm, memo=memo)
    for kind, a, b, size in edits:
        x, y = a % w, b % h
        if kind == "rect":
            gm.cells[y : y + size, x : x + size] = int(Cell.OBSTACLE)
        elif kind == "start":
            gm.start = (x, y)
        elif kind == "goal":
            gm.goal = (x, y)
        elif kind == "step":
            gm.set_cell(x, y, Cell.STEP, 0.05 * size)
        else:
            gm.set_cell(x, y, Cell.OBSTACLE if kind == "obstacle" else Cell.FREE)
        for cell in (gm.start, gm.goal):  # keep the endpoints free (a blocked one is a MapError)
            gm.set_cell(cell[0], cell[1], Cell.FREE)
        got = p.plan(gm, memo=memo)
        want = make_planner(name, over or None).plan(gm)
        _same(got, want)
        assert want.metrics["search_reused"] is False


def _corridor_case():
    """A 30 x 30 open map, start (0, 15), goal (29, 15): traditional A* (Euclidean, ties toward the deeper
    node) expands the straight row y = 15 only, so the cells it reads are the rows 14-16."""
    return empty_map(30, 30, start=(0, 15), goal=(29, 15))


def test_an_edit_far_from_the_search_is_reused_and_the_metrics_follow_the_new_map():
    gm = _corridor_case()
    memo = SearchMemo()
    p = make_planner("astar")
    first = p.plan(gm, memo=memo)
    rows = {int(y) for y in np.nonzero(first.expanded_mask)[0]}
    assert rows == {15}  # the hand-worked premise: one straight row
    assert first.metrics["min_clearance"] is None  # no obstacle yet
    gm.set_cell(15, 18, Cell.OBSTACLE)  # 3 rows from the path: outside the rows 14-16 it read
    second = p.plan(gm, memo=memo)
    assert second.metrics["search_reused"] is True
    assert second.metrics["time_ms"] == first.metrics["time_ms"]  # the reused search's own time
    # the clearance is the new map's: from y = 15 to the near face of the cell (15, 18), y = 17.5
    assert second.metrics["min_clearance"] == pytest.approx(2.5)
    _same(second, make_planner("astar").plan(gm))
    assert memo.stats.reused == 1 and memo.stats.searched == 1


def test_an_edit_beside_the_search_is_searched_again():
    gm = _corridor_case()
    memo = SearchMemo()
    p = make_planner("astar")
    p.plan(gm, memo=memo)
    gm.set_cell(15, 16, Cell.OBSTACLE)  # a neighbour the search read (it was pushed, never expanded)
    again = p.plan(gm, memo=memo)
    assert again.metrics["search_reused"] is False
    _same(again, make_planner("astar").plan(gm))
    gm.set_cell(15, 15, Cell.OBSTACLE)  # on the path
    on_path = p.plan(gm, memo=memo)
    assert on_path.metrics["search_reused"] is False
    assert on_path.metrics["length"] > 29.0  # the straight row is blocked: a detour
    assert memo.stats.reused == 0 and memo.stats.searched == 3


def test_other_settings_and_planners_are_never_mixed_up():
    gm = _corridor_case()
    memo = SearchMemo()
    make_planner("astar").plan(gm, memo=memo)
    octile = make_planner("astar", {"heuristic": "octile"}).plan(gm, memo=memo)
    assert octile.metrics["search_reused"] is False  # another configuration: its own entry
    dij = make_planner("dijkstra").plan(gm, memo=memo)
    assert dij.metrics["search_reused"] is False
    assert dij.metrics["expanded"] > octile.metrics["expanded"]  # Dijkstra floods; not A*'s search reused
    imp = make_planner("improved").plan(gm, memo=memo)
    imp2 = make_planner("improved").plan(gm, memo=memo)
    assert not imp.metrics["search_reused"] and not imp2.metrics["search_reused"]  # reads_radius None
    assert memo.stats.reused == 0


def test_the_dashboard_marks_a_reused_time_cell():
    gm = _corridor_case()
    memo = SearchMemo()
    run_planners(PlanRequest(gm, ("astar", "improved"), memo=memo))
    gm.set_cell(15, 25, Cell.OBSTACLE)
    out = run_planners(PlanRequest(gm, ("astar", "improved"), memo=memo))
    assert out.results["astar"].metrics["search_reused"] is True
    _, rows = metrics_rows(out)
    time_row = next(r for r in rows if r[0].startswith("Time"))
    assert time_row[1].endswith(REUSED_MARK)
    assert not time_row[2].endswith(REUSED_MARK)


def test_bad_memo_size():
    with pytest.raises(ValueError, match="entries"):
        SearchMemo(entries=0)
