"""Live planning for the dashboard: plan requests run by a `LatestWorker` (app/dashboard/worker.py), and the
Table II style metrics table.

`metrics_rows` lays the planners' metrics out as the paper's Table II (comparison items as rows; traditional
A*, improved A* and the percentage reduction as columns), plus one column per extra planner. The metric
definitions are in `planners.metrics`; this module only formats them.
"""

from __future__ import annotations

import math
import os
import sys
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from planners.crossing.cost import COST_GROUP, CrossingCostConfig, cost_config, use_cost_config
from planners.grid import GridMap, MapError
from planners.metrics import above_optimum_pct
from planners.params import ParamError
from planners.registry import make_planner
from planners.result import PlanResult
from planners.search_memo import SearchMemo

from .text import html_text
from .worker import LatestWorker  # noqa: F401  (re-exported: the plan workers are LatestWorkers)


# ------------------------------------------------------------------------------------------ planning
@dataclass
class PlanRequest:
    gm: GridMap
    planners: tuple[str, ...]
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)
    # the Planning panel's memo of searches an edit may leave unchanged (None: every planner searches)
    memo: SearchMemo | None = None


@dataclass
class PlanOutcome:
    results: dict[str, PlanResult]
    errors: dict[str, str]  # planner (or "map") -> one-line message
    elapsed_ms: float = 0.0
    # the exact any-angle shortest length (`shortest_possible`): None until computed, NaN when there is none
    optimum: float | None = None


#: The dashboard's budget for the exact optimum of one plan request (the visgraph's `time_budget_ms`; on the
#: first request of a map version it includes building the corner graph, which later requests reuse).
OPTIMUM_BUDGET_MS = 2000.0
#: Above this many cells the dashboard does not compute the optimum (the corner graph's build grows with the
#: area each corner sees: seconds on open 512 x 512 maps), and the row shows "—".
OPTIMUM_MAX_CELLS = 512 * 512


def shortest_possible(gm: GridMap) -> float | None:
    """The exact any-angle shortest length from the map's start to its goal (`visgraph`, within
    `OPTIMUM_BUDGET_MS`), or None when there is none, it was not found in time, or the map has more than
    `OPTIMUM_MAX_CELLS` cells."""
    if gm.width * gm.height > OPTIMUM_MAX_CELLS:
        return None
    try:
        r = make_planner("visgraph", {"time_budget_ms": OPTIMUM_BUDGET_MS}).plan(gm)
    except (MapError, ParamError):
        return None
    return float(r.metrics["length"]) if r.found else None


def _plan_one(name: str, req: PlanRequest, cost: CrossingCostConfig) -> tuple[PlanResult | None, str | None]:
    """One planner of a request: (result, None), or (None, its one-line message) for bad input or a bug.

    The crossing cost config is set here, in the thread that plans: `use_cost_config` is a context variable,
    and a pool thread does not inherit the submitter's context."""
    try:
        with use_cost_config(cost):  # the Parameters tab's "crossing_cost" group
            planner = make_planner(name, req.overrides.get(name) or None)
            if req.memo is not None and getattr(planner, "reads_radius", None):  # planners.base.GridPlanner
                return planner.plan(req.gm, memo=req.memo), None
            return planner.plan(req.gm), None  # any registered planner: plan(gm) is the whole protocol
    except (MapError, ParamError) as e:
        return None, str(e)
    except Exception as e:  # a planner bug: say so in one line, keep the traceback for the log
        traceback.print_exc(file=sys.stderr)
        return None, f"{name} failed: {type(e).__name__}: {e}"


