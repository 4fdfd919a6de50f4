"""A site-sized map in real Chromium: drawn as image tiles (not one mesh instance per cell), the right way up,
and a click on a cell edits that cell (issue 11 item 5; issue 13's browser check of a large map); at
0.05 m/cell the start and goal markers and the paths stay readable (a size on screen, not the cell's) and a
fine mesh shows no grid-line moiré (issue 13 item 6)."""

from __future__ import annotations

import io as pyio
import math
import time

import numpy as np
from PIL import Image

from app.dashboard import geometry as geo
from planners.grid import Cell, GridMap

from .conftest import ARTIFACTS, main_canvas_box
from .test_dashboard_browser import _shown_kind

N = 2000  # 4 M cells at 0.05 m (100 m x 100 m, issue 13's site): far above texture_above_cells (65 536)
RES = 0.05


def big_map() -> GridMap:
    """An L-shaped wall near the bottom-left corner (row 0 is the bottom row), so that a picture drawn upside
    down or mirrored shows it in the wrong place."""
    cells = np.zeros((N, N), dtype=np.uint8)
    cells[150:180, 150:750] = Cell.OBSTACLE  # a horizontal bar near the bottom
    cells[150:1200, 150:180] = Cell.OBSTACLE  # a vertical bar on the left, going up
    return GridMap(cells=cells, resolution=RES, start=(75, 75), goal=(1900, 1900), name="site-2000")


#: The smallest marker a user can find and read on the first view of a map (diameter, page pixels).
MIN_MARKER_PX = 12
#: The thinnest path line that reads as a line on this page (page pixels).
MIN_PATH_PX = 3


def _green(img: np.ndarray) -> np.ndarray:
    """The goal marker's colour (0, 170, 0), lit: green well above red and blue."""
    r, g, b = (img[..., k].astype(float) for k in range(3))
    return (g > 90) & (g > 1.8 * r) & (g > 1.8 * b)


def _blob_extent(mask: np.ndarray) -> tuple[int, int]:
    """(width, height) in pixels of the True region of `mask`."""
    ys, xs = np.nonzero(mask)
    if len(xs) == 0:
        return 0, 0
    return int(xs.max() - xs.min() + 1), int(ys.max() - ys.min() + 1)


#: A screenshot of a 24 000-instance mesh takes Chromium's software WebGL 15-55 s on a loaded 2-core machine.
SHOT_TIMEOUT_MS = 240_000


def _page_rgb(page) -> np.ndarray:
    return np.asarray(Image.open(pyio.BytesIO(page.screenshot(timeout=SHOT_TIMEOUT_MS))).convert("RGB"))


def _goal_marker_px(live, page, client, img: np.ndarray | None = None) -> tuple[int, int]:
    """The goal marker's size on the page: the green region within 80 px of the goal's projected centre."""
    img = _page_rgb(page) if img is None else img
    x, y = live.screen_xy(page, client, live.dash.state.gm.goal)
    x, y = int(x), int(y)
    win = _green(img[max(y - 80, 0) : y + 80, max(x - 80, 0) : x + 80])
    return _blob_extent(win)


def _path_thickness_px(
    img: np.ndarray, colour: tuple[int, int, int], box: tuple[int, int, int, int]
) -> float:
    """The median thickness (pixels) of the line drawn in `colour` inside `box` (x0, y0, x1, y1), measured
    across each pixel column it crosses (a near-horizontal or -vertical line: the smaller of the two)."""
    x0, y0, x1, y1 = box
    sub = img[y0:y1, x0:x1].astype(int)
    m = np.abs(sub - np.array(colour)).sum(axis=2) < 60
    cols = m.sum(axis=0)
    rows = m.sum(axis=1)
    per_col = np.median(cols[cols > 0]) if (cols > 0).any() else 0.0
    per_row = np.median(rows[rows > 0]) if (rows > 0).any() else 0.0
    return float(min(per_col, per_row)) if per_col and per_row else float(per_col or per_row)


def test_markers_and_paths_are_readable_at_five_centimetres_and_a_fine_mesh_has_no_moire(live, browser):
    """Issue 13's case: a ROS map at 0.05 m/cell, 200 x 120 cells (a mesh, below the tile threshold). The goal
    marker is at least MIN_MARKER_PX across; the free area between the obstacles is one even colour (grid
    lines a pixel or less apart alias into moiré: they are not drawn on a map this fine)."""
    dash, st = live.dash, live.dash.state
    before = st.gm.copy()
    cells = np.zeros((120, 200), np.uint8)
    cells[40:100, 100:104] = Cell.OBSTACLE  # the shorter way round is below it
    gm = GridMap(cells=cells, resolution=RES, start=(20, 60), goal=(180, 60), name="ros-200x120")
    assert st.load_map(gm).ok
    page, client = live.open(browser)
    try:
        live.idle()
        live.wait_fitted(client)  # a screenshot and a projection through viser's default view would differ
        assert not dash.textured  # a mesh: 24 000 cells
        shots: list[np.ndarray] = []

        def drawn() -> bool:  # the mesh and the paths have arrived (one screenshot per try: they are slow)
            shots.append(_page_rgb(page))
            return min(_goal_marker_px(live, page, client, shots[-1])) >= MIN_MARKER_PX

        live.wait_for(drawn, timeout=600, what=f"a goal marker at least {MIN_MARKER_PX} px across")
        img = _page_rgb(page)  # one frame later: the axis labels (drawn by WebGL too) have their glyphs
        assert min(_goal_marker_px(live, page, client, img)) >= MIN_MARKER_PX
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        Image.fromarray(img).save(ARTIFACTS / "ros-200x120-markers.png")
        # free cells between the start and the wall: one colour, no stripes
        xa, ya = live.screen_xy(page, client, (40, 20))
        xb, yb = live.screen_xy(page, client, (90, 28))
        patch = img[int(min(ya, yb)) : int(max(ya, yb)), int(xa) : int(xb)].astype(float)
        assert patch.shape[0] > 10 and patch.shape[1] > 100
        assert patch.std(axis=(0, 1)).max() < 3.0, patch.std(axis=(0, 1))
        # the improved path, drawn from start to goal round the wall, at least MIN_PATH_PX thick
        res = dash.outcome.results["improved"]
        assert res.found
        colour = dash.planning.colour("improved")
        # the path's first leg, from the start toward the wall's lower end (100, 39), lies in this box
        (xa, ya), (xb, yb) = live.screen_xy(page, client, (30, 64)), live.screen_xy(page, client, (70, 34))
        box = (int(min(xa, xb)), int(min(ya, yb)), int(max(xa, xb)), int(max(ya, yb)))
        thick = _path_thickness_px(img, colour, box)
        assert thick >= MIN_PATH_PX, thick
    finally:
        page.close()
        st.load_map(before)
        live.idle()


