"""`trenchnav warmup`: compile every numba kernel into numba's on-disk cache (or check it is already there).

`scripts/setup.sh` runs it last, so the first plan and the dashboard's first paths never wait for the JIT.
The jobs and what "compiled" / "loaded" mean are in `planners.warmup`. numba keeps its cache in
`__pycache__` beside the sources, or in `$NUMBA_CACHE_DIR` when that is set.
"""

from __future__ import annotations

import argparse
import json
import sys

NAME = "warmup"
HELP = "Compile (or load from numba's cache) every planner kernel, so nothing compiles later."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print per-job timings as JSON instead of a bar")


def run(args: argparse.Namespace) -> int:
    from planners import warmup

    jobs = list(warmup.JOBS)
    if args.json:
        summary = warmup.warm_all(jobs)
    else:
        summary = _with_bar(warmup, jobs)
    if args.json:
        out = {
            "kernels": summary.kernels,
            "compiled": summary.compiled,
            "loaded": summary.loaded,
            "compile_s": round(summary.compile_s, 3),
            "load_s": round(summary.load_s, 3),
            "already_warm": summary.already_warm,
            "summary": summary.line(),
            "jobs": [r.to_json() for r in summary.reports],
        }
        print(json.dumps(out))
    else:
        print(summary.line())
    return 1 if any(r.error for r in summary.reports) else 0


def _with_bar(warmup, jobs):
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    titles = {j.name: j.title for j in jobs}
    console = Console(stderr=True)
    with Progress(
        TextColumn("[progress.description]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        console=console,
    ) as bar:
        task = bar.add_task("warming up", total=len(jobs))

        def progress(done: int, total: int, name: str) -> None:
            what = f"warming up {titles[name]}" if name else "all kernels ready"
            bar.update(task, completed=done, description=what)

        summary = warmup.warm_all(jobs, progress)
    if not sys.stderr.isatty():  # no live bar: one line per job instead
        for r in summary.reports:
            print(f"  {r.name:<10} {r.seconds:6.2f} s  {r.status}", file=sys.stderr)
    return summary
