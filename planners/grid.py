"""The one map model: `GridMap`.

Frame (used everywhere in TrenchNav): x to the right (columns), y up (row 0 is the *bottom* row), cell
centres at integer coordinates, so cell (x, y) is the unit square [x-0.5, x+0.5] x [y-0.5, y+0.5]. One grid
unit is `resolution` metres. Arrays are indexed ``cells[y, x]``. Importers convert into this frame.

Cell kinds
----------
- FREE: traversable.
- OBSTACLE: a known obstacle, in the global planner's map.
- UNKNOWN: an unknown static obstacle. It is physically there, but absent from the global planner's map;
  only the local planner sees it, within sensor range.
- STEP: a convex obstacle of a given height in metres (``heights[y, x]``); whether it can be crossed is decided
  by the crossing model (Table I of the paper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from .limits import LIMITS

#: The largest map accepted by every importer, in cells: `planners.limits.InputLimits.max_cells`
#: (documented in maps/README.md).
MAX_CELLS = LIMITS.max_cells


class Cell(IntEnum):
    FREE = 0
    OBSTACLE = 1
    UNKNOWN = 2
    STEP = 3


class MapError(ValueError):
    """A one-line, user-facing error about a map: names the file, the line (if known) and the field."""

    def __init__(
        self, message: str, *, source: str | None = None, line: int | None = None, field: str | None = None
    ):
        message = " ".join(str(message).split())  # one line, whatever the cause's text held
        self.source, self.line, self.field, self.detail = source, line, field, message
        where = source or "<map>"
        if line is not None:
            where += f":{line}"
        super().__init__(f"{where}: {field + ': ' if field else ''}{message}")


@dataclass
class DynamicObstacle:
    """A moving obstacle: travels back and forth along `path` (map coordinates, grid units) at `speed` m/s.

    `radius` is in metres. `phase` in [0, 1) is where along its round trip it starts (seeded by the simulator
    when not given)."""

    path: list[tuple[float, float]]
    speed: float
    radius: float
    phase: float | None = None

    def validate(self, gm: GridMap, where: str = "dynamic") -> None:
        if len(self.path) < 2:
            raise MapError("needs a path of at least 2 points", field=f"{where}.path")
        for i, (x, y) in enumerate(self.path):
            if not (math.isfinite(x) and math.isfinite(y)) or not gm.contains_point(x, y):
                raise MapError(f"point {i} ({x}, {y}) is outside the map", field=f"{where}.path")
        if not (math.isfinite(self.speed) and self.speed >= 0):
            raise MapError(
                f"speed must be a finite number >= 0 m/s, got {self.speed}", field=f"{where}.speed"
            )
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise MapError(
                f"radius must be a finite number > 0 m, got {self.radius}", field=f"{where}.radius"
            )
        if self.phase is not None and not (0.0 <= self.phase < 1.0):
            raise MapError(f"phase must be in [0, 1), got {self.phase}", field=f"{where}.phase")


@dataclass
class GridMap:
    """A 2-D occupancy grid with start, goal, step heights and dynamic obstacles (see module docstring)."""

    cells: np.ndarray  # uint8 [height, width], values of `Cell`
    resolution: float = 1.0  # metres per cell
    start: tuple[int, int] = (0, 0)  # (x, y)
    goal: tuple[int, int] = (0, 0)
    heights: np.ndarray | None = None  # float64 [height, width], metres; non-zero only on STEP cells
    dynamic: list[DynamicObstacle] = field(default_factory=list)
    name: str = "map"
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  # world pose of cell (0,0)'s corner, for ROS export

    def __post_init__(self) -> None:
        self.cells = np.ascontiguousarray(self.cells, dtype=np.uint8)
        if self.cells.ndim != 2 or self.cells.size == 0:
            raise MapError("the grid must be a non-empty 2-D array", field="grid")
        if self.heights is None:
            self.heights = np.zeros(self.cells.shape, dtype=np.float64)
        else:
            self.heights = np.ascontiguousarray(self.heights, dtype=np.float64)
        self.start = (int(self.start[0]), int(self.start[1]))
        self.goal = (int(self.goal[0]), int(self.goal[1]))

    # ----------------------------------------------------------------------------------------- shape
    @property
    def width(self) -> int:
        return int(self.cells.shape[1])

    @property
    def height(self) -> int:
        return int(self.cells.shape[0])

    def in_bounds(self, x: int, y: int) -> bool:
        return 0 <= x < self.width and 0 <= y < self.height

    def contains_point(self, x: float, y: float) -> bool:
        return -0.5 <= x <= self.width - 0.5 and -0.5 <= y <= self.height - 0.5

    # ----------------------------------------------------------------------------------------- masks
    def known_obstacles(self) -> np.ndarray:
        """Cells the global planner treats as blocked, ignoring steps: known obstacles only."""
        return self.cells == Cell.OBSTACLE

    def true_obstacles(self) -> np.ndarray:
        """Every static obstacle that physically exists (known + unknown), ignoring steps."""
        return (self.cells == Cell.OBSTACLE) | (self.cells == Cell.UNKNOWN)

    def steps(self) -> np.ndarray:
        return self.cells == Cell.STEP

    def planning_blocked(self, h_max: float | None = None) -> np.ndarray:
        """The global planner's blocked mask: known obstacles, plus steps higher than `h_max`.

        With `h_max=None` every step is blocked (a planner that knows nothing of crossing)."""
        blocked = self.known_obstacles()
        st = self.steps()
        if h_max is None:
            blocked |= st
        else:
            blocked |= st & (self.heights > h_max)
        return blocked

    # ----------------------------------------------------------------------------------------- edits
    def copy(self, arrays: bool = True) -> GridMap:
        """A copy with its own list of dynamic obstacles; `arrays` False shares the cell and height arrays
        (for readers of a map that nobody edits in place: `AppState.snapshot`)."""
        return GridMap(
            cells=self.cells.copy() if arrays else self.cells,
            resolution=self.resolution,
            start=self.start,
            goal=self.goal,
            heights=self.heights.copy() if arrays else self.heights,
            dynamic=[DynamicObstacle(list(d.path), d.speed, d.radius, d.phase) for d in self.dynamic],
            name=self.name,
            origin=self.origin,
        )

    def set_cell(self, x: int, y: int, kind: Cell, height: float = 0.0) -> None:
        self.cells[y, x] = int(kind)
        self.heights[y, x] = float(height) if kind == Cell.STEP else 0.0

    def validate(self, source: str | None = None, h_max: float | None = None) -> GridMap:
        """Check the invariants; raise `MapError` naming the field. Returns self for chaining."""
        try:
            if self.cells.size > MAX_CELLS:
                raise MapError(
                    f"map of {self.width}x{self.height} cells exceeds the limit of {MAX_CELLS} cells",
                    field="grid",
                )
            if not (math.isfinite(self.resolution) and self.resolution > 0):
                raise MapError(
                    f"must be a finite number > 0 (metres per cell), got {self.resolution}",
                    field="resolution",
                )
            # the kinds are 0..max(Cell): on the uint8 grid one max() (a 2048² map: 1 ms, np.isin: 50 ms)
            if (
                int(self.cells.max()) > max(Cell)
                if self.cells.dtype == np.uint8
                else not np.isin(self.cells, [c.value for c in Cell]).all()
            ):
                raise MapError("contains values that are not cell kinds", field="grid")
            if self.heights.shape != self.cells.shape:
                raise MapError("heights must have the grid's shape", field="heights")
            st = self.steps()
            h = self.heights[st]
            if h.size and (not np.isfinite(h).all() or (h <= 0).any()):
                raise MapError("step heights must be finite and > 0 m", field="heights")
            for name in ("start", "goal"):
                x, y = getattr(self, name)
                if not self.in_bounds(x, y):
                    raise MapError(f"({x}, {y}) is outside the {self.width}x{self.height} map", field=name)
                kind = Cell(int(self.cells[y, x]))
                if kind in (Cell.OBSTACLE, Cell.UNKNOWN) or (
                    kind == Cell.STEP and (h_max is None or self.heights[y, x] > h_max)
                ):
                    raise MapError(f"({x}, {y}) is on an obstacle ({kind.name.lower()})", field=name)
            for i, d in enumerate(self.dynamic):
                d.validate(self, where=f"dynamic[{i}]")
        except MapError as e:
            if source is not None and e.source is None:
                raise MapError(e.detail, source=source, line=e.line, field=e.field) from None
            raise
        return self

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, GridMap):
            return NotImplemented
        return (
            self.cells.shape == other.cells.shape
            and bool((self.cells == other.cells).all())
            and bool((self.heights == other.heights).all())
            and self.resolution == other.resolution
            and self.start == other.start
            and self.goal == other.goal
            and self.name == other.name
            and tuple(self.origin) == tuple(other.origin)
            and [(list(map(tuple, d.path)), d.speed, d.radius, d.phase) for d in self.dynamic]
            == [(list(map(tuple, d.path)), d.speed, d.radius, d.phase) for d in other.dynamic]
        )

    __hash__ = None  # mutable


def empty_map(width: int, height: int, **kw) -> GridMap:
    return GridMap(cells=np.zeros((height, width), dtype=np.uint8), **kw)


def random_map(
    width: int, height: int, density: float, seed: int, *, resolution: float = 1.0, name: str | None = None
) -> GridMap:
    """A seeded random map: each cell is a known obstacle with probability `density`; start bottom-left and
    goal top-right are cleared (with their 3x3 surroundings)."""
    if not (0.0 <= density < 1.0):
        raise MapError(f"density must be in [0, 1), got {density}", field="density")
    rng = np.random.default_rng(seed)
    cells = (rng.random((height, width)) < density).astype(np.uint8)
    start, goal = (0, 0), (width - 1, height - 1)
    for x, y in (start, goal):
        cells[max(0, y - 1) : y + 2, max(0, x - 1) : x + 2] = 0
    return GridMap(
        cells=cells,
        resolution=resolution,
        start=start,
        goal=goal,
        name=name or f"random-{width}x{height}-{density:g}-{seed}",
    )
