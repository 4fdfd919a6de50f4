"""Pure geometry of the dashboard's map view: clicks to cells, and the batched grid mesh.

The scene is in metres: cell (x, y) of the map (see `planners.grid` for the frame) is drawn as a unit quad
of side `resolution` centred on ``(x * resolution, y * resolution, 0)``, on the ground plane z = 0. A click
arrives as a ray (origin, direction) in world coordinates; the cell under it is where the ray meets the
ground plane, rounded to the nearest cell centre. Nothing here touches viser, so it is tested without a
browser.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from planners.grid import Cell, GridMap

from .palette import rgb

#: Colours (RGB, 0-255) of the cell kinds and the map's markers: the dashboard's one palette
#: (app/dashboard/palette.py), after the paper's figures.
COLOURS: dict[str, tuple[int, int, int]] = {
    k: rgb(k) for k in ("free", "obstacle", "unknown", "step_low", "step_high", "dynamic", "start", "goal")
}

#: Step heights at or above this are drawn in the darkest step colour (the paper's h_max is 0.30 m).
STEP_SHADE_MAX_M = 0.35


def ray_to_cell(
    origin: Sequence[float], direction: Sequence[float], width: int, height: int, resolution: float
) -> tuple[int, int] | None:
    """The cell (x, y) whose square the ray hits on the ground plane z = 0, or None.

    None when the ray is parallel to the plane, points away from it, is not finite, or lands outside the
    map. Cell (x, y) covers [x - 0.5, x + 0.5) x [y - 0.5, y + 0.5) in grid units."""
    ox, oy, oz = (float(v) for v in origin)
    dx, dy, dz = (float(v) for v in direction)
    if not all(math.isfinite(v) for v in (ox, oy, oz, dx, dy, dz)) or abs(dz) < 1e-12:
        return None
    t = -oz / dz
    if t < 0:
        return None
    gx = (ox + t * dx) / resolution
    gy = (oy + t * dy) / resolution
    x, y = math.floor(gx + 0.5), math.floor(gy + 0.5)
    if 0 <= x < width and 0 <= y < height:
        return x, y
    return None


def cell_centre(cell: tuple[int, int], resolution: float, z: float = 0.0) -> np.ndarray:
    """World position (metres) of a cell's centre."""
    return np.array([cell[0] * resolution, cell[1] * resolution, z], dtype=np.float64)


def quad_mesh() -> tuple[np.ndarray, np.ndarray]:
    """A unit square in the xy plane centred on the origin, facing +z: (vertices (4,3), faces (2,3))."""
    v = np.array([[-0.5, -0.5, 0.0], [0.5, -0.5, 0.0], [0.5, 0.5, 0.0], [-0.5, 0.5, 0.0]], dtype=np.float32)
    f = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.uint32)
    return v, f


def instance_positions(width: int, height: int, resolution: float) -> np.ndarray:
    """Positions (N, 3) of the grid's instances, instance i = cell (i % width, i // width)."""
    ys, xs = np.mgrid[0:height, 0:width]
    pos = np.zeros((width * height, 3), dtype=np.float32)
    pos[:, 0] = xs.ravel() * resolution
    pos[:, 1] = ys.ravel() * resolution
    return pos


