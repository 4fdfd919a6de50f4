"""The statistics of `bench table3`: one planner on one problem summarised over its runs (seeds), and the
ratio to the reference planner's length."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .problems import REFERENCE, Plan


def _num(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def run_notes(runs: list[dict[str, Any]]) -> list[str]:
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
    notes = run_notes(runs)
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