def _cpus() -> int:
    """The CPUs this process may run on (threads gain nothing on one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def run_planners(req: PlanRequest, *, concurrent: bool = True) -> PlanOutcome:
    """Plan with each planner; bad input becomes a one-line message, never an exception.

    With `concurrent` (the default) the planners run at once, at most as many as there are CPUs (each holds
    its own search arrays, ~0.1 GB at 2048², so a long "Compare also" list does not plan all at once): the
    first in the calling thread, the others in threads of this call's own (not a shared pool, so the extra
    planners' request, ACO taking seconds, never holds back the main two's). The search kernel releases the
    GIL (`nogil`), so on a 2048 x 2048 map the improved A* (~70 ms) runs beside the traditional A*'s ~0.3 s
    search instead of after it, and an edit's paths wait for the slower planner, not for both. That needs a
    free core: with every core busy the threads only share them (0.91-0.95x of the serial time measured at
    2048² on 2 saturated cores, docs/dashboard.md).

    The outcome is the serial one's: the planners share no state but the thread-safe field cache
    (`planners.map_cache`), each thread sets the crossing cost config itself, and results and errors are
    collected in the request's order."""
    t0 = time.perf_counter()
    results: dict[str, PlanResult] = {}
    errors: dict[str, str] = {}
    try:
        req.gm.validate()
    except MapError as e:
        errors["map"] = str(e)
        return PlanOutcome(results, errors, (time.perf_counter() - t0) * 1e3)
    try:
        cost = cost_config(req.overrides.get(COST_GROUP))
    except ParamError as e:
        errors["params"] = str(e)
        return PlanOutcome(results, errors, (time.perf_counter() - t0) * 1e3)
    names = list(dict.fromkeys(req.planners))  # a planner named twice is planned once, as the loop did
    workers = min(len(names), _cpus()) if concurrent else 1
    if workers > 1:
        with ThreadPoolExecutor(max_workers=workers - 1, thread_name_prefix="planner") as pool:
            others = [pool.submit(_plan_one, n, req, cost) for n in names[1:]]
            outs = [_plan_one(names[0], req, cost), *(f.result() for f in others)]
    else:
        outs = [_plan_one(n, req, cost) for n in names]
    for name, (res, err) in zip(names, outs, strict=True):
        if res is not None:
            results[name] = res
        else:
            errors[name] = str(err)
    return PlanOutcome(results, errors, (time.perf_counter() - t0) * 1e3)


def run_versioned(job: tuple[int, PlanRequest]) -> tuple[int, PlanOutcome]:
    """`run_planners` for a job that carries the state version it was made from."""
    version, req = job
    return version, run_planners(req)


def merge_outcomes(main: PlanOutcome, extra: PlanOutcome | None) -> PlanOutcome:
    """The main comparison's outcome with the extra planners' results (when they have arrived) added."""
    if extra is None:
        return main
    return PlanOutcome(
        {**extra.results, **main.results},
        {**extra.errors, **main.errors},
        main.elapsed_ms,
        main.optimum if main.optimum is not None else extra.optimum,
    )


# ------------------------------------------------------------------------------------------ Table II
#: (metric key, the row label in the paper's wording where Table II has the row, decimals)
TABLE2_ROWS: tuple[tuple[str, str, int], ...] = (
    ("expanded", "The number of nodes (expanded)", 0),
    ("length", "The length of the path (grids)", 4),
    ("length_m", "The length of the path (m)", 4),
    ("turns", "The number of turns", 0),
    ("turn_deg", "Total degree of turns (°)", 4),
    ("min_clearance", "Minimum clearance (grids)", 4),
    ("time_ms", "Time: search + smoothing (ms)", 2),
)

#: The row under Table II's rows: each path's `metrics.above_optimum_pct` ("…" until the optimum is known).
OPTIMUM_ROW = "Above the shortest possible path (%)"

PLANNER_TITLES = {
    "astar": "A* algorithm",
    "improved": "The improved A* algorithm",
    "dijkstra": "Dijkstra",
    "visgraph": "Visibility graph (exact)",
    "theta": "Theta*",
    "lazy-theta": "Lazy Theta*",
    "jps": "Jump point search (JPS)",
    "rrt": "RRT",
    "rrt-star": "RRT*",
    "aco": "Ant colony (ACO)",
    "aco-ga": "ACO + genetic algorithm",
    "ssa": "Sparrow search (SSA)",
    "issa": "Improved sparrow search (ISSA)",
}


#: Appended to a Time cell whose search was reused (`planners.search_memo`; metric ``search_reused``).
REUSED_MARK = " (reused)"


