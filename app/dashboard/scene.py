"""Scene drawing for the dashboard: the map (a batched mesh or image tiles, its base, axes, start, goal and
dynamic obstacles, and the camera that looks at it) and the planners' paths.

The map is drawn as ONE batched mesh (one quad instance per cell, coloured per kind), so a 256x256 map is a
single scene node whose colours are updated in place on an edit; a map above `texture_above_cells` is drawn as
image tiles, one pixel per cell, and an edit re-sends only the tiles whose colours changed. Both are clickable:
the owner passes the click and drag callbacks. Positions are in metres, the map on the ground plane z = 0.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import viser

from planners.grid import GridMap
from planners.map_cache import edit_window

from . import geometry as geo
from .palette import EXPANDED_SHADE, RAW_SHADE, lighter, rgb
from .ui import guard


class MapScene:
    """The map's scene nodes on `server`; `draw(gm)` rebuilds the grid when its shape changes, else recolours."""

    def __init__(
        self,
        server: viser.ViserServer,
        *,
        texture_above_cells: int,
        on_click: Callable[[Any], None],
        on_drag: Callable[[Any], None],
        on_marker_drag: Callable[[str, Any], None] | None = None,
    ):
        self.server = server
        self._on_marker_drag = on_marker_drag  # (kind "start"/"goal", drag event): the markers are draggable
        self.texture_above_cells = texture_above_cells
        self._on_click, self._on_drag = on_click, on_drag
        self.grid_handle: Any = None
        self.grid_shape: tuple[int, int, float] | None = None
        self.tiles: dict[tuple[int, int, int, int], Any] = {}  # (x0, x1, y0, y1) -> image handle
        self._tile_image: np.ndarray | None = None  # the colours the tiles show, [H, W, 3]
        self._tile_cells: tuple[np.ndarray, np.ndarray] | None = None  # the cells and heights they show
        self.tiles_sent = 0  # tiles re-sent by edits (the benchmark reads it)
        self._labels: list[Any] = []
        self._labels_visible = True
        self._discs: list[Any] = []  # the moving obstacles' discs, one per obstacle
        self._discs_visible = True
        self.markers: dict[str, Any] = {}  # "start" / "goal" -> its sphere

    def draw(self, gm: GridMap) -> None:
        scene = self.server.scene
        shape = (gm.width, gm.height, gm.resolution)
        if self.grid_shape != shape:
            self._build_grid(gm, geo.colours_of(gm.cells, gm.heights))
        elif self.tiles:
            self._update_tiles(gm)
        else:
            self.grid_handle.batched_colors = geo.cell_colours(gm)
        r = gm.resolution
        u = geo.display_unit(gm.width, gm.height, r)
        self.markers = {}
        for kind, cell in (("start", gm.start), ("goal", gm.goal)):
            h = self.markers[kind] = scene.add_icosphere(
                f"/map/{kind}",
                radius=0.35 * u,
                color=geo.COLOURS[kind],
                position=self.marker_position(gm, cell),
            )
            if self._on_marker_drag is not None:
                cb = self._on_marker_drag
                h.on_drag("left")(guard(lambda ev, kind=kind, cb=cb: cb(kind, ev)))
        self._draw_dynamic(gm)

    def set_labels_visible(self, visible: bool) -> None:
        """Show or hide the map's HTML axis labels (hidden while the crossing view is shown)."""
        self._labels_visible = visible
        for lab in self._labels:
            with contextlib.suppress(Exception):
                lab.visible = visible

    @staticmethod
    def marker_position(gm: GridMap, cell: tuple[int, int]) -> np.ndarray:
        """Where the start or goal sphere of a cell is drawn (metres)."""
        u = geo.display_unit(gm.width, gm.height, gm.resolution)
        return geo.cell_centre(cell, gm.resolution, 0.2 * u)

    @property
    def textured(self) -> bool:
        """The grid is drawn as image tiles (a map above `texture_above_cells`), not as a mesh."""
        return bool(self.tiles)

    def _clear_grid_nodes(self) -> None:
        for h in self.tiles.values():
            h.remove()
        self.tiles = {}
        self._tile_image = None
        self._tile_cells = None
        if self.grid_handle is not None:
            with contextlib.suppress(Exception):
                self.grid_handle.remove()
            self.grid_handle = None

    def _build_tiles(self, gm: GridMap, image: np.ndarray) -> None:
        """The grid as image tiles, one pixel per cell (PNG: lossless), each clickable like the mesh."""
        scene = self.server.scene
        r = gm.resolution
        for x0, x1, y0, y1 in geo.tiles(gm.width, gm.height):
            pos, w_m, h_m = geo.tile_placement(x0, x1, y0, y1, r)
            h = scene.add_image(
                f"/map/tiles/{x0}_{y0}",
                np.ascontiguousarray(image[y0:y1, x0:x1]),
                render_width=w_m,
                render_height=h_m,
                format="png",
                position=pos,
                cast_shadow=False,
                receive_shadow=False,
            )
            h.on_click(guard(self._on_click))
            h.on_drag("left")(guard(self._on_drag))
            self.tiles[(x0, x1, y0, y1)] = h
        self._tile_image = image  # `colours_of` made it for this draw: kept, and updated by `_update_tiles`
        self._tile_cells = (gm.cells.copy(), gm.heights.copy())

    def _update_tiles(self, gm: GridMap) -> None:
        """Recolour only the window of cells that changed since the last draw and re-send only the tiles
        whose colours changed in it (an edit on a 2000 x 2000 map costs its window, not the map)."""
        image, (cells, heights) = self._tile_image, self._tile_cells
        window = edit_window(cells, gm.cells)
        hw = edit_window(heights, gm.heights)
        if hw is not None:
            window = (
                hw
                if window is None
                else (
                    min(window[0], hw[0]),
                    max(window[1], hw[1]),
                    min(window[2], hw[2]),
                    max(window[3], hw[3]),
                )
            )
        if window is None:
            return
        wy0, wy1, wx0, wx1 = window
        new = geo.colours_of(gm.cells[wy0:wy1, wx0:wx1], gm.heights[wy0:wy1, wx0:wx1])
        changed = np.zeros(image.shape[:2], bool)
        changed[wy0:wy1, wx0:wx1] = (new != image[wy0:wy1, wx0:wx1]).any(axis=2)
        image[wy0:wy1, wx0:wx1] = new
        cells[wy0:wy1, wx0:wx1] = gm.cells[wy0:wy1, wx0:wx1]
        heights[wy0:wy1, wx0:wx1] = gm.heights[wy0:wy1, wx0:wx1]
        for (x0, x1, y0, y1), h in self.tiles.items():
            if x1 <= wx0 or x0 >= wx1 or y1 <= wy0 or y0 >= wy1:
                continue
            if changed[y0:y1, x0:x1].any():
                h.image = np.ascontiguousarray(image[y0:y1, x0:x1])
                self.tiles_sent += 1

    def _build_grid(self, gm: GridMap, colours: np.ndarray) -> None:
        """The grid: image tiles above `texture_above_cells`, else one mesh instance per cell; `colours`
        [H, W, 3] from `geo.colours_of` (the tiles keep it)."""
        scene = self.server.scene
        r = gm.resolution
        u = geo.display_unit(gm.width, gm.height, r)
        n = gm.width * gm.height
        self._clear_grid_nodes()
        if n > self.texture_above_cells:
            self._build_tiles(gm, colours)
        else:
            v, f = geo.quad_mesh()
            wxyz = np.zeros((n, 4), dtype=np.float32)
            wxyz[:, 0] = 1.0
            # Slightly smaller quads leave thin grid lines between the cells (small maps only: moiré).
            self.grid_handle = scene.add_batched_meshes_simple(
                "/map/grid",
                vertices=v * geo.quad_scale(gm.width, gm.height) * r,
                faces=f,
                batched_wxyzs=wxyz,
                batched_positions=geo.instance_positions(gm.width, gm.height, r),
                batched_colors=np.ascontiguousarray(colours).reshape(-1, 3),  # instance order
                lod="off",
                side="double",
                cast_shadow=False,
                receive_shadow=False,
                material="standard",
                flat_shading=True,
            )
            self.grid_handle.on_click(guard(self._on_click))
            self.grid_handle.on_drag("left")(guard(self._on_drag))
        scene.add_box(
            "/map/base",
            color=(60, 60, 60),
            dimensions=(gm.width * r, gm.height * r, 0.01 * r),
            position=((gm.width - 1) * r / 2, (gm.height - 1) * r / 2, -0.01 * r),
            cast_shadow=False,
            receive_shadow=False,
        )
        self.grid_shape = (gm.width, gm.height, r)
        for lab in self._labels:
            lab.remove()
        self._labels = []
        for x in geo.axis_ticks(gm.width):
            self._labels.append(
                scene.add_label(
                    f"/map/axes/x{x}",
                    str(x),
                    position=(x * r, -1.0 * u, 0.0),
                    anchor="center-center",
                    visible=self._labels_visible,
                )
            )
        for y in geo.axis_ticks(gm.height):
            self._labels.append(
                scene.add_label(
                    f"/map/axes/y{y}",
                    str(y),
                    position=(-1.0 * u, y * r, 0.0),
                    anchor="center-center",
                    visible=self._labels_visible,
                )
            )
        self._labels.append(
            scene.add_label(
                "/map/axes/name",
                "x (cells) →",
                position=((gm.width / 2) * r, -2.0 * u, 0.0),
                anchor="center-center",
                visible=self._labels_visible,
            )
        )
        self._labels.append(
            scene.add_label(
                "/map/axes/yname",
                "y (cells) ↑",
                position=(-3.8 * u, (gm.height / 2 + 0.5) * r, 0.0),
                anchor="center-center",
                visible=self._labels_visible,
            )
        )
        fov = 50.0 * np.pi / 180.0
        pos, look = geo.look_down_camera(gm.width, gm.height, r, fov)
        self.server.initial_camera.position = pos
        self.server.initial_camera.look_at = look
        self.server.initial_camera.up = (0.0, 0.0, 1.0)
        self.server.initial_camera.fov = fov
        for client in self.server.get_clients().values():
            with contextlib.suppress(Exception):
                client.camera.position = pos
                client.camera.look_at = look

    def _draw_dynamic(self, gm: GridMap) -> None:
        scene = self.server.scene
        r = gm.resolution
        u = geo.display_unit(gm.width, gm.height, r)
        segs = [geo.polyline_segments(np.array(d.path), r, 0.03 * u) for d in gm.dynamic]
        if segs and sum(len(s) for s in segs):
            scene.add_line_segments(
                "/map/dynamic_paths",
                np.concatenate(segs),
                colors=rgb("dynamic_path"),
                thickness=geo.LINE_PX["dynamic"],
                thickness_units="screen",
            )
        else:
            scene.add_line_segments(
                "/map/dynamic_paths", np.zeros((1, 2, 3), np.float32), colors=(0, 0, 0), visible=False
            )
        # One flat disc per obstacle at its first waypoint, of the obstacle's true diameter (radius in metres).
        for h in self._discs[len(gm.dynamic) :]:
            h.remove()
        del self._discs[len(gm.dynamic) :]
        for i, d in enumerate(gm.dynamic):
            p = d.path[0]
            h = scene.add_cylinder(
                f"/map/dynamic_obstacles/{i}",
                radius=float(d.radius),
                height=0.02 * u,
                color=rgb("dynamic"),
                position=(p[0] * r, p[1] * r, 0.04 * u),
                cast_shadow=False,
                receive_shadow=False,
                visible=self._discs_visible,
            )
            if i < len(self._discs):
                self._discs[i] = h
            else:
                self._discs.append(h)

    def set_dynamic_visible(self, visible: bool) -> None:
        """Show or hide the moving obstacles' discs at their first waypoints (hidden while a playback run is
        drawn: the moving cylinders show the obstacles then)."""
        self._discs_visible = visible
        for h in self._discs:
            with contextlib.suppress(Exception):
                h.visible = visible

    def cell_from_event(self, origin: Any, direction: Any, instance: int | None) -> tuple[int, int] | None:
        """The cell a click ray (or, failing that, a mesh instance) hits; None outside the map."""
        w, h, r = self.grid_shape or (0, 0, 1.0)
        cell = (
            geo.ray_to_cell(origin, direction, w, h, r)
            if origin is not None and direction is not None
            else None
        )
        if cell is None and instance is not None and 0 <= instance < w * h:
            cell = geo.instance_to_cell(instance, w)
        return cell


