"""Map tab: the editing tools, bundled and random maps, files (upload, per-tab "Save as", download), the draft
offer; and the map in the scene (`MapScene`), whose clicks and drags apply the current tool."""

from __future__ import annotations

import html
from typing import Any

import numpy as np
import viser

from ..context import PanelContext
from ..scene import MapScene
from ..state import (
    RANDOM_MAX_CELLS,
    TOOL_LABELS,
    Outcome,
    Tool,
    bundled_maps,
    default_save_name,
    save_file_name,
)
from ..text import md_name, md_text
from ..ui import guard, notify, who

#: The upload button says what it takes (a ROS map is its YAML and its image, or a .zip of both).
UPLOAD_LABEL = "Upload map (YAML, .map, ROS YAML+image, zip)"


class MapPanel:
    def __init__(self, ctx: PanelContext):
        self.ctx = ctx
        self.state, self.server = ctx.state, ctx.server
        self._save_fields: dict[int, Any] = {}  # client id -> that tab's own "Save as" field
        self.scene = MapScene(
            self.server,
            texture_above_cells=self.state.config.texture_above_cells,
            on_click=self._on_grid_click,
            on_drag=self._on_grid_drag,
            on_marker_drag=self._on_marker_drag,
        )
        self._build()

    # ------------------------------------------------------------------------------------- GUI
    def _build(self) -> None:
        gui, st = self.server.gui, self.state
        self.info_md = gui.add_markdown("")
        self.draft_md = gui.add_markdown("", visible=False)
        self.draft_buttons = gui.add_button_group("Draft", ("Restore draft", "Discard draft"), visible=False)

        @self.draft_buttons.on_click
        @guard
        def _(ev: viser.GuiEvent) -> None:
            if self.draft_buttons.value == "Restore draft":
                out = st.restore_draft()
                notify(ev.client, out if not out.ok else Outcome(True, "draft restored"))
            else:
                st.discard_draft()
            self.refresh_draft_offer()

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
        @guard
        def _(ev: viser.GuiEvent) -> None:
            out = st.undo() if hist.value == "Undo" else st.redo()
            if not out.ok:
                notify(ev.client, out)

        self.new_dyn = gui.add_button(
            "New dynamic obstacle", hint="The next waypoint clicks start a new one."
        )

        @self.new_dyn.on_click
        @guard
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
        @guard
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
            @guard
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
        @guard
        def _(ev: viser.GuiEvent) -> None:
            notify(ev.client, st.clear())

        with gui.add_folder("Files", expand_by_default=True) as self.files_folder:
            up = gui.add_upload_button(
                UPLOAD_LABEL,
                icon=viser.Icon.UPLOAD,
                hint="Our YAML, a MovingAI .map, a ROS map_server YAML with its image (choose both files at "
                "once, or upload one after the other), or a .zip of a ROS map.yaml with its image; up to "
                f"{st.config.upload_limit_kb} KiB each",
            )
            self.upload_button = up
            self.ctx.uploads.limit(up, st.config.upload_limit_kb * 1024, "upload_limit_kb")

            @up.on_upload
            @guard
            def _(ev: viser.GuiEvent) -> None:
                f = up.value
                out = st.upload_part(who(ev.client), f.name, f.content)
                if not out.ok:
                    notify(ev.client, out, title="Upload failed")
                elif out.changed:
                    notify(ev.client, Outcome(True, out.message or f"loaded {f.name}"), title="Map loaded")
                else:  # one part of a ROS map: the other part is awaited, nothing is loaded yet
                    notify(ev.client, out, title="One more file")

            # Each tab's own "Save as" field goes here, between the upload and the save buttons
            # (`add_save_field`, on connect): a server-wide field would be shared by every tab.
            self._save_field_order = up.order + 0.5
            save = gui.add_button(
                "Save YAML",
                icon=viser.Icon.DEVICE_FLOPPY,
                hint="Save as the file typed in 'Save as', in the workspace folder"
                + (f" {st.workspace}" if st.workspace else " (this server has none)"),
            )

            @save.on_click
            @guard
            def _(ev: viser.GuiEvent) -> None:
                self.save_as(ev.client)

            dl = gui.add_button("Download YAML", icon=viser.Icon.DOWNLOAD)

            @dl.on_click
            @guard
            def _(ev: viser.GuiEvent) -> None:
                if ev.client is not None:
                    ev.client.send_file_download(
                        f"{st.gm.name or 'map'}.yaml", st.export_yaml().encode(), save_immediately=True
                    )

    # ------------------------------------------------------------------------------------- files
    def _default_save_name(self) -> str:
        st = self.state
        return default_save_name(st.gm, st.source_path, st.workspace)

    def add_save_field(self, client: viser.ClientHandle) -> None:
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

    def follow_map(self) -> None:
        """Another map was loaded (or uploaded, cleared, generated): every tab's "Save as" field follows it,
        so that a save never writes the new map under the old map's file name."""
        name = self._default_save_name()
        for cid, field in list(self._save_fields.items()):
            try:
                field.value = name
            except RuntimeError:  # the tab closed: viser removed its field before our disconnect callback ran
                self._save_fields.pop(cid, None)

    def drop_save_field(self, client: viser.ClientHandle) -> None:
        self._save_fields.pop(client.client_id, None)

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
            @guard
            def _(ev: viser.GuiEvent) -> None:
                notify(client, self.state.save(name, confirm=True))
                modal.close()

            @no.on_click
            def _(_: viser.GuiEvent) -> None:
                modal.close()

    # ------------------------------------------------------------------------------------- scene
    def redraw(self) -> None:
        """Draw the state's map and refresh the map's text (name, size, the draft offer)."""
        with self.ctx.view_lock:
            _, gm = self.state.snapshot()
            self.scene.draw(gm)
            self.info_md.content = (
                f"**{md_name(gm.name)}**: {gm.width}×{gm.height} cells, {gm.resolution:g} m/cell; "
                f"start {gm.start}, goal {gm.goal}; {len(gm.dynamic)} dynamic obstacle(s)."
            )
            self.refresh_draft_offer()

    def refresh_draft_offer(self) -> None:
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
    def current_tool(self) -> Tool:
        label = self.tool.value
        return next(t for t, lab in TOOL_LABELS.items() if lab == label)

    def apply_click(self, client: viser.ClientHandle | None, cell: tuple[int, int] | None) -> Outcome:
        out = self.state.apply_tool(
            self.current_tool(), cell, step_height=float(self.step_height.value), who=who(client)
        )
        if not out.ok or (out.message and not out.changed):
            notify(client, out)
        return out

    def _on_grid_click(self, ev: Any) -> None:
        cell = self.scene.cell_from_event(ev.ray_origin, ev.ray_direction, ev.instance_index)
        self.apply_click(ev.client, cell)

    def _on_grid_drag(self, ev: Any) -> None:
        if ev.phase == "start":
            self.state.begin_stroke(who(ev.client))
            cam = _camera_pos(ev.client)
            cell = self.scene.cell_from_event(cam, np.subtract(ev.start_position, cam), ev.instance_index)
            self.apply_click(ev.client, cell)
        elif ev.phase == "update":
            cam = _camera_pos(ev.client)
            cell = self.scene.cell_from_event(cam, np.subtract(ev.end_position, cam), None)
            if cell is not None:
                out = self.state.apply_tool(
                    self.current_tool(), cell, step_height=float(self.step_height.value), who=who(ev.client)
                )
                if not out.ok and "move it first" not in out.message:
                    notify(ev.client, out)
        else:
            self.state.end_stroke(who(ev.client))

    def _on_marker_drag(self, kind: str, ev: Any) -> None:
        """Drag the start or goal marker (as in PathFinding.js): it follows the pointer cell by cell and is
        set where it is let go (one undo step); a refused cell (an obstacle) puts it back."""
        if ev.phase == "start":
            return
        cam = _camera_pos(ev.client)
        cell = self.scene.cell_from_event(cam, np.subtract(ev.end_position, cam), None)
        gm = self.state.gm
        if ev.phase == "update":
            if cell is not None:
                ev.target.position = tuple(self.scene.marker_position(gm, cell))
            return
        tool = Tool.START if kind == "start" else Tool.GOAL
        out = (
            self.state.apply_tool(tool, cell, who=who(ev.client))
            if cell is not None
            else Outcome(False, f"{kind}: outside the map; not moved")
        )
        if not out.ok or not out.changed:
            notify(ev.client, out)
            with self.ctx.view_lock:
                self.scene.draw(self.state.snapshot()[1])  # back where it was


def _camera_pos(client: viser.ClientHandle) -> np.ndarray:
    return np.asarray(client.camera.position, dtype=np.float64)
