"""Planning tab: the A* / improved A* comparison (Table II) planned live, the "Compare also" planners, the
shown layers, the crossings on the improved path, and the paths in the scene (`PathScene`).

The A* / improved A* comparison and the "Compare also" planners run as two jobs on two `LatestWorker`
threads: a slow extra planner (ACO takes seconds) never holds back the main two, which are drawn first; the
extras' columns and paths follow when they are done (keyed by a request counter, so only the latest extras
request is delivered). Each plan waits only for the kernels its planners need (the context's `Preparation`),
outside the planners' clock.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from typing import Any

import viser

from planners.grid import GridMap
from planners.search_memo import SearchMemo

from ..context import PanelContext
from ..palette import planner_colour
from ..paper import TABLE2_PAPER_HEADER, table2_paper_cells, table3_rows
from ..planning import (
    PLANNER_TITLES,
    TABLE2_ROWS,
    PlanOutcome,
    PlanRequest,
    merge_outcomes,
    metrics_rows,
    run_planners,
    run_versioned,
    shortest_possible,
    status_lines,
    table_html,
)
from ..scene import PathScene
from ..state import Outcome
from ..text import md_name, md_text
from ..ui import guard, notify
from ..worker import LatestWorker

BASE, IMPROVED = "astar", "improved"


def crossing_label(c: Any) -> str:
    return f"cell ({c.cell[0]}, {c.cell[1]}): {c.height * 1000:.0f} mm, {c.strategy}"


class PlanningPanel:
    def __init__(self, ctx: PanelContext):
        self.ctx = ctx
        self.state, self.server, self.prep = ctx.state, ctx.server, ctx.prep
        self.planner_names = ctx.planner_names
        self.outcome: PlanOutcome | None = None
        self.drawn_version = -1  # the state version whose paths are on screen
        self.extras_drawn_version = -1  # the state version whose extra planners' results are on screen
        self._drawn_listeners: list[Callable[[int], None]] = []
        self._extra: list[str] = []
        self.legend_listeners: list[Callable[[], None]] = []  # told when the compared planners change
        self.paths = PathScene(self.server)
        debounce_s = self.state.config.debounce_ms / 1000.0
        self.worker: LatestWorker[PlanRequest, PlanOutcome] = LatestWorker(
            self._plan_when_ready, self._deliver, debounce_s=debounce_s, name="plan-worker"
        )
        self.extra_worker: LatestWorker[tuple[int, PlanRequest], tuple[int, PlanOutcome]] = LatestWorker(
            self._plan_extras_when_ready, self._deliver_extra, debounce_s=debounce_s, name="extra-plan-worker"
        )
        self._extra_seq = itertools.count(1)
        self._main_outcome: tuple[int, PlanOutcome] | None = None
        self._extra_outcome: tuple[int, PlanOutcome] | None = None
        # searches an edit provably left unchanged are reused (planners.search_memo): on a site map, the
        # traditional A*'s ~0.4 s search after an edit far from where it searched
        self.memo = SearchMemo()
        self._build()

    # ------------------------------------------------------------------------------------- GUI
    def _build(self) -> None:
        gui = self.server.gui
        self.show_smooth = gui.add_checkbox("Show final paths", True)
        self.show_raw = gui.add_checkbox("Show raw paths", True)
        self.show_expanded = gui.add_checkbox("Show expanded nodes (heatmap)", False)
        for h in (self.show_smooth, self.show_raw, self.show_expanded):
            h.on_update(lambda _: self.redraw())
        self.legend_md = gui.add_markdown(self._legend())
        self.status_md = gui.add_markdown("planning…")
        self.table = gui.add_html("<p>planning…</p>")
        self.table3 = gui.add_html("")  # the paper's Table III beside ours, for the planners it has
        with gui.add_folder("Crossings on the improved path", expand_by_default=False):
            self.cross_dd = gui.add_dropdown("Crossing", ("(none)",), initial_value="(none)")
            play = gui.add_button("Play crossing in 3-D", icon=viser.Icon.STAIRS_UP)

            @play.on_click
            @guard
            def _(ev: viser.GuiEvent) -> None:
                res = self.outcome.results.get(IMPROVED) if self.outcome else None
                items = {crossing_label(c): c for c in (res.crossings if res else [])}
                c = items.get(self.cross_dd.value)
                if c is None:
                    notify(ev.client, Outcome(False, "the improved path crosses no step"))
                    return
                self.ctx.play_crossing(c.height, c.strategy, ev.client)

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
                        for fn in self.legend_listeners:
                            fn()
                        self.redraw()  # the column appears ("…") or goes at once
                        self.request_extras()  # the main two's results stand: only the extras re-plan

                    box.on_update(cb)

    def _legend(self) -> str:
        items = [(PLANNER_TITLES.get(n, n), self.colour(n)) for n in (BASE, IMPROVED, *self._extra)]
        return (
            " · ".join(f"<span style='color:rgb{c}'>■</span> {md_name(t)}" for t, c in items)
            + " (solid: final path, light: raw path)"
        )

    def colour(self, name: str) -> tuple[int, int, int]:
        """The planner's path colour: the dashboard's one palette (app/dashboard/palette.py)."""
        return planner_colour(name)

    # ------------------------------------------------------------------------------------- planning
    def _needs(self, req: PlanRequest) -> tuple[str, ...]:
        """What a plan request waits for: its planners' kernels, and the crossing simulator's on a map with
        steps (their crossing costs)."""
        return (*req.planners, *(("steps",) if req.gm.steps().any() else ()))

    def _plan_when_ready(self, req: PlanRequest) -> PlanOutcome:
        # The wait is outside `run_planners`' clock: compiling is never reported as planning time.
        self.prep.wait(self._needs(req))
        return run_planners(req)

    def _plan_extras_when_ready(self, job: tuple[int, PlanRequest]) -> tuple[int, PlanOutcome]:
        """The extra planners, then the exact optimum for the "above the shortest possible path" row (on
        this worker, so the main two paths never wait for it)."""
        self.prep.wait(self._needs(job[1]))
        version, out = run_versioned(job)
        if "visgraph" in self.planner_names and self.prep.wait(("visgraph",)):
            vg = out.results.get("visgraph")
            best = (
                float(vg.metrics["length"]) if vg is not None and vg.found else shortest_possible(job[1].gm)
            )
            out.optimum = math.nan if best is None else best  # NaN: none (the row shows "—", not "…")
        return version, out

    def prep_status(self) -> str:
        """The preparation's line for the Planning tab's status ("" once every kernel is ready)."""
        p = self.prep
        if p.complete:
            return ""
        doing = f" — {p.title(p.current)}" if p.current else ""
        if not p.ready((BASE, IMPROVED)):
            return f"**Preparing the planners (first start only): {p.done} of {p.total}**{doing}…"
        return f"Preparing the other planners in the background (first start only): {p.done} of {p.total}{doing}…"

    def legend_planners(self) -> list[tuple[str, str, tuple[int, int, int]]]:
        """(name, title, colour) of the compared planners, for the legend."""
        return [(n, PLANNER_TITLES.get(n, n), self.colour(n)) for n in (BASE, IMPROVED, *self._extra)]

    def planners_to_run(self) -> tuple[str, ...]:
        return tuple(n for n in (BASE, IMPROVED, *self._extra) if n in self.planner_names)

    def extra_planners(self) -> tuple[str, ...]:
        return tuple(n for n in self._extra if n in self.planner_names and n not in (BASE, IMPROVED))

    def request_plan(self) -> None:
        if not self.planner_names:
            self.status_md.content = f"**{md_text(self.ctx.planner_error)}**"
            return
        with self.state.lock:
            version, gm = self.state.snapshot()
            overrides = {g: dict(v) for g, v in self.state.overrides.items()}
        main = tuple(n for n in (BASE, IMPROVED) if n in self.planner_names)
        self.worker.submit(version, PlanRequest(gm, main, overrides, self.memo))
        self.request_extras(version, gm, overrides)

    def request_extras(
        self, version: int | None = None, gm: GridMap | None = None, overrides: dict | None = None
    ) -> None:
        """Submit the extra planners' job (even an empty one, so that an older job is not delivered)."""
        if version is None or gm is None or overrides is None:
            with self.state.lock:
                version, gm = self.state.snapshot()
                overrides = {g: dict(v) for g, v in self.state.overrides.items()}
        job = (version, PlanRequest(gm, self.extra_planners(), overrides, self.memo))
        self.extra_worker.submit(next(self._extra_seq), job)

    def _deliver(self, version: int, outcome: PlanOutcome) -> None:
        if version != self.state.version:  # an edit arrived while planning: drop, the newer plan follows
            self.worker.dropped += 1
            return
        with self.ctx.view_lock:
            self._main_outcome = (version, outcome)
            ex = self._extra_outcome
            self.outcome = merge_outcomes(outcome, ex[1] if ex is not None and ex[0] == version else None)
            self.redraw()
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
        with self.ctx.view_lock:
            self._extra_outcome = (version, outcome)
            main = self._main_outcome
            if main is not None and main[0] == version:  # else the main two's delivery merges it
                self.outcome = merge_outcomes(main[1], outcome)
                self.redraw()
                self.extras_drawn_version = version

    def on_paths_drawn(self, fn: Callable[[int], None]) -> None:
        self._drawn_listeners.append(fn)

    # ------------------------------------------------------------------------------------- drawing
    def redraw(self) -> None:
        """Draw the outcome's paths, the crossings, the table and the status."""
        with self.ctx.view_lock:
            out = self.outcome
            res = out.results.get(IMPROVED) if out is not None else None
            crossings = res.crossings if res else []
            self.paths.draw(
                self.state.gm,
                out.results if out is not None else None,
                self.planners_to_run(),
                self.colour,
                show_final=bool(self.show_smooth.value),
                show_raw=bool(self.show_raw.value),
                show_expanded=bool(self.show_expanded.value),
                crossings=crossings,
            )
            labels = tuple(crossing_label(c) for c in crossings) or ("(none)",)
            if tuple(self.cross_dd.options) != labels:
                self.cross_dd.options = labels
                self.cross_dd.value = labels[0]
            if out is None:
                self.table.content = "<p>planning…</p>"
            else:
                header, rows = metrics_rows(out, base=BASE, improved=IMPROVED, extra=tuple(self._extra))
                # one narrow column on screen (the CSV export has the three): A* / improved / reduction
                # (the rows after Table II's, the above-optimum one, have no paper figure)
                n2 = len(TABLE2_ROWS)
                rows = [
                    [*r, " / ".join(c for c in table2_paper_cells(k) if c)]
                    for (k, _, _), r in zip(TABLE2_ROWS, rows[:n2], strict=True)
                ] + [[*r, ""] for r in rows[n2:]]
                self.table.content = table_html(
                    [*header, TABLE2_PAPER_HEADER], rows, table_id="metrics-table"
                )
                h3, rows3 = table3_rows(out.results, self.planners_to_run())
                self.table3.content = (
                    "<p style='margin:6px 0 2px'><strong>Table III</strong> (search time and length)</p>"
                    + table_html(h3, rows3, table_id="table3")
                    if rows3
                    else ""
                )
            self.refresh_status()

    def refresh_status(self) -> None:
        """The Planning tab's status: the plan's messages (or "planning…"), and the preparation's progress."""
        with self.ctx.view_lock:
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

    def close(self) -> None:
        self.worker.stop()
        self.extra_worker.stop()
