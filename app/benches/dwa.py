"""`trenchnav bench dwa`: the speed of the local planner.

- One control step: the median time of `DWAPlanner.step` (numpy, vectorised over every (v, ω) sample and
  every horizon step) on states recorded from a map2 episode, and on the same states in the same run the
  plain Python-loop step of the test oracle tests/oracles_dwa.py, with the ratio (from a source checkout;
  without tests/ the loop columns say n/a). Both at the paper's resolutions
  (0.03 m/s, 0.0175 rad/s); at the default dt = 0.1 s the window holds 3 x 9 samples, so the step is also
  measured with dt = 0.3 s (3 x 21 samples) to show how it scales with the window.
- A whole map2 episode (improved A* + each DWA, seeds 0-4 of the obstacle phases): simulated seconds per
  wall-clock second, the median over the seeds. Target: at least 50x real time; one step under 2 ms.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from app.paths import MAPS_DIR

NAME = "dwa"
HELP = "Time one DWA control step (vectorised vs a Python loop) and a whole map2 episode vs real time."

MAP2 = MAPS_DIR / "map2.yaml"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--states", type=int, default=60, help="recorded states to time the step on (default 60)")
    p.add_argument("--episodes", type=int, default=5, help="map2 episodes per local planner (default 5)")
    p.add_argument("--map", default=str(MAP2), help="the map (default maps/map2.yaml)")


def _states(gm: Any, n: int) -> list[tuple]:
    """(pose, vel, obstacles, target, start, field, resolution) at n evenly spread steps of an episode."""
    from planners.dwa import simulate
    from planners.dwa.planner import Obstacles
    from planners.dwa.world import BoundaryDistanceField

    log: list[Any] = []
    ep = simulate(gm, local="improved-dwa", seed=0, on_step=log.append, config={"predict_dynamic": True})
    res = gm.resolution
    rows = {round(float(r[0]), 6): r for r in ep.trajectory}
    out = []
    for i in np.linspace(0, len(log) - 1, min(n, len(log))).astype(int):
        rec = log[i]
        t, blocked, per, target = rec.t, rec.seen_blocked, rec.perceived, rec.target
        row = rows[round(float(t), 6)]
        field = BoundaryDistanceField(blocked, 10)
        obs = Obstacles(
            static=lambda x, y, f=field: f(x / res, y / res) * res,
            positions=per.positions,
            velocities=per.velocities,
            radii=per.radii,
        )
        out.append(
            (
                (row[1] * res, row[2] * res, row[3]),
                (row[4], row[5]),
                obs,
                target,
                (gm.start[0] * res, gm.start[1] * res),
                field,
                res,
            )
        )
    return out


ORACLE = Path(__file__).resolve().parents[2] / "tests" / "oracles_dwa.py"


def _naive_step() -> Any:
    """The test oracle's plain Python-loop step (tests/oracles_dwa.py of the checkout), or None."""
    if not ORACLE.is_file():
        return None
    spec = importlib.util.spec_from_file_location("_trenchnav_oracles_dwa", ORACLE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.naive_step


def _time_steps(states: list[tuple], dt: float, reps: int = 5) -> dict[str, Any]:
    from planners.dwa.config import RobotLimits
    from planners.dwa.planner import DWAPlanner, default_config
    from planners.params import with_overrides

    cfg = with_overrides(default_config("improved-dwa"), {"dt": dt, "predict_dynamic": True})
    planner = DWAPlanner("improved-dwa", RobotLimits(), cfg)
    naive_step = _naive_step()
    fast, slow, agree, n_samples = [], [], 0, []
    for pose, vel, obs, target, start, field, res in states:
        best = []
        for _ in range(reps):
            t0 = time.perf_counter()
            sr = planner.step(pose, vel, obs, target, start)
            best.append(time.perf_counter() - t0)
        fast.append(min(best))
        n_samples.append(len(sr.samples_v))
        if naive_step is None:
            continue
        t0 = time.perf_counter()
        v, w, _ = naive_step(planner, field, res, pose, vel, obs, target, start)
        slow.append(time.perf_counter() - t0)
        agree += (v, w) == (sr.v, sr.w)
    f = statistics.median(fast)
    s = statistics.median(slow) if slow else None
    return {
        "dt": dt,
        "samples_median": int(statistics.median(n_samples)),
        "horizon_points": planner.n_steps + 1,
        "step_ms": f * 1e3,
        "naive_ms": s * 1e3 if s is not None else None,
        "ratio": s / f if s is not None else None,
        "same_command": agree / len(states) if s is not None else None,
    }


def run(args: argparse.Namespace) -> int:
    from planners.dwa import simulate
    from planners.io import load_map

    gm = load_map(args.map)
    for d in gm.dynamic:
        d.phase = None
    states = _states(gm, args.states)
    steps = [_time_steps(states, dt) for dt in (0.1, 0.3)]
    episodes: dict[str, Any] = {}
    for local in ("dwa", "improved-dwa"):
        simulate(gm, local=local, seed=0)  # warm-up (imports, the global planner's JIT)
        runs = [simulate(gm, local=local, seed=s) for s in range(args.episodes)]
        episodes[local] = {
            "speedup_median": statistics.median(r.speedup for r in runs),
            "sim_s_median": statistics.median(r.time_s for r in runs),
            "wall_s_median": statistics.median(r.wall_s for r in runs),
            "step_ms_median": statistics.median(r.wall_s / max(r.steps, 1) * 1e3 for r in runs),
        }
    out = {
        "map": gm.name,
        "states": len(states),
        "steps": steps,
        "episodes": episodes,
        "targets": {"step_ms": 2.0, "speedup": 50.0},
    }
    if args.json:
        json.dump(out, sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(
        f"One DWA control step on {len(states)} states recorded from a {gm.name} episode "
        "(improved-dwa, predict_dynamic on, paper resolutions 0.03 m/s, 0.0175 rad/s)"
    )
    print(
        f"{'dt s':>6}{'samples':>9}{'horizon':>9}{'numpy ms':>10}{'loop ms':>10}{'ratio':>8}{'same cmd':>10}"
    )
    for s in steps:
        loop = (
            f"{s['naive_ms']:>10.2f}{s['ratio']:>7.0f}x{s['same_command'] * 100:>9.0f}%"
            if s["naive_ms"] is not None
            else f"{'n/a':>10}{'n/a':>8}{'n/a':>10}"
        )
        print(f"{s['dt']:>6.1f}{s['samples_median']:>9}{s['horizon_points']:>9}{s['step_ms']:>10.3f}{loop}")
    print("(median over the states of the best of 5 runs for numpy, one run for the loop; target < 2 ms)")
    print(f"\nWhole {gm.name} episodes (improved A*, seeds 0-{args.episodes - 1}), medians")
    print(f"{'local':<14}{'simulated s':>12}{'wall s':>9}{'x real time':>13}{'ms / step':>11}")
    for local, e in episodes.items():
        print(
            f"{local:<14}{e['sim_s_median']:>12.1f}{e['wall_s_median']:>9.2f}{e['speedup_median']:>12.0f}x"
            f"{e['step_ms_median']:>11.3f}"
        )
    print(
        "(a step of the episode includes sensing, replanning, sub-goal logic and collision checks; "
        "target >= 50x)"
    )
    return 0