def instance_to_cell(index: int, width: int) -> tuple[int, int]:
    return int(index % width), int(index // width)


def cell_colours(gm: GridMap) -> np.ndarray:
    """Per-instance colours (N, 3) uint8 of the grid mesh, instance order as `instance_positions`."""
    return np.ascontiguousarray(colours_of(gm.cells, gm.heights)).reshape(-1, 3)


#: The colour of each cell kind, indexed by the kind's value (steps are shaded by height below).
_KIND_COLOURS = np.zeros((256, 3), np.uint8)
_KIND_COLOURS[:] = COLOURS["free"]
_KIND_COLOURS[Cell.OBSTACLE] = COLOURS["obstacle"]
_KIND_COLOURS[Cell.UNKNOWN] = COLOURS["unknown"]


#: `_KIND_COLOURS` packed one colour per uint32 (r, g, b, 0 in memory order): one 4-byte gather per cell
#: instead of a 3-byte fancy index, 6x faster on a 4096² map (27 vs 160 ms).
_KIND_RGB0 = (
    _KIND_COLOURS[:, 0].astype("<u4")
    | (_KIND_COLOURS[:, 1].astype("<u4") << 8)
    | (_KIND_COLOURS[:, 2].astype("<u4") << 16)
)


def colours_of(cells: np.ndarray, heights: np.ndarray) -> np.ndarray:
    """The colours [H, W, 3] uint8 of a block of cells (a whole map, or the window an edit changed): a new,
    writable array (a strided view of its own packed buffer: `np.ascontiguousarray` it where contiguity
    matters)."""
    out = _KIND_RGB0[cells].view(np.uint8).reshape(*cells.shape, 4)[..., :3]
    st = cells == Cell.STEP
    if st.any():
        frac = np.clip(heights[st] / STEP_SHADE_MAX_M, 0.0, 1.0)[:, None]
        lo = np.array(COLOURS["step_low"], dtype=np.float64)
        hi = np.array(COLOURS["step_high"], dtype=np.float64)
        out[st] = np.round(lo + frac * (hi - lo)).astype(np.uint8)
    return out


#: Side, in cells, of the image tiles a large map is drawn with (one pixel per cell): an edit re-sends only
#: the tiles it changed, and 256 px stays far below every WebGL texture-size limit (>= 4096). An edit's
#: PNG encoding is the tile's: 256² costs a quarter of 512² (about 20 ms instead of 80 ms of CPU on this
#: machine), while a 4096² map is still only 256 tiles.
TEXTURE_TILE_CELLS = 256
#: Above this many cells the tiles are twice as wide (`tile_side`): at 4096² the 256 tiles of 256² cost
#: about 1.7 ms each in viser's scene node bookkeeping alone (0.44 s of a 3 s load); 64 tiles of 512² cost a
#: quarter of that, and an edit re-encodes a 512² tile (~6 ms instead of ~1.5 ms).
LARGE_TILES_ABOVE_CELLS = 2048 * 2048


def tile_side(width: int, height: int) -> int:
    """The side, in cells, of a width x height map's image tiles."""
    return TEXTURE_TILE_CELLS * (2 if width * height > LARGE_TILES_ABOVE_CELLS else 1)


#: Markers (start, goal, dynamic obstacles, crossings) are sized in "display units" of metres: one cell, but
#: never less than the map's larger side divided by this. The first view shows the map's larger side across
#: about 700 px of a 900 px high window (`look_down_camera`), so the start and goal spheres (radius 0.35
#: units) are then at least 0.7 / 30 * 700 ~ 16 px across, whatever the resolution: a 2000 x 2000 map at
#: 0.05 m/cell draws them as large as a 30-cell map at 1 m (issue 13: at 0.05 m/cell, sized by the cell,
#: they were 2-3 px).
MARKER_SPAN_CELLS = 30

#: Line widths in screen pixels (viser's ``thickness_units="screen"``): they stay readable at any zoom and
#: any resolution. Final paths, raw paths (lighter, under the final) and the dynamic obstacles' paths.
LINE_PX = {"final": 4.0, "raw": 2.5, "dynamic": 3.0}

#: Thin grid lines (a gap of `GRID_GAP` of a cell between the mesh's quads) are drawn only when the map's
#: larger side has at most this many cells: above it a cell is under ~14 px at the first view, the gap under
#: one pixel, and the lines alias into moiré, so the quads are drawn edge to edge (and tiles never have them).
GRID_LINES_MAX_CELLS = 64
GRID_GAP = 0.06


def display_unit(width: int, height: int, resolution: float) -> float:
    """Metres per display unit: `resolution`, or the map's larger side over `MARKER_SPAN_CELLS` if larger."""
    return max(resolution, max(width, height) * resolution / MARKER_SPAN_CELLS)


def quad_scale(width: int, height: int) -> float:
    """The side of a grid quad in cells: 1 - `GRID_GAP` (grid lines) on small maps, 1 (none) above
    `GRID_LINES_MAX_CELLS`."""
    return 1.0 - GRID_GAP if max(width, height) <= GRID_LINES_MAX_CELLS else 1.0


def point_precision(width: int, height: int, resolution: float) -> str:
    """viser point clouds default to float16 positions (about 3 significant digits): past 32 m a position
    would be off by more than 1.5 cm, so larger maps send float32."""
    return "float32" if max(width, height) * resolution > 32.0 else "float16"


def tiles(width: int, height: int, tile: int | None = None) -> list[tuple[int, int, int, int]]:
    """The image tiles (x0, x1, y0, y1) of a width x height map: cells x0..x1-1, y0..y1-1, row-major; squares
    of `tile_side` cells unless `tile` is given."""
    tile = tile_side(width, height) if tile is None else tile
    return [
        (x0, min(x0 + tile, width), y0, min(y0 + tile, height))
        for y0 in range(0, height, tile)
        for x0 in range(0, width, tile)
    ]


def tile_placement(x0: int, x1: int, y0: int, y1: int, resolution: float) -> tuple[np.ndarray, float, float]:
    """Centre (metres, on z = 0) and size (metres) of the image of cells x0..x1-1, y0..y1-1: each cell's pixel
    covers its square [x - 0.5, x + 0.5) x [y - 0.5, y + 0.5) grid units."""
    cx = (x0 + x1 - 1) / 2 * resolution
    cy = (y0 + y1 - 1) / 2 * resolution
    return np.array([cx, cy, 0.0]), (x1 - x0) * resolution, (y1 - y0) * resolution


def axis_ticks(n: int) -> list[int]:
    """Cell indices to label along an axis of n cells: every 5 (more on big maps), plus the last."""
    step = 5 if n <= 40 else 10 if n <= 100 else 50 if n <= 500 else 100
    ticks = list(range(0, n, step))
    if ticks[-1] != n - 1:
        ticks.append(n - 1)
    return ticks


def polyline_segments(points: np.ndarray, resolution: float, z: float) -> np.ndarray:
    """A polyline (k, 2) in grid units as line segments (k-1, 2, 3) in metres at height z."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros((0, 2, 3), dtype=np.float32)
    seg = np.zeros((len(p) - 1, 2, 3), dtype=np.float32)
    seg[:, 0, :2] = p[:-1] * resolution
    seg[:, 1, :2] = p[1:] * resolution
    seg[:, :, 2] = z
    return seg


def dashed_segments(points: np.ndarray, resolution: float, z: float, dash: float = 0.5) -> np.ndarray:
    """A polyline (k, 2) in grid units as a dashed line: segments (n, 2, 3) in metres at height z, each
    `dash` grid units long with a gap of `dash` between them (the paper's Fig. 9 draws the global path
    dashed)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros((0, 2, 3), dtype=np.float32)
    seg_len = np.linalg.norm(np.diff(p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg_len)])
    total = float(s[-1])
    starts = np.arange(0.0, total, 2 * dash)
    ends = np.minimum(starts + dash, total)

    def at(d: np.ndarray) -> np.ndarray:
        return np.stack([np.interp(d, s, p[:, 0]), np.interp(d, s, p[:, 1])], axis=1)

    out = np.zeros((len(starts), 2, 3), dtype=np.float32)
    out[:, 0, :2] = at(starts) * resolution
    out[:, 1, :2] = at(ends) * resolution
    out[:, :, 2] = z
    return out


