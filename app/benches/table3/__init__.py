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

The code: `problems` (what runs: the problems and tasks, the warm-up), `runs` (one task in a worker of
`app.benchkit.pool`, with the budget), `stats` (the summaries per planner and problem), `output` (the JSON
report and the text tables).
"""

from __future__ import annotations

import argparse
import json
import time

from app.errors import UserError
from app.paths import MOVINGAI_DIR
from planners.registry import planner_names

from .output import print_text, report
from .problems import (
    BUDGET_S,
    MOVINGAI_MAPS,
    OTHER_SEEDS,
    PROBLEMS,
    REFERENCE,
    REPEATS,
    SEEDS,
    TABLE3_BUDGET_S,
    build,
    prepare_maps,
    warm_up,
)
from .runs import run_tasks
from .stats import collect

NAME = "table3"
HELP = "Rebuild Table III (search time, path length) for every registered planner, then bundled and MovingAI maps."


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
    planners, failed = warm_up(wanted)
    plan = build(args, planners)
    prepare_maps(plan)
    results = run_tasks(plan, args.jobs, args.repeats)
    summ = collect(plan, results)
    out = report(plan, summ, failed, args, time.perf_counter() - t_start)
    if args.json:
        print(json.dumps(out))
    else:
        print_text(out)
    return 0
