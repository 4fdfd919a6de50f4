"""The viser dashboard: a thin composer of panels over one shared `AppState`.

Layout: a tab group in the control panel (Map, Planning, Parameters, Playback, Crossing, Tune) and one 3-D scene
in metres with the map on the ground plane z = 0. Each tab is a panel, a small class built from a
`PanelContext` (app/dashboard/context.py): `MapPanel`, `PlanningPanel`, `ParametersPanel` and `TunePanel` in
app/dashboard/panels/, `PlaybackPanel` in playback_view.py and `CrossingPanel` in crossing_view.py. No panel
imports this module. `Dashboard` builds them, redraws the map panel, syncs the parameter widgets and re-plans
when the state says something changed, and stops the workers on `close`.

Every GUI callback makes exactly one call on `AppState` and shows its `Outcome` message as a notification to
the client that acted. GUI widgets and the scene are server-wide, so every browser tab sees the same map,
results and widget values -- except the "Save as" field, which each tab has for itself (a save writes the
file name typed in the tab that clicked *Save YAML*).
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import viser

from planners.grid import GridMap
from planners.registry import planner_names
from planners.warmup import JOBS, Job, Preparation

from . import geometry as geo
from .context import PanelContext
from .crossing_view import CrossingPanel
from .drafts import DraftWriter
from .pagebridge import PageBridge
from .panels.export import ExportPanel, ExportSources
from .panels.legend import LegendPanel
from .panels.map import MapPanel
from .panels.parameters import PARAMS_UPLOAD_LIMIT, ParametersPanel
from .panels.planning import PlanningPanel
from .panels.shortcuts import ShortcutsPanel
from .panels.tune import TunePanel
from .playback_view import RUN_COLOURS, RUN_TITLES, PlaybackPanel
from .security import AccessPolicy, start_viser_server
from .state import TOOL_LABELS, AppState, DashboardConfig, Outcome, draft_key, prepare_workspace
from .ui import guard, guard_client, notify
from .uploads import UploadGuard
from .widgets import param_groups

AMBIENT_INTENSITY = 2.4
#: Seconds after a page's automatic fit in which a camera report that looks elsewhere refits it (the
#: page's own initial camera may arrive after the fit), `DashboardServer._keep_fitted`.
REFIT_GRACE_S = 3.0


def _to(owner: str, name: str) -> property:
    """An attribute of the dashboard that is `self.<owner>.<name>` (`owner` may be dotted): the
    attributes tests and benchmarks have always read on the dashboard, now a panel's."""

    def of(self: Any) -> Any:
        obj = self
        for part in owner.split("."):
            obj = getattr(obj, part)
        return obj

    def get(self: Any) -> Any:
        return getattr(of(self), name)

    def set_(self: Any, value: Any) -> None:  # e.g. a test wraps `dash.apply_click`: the panel's is wrapped
        setattr(of(self), name, value)

    def del_(self: Any) -> None:  # ... and `del dash.apply_click` restores the panel's method
        delattr(of(self), name)

    return property(get, set_, del_, doc=f"`{owner}.{name}`")


