"""The viser dashboard: panels and views over one shared `AppState`.

Layout: a tab group in the control panel (Map, Planning, Parameters, Playback, Crossing) and one 3-D scene
in metres with the map on the ground plane z = 0. Every GUI callback makes exactly one call on `AppState`
and shows its `Outcome` message as a notification to the client that acted; views redraw from the state
when it tells them something changed. GUI widgets and the scene are server-wide, so every browser tab sees
the same map, results and widget values -- except the "Save as" field, which each tab has for itself
(a save writes the file name typed in the tab that clicked *Save YAML*).

The map is drawn as ONE batched mesh (one quad instance per cell, coloured per kind), so a 256x256 map is a
single scene node whose colours are updated in place on an edit.
"""

from __future__ import annotations

import contextlib
import html
import itertools
import sys
import threading
import traceback
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import viser

from planners.grid import GridMap
from planners.params import specs
from planners.warmup import JOBS, Job, Preparation

from . import geometry as geo
from .planning import (
    PLANNER_TITLES,
    LatestWorker,
    PlanOutcome,
    PlanRequest,
    merge_outcomes,
    metrics_rows,
    run_planners,
    run_versioned,
    status_lines,
    table_html,
)
from .state import (
    RANDOM_MAX_CELLS,
    TOOL_LABELS,
    AppState,
    Outcome,
    Tool,
    bundled_maps,
    default_save_name,
    draft_key,
    prepare_workspace,
    save_file_name,
)
from .text import md_name, md_text, plain_text
from .uploads import UploadGuard

#: Largest accepted parameter file (an exported one is a few KiB).
PARAMS_UPLOAD_LIMIT = 1024 * 1024

#: Colours of the planners' paths (RGB); the raw path is drawn in a lighter shade of the same colour.
PATH_COLOURS: dict[str, tuple[int, int, int]] = {
    "astar": (30, 90, 230),
    "improved": (230, 110, 0),
    "dijkstra": (140, 0, 180),
}
EXTRA_COLOURS = [(0, 150, 150), (150, 80, 40), (90, 90, 90), (200, 0, 120)]
BASE, IMPROVED = "astar", "improved"
AMBIENT_INTENSITY = 2.4
HIDDEN_PARAMS = {("dwa", "critics")}


def _lighter(c: tuple[int, int, int], f: float = 0.55) -> tuple[int, int, int]:
    return tuple(int(v + (255 - v) * f) for v in c)  # type: ignore[return-value]


def _num_text(v: Any) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, float):
        return f"{v:.10g}"
    return str(v)


def _who(client: Any) -> Any:
    """The stroke owner of a client (strokes are per user)."""
    return getattr(client, "client_id", None)


def notify(client: viser.ClientHandle | None, out: Outcome, title: str = "") -> None:
    """Show an outcome's message to the client that acted (errors in red)."""
    if client is None or not out.message:
        return
    # viser shows a notification's title and body as text (not markdown): plain_text only flattens it.
    client.add_notification(
        plain_text(title or ("Done" if out.ok else "Not applied")),
        plain_text(out.message),
        color=None if out.ok else "red",
        auto_close_seconds=4.0 if out.ok else 8.0,
    )


