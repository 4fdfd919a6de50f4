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
import math
import os
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from planners.grid import Cell, DynamicObstacle, GridMap, MapError, random_map
from planners.io import write_atomic
from planners.params import ParamError, as_dict, param, with_overrides

REPO_ROOT = Path(__file__).resolve().parents[2]
#: The bundled maps; they are never overwritten without an explicit confirmation.
MAPS_DIR = REPO_ROOT / "maps"
#: The largest side of a generated random map (an uploaded or loaded map may be larger).
RANDOM_MAX_CELLS = 1024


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
        4096,
        lo=1,
        hi=262144,
        unit="KiB",
        source="our choice: a 4096x4096 MovingAI map (the importers' limit) is ~16 MiB; "
        "4 MiB covers every benchmark map (the 512x512 ones are ~260 KiB)",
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


TOOL_LABELS: dict[Tool, str] = {
    Tool.OBSTACLE: "Toggle obstacle",
    Tool.UNKNOWN: "Toggle unknown obstacle",
    Tool.STEP: "Toggle step",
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
    from planners import io

    return io.dumps_yaml(gm)


def parse_map(filename: str, content: bytes, *, max_unpacked: int = 64 * 1024 * 1024) -> GridMap:
    """Parse an uploaded map in any format planners.io reads; raise `MapError` on bad input.

    A ``.zip`` holding one map file (for a ROS map: its YAML and the image it names) is unpacked into a
    temporary directory first; its unpacked size is limited to `max_unpacked` bytes."""
    from planners import io

    if not filename.lower().endswith(".zip"):
        return io.loads_map(content, name=filename)
    import io as pyio
    import zipfile

    try:
        zf = zipfile.ZipFile(pyio.BytesIO(content))
    except zipfile.BadZipFile:
        raise MapError("not a zip archive", source=filename) from None
    with zf:
        infos = [i for i in zf.infolist() if not i.is_dir()]
        if sum(i.file_size for i in infos) > max_unpacked:
            raise MapError(f"unpacks to more than {max_unpacked // (1024 * 1024)} MiB", source=filename)
        maps = [i for i in infos if i.filename.lower().endswith((".yaml", ".yml", ".map"))]
        if len(maps) != 1:
            raise MapError(f"must hold exactly one .yaml or .map file, found {len(maps)}", source=filename)
        with tempfile.TemporaryDirectory(prefix="trenchnav-upload-") as d:
            for i in infos:
                name = Path(i.filename)
                if name.is_absolute() or ".." in name.parts:
                    raise MapError(f"unsafe path in the archive: {i.filename}", source=filename)
                target = Path(d) / name
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_bytes(zf.read(i))
            return io.load_map(Path(d) / maps[0].filename)


def atomic_write(path: Path, data: str | bytes) -> None:
    """Write `data` to `path` atomically (the map library's writer: temp file, fsync, rename)."""
    write_atomic(path, data)


def is_bundled(path: Path) -> bool:
    try:
        Path(path).resolve().relative_to(MAPS_DIR.resolve())
    except ValueError:
        return False
    return True


def bundled_maps() -> dict[str, Path]:
    """Bundled map name (file stem) -> path."""
    return {p.stem: p for p in sorted(MAPS_DIR.glob("*.yaml")) if not p.name.startswith(".")}


def default_drafts_dir() -> Path:
    base = os.environ.get("XDG_STATE_HOME") or str(Path.home() / ".local" / "state")
    return Path(base) / "trenchnav"


# ------------------------------------------------------------------------------------------ state
Listener = Callable[[str], None]


@dataclass
class _Stroke:
    target: Cell | None = None  # the kind a toggle stroke paints (decided on its first cell)
    height: float = 0.0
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
    #: parameter overrides per group (a planner name, or "dwa"); applied over the config's defaults.
    param_groups: dict[str, type] = field(default_factory=dict)
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.lock = threading.RLock()
        self.version = 0
        self._undo: list[_UndoStep] = []
        self._redo: list[_UndoStep] = []
        self._listeners: list[Listener] = []
        self._strokes: dict[Any, _Stroke] = {}  # per user (client id): several users may drag at once
        self._building: int | None = None  # index of the dynamic obstacle the waypoint tool extends
        self._pending_point: tuple[float, float] | None = None
        self.draft_pending: Path | None = None
        self.gm = self.gm.copy()
        if self.drafts_dir is not None:
            self.drafts_dir = Path(self.drafts_dir)
            self._find_draft()

    # ------------------------------------------------------------------------------------- plumbing
    def subscribe(self, fn: Listener) -> None:
        with self.lock:
            self._listeners.append(fn)

    def _notify(self, reason: str) -> None:
        for fn in list(self._listeners):
            fn(reason)

    def snapshot(self) -> tuple[int, GridMap]:
        """A consistent copy of the map and its version, for a worker or a view."""
        with self.lock:
            return self.version, self.gm.copy()

    def _changed(self, reason: str = "map") -> None:
        # Called with the lock held: bump the version and autosave; listeners run after release.
        self.version += 1
        if reason == "map":
            self._autosave()

    @contextlib.contextmanager
    def _edit(self, reason: str = "map") -> Iterator[list[bool]]:
        """Run an edit under the lock; the body sets flag[0] = True when it changed something."""
        flag = [False]
        with self.lock:
            yield flag
            if flag[0]:
                self._changed(reason)
        if flag[0]:
            self._notify(reason)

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
        """Start a click-and-drag by user `who`: their cells until `end_stroke` are one undo step, painting one
        kind."""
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
        """Apply `tool` to `cell` (x, y) for user `who`. Outside a stroke of theirs, one call is one undo step."""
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
            if tool != Tool.ERASE:
                if stroke is not None and stroke.target is not None:
                    want = stroke.target
                elif cur == want and (want != Cell.STEP or gm.heights[y, x] == h):
                    want = Cell.FREE  # toggle off
                if stroke is not None and stroke.target is None:
                    stroke.target = want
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
            self.gm, inverse = self._undo.pop().apply(self.gm)
            self._redo.append(inverse)
            self._building, self._pending_point = None, None
            flag[0] = True
        return Outcome(True, changed=True)

    def redo(self) -> Outcome:
        with self._edit() as flag:
            if not self._redo:
                return Outcome(False, "redo: nothing to redo")
            self.gm, inverse = self._redo.pop().apply(self.gm)
            self._undo.append(inverse)
            flag[0] = True
        return Outcome(True, changed=True)

    def _replace(self, gm: GridMap, source: Path | None = None) -> None:
        # lock held: the previous map is kept once, as the undo step
        self._push_undo(_UndoStep(full=self.gm))
        self.gm = gm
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
        from planners import io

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

    # ------------------------------------------------------------------------------------- saving
    def export_yaml(self) -> str:
        with self.lock:
            return serialize_map(self.gm)

    def save(self, path: Path | str, *, confirm: bool = False) -> Outcome:
        """Save the map as YAML, atomically. A bundled map needs ``confirm=True`` to be overwritten."""
        p = Path(path)
        if p.suffix.lower() not in (".yaml", ".yml"):
            return Outcome(False, f"save: {p.name}: the file name must end in .yaml")
        if is_bundled(p) and p.exists() and not confirm:
            return Outcome(
                False, f"save: {p.name} is a bundled map; confirm to overwrite it", needs_confirm=True
            )
        text = self.export_yaml()
        try:
            atomic_write(p, text)
        except OSError as e:
            return Outcome(False, f"save: {p}: {e.strerror or e}")
        with self.lock:
            self.source_path = p
        return Outcome(True, f"saved {p}")

    # ------------------------------------------------------------------------------------- drafts
    @property
    def draft_path(self) -> Path | None:
        return None if self.drafts_dir is None else self.drafts_dir / "draft.yaml"

    @property
    def draft_params_path(self) -> Path | None:
        return None if self.drafts_dir is None else self.drafts_dir / "draft-params.yaml"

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
            from planners import io

            gm = io.load_map(p)
        except (MapError, OSError, ValueError):
            return
        if gm != self.gm:
            # Keep the offered draft aside, so that edits made before answering the offer (which autosave
            # over draft.yaml) do not destroy it.
            keep = self.drafts_dir / "draft-restore.yaml"
            try:
                atomic_write(keep, p.read_bytes())
                pp = self.draft_params_path
                keep_params = self.drafts_dir / "draft-restore-params.yaml"
                if pp is not None and pp.exists():
                    atomic_write(keep_params, pp.read_bytes())
                else:  # never pair this draft with an older session's parameters
                    keep_params.unlink(missing_ok=True)
            except OSError:
                return
            self.draft_pending = keep

    def draft_age_s(self) -> float | None:
        p = self.draft_pending
        return None if p is None else max(0.0, time.time() - p.stat().st_mtime)

    def restore_draft(self) -> Outcome:
        p = self.draft_pending
        if p is None:
            return Outcome(False, "restore: no draft to restore")
        from planners import io

        try:
            gm = io.load_map(p)
        except (MapError, OSError) as e:
            return Outcome(False, f"restore: {e}")
        params: dict[str, dict[str, Any]] = {}
        pp = p.with_name("draft-restore-params.yaml")
        if pp.exists():
            try:
                params = yaml.safe_load(pp.read_text()) or {}
            except (OSError, yaml.YAMLError):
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
        """Set one parameter; an unknown key, a value out of range or NaN changes nothing."""
        if group not in self.param_groups:
            return Outcome(False, f"{group}: unknown parameter group")
        with self._edit("params") as flag:
            cur = dict(self.overrides.get(group, {}))
            cur[key] = value
            try:
                cfg = with_overrides(self.param_groups[group](), cur)
            except ParamError as e:
                return Outcome(False, f"{group}.{e}")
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
                return Outcome(False, f"params: unknown group {g!r}; known: {', '.join(self.param_groups)}")
            if not isinstance(vals, dict):
                return Outcome(False, f"params: {g}: expected a mapping of key: value")
            try:
                cfg = with_overrides(self.param_groups[g](), vals)
            except ParamError as e:
                return Outcome(False, f"params: {g}.{e}")
            default = as_dict(self.param_groups[g]())
            new[g] = {k: v for k, v in as_dict(cfg).items() if v != default[k]}
        with self._edit("params") as flag:
            self.overrides = {g: v for g, v in new.items() if v}
            flag[0] = True
            self._autosave_params()
        return Outcome(True, changed=True)

    def import_params(self, text: str | bytes) -> Outcome:
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as e:
            return Outcome(False, f"params: not YAML ({str(e).splitlines()[0]})")
        return self.import_params_dict(data)