class Dashboard:
    """Builds the panels on `server` for `state`, and keeps them in sync with it."""

    def __init__(self, state: AppState, server: viser.ViserServer, prep: Preparation | None = None):
        self.state = state
        self.server = server
        # The numba kernels, compiled or loaded from the cache in a background thread (first-view jobs
        # first): the map is drawn at once, and each plan waits only for the kernels its planners need.
        self.prep = prep if prep is not None else Preparation(JOBS)
        # Uploads are limited while their parts arrive, and each tab sees only its own upload's progress.
        self.uploads = UploadGuard(
            server,
            PARAMS_UPLOAD_LIMIT,
            on_refused=lambda client, msg: notify(client, Outcome(False, msg), title="Upload failed"),
        )
        try:
            names, error = planner_names(), ""
        except Exception as e:  # a broken planner module: the panels say so instead of failing to start
            names, error = [], f"planners unavailable: {type(e).__name__}: {e}"
        self.ctx = PanelContext(
            state=state,
            server=server,
            prep=self.prep,
            uploads=self.uploads,
            planner_names=names,
            planner_error=error,
            play_crossing=lambda h, s, client: self.crossing.play_event(h, s, client),
            show_map_obstacles=lambda visible: self.map_panel.scene.set_dynamic_visible(visible),
            fit_view=lambda client: self.fit_view(client),
        )
        self._setup_scene()
        #: per client id, the last fitted view: (canvas width, height, field of view, look-at, when), which
        #: `_keep_fitted` keeps right while the page settles
        self._fitted: dict[int, tuple[int, int, float, np.ndarray, float]] = {}
        self.bridge = PageBridge(server)  # which tab each page shows (viser does not say)
        self.fit_button = server.gui.add_button(
            "Fit view",
            icon=viser.Icon.ZOOM_RESET,
            hint="Point the camera at the whole map (on the Crossing tab: at the crossing).",
        )
        self.fit_button.on_click(guard(lambda ev: self.fit_view(ev.client)))
        # Above the tabs, always visible: the legend and the "?" list of the keyboard shortcuts.
        self.legend = LegendPanel(
            self.ctx,
            lambda: self.planning.legend_planners() if hasattr(self, "planning") else [],
            [(n, RUN_TITLES[n], RUN_COLOURS[n]) for n in RUN_COLOURS],
        )
        self.shortcuts = ShortcutsPanel(
            self.ctx,
            tuple(TOOL_LABELS.values()),
            {
                "undo": lambda client: state.undo(),
                "redo": lambda client: state.redo(),
                "tool": self._set_tool,
                "fit": self.fit_view,
                "play": lambda client: self.playback.toggle_play(client),
                "play-crossing": lambda client: self.crossing.toggle_play(client),
            },
        )
        with server.gui.add_folder("Export: CSV, PNG, ROS map", expand_by_default=False):
            self.export = ExportPanel(
                self.ctx,
                ExportSources(
                    outcome=lambda: self.planning.outcome,
                    extra=lambda: self.planning.extra_planners(),
                    episodes=lambda: self.playback.episodes,
                    run_titles=RUN_TITLES,
                    run_colours=RUN_COLOURS,
                    crossing=lambda: (self.crossing.data or {}).get("plan"),
                ),
            )
        self.tabs = server.gui.add_tab_group()
        with self.tabs.add_tab("Map", icon=viser.Icon.MAP):
            self.map_panel = MapPanel(self.ctx)
        with self.tabs.add_tab("Planning", icon=viser.Icon.ROUTE):
            self.planning = PlanningPanel(self.ctx)
        with self.tabs.add_tab("Parameters", icon=viser.Icon.ADJUSTMENTS):
            self.parameters = ParametersPanel(self.ctx)
        with self.tabs.add_tab("Playback", icon=viser.Icon.PLAYER_PLAY):
            self.playback = PlaybackPanel(self.ctx)
        with self.tabs.add_tab("Crossing", icon=viser.Icon.STAIRS_UP):
            self.crossing = CrossingPanel(self.ctx)
        self.planning.legend_listeners.append(self.legend.refresh)
        self.legend.refresh()
        with self.tabs.add_tab("Tune", icon=viser.Icon.ADJUSTMENTS_ALT):
            self.tune = TunePanel(self.ctx)
        self.map_panel.redraw()
        self.planning.redraw()
        self.prep.on_progress(lambda *_: self.planning.refresh_status())
        self.prep.start()
        self._map_serial = state.map_serial
        # A site-sized map's draft is written after its paths (app/dashboard/drafts.py)
        self.drafts = DraftWriter(state.autosave_now, self.planning.worker.wait_idle)
        state.autosave_later = self.drafts.request
        state.subscribe(self._on_state_change)
        server.on_client_connect(guard_client(self.map_panel.add_save_field))
        server.on_client_connect(guard_client(self.bridge.add_client))
        server.on_client_connect(guard_client(self._fit_when_sized))
        server.on_client_connect(guard_client(self.shortcuts.install))
        server.on_client_disconnect(self.map_panel.drop_save_field)
        server.on_client_disconnect(self.bridge.drop_client)
        server.on_client_disconnect(lambda client: self._fitted.pop(client.client_id, None))
        self.bridge.on(self._on_page_event)
        self.planning.request_plan()

    def _setup_scene(self) -> None:
        # show_logo=False: the viser logo in the corner (it looks like an axes gizmo) opens viser's About
        # modal, which blocks the panel.
        self.server.gui.configure_theme(
            control_width="large", dark_mode=False, show_share_button=False, show_logo=False
        )
        scene = self.server.scene
        scene.set_up_direction("+z")
        # Flat, even light so that the map's colours read as in the paper's figures.
        scene.configure_environment_map(None)
        scene.configure_default_lights(enabled=False)
        scene.add_light_ambient("/lights/ambient", intensity=AMBIENT_INTENSITY)
        scene.add_light_directional(
            "/lights/sun", intensity=0.6, wxyz=(0.92, 0.2, 0.3, 0.0), cast_shadow=False
        )

    def _on_state_change(self, reason: str) -> None:
        if reason == "map":
            # the plan first: the search kernel releases the GIL (`nogil`), so the grid's recolouring (on a
            # new map its tiles: ~0.5 s at 2048²) runs during the plan's debounce and beside its search
            # instead of before them; the grid's redraw takes `view_lock` at once, the paths' delivery only
            # after the debounce and the search, so the paths are still drawn after the grid
            self.planning.request_plan()
            self.map_panel.redraw()
            if self.state.map_serial != self._map_serial:  # another map: drop what belonged to the old one
                self._map_serial = self.state.map_serial
                self.playback.on_map_replaced()
                self.map_panel.follow_map()
            return
        if reason == "params":
            self.parameters.sync()
            self.playback.params_changed()
        self.planning.request_plan()

    def reset_camera(self, client: viser.ClientHandle, when: float | None = None) -> np.ndarray:
        """Point a client's camera at the whole map from above, left of the control panel (`geo.fit_camera`
        for the client's canvas size); returns the camera position set. The fit is kept right while the
        page settles (`_keep_fitted`; `when`: the time of the fit it corrects, which keeps its grace time)."""
        gm = self.state.gm
        cam = client.camera
        pos, look = geo.fit_camera(
            gm.width, gm.height, gm.resolution, cam.fov, cam.image_width, cam.image_height
        )
        # The up direction first: viser's client applies it by keeping the camera's current position, so
        # sent after the position it stopped the position's short transition where it was, and the view
        # ended between the old one and the fitted one (seen in a browser test: at 0.6 of the distance)
        cam.up_direction = (0.0, 0.0, 1.0)
        cam.position = pos
        cam.look_at = look
        self._fitted[client.client_id] = (
            cam.image_width,
            cam.image_height,
            cam.fov,
            np.asarray(look, dtype=float),
            time.monotonic() if when is None else when,
        )
        return pos

    def _keep_fitted(self, cam: viser.CameraHandle) -> None:
        """Keep a page's automatic fit (`reset_camera`) right while the page settles. The fit is computed
        from the page's first camera report, and the page can change after it: its canvas size or field of
        view (viser's default until the server's initial camera arrives: a fit for 75° instead of 50° put the
        camera at 0.6 of the distance), or the server's initial camera, applied after the fit (another
        look-at). So: a report with another canvas size or field of view refits while the page still looks
        at the fitted point, and within `REFIT_GRACE_S` of the fit a report with another look-at refits too.
        Reports during the page's transition to the fitted position (same look-at, moving position) do not;
        a view the user has moved elsewhere after the grace time is left alone."""
        client = cam.client
        entry = self._fitted.get(client.client_id)
        if entry is None or cam.image_width <= 0 or cam.image_height <= 0:
            return
        w, h, fov, look, when = entry
        ours = bool(np.allclose(cam.look_at, look, atol=1e-3))
        resized = (cam.image_width, cam.image_height) != (w, h) or abs(cam.fov - fov) > 1e-6
        early = time.monotonic() - when <= REFIT_GRACE_S
        if (resized and (ours or early)) or (early and not ours):
            with contextlib.suppress(Exception):  # the page may be closing
                self.reset_camera(client, when=when)
        elif not ours:
            self._fitted.pop(client.client_id, None)  # the user has moved the view

    def fit_view(self, client: viser.ClientHandle | None) -> None:
        """The "Fit view" action: the view of the tab the client shows -- the crossing from the side on the
        Crossing tab, else the whole map from above. (A keyboard shortcut can call this too.)"""
        if client is None:
            return
        if self.bridge.tab_of(client) == "Crossing" and self.crossing.available:
            self.crossing.look(client)
        else:
            self.reset_camera(client)

    def _on_page_event(self, client: viser.ClientHandle, kind: str, value: str) -> None:
        """A page switched tabs: bring that tab's view, and show the map's axis labels only off the Crossing
        tab (the labels are HTML overlays; seen from the crossing they pile up in one cluster)."""
        if kind != "tab":
            return
        on_crossing = value == "Crossing"
        self.map_panel.scene.set_labels_visible(not on_crossing)
        if on_crossing and self.crossing.available:
            self.crossing.look(client)
        elif not on_crossing and self._away_from_map(client):
            self.reset_camera(client)

    def _away_from_map(self, client: viser.ClientHandle) -> bool:
        """The client's camera does not look at the map (e.g. it was moved to the crossing view)."""
        gm = self.state.gm
        look = np.asarray(client.camera.look_at, dtype=float)
        r = gm.resolution
        return not (
            -gm.width * r <= look[0] <= 2 * gm.width * r and -gm.height * r <= look[1] <= 2 * gm.height * r
        )

    def _fit_when_sized(self, client: viser.ClientHandle) -> None:
        """Fit a new page's view to its canvas once the browser has reported the canvas size."""

        def wait() -> None:
            end = time.monotonic() + 20.0
            while time.monotonic() < end:
                with contextlib.suppress(Exception):
                    if client.camera.image_width > 0:
                        self.reset_camera(client)
                        client.camera.on_update(self._keep_fitted)
                        return
                time.sleep(0.05)

        threading.Thread(target=wait, name="fit-on-connect", daemon=True).start()

    def _set_tool(self, label: str, client: viser.ClientHandle | None = None) -> None:
        """The tool shortcuts (1, 2, ...): the Map tab's tool dropdown takes the tool."""
        self.map_panel.tool.value = label

    def close(self) -> None:
        self.state.autosave_later = None
        self.drafts.close()  # a pending draft is written before the server goes
        self.planning.close()
        with contextlib.suppress(Exception):
            self.playback.close()
        with contextlib.suppress(Exception):
            self.crossing.close()
        with contextlib.suppress(Exception):
            self.tune.close()

    # The dashboard's attributes from before the panels (tests, benchmarks): each is a panel's.
    _view_lock = _to("ctx", "view_lock")
    planner_names = _to("ctx", "planner_names")
    # Map panel
    info_md = _to("map_panel", "info_md")
    draft_md = _to("map_panel", "draft_md")
    draft_buttons = _to("map_panel", "draft_buttons")
    tool = _to("map_panel", "tool")
    step_height = _to("map_panel", "step_height")
    map_dd = _to("map_panel", "map_dd")
    load_bundled_btn = _to("map_panel", "load_bundled_btn")
    upload_button = _to("map_panel", "upload_button")
    files_folder = _to("map_panel", "files_folder")
    _save_fields = _to("map_panel", "_save_fields")
    save_as = _to("map_panel", "save_as")
    _default_save_name = _to("map_panel", "_default_save_name")
    _confirm_overwrite = _to("map_panel", "_confirm_overwrite")
    current_tool = _to("map_panel", "current_tool")
    apply_click = _to("map_panel", "apply_click")
    _on_grid_click = _to("map_panel", "_on_grid_click")
    _on_grid_drag = _to("map_panel", "_on_grid_drag")
    _grid_handle = _to("map_panel.scene", "grid_handle")
    _tiles = _to("map_panel.scene", "tiles")
    tiles_sent = _to("map_panel.scene", "tiles_sent")
    textured = _to("map_panel.scene", "textured")
    # Planning panel
    worker = _to("planning", "worker")
    extra_worker = _to("planning", "extra_worker")
    outcome = _to("planning", "outcome")
    drawn_version = _to("planning", "drawn_version")
    extras_drawn_version = _to("planning", "extras_drawn_version")
    on_paths_drawn = _to("planning", "on_paths_drawn")
    status_md = _to("planning", "status_md")
    legend_md = _to("planning", "legend_md")
    table = _to("planning", "table")
    cross_dd = _to("planning", "cross_dd")
    show_smooth = _to("planning", "show_smooth")
    show_raw = _to("planning", "show_raw")
    show_expanded = _to("planning", "show_expanded")
    _extra = _to("planning", "_extra")
    _extra_boxes = _to("planning", "_extra_boxes")
    _legend = _to("planning", "_legend")
    _redraw_paths = _to("planning", "redraw")
    _request_extras = _to("planning", "request_extras")
    _deliver = _to("planning", "_deliver")
    planners_to_run = _to("planning", "planners_to_run")
    extra_planners = _to("planning", "extra_planners")
    prep_status = _to("planning", "prep_status")
    # Parameters panel
    _param_widgets = _to("parameters.widgets", "handles")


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
