"""A site-sized map in real Chromium: drawn as image tiles (not one mesh instance per cell), the right way up,
and a click on a cell edits that cell (issue 11 item 5; issue 13's browser check of a large map)."""

from __future__ import annotations

import io as pyio

import numpy as np
from PIL import Image

from planners.grid import Cell, GridMap

from .test_dashboard_browser import _shown_kind

N = 1500  # 2.25 M cells at 0.05 m: far above texture_above_cells (65 536)
RES = 0.05


def big_map() -> GridMap:
    """An L-shaped wall near the bottom-left corner (row 0 is the bottom row), so that a picture drawn upside
    down or mirrored shows it in the wrong place."""
    cells = np.zeros((N, N), dtype=np.uint8)
    cells[150:180, 150:750] = Cell.OBSTACLE  # a horizontal bar near the bottom
    cells[150:1200, 150:180] = Cell.OBSTACLE  # a vertical bar on the left, going up
    return GridMap(cells=cells, resolution=RES, start=(75, 75), goal=(1425, 1425), name="site-1500")


def test_a_large_map_is_drawn_as_tiles_the_right_way_up_and_a_click_edits_its_cell(live, browser):
    dash, st = live.dash, live.dash.state
    before = st.gm.copy()
    out = st.load_map(big_map())
    assert out.ok, out.message
    page, client = live.open(browser)  # a new tab: its camera is fitted to the large map
    try:
        live.idle()
        assert dash._grid_handle is None  # no per-cell mesh instances
        assert len(dash._tiles) == 9  # 512-cell tiles: 3 x 3 cover 1500 x 1500
        # Where the page draws red (obstacle) and where it draws free: read at projected cell centres.
        probes = {
            (165, 600): "obstacle",  # on the vertical bar, high up the left side
            (500, 165): "obstacle",  # on the horizontal bar, near the bottom
            (165, 1400): "free",  # above the vertical bar's end: a flipped picture would be red here
            (1300, 165): "free",  # right of the horizontal bar's end: a mirrored one would be red here
            (900, 900): "free",
        }

        def shown() -> dict[tuple[int, int], str]:
            img = Image.open(pyio.BytesIO(page.screenshot()))
            return {c: _shown_kind(img, *live.screen_xy(page, client, c)) for c in probes}

        live.wait_for(
            lambda: shown() == probes, timeout=60, what="the tiles to show the map the right way up"
        )
        live.shot(page, "large-map-tiles")
        # A click on a free cell paints exactly that cell (the tile's ray hit converted to a cell).
        cell = (1000, 400)
        x, y = live.screen_xy(page, client, cell)
        v0 = st.version
        page.mouse.click(x, y)
        live.wait_for(lambda: st.version > v0, what="the click on the tile to reach the server")
        painted = np.argwhere(st.gm.cells != big_map().cells)
        assert len(painted) == 1
        py, px = painted[0]
        # one pixel of this page covers ~2 cells of this map: the cell under the pointer, give or take one
        assert abs(int(px) - cell[0]) <= 2 and abs(int(py) - cell[1]) <= 2, (px, py)
        assert st.gm.cells[py, px] == Cell.OBSTACLE
        live.idle()
    finally:
        page.close()
        st.load_map(before)
        live.idle()