def test_a_large_map_is_drawn_as_tiles_the_right_way_up_and_a_click_edits_its_cell(live, browser):
    dash, st = live.dash, live.dash.state
    before = st.gm.copy()
    out = st.load_map(big_map())
    assert out.ok, out.message
    page, client = live.open(browser)  # a new tab: its camera is fitted to the large map
    try:
        live.idle()
        live.wait_fitted(client)
        assert dash._grid_handle is None  # no per-cell mesh instances
        # square tiles of TEXTURE_TILE_CELLS cells cover 2000 x 2000
        assert len(dash._tiles) == math.ceil(2000 / geo.TEXTURE_TILE_CELLS) ** 2
        # Where the page draws red (obstacle) and where it draws free: read at projected cell centres.
        probes = {
            (165, 600): "obstacle",  # on the vertical bar, high up the left side
            (500, 165): "obstacle",  # on the horizontal bar, near the bottom
            (165, 1850): "free",  # above the vertical bar's end: a flipped picture would be red here
            (1850, 165): "free",  # right of the horizontal bar's end: a mirrored one would be red here
            (900, 900): "free",
        }

        def shown() -> dict[tuple[int, int], str]:
            img = Image.open(pyio.BytesIO(page.screenshot()))
            return {c: _shown_kind(img, *live.screen_xy(page, client, c)) for c in probes}

        live.wait_for(
            lambda: shown() == probes, timeout=60, what="the tiles to show the map the right way up"
        )
        live.shot(page, "large-map-tiles")
        # the goal marker reads on a 100 m map as on a small one
        assert min(_goal_marker_px(live, page, client)) >= MIN_MARKER_PX, _goal_marker_px(live, page, client)
        # A click on a free cell paints exactly that cell (the tile's ray hit converted to a cell).
        cell = (1000, 400)
        x, y = live.screen_xy(page, client, cell)
        v0 = st.version
        page.mouse.click(x, y)
        live.wait_for(lambda: st.version > v0, what="the click on the tile to reach the server")
        painted = np.argwhere(st.gm.cells != big_map().cells)
        assert len(painted) == 1
        py, px = painted[0]
        # one pixel of this page covers ~3 cells of this map: the cell under the pointer, give or take one
        assert abs(int(px) - cell[0]) <= 3 and abs(int(py) - cell[1]) <= 3, (px, py)
        assert st.gm.cells[py, px] == Cell.OBSTACLE
        live.idle()
    finally:
        page.close()
        st.load_map(before)
        live.idle()


def test_a_resized_window_keeps_the_fitted_view_and_a_moved_view_is_left_alone(live, browser):
    """A new tab is fitted to the map for its canvas (`Dashboard.reset_camera`); when the window changes
    size and the view is still the fitted one, it is fitted again for the new canvas (the expected view is
    `geo.fit_camera` for the size the page reports). Once the user has looked elsewhere, after the grace
    time, a resize leaves the view alone."""
    from app.dashboard.server import REFIT_GRACE_S

    page, client = live.open(browser)
    try:
        live.idle()
        live.wait_fitted(client)
        w0 = client.camera.image_width
        page.set_viewport_size({"width": 1100, "height": 800})
        live.wait_for(lambda: client.camera.image_width != w0, what="the page to report its new canvas size")
        live.wait_fitted(client)  # fitted for the new canvas
        time.sleep(REFIT_GRACE_S + 0.5)
        fitted = np.asarray(client.camera.look_at, float)
        box = main_canvas_box(page)  # the user pans the view: a right-button drag on the map
        x, y = box["x"] + box["width"] * 0.3, box["y"] + box["height"] * 0.5
        page.mouse.move(x, y)
        page.mouse.down(button="right")
        for k in range(1, 11):
            page.mouse.move(x + 12 * k, y + 6 * k)
        page.mouse.up(button="right")
        live.wait_for(
            lambda: not np.allclose(client.camera.look_at, fitted, atol=1e-2),
            what="the page to report the pan",
        )
        time.sleep(1.0)  # the pan's damping settles
        look = np.asarray(client.camera.look_at, float)
        page.set_viewport_size({"width": 1300, "height": 850})
        live.wait_for(lambda: client.camera.image_width != 1100, what="the second resize to be reported")
        time.sleep(1.0)
        assert np.allclose(client.camera.look_at, look, atol=1e-3), client.camera.look_at
    finally:
        page.close()