def reduction_pct(base: float | None, new: float | None) -> float | None:
    """The paper's "percentage reduction", (base - new) / base * 100; None if base is 0 or missing."""
    if base is None or new is None:
        return None
    b, n = float(base), float(new)
    if not (math.isfinite(b) and math.isfinite(n)) or b == 0:
        return None
    return (b - n) / b * 100.0


def pct_text(red: float | None) -> str:
    """A reduction as text with one decimal; "—" when undefined; never "-0.0%"."""
    if red is None:
        return "—"
    t = f"{red:.1f}%"
    return "0.0%" if t == "-0.0%" else t


def _fmt(v: Any, decimals: int) -> str:
    if v is None:
        return "—"
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, int) or (isinstance(v, float) and decimals == 0 and math.isfinite(v) and v == int(v)):
        return str(int(v))
    if isinstance(v, float):
        if not math.isfinite(v):
            return "∞" if v > 0 else "—"
        return f"{v:.{decimals}f}"
    return str(v)


def metrics_rows(
    outcome: PlanOutcome, *, base: str = "astar", improved: str = "improved", extra: tuple[str, ...] = ()
) -> tuple[list[str], list[list[str]]]:
    """(header, rows) of the Table II layout. A planner with no path shows "no path" in its column."""
    cols = [base, improved, *[e for e in extra if e not in (base, improved)]]
    header = [
        "Comparison items",
        *[PLANNER_TITLES.get(c, c) for c in cols[:2]],
        "Percentage reduction",
        *[PLANNER_TITLES.get(c, c) for c in cols[2:]],
    ]

    def value(planner: str, key: str) -> Any:
        r = outcome.results.get(planner)
        if r is None or not r.found:
            return None
        return r.metrics.get(key)

    def cell(planner: str, key: str, dec: int) -> str:
        r = outcome.results.get(planner)
        if planner in outcome.errors or "map" in outcome.errors:
            return "error"
        if r is None:
            return "…"
        if not r.found:
            return str(r.metrics.get(key, "—")) if key == "expanded" else "no path"
        text = _fmt(r.metrics.get(key), dec)
        if key == "time_ms" and r.metrics.get("search_reused"):
            text += REUSED_MARK  # the edit left this search unchanged: its time is that search's
        return text

    rows = []
    for key, label, dec in TABLE2_ROWS:
        red = reduction_pct(value(base, key), value(improved, key))
        row = [label, cell(base, key, dec), cell(improved, key, dec), pct_text(red)]
        row += [cell(c, key, dec) for c in cols[2:]]
        rows.append(row)

    def above(planner: str) -> str:
        text = cell(planner, "length", 4)
        if text in ("error", "…", "no path"):
            return text
        if outcome.optimum is None:
            return "…"
        return pct_text(above_optimum_pct(value(planner, "length"), outcome.optimum))

    rows.append([OPTIMUM_ROW, above(base), above(improved), "—", *[above(c) for c in cols[2:]]])
    return header, rows


def status_lines(outcome: PlanOutcome | None, planners: tuple[str, ...]) -> list[str]:
    """One-line messages for the panel: errors and planners that found no path."""
    if outcome is None:
        return ["planning…"]
    out = [f"{k}: {v}" if k == "map" else v for k, v in outcome.errors.items()]
    for p in planners:
        r = outcome.results.get(p)
        if r is not None and not r.found:
            out.append(f"{PLANNER_TITLES.get(p, p)}: no path from start to goal")
    return out


def table_html(header: list[str], rows: list[list[str]], *, table_id: str = "") -> str:
    """An HTML table; every header and cell is text (escaped by `html_text`), never markup."""
    th = "".join(f"<th style='text-align:left;padding:2px 6px'>{html_text(h)}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td style='padding:2px 6px'>{html_text(c)}</td>" for c in r) + "</tr>"
        for r in rows
    )
    ident = f" id='{html_text(table_id)}'" if table_id else ""
    return (
        f"<table{ident} style='border-collapse:collapse;font-size:12px'><thead><tr>{th}</tr></thead>"
        f"<tbody>{body}</tbody></table>"
    )