def _guard(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Callbacks never raise into viser: a bug is logged and shown as a one-line notification."""

    def wrapped(event: Any) -> None:
        try:
            fn(event)
        except Exception as e:
            traceback.print_exc(file=sys.stderr)
            client = getattr(event, "client", None)
            if client is not None:
                client.add_notification("Internal error", plain_text(f"{type(e).__name__}: {e}"), color="red")

    return wrapped


def _guard_client(fn: Callable[[Any], Any]) -> Callable[[Any], None]:
    """`_guard` for a connect callback (its argument is the client, not an event)."""

    def wrapped(client: Any) -> None:
        try:
            fn(client)
        except Exception:
            traceback.print_exc(file=sys.stderr)

    return wrapped


class Dashboard:
    """Builds the GUI and the scene on `server` for `state`, and keeps them in sync with it."""

    def __init__(self, state: AppState, server: viser.ViserServer, prep: Preparation | None = None):
        self.state = state
        self.server = server
        # The numba kernels, compiled or loaded from the cache in a background thread (first-view jobs
        # first): the map is drawn at once, and each plan waits only for the kernels its planners need.
        self.prep = prep if prep is not None else Preparation(JOBS)
        self._view_lock = threading.RLock()
        self._grid_handle: Any = None
        self._grid_shape: tuple[int, int, float] | None = None
        self._tiles: dict[tuple[int, int, int, int], Any] = {}  # (x0, x1, y0, y1) -> image handle
        self._tile_image: np.ndarray | None = None  # the colours the tiles show, [H, W, 3]
        self.tiles_sent = 0  # tiles re-sent by edits (the benchmark reads it)
        self._labels: list[Any] = []
        self.outcome: PlanOutcome | None = None
        self.drawn_version = -1  # the state version whose paths are on screen
        self._drawn_listeners: list[Callable[[int], None]] = []
        self._extra: list[str] = []
        self._path_nodes: dict[str, list[Any]] = {}
        self._param_widgets: dict[tuple[str, str], Any] = {}
        self._save_fields: dict[int, Any] = {}  # client id -> that tab's own "Save as" field
        try:
            from planners.registry import planner_names

            self.planner_names = planner_names()
            self.planner_error = ""
        except Exception as e:  # the planners are another module's work; say so in the panel
            self.planner_names = []
            self.planner_error = f"planners unavailable: {type(e).__name__}: {e}"
        # The A* / improved A* comparison and the "Compare also" planners run as two jobs on two threads:
        # a slow extra planner (ACO takes seconds) never holds back the main two, which are drawn first;
        # the extras' columns and paths follow when they are done (keyed by a request counter, so only the
        # latest extras request is delivered).
        self.worker: LatestWorker[PlanRequest, PlanOutcome] = LatestWorker(
            self._plan_when_ready,
            self._deliver,
            debounce_s=state.config.debounce_ms / 1000.0,
            name="plan-worker",
        )
        self.extra_worker: LatestWorker[tuple[int, PlanRequest], tuple[int, PlanOutcome]] = LatestWorker(
            self._plan_extras_when_ready,
            self._deliver_extra,
            debounce_s=state.config.debounce_ms / 1000.0,
            name="extra-plan-worker",
        )
        self._extra_seq = itertools.count(1)
        self._main_outcome: tuple[int, PlanOutcome] | None = None
        self._extra_outcome: tuple[int, PlanOutcome] | None = None
        self.extras_drawn_version = -1  # the state version whose extra planners' results are on screen
        # Uploads are limited while their parts arrive, and each tab sees only its own upload's progress.
        self.uploads = UploadGuard(
            server,
            PARAMS_UPLOAD_LIMIT,
            on_refused=lambda client, msg: notify(client, Outcome(False, msg), title="Upload failed"),
        )
        self._build_gui()
        self._redraw_map()
        self._redraw_paths()
        self.prep.on_progress(lambda *_: self._refresh_status())
        self.prep.start()
        state.subscribe(self._on_state_change)
        server.on_client_connect(_guard_client(self._add_save_field))
        server.on_client_disconnect(lambda c: self._save_fields.pop(c.client_id, None))
        self._request_plan()

    # ------------------------------------------------------------------------------------- GUI
    def _build_gui(self) -> None:
        gui = self.server.gui
        gui.configure_theme(control_width="large", dark_mode=False, show_share_button=False)
        scene = self.server.scene
        scene.set_up_direction("+z")
        # Flat, even light so that the map's colours read as in the paper's figures.
        scene.configure_environment_map(None)
        scene.configure_default_lights(enabled=False)
        scene.add_light_ambient("/lights/ambient", intensity=AMBIENT_INTENSITY)
        scene.add_light_directional(
            "/lights/sun", intensity=0.6, wxyz=(0.92, 0.2, 0.3, 0.0), cast_shadow=False
        )
        self.tabs = gui.add_tab_group()
        with self.tabs.add_tab("Map", icon=viser.Icon.MAP):
            self._build_map_panel()
        with self.tabs.add_tab("Planning", icon=viser.Icon.ROUTE):
            self._build_planning_panel()
        with self.tabs.add_tab("Parameters", icon=viser.Icon.ADJUSTMENTS):
            self._build_params_panel()
        self._build_extra_tabs()

    def _build_extra_tabs(self) -> None:
        """Playback and crossing tabs (in their own modules, built when their planners exist)."""
        from . import crossing_view, playback_view

        with self.tabs.add_tab("Playback", icon=viser.Icon.PLAYER_PLAY):
            self.playback = playback_view.PlaybackPanel(self)
        with self.tabs.add_tab("Crossing", icon=viser.Icon.STAIRS_UP):
            self.crossing = crossing_view.CrossingPanel(self)

    def _build_map_panel(self) -> None:
        gui, st = self.server.gui, self.state
        self.info_md = gui.add_markdown("")
        self.draft_md = gui.add_markdown("", visible=False)
        self.draft_buttons = gui.add_button_group("Draft", ("Restore draft", "Discard draft"), visible=False)

        @self.draft_buttons.on_click
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            if self.draft_buttons.value == "Restore draft":
                out = st.restore_draft()
                notify(ev.client, out if not out.ok else Outcome(True, "draft restored"))
            else:
                st.discard_draft()
            self._refresh_draft_offer()

        self.tool = gui.add_dropdown(
            "Tool",
            tuple(TOOL_LABELS.values()),
            initial_value=TOOL_LABELS[Tool.OBSTACLE],
            hint="What a click (or a click-and-drag) on the map does.",
        )
        self.step_height = gui.add_number(
            "Step height (m)",
            st.config.default_step_height_m,
            min=0.001,
            max=1.0,
            step=0.01,
            hint="Height of cells drawn with the step tool, metres.",
        )
        hist = gui.add_button_group("History", ("Undo", "Redo"))

        @hist.on_click
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            out = st.undo() if hist.value == "Undo" else st.redo()
            if not out.ok:
                notify(ev.client, out)

        self.new_dyn = gui.add_button(
            "New dynamic obstacle", hint="The next waypoint clicks start a new one."
        )

        @self.new_dyn.on_click
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            st.new_dynamic_obstacle()
            notify(ev.client, Outcome(True, "waypoint clicks now start a new dynamic obstacle"))

        bundled = bundled_maps()  # maps/*.yaml, then the MovingAI benchmark maps as "movingai/<name>"
        names = list(bundled)
        src = st.source_path.resolve() if st.source_path is not None else None
        by_src = [n for n, p in bundled.items() if src is not None and p.resolve() == src]
        initial = by_src[0] if by_src else st.gm.name if st.gm.name in names else (names[0] if names else "")
        self.map_dd = gui.add_dropdown(
            "Bundled map",
            tuple(names) or ("(none)",),
            initial_value=initial or "(none)",
            hint="The maps in maps/ and the MovingAI benchmark maps in maps/movingai/ (start and goal: the "
            "first problem of the map's .scen file).",
        )
        load = self.load_bundled_btn = gui.add_button("Load bundled map")

        @load.on_click
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            notify(ev.client, st.load_bundled(self.map_dd.value))

        with gui.add_folder("Random map", expand_by_default=False):
            self.rand_density = gui.add_number("Density", 0.25, min=0.0, max=0.9, step=0.05)
            self.rand_seed = gui.add_number("Seed", 1, min=0, max=2**31 - 1, step=1)
            # (viser refuses an initial value above the maximum: a loaded 2000x2000 map must not crash serve)
            self.rand_w = gui.add_number(
                "Width (cells)", min(st.gm.width, RANDOM_MAX_CELLS), min=2, max=RANDOM_MAX_CELLS, step=1
            )
            self.rand_h = gui.add_number(
                "Height (cells)", min(st.gm.height, RANDOM_MAX_CELLS), min=2, max=RANDOM_MAX_CELLS, step=1
            )
            gen = gui.add_button("Generate")

            @gen.on_click
            @_guard
            def _(ev: viser.GuiEvent) -> None:
                notify(
                    ev.client,
                    st.randomize(
                        self.rand_density.value,
                        self.rand_seed.value,
                        int(self.rand_w.value),
                        int(self.rand_h.value),
                    ),
                )

        clear = gui.add_button("Clear map", color="red", hint="Free every cell (undo brings it back).")

        @clear.on_click
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            notify(ev.client, st.clear())

        with gui.add_folder("Files", expand_by_default=True) as self.files_folder:
            up = gui.add_upload_button(
                "Upload map",
                icon=viser.Icon.UPLOAD,
                hint=f"Our YAML, a MovingAI .map, or a .zip of a ROS map.yaml with its image; up to {st.config.upload_limit_kb} KiB",
            )
            self.upload_button = up
            self.uploads.limit(up, st.config.upload_limit_kb * 1024, "upload_limit_kb")

            @up.on_upload
            @_guard
            def _(ev: viser.GuiEvent) -> None:
                f = up.value
                out = st.upload(f.name, f.content)
                notify(
                    ev.client,
                    out if not out.ok else Outcome(True, f"loaded {f.name}"),
                    title="Upload failed" if not out.ok else "",
                )

            # Each tab's own "Save as" field goes here, between the upload and the save buttons
            # (`_add_save_field`, on connect): a server-wide field would be shared by every tab.
            self._save_field_order = up.order + 0.5
            save = gui.add_button(
                "Save YAML",
                icon=viser.Icon.DEVICE_FLOPPY,
                hint="Save as the file typed in 'Save as', in the workspace folder"
                + (f" {st.workspace}" if st.workspace else " (this server has none)"),
            )

            @save.on_click
            @_guard
            def _(ev: viser.GuiEvent) -> None:
                self.save_as(ev.client)

            dl = gui.add_button("Download YAML", icon=viser.Icon.DOWNLOAD)

            @dl.on_click
            @_guard
            def _(ev: viser.GuiEvent) -> None:
                if ev.client is not None:
                    ev.client.send_file_download(
                        f"{st.gm.name or 'map'}.yaml", st.export_yaml().encode(), save_immediately=True
                    )

    def _default_save_name(self) -> str:
        st = self.state
        return default_save_name(st.gm, st.source_path, st.workspace)

    def _add_save_field(self, client: viser.ClientHandle) -> None:
        """Give a newly connected tab its own "Save as" field inside the shared Files folder."""
        with self.files_folder:
            field = client.gui.add_text(
                "Save as",
                self._default_save_name(),
                hint="A file name (NAME.yaml) in the workspace folder, not a path. Download YAML puts the "
                "map anywhere else.",
                order=self._save_field_order,
            )
        self._save_fields[client.client_id] = field

    def save_as(self, client: viser.ClientHandle | None) -> Outcome:
        """Save to the file name in `client`'s own "Save as" field; asks `client` to confirm an overwrite."""
        field = self._save_fields.get(getattr(client, "client_id", None))
        if field is None:
            out = Outcome(False, "Save as: this tab has no Save as field yet; reload the page")
            notify(client, out)
            return out
        text = field.value
        out = self.state.save(text)
        if out.needs_confirm and client is not None:
            self._confirm_overwrite(client, save_file_name(text), out.message)
        else:
            notify(client, out)
        return out

    def _confirm_overwrite(self, client: viser.ClientHandle, name: str, why: str) -> None:
        with client.gui.add_modal("Overwrite?") as modal:
            client.gui.add_markdown(
                md_text(why.removeprefix("Save as: ").replace("; confirm to overwrite it", "."))
            )
            yes = client.gui.add_button("Overwrite", color="red")
            no = client.gui.add_button("Cancel")

            @yes.on_click
            @_guard
            def _(ev: viser.GuiEvent) -> None:
                notify(client, self.state.save(name, confirm=True))
                modal.close()

            @no.on_click
            def _(_: viser.GuiEvent) -> None:
                modal.close()

    def _build_planning_panel(self) -> None:
        gui = self.server.gui
        self.show_smooth = gui.add_checkbox("Show final paths", True)
        self.show_raw = gui.add_checkbox("Show raw paths", True)
        self.show_expanded = gui.add_checkbox("Show expanded nodes (heatmap)", False)
        for h in (self.show_smooth, self.show_raw, self.show_expanded):
            h.on_update(lambda _: self._redraw_paths())
        self.legend_md = gui.add_markdown(self._legend())
        self.status_md = gui.add_markdown("planning…")
        self.table = gui.add_html("<p>planning…</p>")
        with gui.add_folder("Crossings on the improved path", expand_by_default=False):
            self.cross_dd = gui.add_dropdown("Crossing", ("(none)",), initial_value="(none)")
            play = gui.add_button("Play crossing in 3-D", icon=viser.Icon.STAIRS_UP)

            @play.on_click
            @_guard
            def _(ev: viser.GuiEvent) -> None:
                res = self.outcome.results.get(IMPROVED) if self.outcome else None
                items = {self._crossing_label(c): c for c in (res.crossings if res else [])}
                c = items.get(self.cross_dd.value)
                if c is None:
                    notify(ev.client, Outcome(False, "the improved path crosses no step"))
                    return
                self.crossing.play_event(c.height, c.strategy, ev.client)

        others = [n for n in self.planner_names if n not in (BASE, IMPROVED)]
        self._extra_boxes: dict[str, Any] = {}
        if others:
            with gui.add_folder("Compare also"):
                for n in others:
                    box = gui.add_checkbox(
                        PLANNER_TITLES.get(n, n), False, hint=f"Add {n} as a table column."
                    )
                    self._extra_boxes[n] = box

                    def cb(_: Any, n: str = n, box: Any = box) -> None:
                        if box.value and n not in self._extra:
                            self._extra.append(n)
                        elif not box.value and n in self._extra:
                            self._extra.remove(n)
                        self.legend_md.content = self._legend()
                        self._redraw_paths()  # the column appears ("…") or goes at once
                        self._request_extras()  # the main two's results stand: only the extras re-plan

                    box.on_update(cb)

    def _legend(self) -> str:
        items = [(PLANNER_TITLES.get(n, n), self._colour(n)) for n in (BASE, IMPROVED, *self._extra)]
        return (
            " · ".join(f"<span style='color:rgb{c}'>■</span> {md_name(t)}" for t, c in items)
            + " (solid: final path, light: raw path)"
        )

    def _colour(self, name: str) -> tuple[int, int, int]:
        if name in PATH_COLOURS:
            return PATH_COLOURS[name]
        i = self.planner_names.index(name) if name in self.planner_names else 0
        return EXTRA_COLOURS[i % len(EXTRA_COLOURS)]

    def _build_params_panel(self) -> None:
        gui, st = self.server.gui, self.state
        gui.add_markdown(
            "Ranges, units and sources come from the configuration dataclasses "
            "(`planners.params`). Changing a value re-plans."
        )
        btns = gui.add_button_group("Parameters", ("Reset to paper defaults", "Export YAML"))

        @btns.on_click
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            if btns.value == "Reset to paper defaults":
                st.reset_params()
                notify(ev.client, Outcome(True, "parameters reset to the paper's defaults"))
            elif ev.client is not None:
                ev.client.send_file_download(
                    "trenchnav-params.yaml", st.export_params().encode(), save_immediately=True
                )

        imp = gui.add_upload_button("Import params YAML", icon=viser.Icon.UPLOAD)
        self.uploads.limit(imp, PARAMS_UPLOAD_LIMIT, "the parameter-file limit")

        @imp.on_upload
        @_guard
        def _(ev: viser.GuiEvent) -> None:
            f = imp.value
            if len(f.content) > PARAMS_UPLOAD_LIMIT:
                notify(ev.client, Outcome(False, f"{f.name}: larger than 1 MiB; not a parameter file"))
                return
            notify(ev.client, st.import_params(f.content) if f.content else Outcome(False, "empty file"))

        for group in st.param_groups:
            with gui.add_folder(self._group_title(group), expand_by_default=group == IMPROVED):
                self._build_group_widgets(group)

    @staticmethod
    def _group_title(group: str) -> str:
        return {"astar": "Traditional A*", "improved": "Improved A*", "dwa": "DWA (both variants)"}.get(
            group, group
        )

    def _build_group_widgets(self, group: str) -> None:
        gui, st = self.server.gui, self.state
        cls = st.param_groups[group]
        cfg = st.config_for(group)
        # Mechanism toggles first; the DWA's critic list is not a widget: each fused run has its own (Eq. 4/7).
        ordered = sorted(
            (s for s in specs(cls) if (group, s.name) not in HIDDEN_PARAMS), key=lambda s: s.type is not bool
        )
        for s in ordered:
            unit = f" ({s.unit})" if s.unit else ""
            rng = ""
            if s.lo is not None or s.hi is not None:
                rng = f" Range {s.lo if s.lo is not None else '-∞'} … {s.hi if s.hi is not None else '∞'}{unit}."
            hint = f"{s.help}{rng} Default {s.default}. Source: {s.source}".strip()
            value = getattr(cfg, s.name)
            label = f"{s.name}{unit}"
            if s.type is bool:
                h = gui.add_checkbox(label, bool(value), hint=hint)
            elif s.choices:
                h = gui.add_dropdown(
                    label, tuple(str(c) for c in s.choices), initial_value=str(value), hint=hint
                )
            elif s.type in (int, float):
                # A typed number field (not viser's numeric input, which silently drops text such as "NaN"):
                # the server parses it with the spec, so bad input is reported instead of ignored.
                h = gui.add_text(label, _num_text(value), hint=hint)
            else:
                h = gui.add_text(label, str(value), hint=hint)
            self._param_widgets[(group, s.name)] = h

            def cb(ev: viser.GuiEvent, group: str = group, name: str = s.name, h: Any = h) -> None:
                if ev.client is None:  # a programmatic update (sync from state): nothing to apply
                    return
                out = st.set_param(group, name, h.value)
                if not out.ok:
                    notify(ev.client, out, title="Parameter not applied")
                    self._sync_param_widgets()

            h.on_update(_guard(cb))

    def _sync_param_widgets(self) -> None:
        for (group, name), h in self._param_widgets.items():
            v = getattr(self.state.config_for(group), name)
            want = _num_text(v) if isinstance(h.value, str) and not isinstance(v, str) else v
            with contextlib.suppress(Exception):
                if h.value != want:
                    h.value = want

    # ------------------------------------------------------------------------------------- scene: map
    def _redraw_map(self) -> None:
        with self._view_lock:
            _, gm = self.state.snapshot()
            scene = self.server.scene
            shape = (gm.width, gm.height, gm.resolution)
            colours = geo.cell_colours(gm)
            if self._grid_shape != shape:
                self._build_grid(gm, colours)
            elif self._tiles:
                self._update_tiles(colours.reshape(gm.height, gm.width, 3))
            else:
                self._grid_handle.batched_colors = colours
            r = gm.resolution
            u = geo.display_unit(gm.width, gm.height, r)
            scene.add_icosphere(
                "/map/start",
                radius=0.35 * u,
                color=geo.COLOURS["start"],
                position=geo.cell_centre(gm.start, r, 0.2 * u),
            )
            scene.add_icosphere(
                "/map/goal",
                radius=0.35 * u,
                color=geo.COLOURS["goal"],
                position=geo.cell_centre(gm.goal, r, 0.2 * u),
            )
            self._draw_dynamic(gm)
            self.info_md.content = (
                f"**{md_name(gm.name)}**: {gm.width}×{gm.height} cells, {gm.resolution:g} m/cell; "
                f"start {gm.start}, goal {gm.goal}; {len(gm.dynamic)} dynamic obstacle(s)."
            )
            self._refresh_draft_offer()

    @property
    def textured(self) -> bool:
        """The grid is drawn as image tiles (a map above `texture_above_cells`), not as a mesh."""
        return bool(self._tiles)

    def _clear_grid_nodes(self) -> None:
        for h in self._tiles.values():
            h.remove()
        self._tiles = {}
        self._tile_image = None
        if self._grid_handle is not None:
            with contextlib.suppress(Exception):
                self._grid_handle.remove()
            self._grid_handle = None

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
            h.on_click(_guard(self._on_grid_click))
            h.on_drag("left")(_guard(self._on_grid_drag))
            self._tiles[(x0, x1, y0, y1)] = h
        self._tile_image = image.copy()

    def _update_tiles(self, image: np.ndarray) -> None:
        """Re-send only the tiles whose cells changed colour."""
        old = self._tile_image
        changed = (image != old).any(axis=2) if old is not None and old.shape == image.shape else None
        for (x0, x1, y0, y1), h in self._tiles.items():
            if changed is None or changed[y0:y1, x0:x1].any():
                h.image = np.ascontiguousarray(image[y0:y1, x0:x1])
                self.tiles_sent += 1
        self._tile_image = image.copy()

    def _build_grid(self, gm: GridMap, colours: np.ndarray) -> None:
        scene = self.server.scene
        r = gm.resolution
        u = geo.display_unit(gm.width, gm.height, r)
        n = gm.width * gm.height
        self._clear_grid_nodes()
        if n > self.state.config.texture_above_cells:
            self._build_tiles(gm, colours.reshape(gm.height, gm.width, 3))
        else:
            v, f = geo.quad_mesh()
            wxyz = np.zeros((n, 4), dtype=np.float32)
            wxyz[:, 0] = 1.0
            # Slightly smaller quads leave thin grid lines between the cells.
            self._grid_handle = scene.add_batched_meshes_simple(
                "/map/grid",
                vertices=v * 0.94 * r,
                faces=f,
                batched_wxyzs=wxyz,
                batched_positions=geo.instance_positions(gm.width, gm.height, r),
                batched_colors=colours,
                lod="off",
                side="double",
                cast_shadow=False,
                receive_shadow=False,
                material="standard",
                flat_shading=True,
            )
            self._grid_handle.on_click(_guard(self._on_grid_click))
            self._grid_handle.on_drag("left")(_guard(self._on_grid_drag))
        scene.add_box(
            "/map/base",
            color=(60, 60, 60),
            dimensions=(gm.width * r, gm.height * r, 0.01 * r),
            position=((gm.width - 1) * r / 2, (gm.height - 1) * r / 2, -0.01 * r),
            cast_shadow=False,
            receive_shadow=False,
        )
        self._grid_shape = (gm.width, gm.height, r)
        for lab in self._labels:
            lab.remove()
        self._labels = []
        for x in geo.axis_ticks(gm.width):
            self._labels.append(
                scene.add_label(
                    f"/map/axes/x{x}", str(x), position=(x * r, -1.0 * u, 0.0), anchor="center-center"
                )
            )
        for y in geo.axis_ticks(gm.height):
            self._labels.append(
                scene.add_label(
                    f"/map/axes/y{y}", str(y), position=(-1.0 * u, y * r, 0.0), anchor="center-center"
                )
            )
        self._labels.append(
            scene.add_label(
                "/map/axes/name",
                "x (cells) →",
                position=((gm.width / 2) * r, -2.0 * u, 0.0),
                anchor="center-center",
            )
        )
        self._labels.append(
            scene.add_label(
                "/map/axes/yname",
                "y (cells) ↑",
                position=(-3.8 * u, (gm.height / 2 + 0.5) * r, 0.0),
                anchor="center-center",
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
                "/map/dynamic_paths", np.concatenate(segs), colors=geo.COLOURS["dynamic"], thickness=0.12 * u
            )
        else:
            scene.add_line_segments(
                "/map/dynamic_paths", np.zeros((1, 2, 3), np.float32), colors=(0, 0, 0), visible=False
            )
        pts = np.array(
            [[p[0] * r, p[1] * r, 0.05 * u] for d in gm.dynamic for p in d.path[:1]], dtype=np.float32
        ).reshape(-1, 3)
        scene.add_point_cloud(
            "/map/dynamic_obstacles",
            pts if len(pts) else np.zeros((1, 3), np.float32),
            colors=geo.COLOURS["dynamic"],
            point_size=0.8 * u,
            point_shape="circle",
            visible=bool(len(pts)),
        )

    def _refresh_draft_offer(self) -> None:
        age = self.state.draft_age_s()
        pending = self.state.draft_pending is not None
        if pending:
            self.draft_md.content = (
                f"**A draft of {html.escape(self.state.draft_map)}, autosaved {age / 60:.0f} min ago, is "
                "available** (edits of an earlier session of this server). Restore it?"
            )
        self.draft_md.visible = pending
        self.draft_buttons.visible = pending

    # ------------------------------------------------------------------------------------- clicks
    def _cell_from_event(self, origin: Any, direction: Any, instance: int | None) -> tuple[int, int] | None:
        w, h, r = self._grid_shape or (0, 0, 1.0)
        cell = (
            geo.ray_to_cell(origin, direction, w, h, r)
            if origin is not None and direction is not None
            else None
        )
        if cell is None and instance is not None and 0 <= instance < w * h:
            cell = geo.instance_to_cell(instance, w)
        return cell

    def current_tool(self) -> Tool:
        label = self.tool.value
        return next(t for t, lab in TOOL_LABELS.items() if lab == label)

    def apply_click(self, client: viser.ClientHandle | None, cell: tuple[int, int] | None) -> Outcome:
        out = self.state.apply_tool(
            self.current_tool(), cell, step_height=float(self.step_height.value), who=_who(client)
        )
        if not out.ok or (out.message and not out.changed):
            notify(client, out)
        return out

    def _on_grid_click(self, ev: Any) -> None:
        cell = self._cell_from_event(ev.ray_origin, ev.ray_direction, ev.instance_index)
        self.apply_click(ev.client, cell)

    def _on_grid_drag(self, ev: Any) -> None:
        if ev.phase == "start":
            self.state.begin_stroke(_who(ev.client))
            cell = self._cell_from_event(
                self._camera_pos(ev.client),
                np.subtract(ev.start_position, self._camera_pos(ev.client)),
                ev.instance_index,
            )
            self.apply_click(ev.client, cell)
        elif ev.phase == "update":
            cam = self._camera_pos(ev.client)
            cell = self._cell_from_event(cam, np.subtract(ev.end_position, cam), None)
            if cell is not None:
                out = self.state.apply_tool(
                    self.current_tool(), cell, step_height=float(self.step_height.value), who=_who(ev.client)
                )
                if not out.ok and "move it first" not in out.message:
                    notify(ev.client, out)
        else:
            self.state.end_stroke(_who(ev.client))

    @staticmethod
    def _camera_pos(client: viser.ClientHandle) -> np.ndarray:
        return np.asarray(client.camera.position, dtype=np.float64)

    # ------------------------------------------------------------------------------------- planning
    def _on_state_change(self, reason: str) -> None:
        if reason == "map":
            self._redraw_map()
        if reason == "params":
            self._sync_param_widgets()
        self._request_plan()

    def _needs(self, req: PlanRequest) -> tuple[str, ...]:
        """What a plan request waits for: its planners' kernels, and the crossing simulator's on a map with
        steps (their crossing costs)."""
        return (*req.planners, *(("steps",) if req.gm.steps().any() else ()))

    def _plan_when_ready(self, req: PlanRequest) -> PlanOutcome:
        # The wait is outside `run_planners`' clock: compiling is never reported as planning time.
        self.prep.wait(self._needs(req))
        return run_planners(req)

    def _plan_extras_when_ready(self, job: tuple[int, PlanRequest]) -> tuple[int, PlanOutcome]:
        self.prep.wait(self._needs(job[1]))
        return run_versioned(job)

    def prep_status(self) -> str:
        """The preparation's line for the Planning tab's status ("" once every kernel is ready)."""
        p = self.prep
        if p.complete:
            return ""
        doing = f" — {p.title(p.current)}" if p.current else ""
        if not p.ready((BASE, IMPROVED)):
            return f"**Preparing the planners (first start only): {p.done} of {p.total}**{doing}…"
        return f"Preparing the other planners in the background (first start only): {p.done} of {p.total}{doing}…"

    def planners_to_run(self) -> tuple[str, ...]:
        return tuple(n for n in (BASE, IMPROVED, *self._extra) if n in self.planner_names)

    def _request_plan(self) -> None:
        if not self.planner_names:
            self.status_md.content = f"**{md_text(self.planner_error)}**"
            return
        with self.state.lock:
            version, gm = self.state.snapshot()
            overrides = {g: dict(v) for g, v in self.state.overrides.items()}
        main = tuple(n for n in (BASE, IMPROVED) if n in self.planner_names)
        self.worker.submit(version, PlanRequest(gm, main, overrides))
        self._request_extras(version, gm, overrides)

    def extra_planners(self) -> tuple[str, ...]:
        return tuple(n for n in self._extra if n in self.planner_names and n not in (BASE, IMPROVED))

    def _request_extras(
        self, version: int | None = None, gm: GridMap | None = None, overrides: dict | None = None
    ) -> None:
        """Submit the extra planners' job (even an empty one, so that an older job is not delivered)."""
        if version is None or gm is None or overrides is None:
            with self.state.lock:
                version, gm = self.state.snapshot()
                overrides = {g: dict(v) for g, v in self.state.overrides.items()}
        job = (version, PlanRequest(gm, self.extra_planners(), overrides))
        self.extra_worker.submit(next(self._extra_seq), job)

    def _deliver(self, version: int, outcome: PlanOutcome) -> None:
        if version != self.state.version:  # an edit arrived while planning: drop, the newer plan follows
            self.worker.dropped += 1
            return
        with self._view_lock:
            self._main_outcome = (version, outcome)
            ex = self._extra_outcome
            self.outcome = merge_outcomes(outcome, ex[1] if ex is not None and ex[0] == version else None)
            self._redraw_paths()
            self.drawn_version = version
            if ex is not None and ex[0] == version:
                self.extras_drawn_version = version
        for fn in list(self._drawn_listeners):
            fn(version)

    def _deliver_extra(self, _seq: int, job: tuple[int, PlanOutcome]) -> None:
        version, outcome = job
        if version != self.state.version:  # the map changed meanwhile: the newer extras job follows
            self.extra_worker.dropped += 1
            return
        with self._view_lock:
            self._extra_outcome = (version, outcome)
            main = self._main_outcome
            if main is not None and main[0] == version:  # else the main two's delivery merges it
                self.outcome = merge_outcomes(main[1], outcome)
                self._redraw_paths()
                self.extras_drawn_version = version

    def on_paths_drawn(self, fn: Callable[[int], None]) -> None:
        self._drawn_listeners.append(fn)

    def _redraw_paths(self) -> None:
        with self._view_lock:
            scene = self.server.scene
            out = self.outcome
            gm = self.state.gm
            r = gm.resolution
            u = geo.display_unit(gm.width, gm.height, r)  # sizes (not positions) in display units
            planners = self.planners_to_run()
            # Remove planners no longer compared.
            for name in list(self._path_nodes):
                if name not in planners or out is None or name not in out.results:
                    for h in self._path_nodes.pop(name):
                        h.remove()
            if out is not None:
                for i, name in enumerate(planners):
                    res = out.results.get(name)
                    if res is None:
                        continue
                    c = self._colour(name)
                    z = (0.06 + 0.02 * i) * u
                    nodes = []
                    found = res.found and len(res.path) >= 2
                    nodes.append(
                        scene.add_line_segments(
                            f"/paths/{name}/final",
                            geo.polyline_segments(res.path, r, z)
                            if found
                            else np.zeros((1, 2, 3), np.float32),
                            colors=c,
                            thickness=0.14 * u,
                            visible=bool(found and self.show_smooth.value),
                        )
                    )
                    raw = np.asarray(res.raw_path, dtype=np.float64)
                    nodes.append(
                        scene.add_line_segments(
                            f"/paths/{name}/raw",
                            geo.polyline_segments(raw, r, z - 0.01 * u)
                            if len(raw) >= 2
                            else np.zeros((1, 2, 3), np.float32),
                            colors=_lighter(c),
                            thickness=0.08 * u,
                            visible=bool(len(raw) >= 2 and self.show_raw.value),
                        )
                    )
                    m = res.expanded_mask
                    # sent only while shown: on a large map it is millions of points
                    if m is not None and self.show_expanded.value and m.any():
                        ys, xs = np.nonzero(m)
                        off = (i - 0.5) * 0.18 * r
                        pts = np.stack([xs * r + off, ys * r, np.full(len(xs), 0.02 * u)], axis=1).astype(
                            np.float32
                        )
                        nodes.append(
                            scene.add_point_cloud(
                                f"/paths/{name}/expanded",
                                pts,
                                colors=_lighter(c, 0.25),
                                point_size=0.3 * u,
                                point_shape="circle",
                                visible=bool(self.show_expanded.value),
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
                    self._path_nodes[name] = nodes
            res = out.results.get(IMPROVED) if out is not None else None
            labels = tuple(self._crossing_label(c) for c in (res.crossings if res else [])) or ("(none)",)
            if tuple(self.cross_dd.options) != labels:
                self.cross_dd.options = labels
                self.cross_dd.value = labels[0]
            crossings = res.crossings if res else []
            pts = np.array([[c.cell[0] * r, c.cell[1] * r, 0.2 * u] for c in crossings], dtype=np.float32)
            scene.add_point_cloud(
                "/paths/crossings",
                pts if len(pts) else np.zeros((1, 3), np.float32),
                colors=(120, 60, 10),
                point_size=0.9 * u,
                point_shape="diamond",
                visible=bool(len(pts)),
            )
            # table and status
            if out is None:
                self.table.content = "<p>planning…</p>"
            else:
                header, rows = metrics_rows(out, base=BASE, improved=IMPROVED, extra=tuple(self._extra))
                self.table.content = table_html(header, rows, table_id="metrics-table")
            self._refresh_status()

    def _refresh_status(self) -> None:
        """The Planning tab's status: the plan's messages (or "planning…"), and the preparation's progress."""
        with self._view_lock:
            out = self.outcome
            if out is None:
                text = "planning…"
            else:
                lines = status_lines(out, self.planners_to_run())
                text = (
                    "\n\n".join(f"**{md_text(ln)}**" for ln in lines)
                    if lines
                    else f"Both paths found; planned in {out.elapsed_ms:.1f} ms."
                )
                waiting = [
                    PLANNER_TITLES.get(n, n)
                    for n in self.extra_planners()
                    if n not in out.results and n not in out.errors and "map" not in out.errors
                ]
                if waiting:
                    text += f"\n\nStill planning: {', '.join(map(md_name, waiting))}…"
            prep = self.prep_status()
            if prep:
                blocking = out is None and not self.prep.ready((BASE, IMPROVED))
                text = prep if blocking else f"{text}\n\n{prep}"
            if self.status_md.content != text:
                self.status_md.content = text

    def reset_camera(self, client: viser.ClientHandle) -> None:
        """Point a client's camera back at the whole map (the crossing view moves it)."""
        client.camera.position = self.server.initial_camera.position
        client.camera.look_at = self.server.initial_camera.look_at

    @staticmethod
    def _crossing_label(c: Any) -> str:
        return f"cell ({c.cell[0]}, {c.cell[1]}): {c.height * 1000:.0f} mm, {c.strategy}"

    def close(self) -> None:
        self.worker.stop()
        self.extra_worker.stop()
        with contextlib.suppress(Exception):
            self.playback.close()
        with contextlib.suppress(Exception):
            self.crossing.close()


# ------------------------------------------------------------------------------------------ assembly
def param_groups() -> dict[str, type]:
    """The parameter groups shown in the Parameters tab, from the algorithms' own config dataclasses."""
    groups: dict[str, type] = {}
    try:
        from planners.registry import planner_info, planner_names

        for name in (IMPROVED, BASE, *[n for n in planner_names() if n not in (BASE, IMPROVED)]):
            groups[name] = planner_info(name).config_cls
    except Exception as e:
        print(f"trenchnav serve: warning: planners unavailable ({type(e).__name__}: {e})", file=sys.stderr)
    try:
        from planners.dwa.config import DWAConfig, RobotLimits, SimConfig

        groups.update({"robot": RobotLimits, "dwa": DWAConfig, "sim": SimConfig})
    except Exception as e:
        print(
            f"trenchnav serve: warning: local planning unavailable ({type(e).__name__}: {e})", file=sys.stderr
        )
    return groups


def create_dashboard(
    gm: GridMap,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    drafts_dir: Path | None = None,
    config: Any = None,
    source_path: Path | None = None,
    workspace: Path | None = None,
    token: str | None = None,
    allowed_hosts: tuple[str, ...] = (),
    warmup_jobs: Sequence[Job] | None = None,
) -> tuple[viser.ViserServer, Dashboard]:
    """Start a viser server on host:port with a dashboard for `gm`. The caller checks the port first.

    `workspace` is the one folder "Save as" writes into (created if missing); None turns saving off.

    Access (app/dashboard/security.py): the Host and Origin checks and the anti-framing headers are always
    on; `token` None means no token is asked for (in-process tests and benchmarks), while `trenchnav serve`
    always passes a fresh one unless --no-token. `allowed_hosts` adds Host names besides the server's own.

    `warmup_jobs` (default `planners.warmup.JOBS`) are the kernel preparations the dashboard runs."""
    from .security import AccessPolicy, start_viser_server
    from .state import DashboardConfig

    # Started first: with a warm cache the kernels load while the server and the GUI are being built.
    prep = Preparation(JOBS if warmup_jobs is None else warmup_jobs).start()
    ws = prepare_workspace(workspace) if workspace is not None else None
    state = AppState(
        gm,
        config=config or DashboardConfig(),
        drafts_dir=drafts_dir,
        source_path=source_path,
        param_groups=param_groups(),
        workspace=ws,
        draft_key=draft_key(ws, port),
    )
    policy = AccessPolicy.for_bind(host, token=token, extra_hosts=allowed_hosts)
    server = start_viser_server(policy, host=host, port=port, label="TrenchNav", verbose=False)
    try:
        dash = Dashboard(state, server, prep)
        dash.access = policy
    except BaseException:
        server.stop()
        raise
    return server, dash
