"""The live Dashboard without a browser: its click and drag handlers (events as viser delivers them, including
a batched-mesh click without an instance index), re-planning on edits and dropping stale results."""

from __future__ import annotations

import threading
import time
from typing import Any

import numpy as np
import pytest

from app.dashboard.planning import PlanOutcome
from app.dashboard.server import create_dashboard
from planners.grid import Cell, GridMap
from tests.support import Click, Drag, FakeCamera, FakeClient, free_port

pytestmark = pytest.mark.integration  # starts a real server or subprocess (see tests/conftest.py)


def wait_drawn(dash, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if dash.drawn_version == dash.state.version and dash.worker.wait_idle(0.01):
            return
        time.sleep(0.01)
    raise AssertionError("not redrawn")


@pytest.fixture(scope="module")
def dash():
    cells = np.zeros((12, 12), dtype=np.uint8)
    gm = GridMap(cells=cells, resolution=0.5, start=(0, 0), goal=(11, 11), name="server-test")
    server, d = create_dashboard(gm, port=free_port())
    wait_drawn(d)
    yield d
    d.close()
    server.stop()


def test_a_click_without_an_instance_maps_through_the_ray(dash):
    st = dash.state
    client = FakeClient(FakeCamera((0.0, 0.0, 10.0)), [])
    # Cell (4, 6) at resolution 0.5 is centred at (2.0, 3.0) m; an oblique ray from (0, 0, 10) through it.
    target = np.array([2.0, 3.0, 0.0])
    origin = np.array([0.0, 0.0, 10.0])
    dash._on_grid_click(Click(tuple(origin), tuple(target - origin), None, client))
    assert st.gm.cells[6, 4] == Cell.OBSTACLE
    wait_drawn(dash)
    res = dash.outcome.results["astar"]
    assert (4, 6) not in {tuple(int(v) for v in c) for c in res.raw_path}
    st.undo()
    wait_drawn(dash)


def test_a_click_off_the_map_is_reported_and_changes_nothing(dash):
    client = FakeClient(FakeCamera((0.0, 0.0, 10.0)), [])
    v = dash.state.version
    dash._on_grid_click(Click((-5.0, -5.0, 10.0), (0.0, 0.0, -1.0), None, client))
    assert dash.state.version == v
    assert client.notes and "not on a map cell" in client.notes[0]


def test_a_drag_paints_cells_under_the_pointer_in_one_undo_step(dash):
    st = dash.state
    before = st.gm.copy()
    cam = (3.0, 1.0, 8.0)
    client = FakeClient(FakeCamera(cam), [])

    def on_ray(cell):  # a point on the camera ray through cell's centre (what viser's drag plane gives)
        c = np.array([cell[0] * 0.5, cell[1] * 0.5, 0.0])
        return tuple(np.array(cam) + 0.7 * (c - np.array(cam)))

    dash._on_grid_drag(Drag("start", on_ray((2, 3)), on_ray((2, 3)), 3 * 12 + 2, client))
    for x in range(3, 8):
        dash._on_grid_drag(Drag("update", on_ray((2, 3)), on_ray((x, 3)), 3 * 12 + 2, client))
    dash._on_grid_drag(Drag("end", on_ray((2, 3)), on_ray((7, 3)), 3 * 12 + 2, client))
    assert list(st.gm.cells[3, 2:8]) == [Cell.OBSTACLE] * 6
    st.undo()
    assert st.gm == before
    wait_drawn(dash)


def test_a_result_for_an_old_version_is_not_drawn(dash):
    wait_drawn(dash)
    shown = dash.outcome
    dash._deliver(dash.state.version - 1, PlanOutcome({}, {"map": "stale"}))
    assert dash.outcome is shown and dash.drawn_version == dash.state.version


def test_parameter_widgets_are_generated_from_the_specs(dash):
    from planners.improved import ImprovedConfig
    from planners.params import specs

    names = {n for g, n in dash._param_widgets if g == "improved"}
    assert names == {s.name for s in specs(ImprovedConfig)}
    assert ("dwa", "critics") not in dash._param_widgets
    assert ("dwa", "alpha") in dash._param_widgets and ("robot", "v_max") in dash._param_widgets


def test_a_movingai_map_loads_through_the_bundled_map_list_and_both_planners_find_a_path(tmp_path):
    # The MovingAI benchmark maps sit in the Map panel's bundled list beside the YAML maps; choosing one and
    # clicking "Load bundled map" loads exactly what planners.io reads from the file (start and goal: the
    # first problem of its .scen file), and both planners draw a path between them.
    from app.dashboard.state import is_bundled
    from app.paths import movingai_dir
    from planners import io

    on_disk = sorted(p.stem for p in movingai_dir().glob("*.map"))
    assert len(on_disk) == 8
    gm0 = GridMap(cells=np.zeros((6, 6), dtype=np.uint8), resolution=1.0, start=(0, 0), goal=(5, 5), name="s")
    server, d = create_dashboard(gm0, port=free_port(), drafts_dir=tmp_path)
    try:
        wait_drawn(d)
        options = tuple(d.map_dd.options)
        assert {"map1", "map2"} <= set(options)
        assert [o for o in options if o.startswith("movingai/")] == [f"movingai/{n}" for n in on_disk]
        path = movingai_dir() / "den312d.map"
        expected = io.load_map(path)
        first = io.load_scen(str(path) + ".scen")[0]
        assert (expected.start, expected.goal) == (first.start, first.goal)

        d.map_dd.value = "movingai/den312d"  # choose in the dropdown ...
        d.load_bundled_btn.value = True  # ... and click load (viser runs the click callbacks)
        st = d.state
        assert st.gm == expected and np.array_equal(st.gm.cells, expected.cells)
        assert (st.gm.width, st.gm.height) == (65, 81)
        assert st.source_path == path and is_bundled(st.source_path)
        assert d._default_save_name() == "den312d.yaml"  # a file name in the workspace, never the data's path
        wait_drawn(d)
        for name in ("astar", "improved"):
            res = d.outcome.results[name]
            assert res.found, name
            cells = [tuple(int(v) for v in c) for c in res.raw_path]
            assert cells[0] == first.start and cells[-1] == first.goal, name
            assert all(not st.gm.planning_blocked()[y, x] for x, y in cells), name
    finally:
        d.close()
        server.stop()


def _click_through(cam: np.ndarray, cell: tuple[int, int], client: Any, r: float = 0.5) -> Click:
    """A click on `cell` as viser delivers it: a ray from the camera through the cell's centre, no instance."""
    c = np.array([cell[0] * r, cell[1] * r, 0.0])
    return Click(tuple(cam), tuple(c - cam), None, client)


def _burst(rng: np.random.Generator, cells: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """The events a burst of clicks on `cells` delivers: each one dropped (p = 0.25), delivered once, or
    delivered twice (p = 0.25); then a few clicks again on cells already done (the user re-clicking)."""
    out: list[tuple[int, int]] = []
    for c in cells:
        u = rng.random()
        if u < 0.25:
            continue
        out.append(c)
        if u > 0.75:
            out.append(c)
    if out:
        out += [out[int(i)] for i in rng.integers(len(out), size=5)]
    return out


def test_a_burst_with_lost_and_repeated_clicks_ends_as_painted_and_drawn_as_the_state(dash):
    """Issue 11 item 9: paint and erase are idempotent, so a dropped or duplicated event never flips a cell,
    and after a burst (clicks and drag strokes from four clients on viser's thread pool at once) the grid the
    clients are sent is the server's state."""
    from app.dashboard.geometry import COLOURS
    from app.dashboard.state import TOOL_LABELS, Tool

    st = dash.state
    w, h = st.gm.width, st.gm.height
    rng = np.random.default_rng(20240611)
    inner = [(x, y) for x in range(1, w - 1) for y in range(1, h - 1)]
    order = [inner[int(i)] for i in rng.permutation(len(inner))]
    cam = np.array([2.7, 2.9, 9.0])
    clients = [FakeClient(FakeCamera(tuple(cam)), [], client_id=100 + k) for k in range(4)]

    def run(tool: Tool, per_client: list[list[tuple[int, int]]], strokes: list[list[tuple[int, int]]]):
        dash.tool.value = TOOL_LABELS[tool]
        assert dash.current_tool() == tool

        def clicks(client, events):
            for c in events:
                dash._on_grid_click(_click_through(cam, c, client))

        def drag(client, events):  # one stroke: start on its first cell, pointer updates over the rest
            def on_ray(cell):
                c = np.array([cell[0] * 0.5, cell[1] * 0.5, 0.0])
                return tuple(cam + 0.6 * (c - cam))

            first = events[0]
            dash._on_grid_drag(Drag("start", on_ray(first), on_ray(first), None, client))
            for c in events[1:]:
                dash._on_grid_drag(Drag("update", on_ray(first), on_ray(c), None, client))
            dash._on_grid_drag(Drag("end", on_ray(first), on_ray(events[-1]), None, client))

        jobs = [threading.Thread(target=clicks, args=(clients[k], per_client[k])) for k in range(2)]
        jobs += [
            threading.Thread(target=drag, args=(clients[2 + k], strokes[k])) for k in range(2) if strokes[k]
        ]
        for t in jobs:
            t.start()
        for t in jobs:
            t.join()

    # Paint: 60 cells clicked by two clients, 30 more in two drag strokes; a quarter of the events lost.
    click_cells, stroke_cells = order[:60], order[60:90]
    paint_clicks = [_burst(rng, click_cells[0::2]), _burst(rng, click_cells[1::2])]
    paint_strokes = [
        [stroke_cells[0], *_burst(rng, stroke_cells[1:15])],
        [stroke_cells[15], *_burst(rng, stroke_cells[16:])],
    ]
    run(Tool.OBSTACLE, paint_clicks, paint_strokes)
    painted = {c for ev in paint_clicks + paint_strokes for c in ev}
    # Erase: some painted cells and some free ones, with the same kind of losses and repeats.
    targets = sorted(painted)[::3] + order[90:96]
    erase_clicks = [_burst(rng, targets[0::2]), _burst(rng, targets[1::2])]
    run(Tool.ERASE, erase_clicks, [[], []])
    erased = {c for ev in erase_clicks for c in ev}
    expected = painted - erased
    assert len(expected) > 40 and erased & painted  # the draw was not degenerate

    ys, xs = np.nonzero(st.gm.cells == Cell.OBSTACLE)
    assert set(zip(xs.tolist(), ys.tolist(), strict=True)) == expected
    assert (st.gm.cells[st.gm.cells != Cell.OBSTACLE] == Cell.FREE).all()
    # What the clients are sent: the grid mesh's per-cell colours (instance y * w + x), against the expected set.
    want = np.tile(np.array(COLOURS["free"], np.uint8), (w * h, 1))
    for x, y in expected:
        want[y * w + x] = COLOURS["obstacle"]
    assert np.array_equal(np.asarray(dash._grid_handle.batched_colors), want)
    assert all(not c.notes for c in clients), [c.notes for c in clients]

    dash.tool.value = TOOL_LABELS[Tool.OBSTACLE]
    st.clear()
    wait_drawn(dash)


def test_a_map_loads_while_a_closing_tab_still_has_its_save_field():
    """A tab closes: viser removes its "Save as" field at once, our disconnect callback drops it later. A map
    loaded in between had raised (`RuntimeError: Cannot assign to 'value' on a removed GuiTextHandle`) out
    of the load, seen in a browser test that closed its page and loaded a map. The load must succeed, and
    the other tab's field follow the new map."""
    from app.dashboard.wsclient import ViserWsClient
    from tests.support import wait_until

    gm = GridMap(cells=np.zeros((8, 8), np.uint8), resolution=1.0, start=(0, 0), goal=(7, 7), name="first")
    server, dash = create_dashboard(gm, port=free_port())
    clients = [ViserWsClient(server.get_port()), ViserWsClient(server.get_port())]
    try:
        wait_until(lambda: len(dash._save_fields) == 2, what="both tabs' Save as fields")
        closing, staying = sorted(dash._save_fields)
        dash._save_fields[closing].remove()  # what viser does when the tab's connection ends
        other = GridMap(
            cells=np.zeros((9, 9), np.uint8), resolution=1.0, start=(0, 0), goal=(8, 8), name="other"
        )
        assert dash.state.load_map(other).ok
        assert closing not in dash._save_fields
        assert dash._save_fields[staying].value == "other.yaml"
        assert dash.state.gm.name == "other"
    finally:
        for c in clients:
            c.close()
        dash.close()
        server.stop()
