"""`trenchnav bench table3`: rebuild the paper's Table III (search time and path length) for every planner.

Three parts, all generic over the planner registry (the only per-planner data is the paper's own figures):

1. Table III on maps/map1.yaml: time and length of every registered planner, the paper's figures beside
   ours, the ratio of each length to `visgraph`'s (the exact Euclidean shortest path); stochastic planners
   (registered ``stochastic=True``, with a ``seed`` field: `planners.kinds`) over seeds 0..N-1 (``--seeds``,
   default 20) with the mean, sample std, min–max of length and time and the success count.
2. Every planner on every bundled map (maps/*.yaml).
3. Every planner on a sample of MovingAI problems (``--problems`` per map, taken evenly across the .scen file).

Parts 2 and 3 give stochastic planners fewer seeds (``--other-seeds``, default 3).

Time is the wall time of one ``plan()`` call, measured around the call (map preparation, search,
smoothing, metrics), after a warm-up run of every planner on map1 (numba compiled before any timing; the
planners' own ``metrics["time_ms"]`` is kept in the JSON as ``own_time_ms``). A deterministic planner's time
on a problem is the median of up to ``--repeats`` calls (at most about 1 s of repeats); a stochastic
planner's is over seeds, one call each.

Every run happens in a forked worker process (``--jobs`` of them) so that a run can be stopped: a
``plan()`` call that runs past the budget (``--budget`` seconds; `TABLE3_BUDGET_S` on map1) is stopped, and
that planner is skipped, with the reason printed, on every later problem whose map has at least as many
cells (problems run from the smallest map up). Nothing is dropped silently.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import multiprocessing as mp
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from app.errors import UserError
from app.paths import MAPS_DIR, MOVINGAI_DIR
from planners.grid import GridMap
from planners.kinds import is_stochastic, small_budget
from planners.registry import make_planner, planner_names

NAME = "table3"
HELP = "Rebuild Table III (search time, path length) for every registered planner, then bundled and MovingAI maps."

TABLE3_MAP = "map1"
#: The paper's Table III: planner (our registry name) -> (search time in s, path length in grid units).
PAPER: dict[str, tuple[float, float]] = {
    "aco": (3.114, 33.2174),
    "aco-ga": (13.085, 28.2372),
    "ssa": (1.062, 29.1789),
    "issa": (0.904, 28.7602),
    "improved": (0.025, 28.5241),
}
REFERENCE = "visgraph"  # the exact Euclidean shortest path: the ratio's denominator
MOVINGAI_MAPS = ("den201d", "den312d", "Boston_0_256", "64room_005", "maze512-8-4", "random512-40-5")
SEEDS = 20
OTHER_SEEDS = 3
PROBLEMS = 3
BUDGET_S = 10.0
TABLE3_BUDGET_S = 120.0  # map1 is Table III itself: the paper's slowest planner took 13 s there
REPEATS = 7
REPEAT_CAP_S = 1.0  # a deterministic planner repeats while the repeats so far stay under this
WARM_FRACTION = 0.02  # the warm-up run scales budget fields (iterations, ants, ...) down to 2 %


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true")
    p.add_argument(
        "--seeds", type=int, default=SEEDS, help=f"seeds per stochastic planner on map1 (default {SEEDS})"
    )
    p.add_argument(
        "--other-seeds",
        type=int,
        default=OTHER_SEEDS,
        help=f"seeds per stochastic planner on the other maps (default {OTHER_SEEDS})",
    )
    p.add_argument("--jobs", type=int, default=1, help="worker processes (default 1; more share the cores)")
    p.add_argument(
        "--budget",
        type=float,
        default=BUDGET_S,
        help=f"seconds one plan() call may take off map1 before the planner is skipped on larger maps "
        f"(default {BUDGET_S:g}; {TABLE3_BUDGET_S:g} s on map1)",
    )
    p.add_argument(
        "--repeats", type=int, default=REPEATS, help=f"calls per deterministic run (default {REPEATS})"
    )
    p.add_argument(
        "--planners", nargs="*", help=f"planners (default: every registered; {REFERENCE} always added)"
    )
    p.add_argument("--maps", nargs="*", help="bundled map files (default: every maps/*.yaml)")
    p.add_argument(
        "--movingai", default=str(MOVINGAI_DIR), help="directory of the MovingAI maps (default maps/movingai)"
    )
    p.add_argument(
        "--movingai-maps",
        nargs="*",
        default=list(MOVINGAI_MAPS),
        help="MovingAI map names (default: a sample)",
    )
    p.add_argument(
        "--problems",
        type=int,
        default=PROBLEMS,
        help=f"problems per MovingAI map (default {PROBLEMS}; 0: none)",
    )


# ------------------------------------------------------------------------------------------ problems
@dataclass
class Problem:
    key: str
    map: str
    gm: GridMap
    start: tuple[int, int]
    goal: tuple[int, int]
    seeds: int  # seeds per stochastic planner
    budget_s: float
    optimal: float | None = None  # the .scen optimum (8-connected, no corner cutting), for reference
    line: int | None = None  # the .scen line

    @property
    def cells(self) -> int:
        return self.gm.width * self.gm.height

    @property
    def label(self) -> str:
        s = f"{self.map} ({self.gm.width}x{self.gm.height})"
        return s if self.line is None else f"{s} scen line {self.line}"


@dataclass
class Task:
    planner: str
    problem: str
    seed: int | None  # None: a deterministic planner


@dataclass
class Plan:
    """What the bench runs: the problems of each part and the tasks over them."""

    planners: list[str]
    stochastic: dict[str, bool]
    problems: dict[str, Problem]
    table3: str
    bundled: list[str]
    movingai: dict[str, list[str]]
    tasks: list[Task] = field(default_factory=list)


def _scen_sample(n: int, total: int) -> list[int]:
    """n indices spread evenly over a .scen file of `total` lines (the middle of each n-th)."""
    return sorted({min(total - 1, int(total * (k + 0.5) / n)) for k in range(n)})


def build(args: argparse.Namespace, planners: list[str]) -> Plan:
    from planners.io import load_map, load_movingai, load_scen

    if args.seeds < 1 or args.other_seeds < 1:
        raise UserError("--seeds and --other-seeds must be >= 1")
    problems: dict[str, Problem] = {}

    def add(pb: Problem) -> str:
        problems.setdefault(pb.key, pb)
        return pb.key

    gm = load_map(MAPS_DIR / f"{TABLE3_MAP}.yaml")
    t3 = add(Problem(TABLE3_MAP, TABLE3_MAP, gm, gm.start, gm.goal, args.seeds, TABLE3_BUDGET_S))
    paths = [Path(p) for p in args.maps] if args.maps is not None else sorted(MAPS_DIR.glob("*.yaml"))
    bundled = []
    for p in paths:
        if p.resolve() == (MAPS_DIR / f"{TABLE3_MAP}.yaml").resolve():
            bundled.append(t3)  # Table III's own runs
            continue
        gm = load_map(p)
        bundled.append(add(Problem(p.stem, p.stem, gm, gm.start, gm.goal, args.other_seeds, args.budget)))
    movingai: dict[str, list[str]] = {}
    if args.problems > 0:
        d = Path(args.movingai)
        for name in args.movingai_maps:
            path = d / f"{name}.map"
            gm = load_movingai(path)  # missing data is an error (MapError), never a skip
            scen = load_scen(str(path) + ".scen")
            keys = []
            for i in _scen_sample(args.problems, len(scen)):
                s = scen[i]
                keys.append(
                    add(
                        Problem(
                            f"{name}:{s.line}",
                            name,
                            gm,
                            s.start,
                            s.goal,
                            args.other_seeds,
                            args.budget,
                            s.optimal,
                            s.line,
                        )
                    )
                )
            movingai[name] = keys
    stochastic = {n: is_stochastic(n) for n in planners}
    plan = Plan(planners, stochastic, problems, t3, bundled, movingai)
    # Smallest maps first, so that a planner over its budget is skipped on the larger ones only.
    order = sorted(problems.values(), key=lambda pb: pb.cells)
    for pb in order:
        for n in planners:
            seeds: list[int | None] = list(range(pb.seeds)) if stochastic[n] else [None]
            plan.tasks += [Task(n, pb.key, s) for s in seeds]
    return plan


# ------------------------------------------------------------------------------------------ workers
_PROBLEMS: dict[str, Problem] = {}  # set before the workers fork; they inherit it


def _execute(task: Task, repeats: int) -> dict[str, Any]:
    pb = _PROBLEMS[task.problem]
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


def _serve(conn: Any, repeats: int) -> None:
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            res = _execute(task, repeats)
        except Exception as e:
            res = {"error": f"{type(e).__name__}: {e}"}
        conn.send(res)


class _Slot:
    """One forked worker process; `run` returns None when the task ran past its timeout (then the process
    is killed and the next task forks a fresh one)."""

    def __init__(self, ctx: Any, repeats: int):
        self.ctx, self.repeats = ctx, repeats
        self.proc: Any = None
        self.conn: Any = None

    def _start(self) -> None:
        parent, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_serve, args=(child, self.repeats), daemon=True)
        self.proc.start()
        child.close()
        self.conn = parent

    def _kill(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.join()
            self.conn.close()
        self.proc = self.conn = None

    def run(self, task: Task, timeout: float) -> dict[str, Any] | None:
        if self.proc is None or not self.proc.is_alive():
            self._start()
        self.conn.send(task)
        if self.conn.poll(timeout):
            try:
                return self.conn.recv()
            except EOFError:
                code = self.proc.exitcode
                self._kill()
                return {"error": f"the worker process died (exit code {code})"}
        self._kill()
        return None

    def close(self) -> None:
        if self.proc is not None:
            try:
                self.conn.send(None)
                self.proc.join(timeout=5)
            except (OSError, BrokenPipeError):
                pass
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join()
            self.conn.close()
        self.proc = self.conn = None


def run_tasks(plan: Plan, jobs: int, repeats: int, log: Any = None) -> list[dict[str, Any]]:
    """Run every task in `jobs` forked workers; one result dict per task (``found``/``length``/... or
    ``skipped``, ``timeout``, ``error`` with a reason)."""
    log = sys.stderr if log is None else log  # at call time: a default bound at import outlives a capture
    _PROBLEMS.clear()
    _PROBLEMS.update(plan.problems)
    results: list[dict[str, Any] | None] = [None] * len(plan.tasks)
    over: dict[str, tuple[int, str]] = {}  # planner -> (cells of the map where it went over, reason)
    lock = threading.Lock()
    pending = iter(enumerate(plan.tasks))
    ctx = mp.get_context("fork")

    def take() -> tuple[int, Task] | None:
        with lock:
            for i, t in pending:
                o = over.get(t.planner)
                if o is not None and plan.problems[t.problem].cells >= o[0]:
                    results[i] = {"skipped": f"over the budget on {o[1]}"}
                    continue
                return i, t
            return None

    def work() -> None:
        slot = _Slot(ctx, repeats)
        try:
            while (item := take()) is not None:
                i, t = item
                pb = plan.problems[t.problem]
                res = slot.run(t, pb.budget_s + REPEAT_CAP_S)
                with lock:
                    reason = None
                    if res is None:
                        reason = f"a plan() call ran past the {pb.budget_s:g} s budget on {pb.label}: stopped"
                        res = {"timeout": pb.budget_s}
                    elif res.get("first_s", 0.0) > pb.budget_s:
                        reason = f"a plan() call took {res['first_s']:.1f} s (budget {pb.budget_s:g} s) on {pb.label}"
                    if reason is not None and t.planner not in over:
                        over[t.planner] = (pb.cells, pb.label)
                        print(
                            f"table3: {t.planner}: {reason}; skipped on maps of >= {pb.cells} cells", file=log
                        )
                    results[i] = res
        finally:
            slot.close()

    threads = [threading.Thread(target=work, daemon=True) for _ in range(max(1, jobs))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return [r if r is not None else {"error": "not run"} for r in results]


# ------------------------------------------------------------------------------------------ statistics
def _num(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def _notes(runs: list[dict[str, Any]]) -> list[str]:
    """Why runs have no result, and paths that break the collision rule, in words."""
    out = []
    invalid = sum(1 for r in runs if r.get("found") and not r.get("valid"))
    if invalid:
        out.append(f"{invalid} path(s) fail los_exact (the collision rule): no ratio")
    stopped = [r["timeout"] for r in runs if "timeout" in r]
    if stopped:
        out.append(f"{len(stopped)} run(s) stopped at the {stopped[0]:g} s budget")
    for why in sorted({r["skipped"] for r in runs if "skipped" in r}):
        out.append(f"{sum(r.get('skipped') == why for r in runs)} run(s) skipped: {why}")
    for why in sorted({r["error"] for r in runs if "error" in r}):
        out.append(f"{sum(r.get('error') == why for r in runs)} run(s) failed: {why}")
    return out


def summarise(runs: list[dict[str, Any]], stochastic: bool, ref_length: float | None) -> dict[str, Any]:
    """One planner on one problem: for a stochastic planner over its seeds (sample std, ddof 1)."""
    done = [r for r in runs if "found" in r]
    lengths = [r["length"] for r in done if r["found"]]
    times = [r["time_s"] for r in done]
    notes = _notes(runs)
    out: dict[str, Any] = {
        "stochastic": stochastic,
        "runs": len(runs),
        "completed": len(done),
        "found": len(lengths),
        "valid": sum(1 for r in done if r.get("valid")),
        "length": _num(float(np.mean(lengths))) if lengths else None,
        "time_ms": 1e3 * float(np.median(times)) if times else None,
        "own_time_ms": _num(float(np.median([r["own_time_ms"] for r in done]))) if done else None,
        "expanded": _num(float(np.median([r["expanded"] for r in done]))) if done else None,
        "ratio": None,
        "notes": notes,
        "timeouts": sum("timeout" in r for r in runs),
        "skipped": all("skipped" in r for r in runs),
        "detail": runs,
    }
    # the ratio only for paths under the collision rule (a squeeze past two diagonal obstacles can be
    # shorter than the exact optimum, which forbids it)
    valid = [r["length"] for r in done if r["found"] and r.get("valid")]
    if ref_length and valid:
        out["ratio"] = float(np.mean(valid)) / ref_length
    if stochastic:

        def spread(v: list[float], scale: float = 1.0) -> dict[str, float | None]:
            a = np.asarray(v, dtype=np.float64) * scale
            return {
                "mean": float(a.mean()) if len(a) else None,
                "std": float(a.std(ddof=1)) if len(a) > 1 else None,
                "min": float(a.min()) if len(a) else None,
                "max": float(a.max()) if len(a) else None,
            }

        out["length_stats"] = spread(lengths)
        out["time_ms_stats"] = spread(times, 1e3)
        out["ratios"] = [x / ref_length for x in valid] if ref_length else []
    else:
        out["calls"] = done[0]["calls"] if done else 0
        out["ratios"] = [out["ratio"]] if out["ratio"] is not None else []
    return out


def collect(plan: Plan, results: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, Any]]]:
    """problem key -> planner -> summary (with the ratio to the reference's length on that problem)."""
    runs: dict[tuple[str, str], list[dict[str, Any]]] = {}
    for t, r in zip(plan.tasks, results):
        runs.setdefault((t.problem, t.planner), []).append({"seed": t.seed, **r})
    out: dict[str, dict[str, dict[str, Any]]] = {}
    for key in plan.problems:
        ref = None
        if REFERENCE in plan.planners:
            s = summarise(runs.get((key, REFERENCE), []), plan.stochastic[REFERENCE], None)
            ref = s["length"] if s["found"] else None
        out[key] = {n: summarise(runs.get((key, n), []), plan.stochastic[n], ref) for n in plan.planners}
    return out


def _warm_up(planners: list[str]) -> tuple[list[str], dict[str, str]]:
    """One untimed run of every planner on map1 (numba compiles here, before any fork or timing); a
    planner whose warm-up fails is left out with the reason."""
    from planners.io import load_map
    from planners.warmup import jobs_for, run_jobs

    run_jobs(jobs_for(planners))
    gm = load_map(MAPS_DIR / f"{TABLE3_MAP}.yaml")
    ok, failed = [], {}
    for n in planners:
        try:
            make_planner(n, small_budget(n, WARM_FRACTION) or None).plan(gm)
            ok.append(n)
        except Exception as e:
            failed[n] = f"warm-up failed: {type(e).__name__}: {e}"
    return ok, failed


def _prepare_maps(plan: Plan) -> None:
    """Fill the per-process caches of map preparation before the workers fork: the first `planning_grid`
    of a map with steps simulates each distinct step height once (memoised), which would otherwise be
    timed as part of whichever planner ran first."""
    from planners.planning_grid import planning_grid

    for pb in plan.problems.values():
        with contextlib.suppress(Exception):  # a bad problem is reported by each planner's own run
            planning_grid(pb.gm, pb.start, pb.goal)


# ------------------------------------------------------------------------------------------ run
def run(args: argparse.Namespace) -> int:
    t_start = time.perf_counter()
    registered = planner_names()
    if args.planners:
        unknown = [n for n in args.planners if n not in registered]
        if unknown:
            raise UserError(f"unknown planner(s) {', '.join(unknown)}; known: {', '.join(registered)}")
        wanted = [n for n in registered if n in args.planners or n == REFERENCE]
    else:
        wanted = registered
    planners, failed = _warm_up(wanted)
    plan = build(args, planners)
    _prepare_maps(plan)
    results = run_tasks(plan, args.jobs, args.repeats)
    summ = collect(plan, results)
    out = report(plan, summ, failed, args, time.perf_counter() - t_start)
    if args.json:
        print(json.dumps(out))
    else:
        _print(out)
    return 0


def report(
    plan: Plan,
    summ: dict[str, dict[str, dict[str, Any]]],
    failed: dict[str, str],
    args: argparse.Namespace,
    wall_s: float,
) -> dict[str, Any]:
    def problem_info(key: str) -> dict[str, Any]:
        pb = plan.problems[key]
        return {
            "map": pb.map,
            "size": f"{pb.gm.width}x{pb.gm.height}",
            "start": list(pb.start),
            "goal": list(pb.goal),
            "seeds": pb.seeds,
            "budget_s": pb.budget_s,
            "scen_line": pb.line,
            "scen_optimal": pb.optimal,
        }

    registered = set(planner_names())
    t3 = summ[plan.table3]
    rows = []
    for n in [*PAPER, *[p for p in plan.planners if p not in PAPER]]:
        paper = PAPER.get(n)
        rows.append(
            {
                "planner": n,
                "registered": n in registered,
                "paper": None if paper is None else {"time_s": paper[0], "length": paper[1]},
                "ours": t3.get(n),
                "failed": failed.get(n),
            }
        )
    movingai = []
    for name, keys in plan.movingai.items():
        agg = {}
        for n in plan.planners:
            ss = [summ[k][n] for k in keys]
            ratios = [x for s in ss for x in s["ratios"]]
            times = [s["time_ms"] for s in ss if s["time_ms"] is not None]
            agg[n] = {
                "stochastic": plan.stochastic[n],
                "runs": sum(s["runs"] for s in ss),
                "found": sum(s["found"] for s in ss),
                "completed": sum(s["completed"] for s in ss),
                "mean_ratio": float(np.mean(ratios)) if ratios else None,
                "worst_ratio": float(np.max(ratios)) if ratios else None,
                "median_time_ms": float(np.median(times)) if times else None,
                "notes": _notes([r for s in ss for r in s["detail"]]),
            }
        pb0 = plan.problems[keys[0]]
        movingai.append(
            {
                "map": name,
                "size": f"{pb0.gm.width}x{pb0.gm.height}",
                "problems": [{**problem_info(k), "results": summ[k]} for k in keys],
                "summary": agg,
            }
        )
    return {
        "definitions": {
            "length": "Euclidean length of the final path, grid units (planners/metrics.py)",
            "ratio": f"length / {REFERENCE}'s length on the same problem ({REFERENCE}: the exact Euclidean "
            "shortest path under the los_exact collision rule), so 1 is optimal; only for paths that pass "
            "los_exact (stochastic: the mean over those)",
            "time_ms": "wall time of one plan() call measured around the call (map preparation, search, "
            "smoothing, metrics), numba compiled beforehand; median of up to `repeats` calls for a "
            "deterministic planner, median over seeds (one call each) for a stochastic one",
            "own_time_ms": "median of the planner's own metrics time_ms (search + smoothing)",
            "stochastic": "the planner's Config has a `seed` field; std is the sample standard deviation",
            "paper": "the paper's Table III (search time in s, length in grid units) on its own map1",
        },
        "settings": {
            "seeds": args.seeds,
            "other_seeds": args.other_seeds,
            "jobs": args.jobs,
            "budget_s": args.budget,
            "table3_budget_s": TABLE3_BUDGET_S,
            "repeats": args.repeats,
            "repeat_cap_s": REPEAT_CAP_S,
            "problems_per_movingai_map": args.problems,
        },
        "planners": [{"name": n, "stochastic": plan.stochastic[n]} for n in plan.planners],
        "failed": failed,
        "table3": {**problem_info(plan.table3), "rows": rows},
        "bundled": [{**problem_info(k), "results": summ[k]} for k in plan.bundled],
        "movingai": movingai,
        "wall_s": wall_s,
    }


# ------------------------------------------------------------------------------------------ printing
def _f(v: float | None, spec: str = ".4f") -> str:
    return "-" if v is None else format(v, spec)


def _ms(v: float | None) -> str:
    if v is None:
        return "-"
    return f"{v:.3f}" if v < 10 else f"{v:.1f}" if v < 1000 else f"{v:.0f}"


def _found(s: dict[str, Any]) -> str:
    return f"{s['found']}/{s['runs']}"


def _note(s: dict[str, Any]) -> str:
    return "; ".join(s["notes"])


def _print(out: dict[str, Any]) -> None:
    st = out["settings"]
    t3 = out["table3"]
    n_seeds = t3["seeds"]
    print(
        f"Table III: search time and path length on maps/{t3['map']}.yaml ({t3['size']}, start {tuple(t3['start'])}, goal {tuple(t3['goal'])})"
    )
    print(
        "  length: Euclidean length of the final path, grid units.  ratio: length / visgraph's length (the\n"
        "  exact Euclidean shortest path under our collision rule), so 1.0000 is optimal; given only for\n"
        "  paths that pass los_exact, the collision rule (every path is checked; a failure is noted).\n"
        "  time: wall time of one plan() call measured around the call (map preparation, search, smoothing,\n"
        f"  metrics), numba compiled beforehand by a warm-up run; median of up to {st['repeats']} calls for a\n"
        f"  deterministic planner, median over seeds 0-{n_seeds - 1} (one call each) for a stochastic one (its\n"
        "  Config has a seed); for those, length is the mean over the seeds that found a path.\n"
        "  found: runs that found a path / runs.  The paper's grid is not published: our map1 is our own\n"
        "  20x20 map, so compare the shape of the table, not the digits.\n"
    )
    print(
        f"  {'planner':<12}{'paper ms':>10}{'paper len':>11}  |{'time ms':>10}{'length':>10}{'ratio':>8}{'found':>7}  note"
    )
    for r in t3["rows"]:
        p = r["paper"]
        line = f"  {r['planner']:<12}{_f(p and 1e3 * p['time_s'], 'g'):>10}{_f(p and p['length']):>11}  |"
        s = r["ours"]
        if s is None:
            why = "not registered on this build" if not r["registered"] else "not selected (--planners)"
            line += f"  {r['failed'] or why}"
        else:
            line += (
                f"{_ms(s['time_ms']):>10}{_f(s['length']):>10}{_f(s['ratio']):>8}{_found(s):>7}  {_note(s)}"
            )
        print(line.rstrip())
    stoch = [r for r in t3["rows"] if r["ours"] is not None and r["ours"]["stochastic"]]
    print()
    if stoch:
        print(
            f"  Stochastic planners on map1, seeds 0-{n_seeds - 1}, one plan() each (std: sample standard deviation):"
        )
        print(
            f"  {'planner':<12}{'found':>7}{'length mean ± std':>22}{'(min – max)':>22}{'time ms mean ± std':>24}{'(min – max)':>22}"
        )
        for r in stoch:
            s = r["ours"]
            ls, ts = s["length_stats"], s["time_ms_stats"]
            print(
                f"  {r['planner']:<12}{_found(s):>7}{_f(ls['mean']) + ' ± ' + _f(ls['std']):>22}"
                f"{'(' + _f(ls['min']) + ' – ' + _f(ls['max']) + ')':>22}"
                f"{_ms(ts['mean']) + ' ± ' + _ms(ts['std']):>24}{'(' + _ms(ts['min']) + ' – ' + _ms(ts['max']) + ')':>22}"
            )
    else:
        print("  No stochastic planner (Config with a seed field) is registered on this build.")
    print()
    print(
        f"Every planner on the bundled maps (stochastic planners: seeds 0-{st['other_seeds'] - 1} here, map1: "
        f"0-{n_seeds - 1};\nlength and ratio are their means over the seeds that found a path; budget "
        f"{st['budget_s']:g} s per plan() call)"
    )
    for b in out["bundled"]:
        print(f"\n  {b['map']} ({b['size']}, start {tuple(b['start'])}, goal {tuple(b['goal'])})")
        print(f"    {'planner':<12}{'found':>7}{'length':>11}{'± std':>9}{'ratio':>8}{'time ms':>10}  note")
        for n, s in b["results"].items():
            std = s.get("length_stats", {}).get("std")
            print(
                f"    {n:<12}{_found(s):>7}{_f(s['length']):>11}{_f(std):>9}{_f(s['ratio']):>8}"
                f"{_ms(s['time_ms']):>10}  {_note(s)}".rstrip()
            )
    if out["movingai"]:
        print(
            f"\nEvery planner on MovingAI problems ({st['problems_per_movingai_map']} per map taken evenly across "
            f"the .scen file; stochastic planners:\nseeds 0-{st['other_seeds'] - 1}; found: runs that found a path / "
            "runs; ratio over the runs whose path passes los_exact, on the\nproblems where visgraph found one; "
            f"time: median over the problems of each problem's time; budget {st['budget_s']:g} s per plan() call)"
        )
        for m in out["movingai"]:
            lines = ", ".join(f"{p['scen_line']} ({p['scen_optimal']:.2f})" for p in m["problems"])
            print(f"\n  {m['map']} ({m['size']}): .scen lines (8-connected optimum) {lines}")
            print(f"    {'planner':<12}{'found':>7}{'mean ratio':>12}{'worst':>9}{'time ms':>10}  note")
            for n, a in m["summary"].items():
                print(
                    f"    {n:<12}{str(a['found']) + '/' + str(a['runs']):>7}{_f(a['mean_ratio']):>12}{_f(a['worst_ratio']):>9}"
                    f"{_ms(a['median_time_ms']):>10}  {'; '.join(a['notes'])}".rstrip()
                )
    if out["failed"]:
        print("\nLeft out:")
        for n, why in out["failed"].items():
            print(f"  {n}: {why}")
    print(f"\n(bench wall time {out['wall_s']:.0f} s, {st['jobs']} worker process(es))")