class PathScene:
    """The planners' paths: per planner a final path, its raw path (lighter) and, when shown, the expanded
    nodes; and the crossings of the improved path as diamonds."""

    def __init__(self, server: viser.ViserServer):
        self.server = server
        self.nodes: dict[str, list[Any]] = {}

    def draw(
        self,
        gm: GridMap,
        results: dict[str, Any] | None,
        planners: Sequence[str],
        colour: Callable[[str], tuple[int, int, int]],
        *,
        show_final: bool,
        show_raw: bool,
        show_expanded: bool,
        crossings: Sequence[Any] = (),
    ) -> None:
        scene = self.server.scene
        r = gm.resolution
        u = geo.display_unit(gm.width, gm.height, r)  # sizes (not positions) in display units
        # Remove planners no longer compared.
        for name in list(self.nodes):
            if name not in planners or results is None or name not in results:
                for h in self.nodes.pop(name):
                    h.remove()
        if results is not None:
            for i, name in enumerate(planners):
                res = results.get(name)
                if res is None:
                    continue
                c = colour(name)
                z = (0.06 + 0.02 * i) * u
                nodes = []
                found = res.found and len(res.path) >= 2
                nodes.append(
                    scene.add_line_segments(
                        f"/paths/{name}/final",
                        geo.polyline_segments(res.path, r, z) if found else np.zeros((1, 2, 3), np.float32),
                        colors=c,
                        thickness=geo.LINE_PX["final"],
                        thickness_units="screen",
                        visible=bool(found and show_final),
                    )
                )
                raw = np.asarray(res.raw_path, dtype=np.float64)
                nodes.append(
                    scene.add_line_segments(
                        f"/paths/{name}/raw",
                        geo.polyline_segments(raw, r, z - 0.01 * u)
                        if len(raw) >= 2
                        else np.zeros((1, 2, 3), np.float32),
                        colors=lighter(c, RAW_SHADE),
                        thickness=geo.LINE_PX["raw"],
                        thickness_units="screen",
                        visible=bool(len(raw) >= 2 and show_raw),
                    )
                )
                m = res.expanded_mask
                # sent only while shown: on a large map it is millions of points
                if m is not None and show_expanded and m.any():
                    ys, xs = np.nonzero(m)
                    off = (i - 0.5) * 0.18 * r
                    pts = np.stack([xs * r + off, ys * r, np.full(len(xs), 0.02 * u)], axis=1).astype(
                        np.float32
                    )
                    nodes.append(
                        scene.add_point_cloud(
                            f"/paths/{name}/expanded",
                            pts,
                            colors=lighter(c, EXPANDED_SHADE),
                            point_size=0.3 * r,  # one per cell: sized by the cell
                            point_shape="circle",
                            precision=geo.point_precision(gm.width, gm.height, r),
                            visible=True,
                        )
                    )
                else:  # replaces an earlier, shown one
                    nodes.append(
                        scene.add_point_cloud(
                            f"/paths/{name}/expanded",
                            np.zeros((1, 3), np.float32),
                            colors=(0, 0, 0),
                            point_size=0.3 * u,
                            visible=False,
                        )
                    )
                self.nodes[name] = nodes
        pts = np.array([[c.cell[0] * r, c.cell[1] * r, 0.2 * u] for c in crossings], dtype=np.float32)
        scene.add_point_cloud(
            "/paths/crossings",
            pts if len(pts) else np.zeros((1, 3), np.float32),
            colors=rgb("crossing"),
            point_size=0.9 * u,
            point_shape="diamond",
            precision=geo.point_precision(gm.width, gm.height, r),
            visible=bool(len(pts)),
        )
