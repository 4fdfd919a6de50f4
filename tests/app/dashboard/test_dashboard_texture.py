"""Large maps are drawn as image tiles, one pixel per cell (issue 11, item 5): they serve, clicks reach the right
cell, and an edit re-sends only the tile it changed."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from app.dashboard import geometry as geo
from app.dashboard.server import create_dashboard
from app.dashboard.state import TOOL_LABELS, DashboardConfig, Tool
from app.dashboard.wsclient import ViserWsClient
from planners.grid import Cell, empty_map, random_map
from tests.support import Click, FakeClient, free_port

pytestmark = pytest.mark.integration  # starts a real server or subprocess (see tests/conftest.py)


def test_a_2000_by_2000_site_map_serves_as_tiles_and_a_click_edits_the_cell_under_it():
    gm = empty_map(2000, 2000, start=(0, 0), goal=(1999, 1999), resolution=0.05)
    server, dash = create_dashboard(gm, port=free_port())
    try:
        assert dash.textured and dash._grid_handle is None
        t = geo.TEXTURE_TILE_CELLS
        assert len(dash._tiles) == math.ceil(2000 / t) ** 2  # square tiles of t cells, the last ones cut
        # the tiles cover every cell exactly once, each at its cells' squares
        cover = np.zeros((2000, 2000), int)
        for (x0, x1, y0, y1), h in dash._tiles.items():
            cover[y0:y1, x0:x1] += 1
            assert h.image.shape == (y1 - y0, x1 - x0, 3)
            # left edge of the tile = left edge of cell x0, in metres
            assert np.isclose(h.position[0] - h.render_width / 2, (x0 - 0.5) * 0.05)
            assert np.isclose(h.position[1] - h.render_height / 2, (y0 - 0.5) * 0.05)
        assert (cover == 1).all()
        # a click straight down on cell (1234, 567)'s centre, as an image click (no instance index)
        dash.tool.value = TOOL_LABELS[Tool.OBSTACLE]
        c = FakeClient()
        ev = Click((1234 * 0.05 + 0.01, 567 * 0.05 - 0.01, 30.0), (0.0, 0.0, -1.0), None, c)
        dash._on_grid_click(ev)
        assert dash.state.gm.cells[567, 1234] == Cell.OBSTACLE and c.notes == []
        tile = next(h for (x0, x1, y0, y1), h in dash._tiles.items() if x0 <= 1234 < x1 and y0 <= 567 < y1)
        assert tuple(tile.image[567 - 567 // t * t, 1234 - 1234 // t * t]) == geo.COLOURS["obstacle"]
    finally:
        dash.close()
        server.stop()


def test_the_threshold_decides_mesh_or_tiles():
    gm = empty_map(256, 256, start=(0, 0), goal=(255, 255))  # 65536 cells: the default threshold itself
    server, dash = create_dashboard(gm, port=free_port())
    try:
        assert not dash.textured and dash._grid_handle is not None
    finally:
        dash.close()
        server.stop()
    server, dash = create_dashboard(gm, port=free_port(), config=DashboardConfig(texture_above_cells=1000))
    try:
        assert dash.textured and len(dash._tiles) == 1
        # loading a small map goes back to the mesh (and drops the tiles)
        assert dash.state.load_map(empty_map(20, 20, start=(0, 0), goal=(19, 19))).ok
        assert not dash.textured and dash._grid_handle is not None
        assert dash.state.gm.width * dash.state.gm.height == len(dash._grid_handle.batched_colors)
    finally:
        dash.close()
        server.stop()


def test_an_edit_resends_only_the_changed_tile():
    gm = random_map(1024, 1024, 0.2, 3, resolution=0.05)
    port = free_port()
    server, dash = create_dashboard(gm, port=port)
    client = ViserWsClient(port)
    try:
        end = time.monotonic() + 20
        while not server.get_clients() and time.monotonic() < end:
            time.sleep(0.05)
        load = client.quiet(1.0)
        t = geo.TEXTURE_TILE_CELLS
        assert dash.textured and len(dash._tiles) == math.ceil(1024 / t) ** 2
        # the load: far less than a mesh (~31 bytes per cell)
        # (viser compresses its messages, so the wire can carry fewer bytes than the PNGs: with OpenCV's
        # faster, looser PNG encoding it does)
        png = sum(len(h._data) for h in dash._tiles.values())
        assert 0 < png < 1024 * 1024 * 8 and 0 < load < 1024 * 1024 * 8
        free = np.argwhere(dash.state.gm.cells == Cell.FREE)
        y, x = next(
            (int(a), int(b)) for a, b in free if (b, a) not in (gm.start, gm.goal) and b > 600 and a > 600
        )
        sent = dash.tiles_sent
        before = {k: h._data for k, h in dash._tiles.items()}
        assert dash.state.apply_tool(Tool.OBSTACLE, (x, y)).changed
        assert dash.tiles_sent == sent + 1
        changed = [k for k, h in dash._tiles.items() if h._data is not before[k]]
        x0, y0 = x // t * t, y // t * t  # the tile of (x, y)
        box = (x0, min(x0 + t, 1024), y0, min(y0 + t, 1024))
        assert changed == [box]
        # the re-sent tile shows the map's colours (oracle: cell_colours of the edited map)
        want = geo.cell_colours(dash.state.gm).reshape(1024, 1024, 3)[box[2] : box[3], box[0] : box[1]]
        assert (dash._tiles[box].image == want).all()
        client.quiet(0.5)
    finally:
        client.close()
        dash.close()
        server.stop()


def test_tiles_cover_every_cell_once_and_are_twice_as_wide_above_the_large_tile_threshold():
    """Hand-worked: 2048² (at the threshold) is 8 x 8 tiles of 256; one cell more than the threshold, e.g.
    2049 x 2048, is 5 x 4 tiles of 512 (the last column one cell wide); either way every cell once."""
    assert geo.LARGE_TILES_ABOVE_CELLS == 2048 * 2048
    for (w, h), side, count in (((2048, 2048), 256, 64), ((2049, 2048), 512, 20), ((4096, 4096), 512, 64)):
        ts = geo.tiles(w, h)
        assert geo.tile_side(w, h) == side and len(ts) == count
        cover = np.zeros((h, w), np.int8)
        for x0, x1, y0, y1 in ts:
            assert x1 - x0 <= side and y1 - y0 <= side
            cover[y0:y1, x0:x1] += 1
        assert (cover == 1).all()
