"""What `bench table3` runs: Table III's constants, the problems of its three parts, the tasks over them,
and the untimed preparation before any timing (warm-up, map caches)."""

from __future__ import annotations

import argparse
import contextlib
from dataclasses import dataclass, field
from pathlib import Path

from app.errors import UserError
from app.paths import MAPS_DIR
from planners.grid import GridMap
from planners.kinds import is_stochastic, small_budget
from planners.registry import make_planner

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


def warm_up(planners: list[str]) -> tuple[list[str], dict[str, str]]:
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


def prepare_maps(plan: Plan) -> None:
    """Fill the per-process caches of map preparation before the workers fork: the first `planning_grid`
    of a map with steps simulates each distinct step height once (memoised), which would otherwise be
    timed as part of whichever planner ran first."""
    from planners.planning_grid import planning_grid

    for pb in plan.problems.values():
        with contextlib.suppress(Exception):  # a bad problem is reported by each planner's own run
            planning_grid(pb.gm, pb.start, pb.goal)
