"""Parameters tab: reset and export, import of a parameter file, and one folder of widgets per parameter
group (generated from the config dataclasses by `app.dashboard.widgets`)."""

from __future__ import annotations

import viser

from ..context import PanelContext
from ..state import Outcome
from ..ui import guard, notify
from ..widgets import IMPROVED, ParamWidgets, group_title

#: Largest accepted parameter file (an exported one is a few KiB).
PARAMS_UPLOAD_LIMIT = 1024 * 1024


class ParametersPanel:
    def __init__(self, ctx: PanelContext):
        self.ctx = ctx
        self.state, self.server = ctx.state, ctx.server
        self.widgets = ParamWidgets(self.state, self.server)
        self._build()

    def _build(self) -> None:
        gui, st = self.server.gui, self.state
        gui.add_markdown(
            "Ranges, units and sources come from the configuration dataclasses "
            "(`planners.params`). Changing a value re-plans."
        )
        btns = gui.add_button_group("Parameters", ("Reset to paper defaults", "Export YAML"))

        @btns.on_click
        @guard
        def _(ev: viser.GuiEvent) -> None:
            if btns.value == "Reset to paper defaults":
                st.reset_params()
                notify(ev.client, Outcome(True, "parameters reset to the paper's defaults"))
            elif ev.client is not None:
                ev.client.send_file_download(
                    "trenchnav-params.yaml", st.export_params().encode(), save_immediately=True
                )

        imp = gui.add_upload_button("Import params YAML", icon=viser.Icon.UPLOAD)
        self.ctx.uploads.limit(imp, PARAMS_UPLOAD_LIMIT, "the parameter-file limit")

        @imp.on_upload
        @guard
        def _(ev: viser.GuiEvent) -> None:
            f = imp.value
            if len(f.content) > PARAMS_UPLOAD_LIMIT:
                notify(ev.client, Outcome(False, f"{f.name}: larger than 1 MiB; not a parameter file"))
                return
            notify(ev.client, st.import_params(f.content) if f.content else Outcome(False, "empty file"))

        for group in st.param_groups:
            with gui.add_folder(group_title(group), expand_by_default=group == IMPROVED):
                self.widgets.build_group(group)

    def sync(self) -> None:
        """The widgets show the state's parameters (after a reset, an import or a refused change)."""
        self.widgets.sync()