def look_down_camera(
    width: int, height: int, resolution: float, fov_rad: float
) -> tuple[np.ndarray, np.ndarray]:
    """A camera position and look-at point that show the whole map from straight above (slightly tilted
    so that "up" on the screen is +y)."""
    cx, cy = (width - 1) * resolution / 2, (height - 1) * resolution / 2
    span = max(width, height) * resolution
    dist = 0.64 * span / math.tan(fov_rad / 2)
    cx += 0.2 * span  # the control panel covers the right of the window: show the map left of it
    return np.array([cx, cy - 0.02 * dist, dist]), np.array([cx, cy, 0.0])


#: The control panel floats over the right of the canvas: viser's "large" width (24 em of 16 px) and a
#: 1 em gap on each side. `fit_camera` keeps the map left of it.
PANEL_PX = 24 * 16 + 2 * 16
#: Room left around the map when the view is fitted (a fraction of its size on each side).
FIT_MARGIN = 0.08


def fit_camera(
    width: int,
    height: int,
    resolution: float,
    fov_rad: float,
    image_w: int,
    image_h: int,
    panel_px: int = PANEL_PX,
) -> tuple[np.ndarray, np.ndarray]:
    """Camera position and look-at point that show the whole map from above in the part of an image_w x image_h
    canvas that the control panel leaves free (its left, `image_w - panel_px` pixels wide, or the whole canvas
    when that would be narrower than half of it), with `FIT_MARGIN` around the map. `fov_rad` is vertical."""
    if image_w <= 0 or image_h <= 0:
        return look_down_camera(width, height, resolution, fov_rad)
    cx, cy = (width - 1) * resolution / 2, (height - 1) * resolution / 2
    span_x, span_y = width * resolution * (1 + 2 * FIT_MARGIN), height * resolution * (1 + 2 * FIT_MARGIN)
    free = image_w - panel_px if image_w - panel_px >= image_w / 2 else image_w
    t = math.tan(fov_rad / 2)
    aspect = image_w / image_h
    # At distance d the canvas shows 2 d t vertically and 2 d t aspect horizontally; the map must fit in the
    # free fraction of the width and in the height.
    d = max(span_y / (2 * t), span_x / (2 * t * aspect * free / image_w))
    shift = (image_w - free) / image_w * d * t * aspect  # the free part's centre, right of the canvas centre
    return np.array([cx + shift, cy - 0.02 * d, d]), np.array([cx + shift, cy, 0.0])
