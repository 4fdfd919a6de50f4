"""The two outputs of `bench table3`: `report` builds the JSON document (``--json`` prints it), and
`print_text` prints the same document as tables."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from planners.registry import planner_names

from .problems import PAPER, REFERENCE, REPEAT_CAP_S, TABLE3_BUDGET_S, Plan
from .stats import run_notes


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
                "notes": run_notes([r for s in ss for r in s["detail"]]),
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


def print_text(out: dict[str, Any]) -> None:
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
