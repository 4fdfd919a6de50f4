"""`AppState`: everything the dashboard shows, and every change to it, behind one lock.

The GUI is a thin shell: a callback turns an event into one call on `AppState` (apply a tool to a cell,
undo, load a map, set a parameter, ...), which validates it, changes the state under `lock`, records an undo
step, autosaves a draft and then tells the subscribers (the views and the planning worker) what changed.
A rejected change returns an `Outcome` with ``ok=False`` and a one-line message for a notification, and the
state is left exactly as it was. viser runs callbacks concurrently on a thread pool, and several browser
tabs share one `AppState`, so an edit in one tab reaches the others through the subscribers.
"""

from __future__ import annotations

import contextlib
import dataclasses
import errno
import hashlib
import io as io_bytes
import math
import os
import re
import stat
import threading
import time
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np
import yaml

# The bundled maps: maps/*.yaml and the MovingAI benchmark maps (app/paths.py); they are never overwritten
# without an explicit confirmation. Looked up here at call time, so a test can point them elsewhere.
from app.paths import MAPS_DIR, MOVINGAI_DIR
from planners import io, safe_yaml
from planners.grid import Cell, DynamicObstacle, GridMap, MapError, random_map
from planners.io import remove_stale_temps, write_atomic
from planners.limits import LIMITS
from planners.param_route import apply_overrides
from planners.params import ParamError, as_dict, param, with_overrides
from planners.text import short_repr

from .drafts import DEFER_AUTOSAVE_CELLS

#: The largest side of a generated random map: 2048, the side of the largest map a loader accepts
#: (`planners.limits.InputLimits.max_cells` = 2048 x 2048), so the Random-map panel can make a site-sized map.
RANDOM_MAX_CELLS = 2048


@dataclass(frozen=True)
class DashboardConfig:
    """The dashboard's own tunables (not the algorithms': those live with the algorithms)."""

    history_steps: int = param(
        100,
        lo=50,
        hi=10000,
        unit="steps",
        source="issue 5: undo and redo of at least 50 steps; 100 is our margin",
        help="How many edits undo can take back.",
    )
    upload_limit_kb: int = param(
        16384,
        lo=1,
        hi=262144,
        unit="KiB",
        source="issue 11: a 2048x2048 site map is 4.2 MB as PGM or .map text and 12.6 MB as RGB PPM; 16 MiB "
        "admits each, equals planners.limits' max_unpacked_bytes, and is enforced while the parts arrive",
        help="Largest accepted upload.",
    )
    texture_above_cells: int = param(
        65536,
        lo=0,
        hi=1 << 26,
        unit="cells",
        source="our choice: up to 256x256 (the largest benchmark maps) one mesh instance per cell is cheap "
        "(~2 MB per client); above it the mesh costs ~31 B per cell per client on load and on every edit "
        "(508 MB for 4096x4000), while image tiles cost about a byte per cell (PNG) and an edit re-sends one tile",
        help="maps with more cells than this are drawn as image tiles, one pixel per cell",
    )
    debounce_ms: float = param(
        25.0,
        lo=0.0,
        hi=2000.0,
        unit="ms",
        source="our choice: merges a drag's burst of edits while staying well inside the "
        "100 ms edit-to-redraw target",
        help="How long the planner waits for further edits before it plans.",
    )
    default_step_height_m: float = param(
        0.10,
        lo=0.001,
        hi=1.0,
        unit="m",
        source="the paper's 10 cm crossing experiment (Fig. 11a)",
        help="Height given to cells painted with the step tool.",
    )
    dynamic_speed: float = param(
        0.3,
        lo=0.0,
        hi=5.0,
        unit="m/s",
        source="our choice: a walking-pace obstacle, slower than the robot's 1 m/s",
        help="Speed of a dynamic obstacle created with the waypoint tool.",
    )
    dynamic_radius: float = param(
        0.4,
        lo=0.05,
        hi=5.0,
        unit="m",
        source="our choice: a person-sized obstacle",
        help="Radius of a dynamic obstacle created with the waypoint tool.",
    )


class Tool(StrEnum):
    OBSTACLE = "obstacle"
    UNKNOWN = "unknown"
    STEP = "step"
    ERASE = "erase"
    START = "start"
    GOAL = "goal"
    WAYPOINT = "waypoint"


#: The cell tools paint (or erase) and never toggle: applying one twice is the same as once, so a click that
#: the browser drops or sends twice can never flip a cell back (viser's client sends at most one click per
#: 50 ms and drops the others).
TOOL_LABELS: dict[Tool, str] = {
    Tool.OBSTACLE: "Paint obstacle",
    Tool.UNKNOWN: "Paint unknown obstacle",
    Tool.STEP: "Paint step",
    Tool.ERASE: "Erase",
    Tool.START: "Set start",
    Tool.GOAL: "Set goal",
    Tool.WAYPOINT: "Dynamic-obstacle waypoint",
}


@dataclass(frozen=True)
class Outcome:
    """The result of one user action: `ok`, and a one-line `message` for a notification."""

    ok: bool
    message: str = ""
    needs_confirm: bool = False
    changed: bool = False


