"""One `bench table3` task (a planner on a problem, one seed) run in a forked worker of
`app.benchkit.pool`, and the budget rule: a planner over its budget is skipped on every later problem
whose map has at least as many cells."""

from __future__ import annotations

import sys
import time
from typing import Any

import numpy as np

from app.benchkit.pool import run_pool
from planners.registry import make_planner

from .problems import REPEAT_CAP_S, Plan, Problem, Task


def _execute(pb: Problem, task: Task, repeats: int) -> dict[str, Any]:
    planner = make_planner(task.planner, None if task.seed is None else {"seed": task.seed})
    times: list[float] = []
    while True:
        t0 = time.perf_counter()
        r = planner.plan(pb.gm, pb.start, pb.goal)
        times.append(time.perf_counter() - t0)
        if task.seed is not None or len(times) >= repeats or sum(times) + times[-1] > REPEAT_CAP_S:
            break
    m = r.metrics
    return {
        "found": bool(r.found),
        "valid": bool(r.found) and _valid(pb, r.path),
        "length": float(m["length"]) if r.found else None,
        "time_s": float(np.median(times)),
        "first_s": times[0],
        "calls": len(times),
        "own_time_ms": m.get("time_ms"),
        "expanded": m.get("expanded"),
    }


def _valid(pb: Problem, path: np.ndarray) -> bool:
    """The path runs from start to goal and every segment passes `los_exact` (the collision rule) on the
    planning grid's blocked mask (obstacles and impassable steps)."""
    from planners.geometry import los_exact
    from planners.planning_grid import planning_grid

    p = np.asarray(path, dtype=np.float64)
    if len(p) == 0 or tuple(p[0]) != tuple(pb.start) or tuple(p[-1]) != tuple(pb.goal):
        return False
    blocked = planning_grid(pb.gm, pb.start, pb.goal).blocked
    return all(los_exact(blocked, a[0], a[1], b[0], b[1]) for a, b in zip(p[:-1], p[1:]))


def run_tasks(plan: Plan, jobs: int, repeats: int, log: Any = None) -> list[dict[str, Any]]:
    """Run every task in `jobs` forked workers; one result dict per task (``found``/``length``/... or
    ``skipped``, ``timeout``, ``error`` with a reason)."""
    log = sys.stderr if log is None else log  # at call time: a default bound at import outlives a capture
    problems = plan.problems  # the workers fork and inherit it
    over: dict[str, tuple[int, str]] = {}  # planner -> (cells of the map where it went over, reason)

    def skip(t: Task) -> dict[str, Any] | None:
        o = over.get(t.planner)
        if o is not None and problems[t.problem].cells >= o[0]:
            return {"skipped": f"over the budget on {o[1]}"}
        return None

    def done(t: Task, res: dict[str, Any] | None) -> dict[str, Any]:
        pb = problems[t.problem]
        reason = None
        if res is None:
            reason = f"a plan() call ran past the {pb.budget_s:g} s budget on {pb.label}: stopped"
            res = {"timeout": pb.budget_s}
        elif res.get("first_s", 0.0) > pb.budget_s:
            reason = f"a plan() call took {res['first_s']:.1f} s (budget {pb.budget_s:g} s) on {pb.label}"
        if reason is not None and t.planner not in over:
            over[t.planner] = (pb.cells, pb.label)
            print(f"table3: {t.planner}: {reason}; skipped on maps of >= {pb.cells} cells", file=log)
        return res

    results = run_pool(
        plan.tasks,
        lambda t: _execute(problems[t.problem], t, repeats),
        jobs,
        timeout=lambda t: problems[t.problem].budget_s + REPEAT_CAP_S,
        skip=skip,
        done=done,
    )
    return [r if r is not None else {"error": "not run"} for r in results]