# ------------------------------------------------------------------------------------------ map files
def serialize_map(gm: GridMap) -> str:
    """Our YAML map format (planners.io)."""
    return io.dumps_yaml(gm)


def parse_map(filename: str, content: bytes, *, max_unpacked: int | None = None) -> GridMap:
    """Parse an uploaded map in any format planners.io reads, a ``.zip`` included (one map file and, for a
    ROS map, its image; read in memory, `planners.io.archive`); raise `MapError` on bad input. The limits
    are `planners.limits.InputLimits` (`max_unpacked` overrides `max_unpacked_bytes`)."""
    limits = LIMITS if max_unpacked is None else dataclasses.replace(LIMITS, max_unpacked_bytes=max_unpacked)
    return io.parse_upload(filename, content, limits=limits)


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write `data` to `path` atomically (the map library's writer: temp file, fsync, rename)."""
    write_atomic(path, data)


def _held_map(path: Path) -> str | None:
    """The name of the map a file holds ("unnamed" without one), or None when it is not a map we can read."""
    try:
        return io.load_map(path).name or "unnamed"
    except (MapError, OSError, ValueError, yaml.YAMLError):
        return None


#: Image files a ROS map_server YAML may name (planners.io.ros reads PGM and PNG; the others are refused there).
_ROS_IMAGE_EXT = (".pgm", ".png", ".ppm", ".bmp", ".jpg", ".jpeg", ".gif", ".tif", ".tiff")


def _ros_image_name(lower_name: str, content: bytes) -> str | None:
    """The `image:` a ROS map_server YAML names, or None when `content` is not one (another format, or not
    YAML at all: `upload` says what is wrong with it)."""
    if not lower_name.endswith((".yaml", ".yml")):
        return None
    try:
        doc = safe_yaml.load(content.decode("utf-8-sig"))
    except (UnicodeDecodeError, ValueError, yaml.YAMLError):
        return None
    if (
        not isinstance(doc, dict)
        or "grid" in doc
        or not isinstance(doc.get("image"), str)
        or not doc["image"]
    ):
        return None
    return doc["image"]


def is_bundled(path: Path) -> bool:
    """True for a path inside maps/ or the MovingAI data directory."""
    p = Path(path).resolve()
    return any(p.is_relative_to(d.resolve()) for d in (MAPS_DIR, MOVINGAI_DIR))


def bundled_maps() -> dict[str, Path]:
    """Bundled map name -> path: the YAML maps by file stem ("map1"), then the MovingAI benchmark maps as
    "movingai/<stem>" ("movingai/den201d"; loaded with their .scen file's first problem as start and goal)."""
    out = {p.stem: p for p in sorted(MAPS_DIR.glob("*.yaml")) if not p.name.startswith(".")}
    out.update(
        {f"movingai/{p.stem}": p for p in sorted(MOVINGAI_DIR.glob("*.map")) if not p.name.startswith(".")}
    )
    return out


def default_drafts_dir() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "trenchnav"


# ------------------------------------------------------------------------------------------ workspace
#: Longest file name that "Save as" accepts, in characters, ".yaml" included.
SAVE_NAME_MAX = 100
#: A leftover temporary file of the atomic writer older than this is deleted at start (a live writer keeps
#: its temporary file for milliseconds).
STALE_TEMP_S = 10.0
_SAVE_NAME_CHARS = re.compile(r"^\w[\w .+-]*$")


def default_workspace_dir() -> Path:
    """Where "Save as" writes unless ``serve --workspace`` says otherwise: $XDG_DATA_HOME/trenchnav, or
    ~/.local/share/trenchnav."""
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / "trenchnav"


def prepare_workspace(path: Path | str) -> Path:
    """Create the workspace folder if needed and return its resolved path; OSError when it cannot be one."""
    p = Path(path).expanduser()
    if p.exists() and not p.is_dir():
        raise NotADirectoryError(errno.ENOTDIR, "it is not a folder", str(p))
    p.mkdir(parents=True, exist_ok=True)
    return p.resolve()


def save_file_name(text: str) -> str:
    """The file name that the "Save as" field's `text` stands for; ValueError with a one-line message otherwise.

    It is a file name in the workspace, never a path: no / or \\, no leading "." or "~", no "..", no control
    characters (NUL included), at most `SAVE_NAME_MAX` characters of letters, digits, space, "_", ".", "+"
    and "-". Surrounding spaces are ignored; a name without any extension gets ".yaml"; any other extension
    is refused."""
    name = str(text).strip()
    if not name:
        raise ValueError("Save as: type a file name, for example map.yaml")
    if any(ord(c) < 32 or ord(c) == 127 for c in name):
        raise ValueError("Save as: the file name contains a control character")
    if "/" in name or "\\" in name:
        raise ValueError("Save as: type a file name without / or \\; files are saved in the workspace folder")
    if name.startswith((".", "~")):
        raise ValueError("Save as: the file name must not start with '.' or '~'")
    if ".." in name:
        raise ValueError("Save as: the file name must not contain '..'")
    if not name.lower().endswith(".yaml"):
        if "." in name:
            raise ValueError("Save as: the file name must end in .yaml")
        name += ".yaml"
    if len(name) > SAVE_NAME_MAX:
        raise ValueError(f"Save as: the file name is longer than {SAVE_NAME_MAX} characters")
    if not _SAVE_NAME_CHARS.match(name):
        raise ValueError("Save as: use only letters, digits, spaces and _ . + - in the file name")
    return name


def default_save_name(gm: GridMap, source: Path | None, workspace: Path | None) -> str:
    """What "Save as" shows first: the opened file's name when it is in the workspace, else the map's name
    (or "map") made into a valid file name."""
    if source is not None and workspace is not None and Path(source).resolve().parent == workspace:
        with contextlib.suppress(ValueError):
            return save_file_name(Path(source).name)
    stem = re.sub(r"[^\w+-]+", "-", gm.name or "").strip("-_")[: SAVE_NAME_MAX - 5]
    try:
        return save_file_name(stem or "map")
    except ValueError:
        return "map.yaml"


def draft_key(workspace: Path | None, port: int | None) -> str:
    """The drafts of one server: a short hash of its workspace folder and port, so that two servers sharing
    the drafts folder keep one draft each."""
    return hashlib.sha256(f"{workspace}\0{port}".encode()).hexdigest()[:12]


# ------------------------------------------------------------------------------------------ state
Listener = Callable[[str], None]


@dataclass
class _Stroke:
    pushed: bool = False
    step: _UndoStep | None = None  # the undo step this stroke records into


_META = ("start", "goal", "dynamic")


def _copy_meta(key: str, value: Any) -> Any:
    if key == "dynamic":
        return [DynamicObstacle(list(d.path), d.speed, d.radius, d.phase) for d in value]
    return value


class _UndoStep:
    """One undo step: what an edit changed, not a copy of the map.

    A cell edit holds the changed cells' flat indices (row-major, ``y * width + x``) with their kinds and
    heights, and the previous start / goal / dynamic obstacles when the edit changed them; a whole-map
    replacement (load, clear, random map) holds the previous map once. The step holds the values to
    restore; `apply` restores them and returns the inverse step, which holds the values it replaced (the
    new ones). Undo applies a step and pushes its inverse onto the redo stack, and redo the other way.
    """

    __slots__ = ("cells", "full", "heights", "idx", "meta")

    def __init__(self, full: GridMap | None = None) -> None:
        self.idx = np.zeros(0, dtype=np.int64)
        self.cells = np.zeros(0, dtype=np.uint8)
        self.heights = np.zeros(0, dtype=np.float64)
        self.meta: dict[str, Any] = {}
        self.full = full

    def record_cell(self, gm: GridMap, x: int, y: int) -> None:
        """Remember cell (x, y) as it is now, before it changes (the first value of a stroke wins)."""
        i = y * gm.width + x
        if (self.idx == i).any():
            return
        self.idx = np.append(self.idx, np.int64(i))
        self.cells = np.append(self.cells, gm.cells[y, x]).astype(np.uint8)
        self.heights = np.append(self.heights, gm.heights[y, x])

    def record_meta(self, gm: GridMap, key: str) -> None:
        if key not in self.meta:
            self.meta[key] = _copy_meta(key, getattr(gm, key))

    def nbytes(self) -> int:
        """Bytes of the arrays this step holds (the whole map's arrays for a replacement)."""
        n = self.idx.nbytes + self.cells.nbytes + self.heights.nbytes
        if self.full is not None:
            n += self.full.cells.nbytes + self.full.heights.nbytes
        return n

    def apply(self, gm: GridMap) -> tuple[GridMap, _UndoStep]:
        """Restore this step's values on `gm`; returns the map (another object for a replacement) and the
        inverse step."""
        if self.full is not None:
            return self.full, _UndoStep(full=gm)
        inv = _UndoStep()
        inv.idx = self.idx
        flat_c, flat_h = gm.cells.reshape(-1), gm.heights.reshape(-1)
        inv.cells = flat_c[self.idx].copy()
        inv.heights = flat_h[self.idx].copy()
        flat_c[self.idx] = self.cells
        flat_h[self.idx] = self.heights
        for key, value in self.meta.items():
            inv.meta[key] = getattr(gm, key)
            setattr(gm, key, value)
        return gm, inv


@dataclass
class AppState:
    """The shared state of the dashboard (see module docstring). Construct with `AppState.create`."""

    gm: GridMap
    config: DashboardConfig = field(default_factory=DashboardConfig)
    drafts_dir: Path | None = None
    source_path: Path | None = None
    #: The folder "Save as" writes into (`save`); None: saving is off (Download still works).
    workspace: Path | None = None
    #: Names this server's draft files (`draft_key`); "" gives the plain draft.yaml.
    draft_key: str = ""
    #: parameter overrides per group (a planner name, or "dwa"); applied over the config's defaults.
    param_groups: dict[str, type] = field(default_factory=dict)
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.lock = threading.RLock()
        self.version = 0
        #: the last `snapshot`'s copy: (version, the map object copied, the copy)
        self._snap: tuple[int, GridMap, GridMap] | None = None
        #: Set by the dashboard: takes the autosave of a map above `DEFER_AUTOSAVE_CELLS` cells (a
        #: `DraftWriter.request`, which later calls `autosave_now`); None: every autosave is synchronous.
        self.autosave_later: Callable[[], None] | None = None
        #: Counts whole-map replacements (load, upload, clear, random map, and undo or redo of one): the
        #: views drop what they drew for the map before (a playback run, the "Save as" name).
        self.map_serial = 0
        self._undo: list[_UndoStep] = []
        self._redo: list[_UndoStep] = []
        self._listeners: list[Listener] = []
        self._strokes: dict[Any, _Stroke] = {}  # per user (client id): several users may drag at once
        self._building: int | None = None  # index of the dynamic obstacle the waypoint tool extends
        self._pending_point: tuple[float, float] | None = None
        self._ros_parts: dict[Any, dict[str, tuple[str, bytes]]] = {}  # per user: a ROS YAML or image waiting
        self.draft_pending: Path | None = None
        self.draft_map = ""  # which map the offered draft is: its name and size
        self.draft_mtime = 0.0
        self.gm = self.gm.copy()
        if self.workspace is not None:
            self.workspace = Path(self.workspace).resolve()
            remove_stale_temps(self.workspace, STALE_TEMP_S)
        if self.drafts_dir is not None:
            self.drafts_dir = Path(self.drafts_dir)
            remove_stale_temps(self.drafts_dir, STALE_TEMP_S)
            self._find_draft()

    # ------------------------------------------------------------------------------------- plumbing
    def subscribe(self, fn: Listener) -> None:
        with self.lock:
            self._listeners.append(fn)

    def _notify(self, reason: str) -> None:
        for fn in list(self._listeners):
            fn(reason)

    def snapshot(self) -> tuple[int, GridMap]:
        """A consistent copy of the map and its version, for a worker or a view. Readers only: the cell and
        height arrays are copied once per version and shared by every snapshot of that version (a new map
        was copied four times, by the map's redraw, both plans and the extra planners: 0.6 s at 4096²);
        each snapshot has its own `GridMap` and list of dynamic obstacles. Edits change the state's map,
        never a snapshot."""
        with self.lock:
            snap = self._snap
            if snap is None or snap[0] != self.version or snap[1] is not self.gm:
                snap = self._snap = (self.version, self.gm, self.gm.copy())
            return self.version, snap[2].copy(arrays=False)

    def _changed(self, reason: str = "map") -> None:
        # Called with the lock held: bump the version; listeners run after release, then the autosave.
        self.version += 1

    @contextlib.contextmanager
    def _edit(self, reason: str = "map") -> Iterator[list[bool]]:
        """Run an edit under the lock; the body sets flag[0] = True when it changed something. The listeners
        (redraw, re-plan) run first, then the draft autosave, before the edit returns: the draft written is
        the state as it is then (a newer edit's, if one came in between, which autosaves too). On a map
        above `DEFER_AUTOSAVE_CELLS` cells with `autosave_later` set (the dashboard's `DraftWriter`), the
        draft is written after the edit's paths are drawn instead (0.1-0.2 s of CPU on a 2048 x 2048 map
        that would otherwise run beside both plans)."""
        flag = [False]
        with self.lock:
            yield flag
            if flag[0]:
                self._changed(reason)
        if flag[0]:
            try:
                self._notify(reason)
            finally:
                if reason == "map":
                    later = self.autosave_later
                    if later is not None and self.gm.cells.size > DEFER_AUTOSAVE_CELLS:
                        later()  # a site-sized map: written after the paths (app/dashboard/drafts.py)
                    else:
                        with self.lock:
                            self._autosave()

    def _push_undo(self, step: _UndoStep | None = None) -> _UndoStep:
        """Open a new undo step (a cell edit's, or with `step` a whole-map replacement's); clears redo."""
        step = step or _UndoStep()
        self._undo.append(step)
        if len(self._undo) > self.config.history_steps:
            del self._undo[0]
        self._redo.clear()
        return step

    def undo_nbytes(self) -> int:
        """Bytes of the arrays held by the undo and redo stacks (tests and the memory benchmark)."""
        with self.lock:
            return sum(s.nbytes() for s in (*self._undo, *self._redo))

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    # ------------------------------------------------------------------------------------- tools
    def begin_stroke(self, who: Any = None) -> None:
        """Start a click-and-drag by user `who`: their cells until `end_stroke` are one undo step."""
        with self.lock:
            self._strokes[who] = _Stroke()

    def end_stroke(self, who: Any = None) -> None:
        with self.lock:
            self._strokes.pop(who, None)

    def apply_tool(
        self,
        tool: Tool | str,
        cell: tuple[int, int] | None,
        *,
        step_height: float | None = None,
        who: Any = None,
    ) -> Outcome:
        """Apply `tool` to `cell` (x, y) for user `who`. Outside a stroke of theirs, one call is one undo step.

        Idempotent: a cell tool sets the cell to its kind (Erase: free; a step: the given height), whatever
        the cell was, so the same call twice changes nothing the second time."""
        try:
            tool = Tool(tool)
        except ValueError:
            return Outcome(False, f"tool: unknown tool {tool!r}")
        if cell is None:
            return Outcome(False, "click: not on a map cell")
        x, y = int(cell[0]), int(cell[1])
        h = self.config.default_step_height_m if step_height is None else step_height
        if tool == Tool.STEP and not (isinstance(h, int | float) and math.isfinite(h) and 0 < h <= 1.0):
            return Outcome(False, f"step height: must be a number in (0, 1] m, got {h}")
        with self._edit() as flag:
            gm = self.gm
            if not gm.in_bounds(x, y):
                return Outcome(False, f"click: ({x}, {y}) is outside the {gm.width}x{gm.height} map")
            stroke = self._strokes.get(who)
            if tool in (Tool.START, Tool.GOAL):
                if Cell(int(gm.cells[y, x])) != Cell.FREE:
                    kind = Cell(int(gm.cells[y, x])).name.lower()
                    return Outcome(
                        False, f"{tool.value}: ({x}, {y}) is on an obstacle ({kind}); choose a free cell"
                    )
                other = gm.goal if tool == Tool.START else gm.start
                if (x, y) == other:
                    return Outcome(
                        False, f"{tool.value}: ({x}, {y}) is the {'goal' if tool == Tool.START else 'start'}"
                    )
                if getattr(gm, tool.value) == (x, y):
                    return Outcome(True)
                self._push_step(stroke).record_meta(gm, tool.value)
                setattr(gm, tool.value, (x, y))
                flag[0] = True
                return Outcome(True, changed=True)
            if tool == Tool.WAYPOINT:
                return self._add_waypoint(x, y, stroke, flag)
            # cell kinds
            kind_of = {
                Tool.OBSTACLE: Cell.OBSTACLE,
                Tool.UNKNOWN: Cell.UNKNOWN,
                Tool.STEP: Cell.STEP,
                Tool.ERASE: Cell.FREE,
            }
            want = kind_of[tool]
            cur = Cell(int(gm.cells[y, x]))
            if want != Cell.FREE and (x, y) in (gm.start, gm.goal):
                which = "start" if (x, y) == gm.start else "goal"
                return Outcome(False, f"{tool.value}: ({x}, {y}) is the {which}; move it first")
            new_h = h if want == Cell.STEP else 0.0
            if cur == want and gm.heights[y, x] == new_h:
                return Outcome(True)
            self._push_step(stroke).record_cell(gm, x, y)
            gm.set_cell(x, y, want, new_h)
            flag[0] = True
            return Outcome(True, changed=True)

    def _push_step(self, stroke: _Stroke | None) -> _UndoStep:
        """The undo step an edit records into: a new one, or its stroke's while that step is still on the undo
        stack (another user's click in between is a step of its own; after an undo of the stroke's step the
        stroke goes on in a new step)."""
        if stroke is None:
            return self._push_undo()
        if not stroke.pushed or stroke.step is None or not any(s is stroke.step for s in self._undo):
            stroke.step = self._push_undo()
            stroke.pushed = True
        return stroke.step

    def new_dynamic_obstacle(self) -> None:
        """The next waypoint click starts a new dynamic obstacle instead of extending the current one."""
        with self.lock:
            self._building = None
            self._pending_point = None

    def _add_waypoint(self, x: int, y: int, stroke: _Stroke | None, flag: list[bool]) -> Outcome:
        gm = self.gm
        p = (float(x), float(y))
        if self._building is not None and self._building < len(gm.dynamic):
            d = gm.dynamic[self._building]
            if tuple(d.path[-1]) == p:
                return Outcome(True)
            self._push_step(stroke).record_meta(gm, "dynamic")
            d = gm.dynamic[self._building]  # (recording copied the list; the map keeps its own objects)
            d.path.append(p)
            flag[0] = True
            return Outcome(
                True, f"waypoint {len(d.path)} added to dynamic obstacle {self._building + 1}", changed=True
            )
        if self._pending_point is None or self._pending_point == p:
            self._pending_point = p
            return Outcome(True, f"first waypoint at ({x}, {y}); click a second cell to create the obstacle")
        self._push_step(stroke).record_meta(gm, "dynamic")
        gm.dynamic.append(
            DynamicObstacle([self._pending_point, p], self.config.dynamic_speed, self.config.dynamic_radius)
        )
        self._building = len(gm.dynamic) - 1
        self._pending_point = None
        flag[0] = True
        return Outcome(True, f"dynamic obstacle {len(gm.dynamic)} created", changed=True)

    # ------------------------------------------------------------------------------------- history
    def undo(self) -> Outcome:
        with self._edit() as flag:
            if not self._undo:
                return Outcome(False, "undo: nothing to undo")
            step = self._undo.pop()
            self.gm, inverse = step.apply(self.gm)
            self.map_serial += step.full is not None
            self._redo.append(inverse)
            self._building, self._pending_point = None, None
            flag[0] = True
        return Outcome(True, changed=True)

    def redo(self) -> Outcome:
        with self._edit() as flag:
            if not self._redo:
                return Outcome(False, "redo: nothing to redo")
            step = self._redo.pop()
            self.gm, inverse = step.apply(self.gm)
            self.map_serial += step.full is not None
            self._undo.append(inverse)
            flag[0] = True
        return Outcome(True, changed=True)

    def _replace(self, gm: GridMap, source: Path | None = None) -> None:
        # lock held: the previous map is kept once, as the undo step
        self._push_undo(_UndoStep(full=self.gm))
        self.gm = gm
        self.map_serial += 1
        self.source_path = source
        self._building, self._pending_point = None, None

    def clear(self) -> Outcome:
        """Every cell free and no dynamic obstacles; start and goal kept."""
        with self._edit() as flag:
            gm = self.gm.copy()
            gm.cells[:] = Cell.FREE
            gm.heights[:] = 0.0
            gm.dynamic = []
            self._replace(gm, self.source_path)
            flag[0] = True
        return Outcome(True, changed=True)

    def randomize(
        self, density: float, seed: int, width: int | None = None, height: int | None = None
    ) -> Outcome:
        """A seeded random map of the current size (or the one given); start and goal at opposite corners."""
        try:
            d = float(density)
            s = int(seed)
        except (TypeError, ValueError):
            return Outcome(False, "random map: density and seed must be numbers")
        if not math.isfinite(d):
            return Outcome(False, "density: must be a finite number in [0, 1)")
        with self._edit() as flag:
            w = int(width or self.gm.width)
            h = int(height or self.gm.height)
            if not (2 <= w <= RANDOM_MAX_CELLS and 2 <= h <= RANDOM_MAX_CELLS):
                return Outcome(False, f"random map: size must be 2..{RANDOM_MAX_CELLS} cells, got {w}x{h}")
            try:
                gm = random_map(w, h, d, s, resolution=self.gm.resolution)
            except MapError as e:
                return Outcome(False, str(e))
            self._replace(gm)
            flag[0] = True
        return Outcome(True, changed=True)

    def load_map(self, gm: GridMap, source: Path | None = None) -> Outcome:
        try:
            gm.validate(source=str(source) if source else None)
        except MapError as e:
            return Outcome(False, str(e))
        with self._edit() as flag:
            self._replace(gm.copy(), source)
            flag[0] = True
        return Outcome(True, changed=True)

    def load_bundled(self, name: str) -> Outcome:
        maps = bundled_maps()
        if name not in maps:
            return Outcome(False, f"map: no bundled map named {name!r}")
        try:
            gm = io.load_map(maps[name])
        except MapError as e:
            return Outcome(False, str(e))
        return self.load_map(gm, maps[name])

    def upload(self, filename: str, content: bytes) -> Outcome:
        """Load an uploaded file; a file over the size limit or one that does not parse changes nothing."""
        limit = self.config.upload_limit_kb * 1024
        if len(content) > limit:
            return Outcome(
                False,
                f"{filename or 'upload'}: file of {len(content) / 1024:.0f} KiB exceeds the "
                f"upload limit of {self.config.upload_limit_kb} KiB",
            )
        if not content:
            return Outcome(False, f"{filename or 'upload'}: the file is empty")
        try:
            gm = parse_map(filename, content)
            gm.validate(source=filename)
        except MapError as e:
            return Outcome(False, str(e))
        except (ValueError, UnicodeDecodeError, yaml.YAMLError, OSError) as e:
            return Outcome(
                False, f"{filename}: not a map file ({type(e).__name__}: {str(e).splitlines()[0]})"
            )
        return self.load_map(gm, None)

    def upload_part(self, who: Any, filename: str, content: bytes) -> Outcome:
        """An upload that may be one part of a ROS map: its map_server YAML or its image, uploaded together
        (the page sends them one after the other) or one after the other, in either order. A part waits,
        per user `who`, for the other (the YAML's ``image:`` names it); the pair is read as a zip of both
        would be (`upload`). Any other file is `upload`ed at once. A YAML alone never says it is loaded: it
        says which image to upload next."""
        name = PurePosixPath(str(filename).replace("\\", "/")).name
        low = name.lower()
        with self.lock:
            parts = self._ros_parts.setdefault(who, {})
        if low.endswith(_ROS_IMAGE_EXT):
            with self.lock:
                parts["image"] = (name, bytes(content))
            yaml_part = parts.get("yaml")
            if yaml_part is None:
                return Outcome(
                    True,
                    f"{name}: image received; now upload the ROS map YAML that names it (or a .zip of both)",
                )
            return self._ros_pair(who, yaml_part, (name, bytes(content)))
        image = _ros_image_name(low, content)
        if image is None:  # not a ROS map YAML: an ordinary upload
            with self.lock:
                self._ros_parts.pop(who, None)
            return self.upload(filename, content)
        with self.lock:
            parts["yaml"] = (name, bytes(content))
        img = parts.get("image")
        if img is not None and img[0] == PurePosixPath(image).name:
            return self._ros_pair(who, (name, bytes(content)), img)
        return Outcome(
            True,
            f"{name}: ROS map YAML received, not loaded yet: now upload its image {PurePosixPath(image).name!r} "
            "(or both files at once, or a .zip of both)",
        )

    def _ros_pair(self, who: Any, yaml_part: tuple[str, bytes], image_part: tuple[str, bytes]) -> Outcome:
        """Load a ROS map from its YAML and image (in memory, as a zip of both: `upload`)."""
        (yname, ydata), (iname, idata) = yaml_part, image_part
        wanted = _ros_image_name(yname.lower(), ydata) or ""
        if PurePosixPath(wanted).name != iname:
            return Outcome(
                True,
                f"{yname}: its image is {PurePosixPath(wanted).name!r}, not {iname!r}; upload that image",
            )
        buf = io_bytes.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as zf:
            doc = safe_yaml.load(ydata.decode("utf-8-sig"))
            doc["image"] = iname  # the pair sits side by side in the zip
            zf.writestr(yname, yaml.safe_dump(doc, sort_keys=False))
            zf.writestr(iname, idata)
        out = self.upload(f"{yname} + {iname}", buf.getvalue())
        with self.lock:
            self._ros_parts.pop(who, None)
        if out.ok:
            return Outcome(True, f"loaded {yname} with its image {iname}", changed=out.changed)
        return out

    # ------------------------------------------------------------------------------------- saving
    def export_yaml(self) -> str:
        with self.lock:
            return serialize_map(self.gm)

    def save(self, name: str, *, confirm: bool = False) -> Outcome:
        """Save the map as YAML, atomically, as the file `name` (see `save_file_name`) in the workspace.

        An existing file is overwritten only with ``confirm=True`` (``needs_confirm`` asks for it) and keeps
        its permissions; a symbolic link, or anything that is not a regular file, is refused even then."""
        ws = self.workspace
        if ws is None:
            return Outcome(False, "Save as: this server has no workspace folder; use Download YAML")
        try:
            fname = save_file_name(name)
        except ValueError as e:
            return Outcome(False, str(e))
        if not ws.is_dir():
            return Outcome(False, f"Save as: the workspace folder {ws} does not exist any more")
        target = ws / fname
        try:
            old = os.lstat(target)
        except FileNotFoundError:
            old = None
        except OSError as e:
            return Outcome(False, f"Save as: {fname}: {e.strerror or e}")
        if old is not None:
            if stat.S_ISLNK(old.st_mode):
                return Outcome(
                    False,
                    f"Save as: {fname} in the workspace is a symbolic link; saving never follows or replaces "
                    "one, choose another name",
                )
            if not stat.S_ISREG(old.st_mode):
                return Outcome(False, f"Save as: {fname} in the workspace is not a regular file")
            if not confirm:
                what = "a bundled map" if is_bundled(target) else "an existing file"
                held = _held_map(target)
                with self.lock:
                    cur = self.gm.name or "unnamed"
                if held is not None and held != cur:
                    what += f" that holds another map, {held!r}, not {cur!r}"
                return Outcome(
                    False, f"Save as: {fname} is {what}; confirm to overwrite it", needs_confirm=True
                )
        text = self.export_yaml()
        try:
            atomic_write(target, text)
        except OSError as e:
            return Outcome(False, f"Save as: {fname}: {e.strerror or e}")
        with self.lock:
            self.source_path = target
        return Outcome(True, f"saved {fname} in {ws}")

    # ------------------------------------------------------------------------------------- drafts
    def _draft_file(self, part: str = "") -> Path | None:
        # draft[-KEY][-part].yaml: one set of draft files per server (workspace and port, `draft_key`).
        if self.drafts_dir is None:
            return None
        stem = "-".join(x for x in ("draft", self.draft_key, part) if x)
        return self.drafts_dir / f"{stem}.yaml"

    @property
    def draft_path(self) -> Path | None:
        return self._draft_file()

    @property
    def draft_params_path(self) -> Path | None:
        return self._draft_file("params")

    def autosave_now(self) -> None:
        """Write the draft of the state as it is now (the `DraftWriter`'s save)."""
        with self.lock:
            self._autosave()

    def _autosave(self) -> None:
        # lock held. A failing autosave must never break an edit.
        if self.draft_path is None:
            return
        try:
            atomic_write(self.draft_path, serialize_map(self.gm))
            atomic_write(self.draft_params_path, yaml.safe_dump(self.overrides, sort_keys=True))
        except OSError as e:
            print(f"trenchnav serve: warning: autosave to {self.draft_path} failed: {e}")

    def _find_draft(self) -> None:
        p = self.draft_path
        if p is None or not p.exists():
            return
        try:
            gm = io.load_map(p)
        except (MapError, OSError, ValueError):
            return
        if gm != self.gm:
            # Keep the offered draft aside, so that edits made before answering the offer (which autosave
            # over draft.yaml) do not destroy it.
            keep = self._draft_file("restore")
            try:
                atomic_write(keep, p.read_bytes())
                pp = self.draft_params_path
                keep_params = self._draft_file("restore-params")
                if pp is not None and pp.exists():
                    atomic_write(keep_params, pp.read_bytes())
                else:  # never pair this draft with an older session's parameters
                    keep_params.unlink(missing_ok=True)
            except OSError:
                return
            self.draft_pending = keep
            self.draft_map = f"{gm.name or 'unnamed'} ({gm.width}×{gm.height} cells)"
            self.draft_mtime = p.stat().st_mtime

    def draft_age_s(self) -> float | None:
        """How long ago the offered draft was autosaved (by the earlier session), seconds."""
        if self.draft_pending is None:
            return None
        return max(0.0, time.time() - self.draft_mtime)

    def restore_draft(self) -> Outcome:
        p = self.draft_pending
        if p is None:
            return Outcome(False, "restore: no draft to restore")
        try:
            gm = io.load_map(p)
        except (MapError, OSError) as e:
            return Outcome(False, f"restore: {e}")
        params: dict[str, dict[str, Any]] = {}
        pp = self._draft_file("restore-params")
        if pp.exists():
            try:
                params = safe_yaml.load(pp.read_text()) or {}
            except (OSError, ValueError, yaml.YAMLError):  # ValueError: safe_yaml's YamlInputError
                params = {}
        out = self.load_map(gm, None)
        if out.ok and params:
            self.import_params_dict(params)
        if out.ok:
            with self.lock:
                self.draft_pending = None
        return out

    def discard_draft(self) -> None:
        with self.lock:
            self.draft_pending = None

    # ------------------------------------------------------------------------------------- parameters
    def config_for(self, group: str) -> Any:
        """The config instance of `group` with the current overrides applied."""
        with self.lock:
            cls = self.param_groups[group]
            return with_overrides(cls(), self.overrides.get(group, {}))

    def set_param(self, group: str, key: str, value: Any) -> Outcome:
        """Set one parameter; an unknown key, a value out of range or NaN, or a value that breaks a rule between
        fields (`planners.param_route.apply_overrides`) changes nothing."""
        if group not in self.param_groups:
            return Outcome(False, f"{group}: unknown parameter group")
        with self._edit("params") as flag:
            cur = dict(self.overrides.get(group, {}))
            cur[key] = value
            try:  # the one parameter route (planners/param_route.py), as the CLI's --set
                cfg = apply_overrides({group: self.param_groups[group]}, {group: cur})[group]
            except ParamError as e:
                return Outcome(False, str(e))
            new = getattr(cfg, key)
            default = getattr(self.param_groups[group](), key)
            if new == default:
                cur.pop(key)
            else:
                cur[key] = new
            if cur == self.overrides.get(group, {}):
                return Outcome(True)
            self.overrides[group] = cur
            flag[0] = True
            self._autosave_params()
        return Outcome(True, changed=True)

    def _autosave_params(self) -> None:
        if self.draft_params_path is None:
            return
        with contextlib.suppress(OSError):
            atomic_write(self.draft_params_path, yaml.safe_dump(self.overrides, sort_keys=True))

    def reset_params(self) -> Outcome:
        with self._edit("params") as flag:
            if any(self.overrides.values()):
                self.overrides = {}
                flag[0] = True
                self._autosave_params()
        return Outcome(True, changed=flag[0])

    def export_params(self) -> str:
        """Every parameter of every group (not only the overrides) as YAML."""
        with self.lock:
            out = {g: as_dict(self.config_for(g)) for g in self.param_groups}
        return yaml.safe_dump(out, sort_keys=False)

    def import_params_dict(self, data: Any) -> Outcome:
        if not isinstance(data, dict):
            return Outcome(False, "params: expected a mapping of group -> {key: value}")
        new: dict[str, dict[str, Any]] = {}
        for g, vals in data.items():
            if g not in self.param_groups:
                return Outcome(
                    False, f"params: unknown group {short_repr(g)}; known: {', '.join(self.param_groups)}"
                )
            if not isinstance(vals, dict):
                return Outcome(False, f"params: {g}: expected a mapping of key: value")
            try:
                cfg = apply_overrides({g: self.param_groups[g]}, {g: vals})[g]
            except ParamError as e:
                return Outcome(False, f"params: {e}")
            default = as_dict(self.param_groups[g]())
            new[g] = {k: v for k, v in as_dict(cfg).items() if v != default[k]}
        with self._edit("params") as flag:
            self.overrides = {g: v for g, v in new.items() if v}
            flag[0] = True
            self._autosave_params()
        return Outcome(True, changed=True)

    def import_params(self, text: str | bytes) -> Outcome:
        """Parameters from a YAML file (read by `planners.safe_yaml`: no anchors or aliases, bounded depth)."""
        try:
            data = safe_yaml.load(text)
        except safe_yaml.YamlInputError as e:
            return Outcome(False, f"params: not accepted ({e})")
        return self.import_params_dict(data)
