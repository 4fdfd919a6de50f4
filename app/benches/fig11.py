"""`trenchnav bench fig11`: the obstacle-crossing experiment of section 3.3 (Fig. 11) and a height sweep.

Both runs of the paper: a 10 cm step with strategy 1 and a 20 cm step with strategy 2, simulated in side view,
with the paper's qualitative observations checked (both succeed; the pitch is higher for 20 cm). Then a sweep
of h from 0 to 350 mm: Table I's class, what `plan_crossing` decides, and what the simulator says each
strategy would physically do, marking where crossing stops being possible.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from typing import TYPE_CHECKING

from planners.crossing import plan_crossing
from planners.crossing.classify import IMPASSABLE, classify
from planners.crossing.geometry import load_geometry
from planners.crossing.strategies import CrossingConfig
from planners.params import ParamError

if TYPE_CHECKING:
    from planners.crossing.simulator import CrossingPlan, SimResult

NAME = "fig11"
HELP = "Rebuild Fig. 11 (10 cm with strategy 1, 20 cm with strategy 2) and sweep h from 0 to 350 mm."


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--step-mm", type=int, default=10, help="sweep step in millimetres (default 10)")
    p.add_argument("--max-mm", type=int, default=350, help="sweep end in millimetres (default 350)")
    p.add_argument("--plot", metavar="FILE.png", help="draw the two Fig. 11 panels (matplotlib)")


def _physics(h: float, strategy: str, cfg: CrossingConfig) -> tuple[CrossingPlan, float]:
    """`plan_crossing` with a strategy, regardless of Table I (to see where the physics stops). Below h_max
    its verdict is the one `plan_crossing` gives with Table I, the same code judging the same simulation."""
    t0 = time.perf_counter()
    plan = plan_crossing(h, load_geometry(), strategy, cfg=cfg, enforce_h_max=False)
    return plan, time.perf_counter() - t0


def _cell(sim: SimResult) -> dict:
    ok = sim.ok and sim.min_margin > 0 and sim.on_top
    return {
        "ok": ok,
        "peak_pitch_deg": round(math.degrees(sim.peak_pitch), 3),
        "min_stability_margin": round(sim.min_margin, 4),
        "duration_s": round(float(sim.timeline.t[-1]), 2),
        "failure": sim.failure,
    }


def run(args: argparse.Namespace) -> int:
    if args.step_mm <= 0:
        raise ParamError("--step-mm", f"must be > 0, got {args.step_mm}")
    if not 0 <= args.max_mm <= 1000:
        raise ParamError("--max-mm", f"must be in [0, 1000], got {args.max_mm}")
    g = load_geometry()
    cfg = CrossingConfig()

    runs = []
    plans = []
    for h, strategy in ((0.10, "1"), (0.20, "2")):
        plan = plan_crossing(h, g, strategy, cfg=cfg)
        plans.append(plan)
        sim = plan.sim
        assert sim is not None
        tl = sim.timeline
        runs.append(
            {
                "height": h,
                "strategy": plan.strategy,
                "passable": plan.passable,
                "peak_pitch_deg": round(math.degrees(sim.peak_pitch), 3),
                "min_stability_margin": round(sim.min_margin, 4),
                "z_rear_point_rise_mm": round(1000 * (tl.z_rear_point[-1] - tl.z_rear_point[0]), 1),
                "duration_s": round(float(tl.t[-1]), 2),
                "reason": plan.reason,
            }
        )
    observations = {
        "both crossings succeed": all(r["passable"] for r in runs),
        "pitch higher for 20 cm than for 10 cm": runs[1]["peak_pitch_deg"] > runs[0]["peak_pitch_deg"],
        "rear-axle target rises by the step height": all(
            abs(r["z_rear_point_rise_mm"] - 1000 * r["height"]) < 5 for r in runs
        ),
    }

    sweep = []
    times = []
    limit_mm = None
    for mm in range(0, args.max_mm + 1, args.step_mm):
        h = mm / 1000
        cls = classify(h, g.h_max)
        phys, verdict = {}, {}
        for s in ("strategy-1", "strategy-2"):
            plan, dt = _physics(h, s, cfg)
            times.append(dt)
            assert plan.sim is not None
            phys[s] = _cell(plan.sim)
            verdict[s] = plan.passable
        if cls == IMPASSABLE:
            decided, passable = None, False
        else:
            decided = cls
            passable = verdict[cls]
        if not passable and limit_mm is None:
            limit_mm = mm
        sweep.append(
            {"h_mm": mm, "classification": cls, "strategy": decided, "passable": passable, "physics": phys}
        )

    if args.plot:
        from app.commands.cross import write_plot

        write_plot(
            [(plans[0], "(a) h = 10 cm, strategy 1"), (plans[1], "(b) h = 20 cm, strategy 2")], args.plot
        )

    if args.json:
        json.dump(
            {
                "h_max": g.h_max,
                "runs": runs,
                "observations": observations,
                "sweep": sweep,
                "crossing_stops_at_mm": limit_mm,
                "timing": {
                    "simulations": len(times),
                    "median_s": round(statistics.median(times), 4),
                    "total_s": round(sum(times), 2),
                },
            },
            sys.stdout,
        )
        sys.stdout.write("\n")
        return 0

    print(f"Fig. 11 (section 3.3), simulated; h_max = {g.h_max:.2f} m (Table I)")
    print(f"{'run':<22} {'passable':>8} {'peak pitch':>11} {'min margin':>11} {'z rise':>8} {'duration':>9}")
    for r in runs:
        print(
            f"{r['height'] * 100:.0f} cm, {r['strategy']:<12} {'yes' if r['passable'] else 'no':>8} "
            f"{r['peak_pitch_deg']:>9.2f}° {r['min_stability_margin']:>9.3f} m {r['z_rear_point_rise_mm']:>5.0f} mm "
            f"{r['duration_s']:>7.1f} s"
        )
    ratio = runs[1]["peak_pitch_deg"] / runs[0]["peak_pitch_deg"] if runs[0]["peak_pitch_deg"] else math.inf
    print(f"peak pitch ratio 20 cm / 10 cm: {ratio:.2f}")
    for k, v in observations.items():
        print(f"  paper's observation - {k}: {'reproduced' if v else 'NOT reproduced'}")
    print()
    print("Sweep: Table I decision, then what each strategy does in the simulator (peak pitch / min margin)")
    print(f"{'h mm':>5} {'Table I':<11} {'decision':<20} {'strategy 1':<24} {'strategy 2':<24}")
    for row in sweep:
        dec = (
            f"{row['strategy']} ok"
            if row["passable"]
            else ("refused" if row["strategy"] is None else f"{row['strategy']} fails")
        )
        cells = []
        for s in ("strategy-1", "strategy-2"):
            c = row["physics"][s]
            cells.append(
                f"{'ok ' if c['ok'] else 'no '} {c['peak_pitch_deg']:5.1f}° {c['min_stability_margin']:7.3f} m"
            )
        mark = "  <-- crossing stops being possible" if row["h_mm"] == limit_mm else ""
        print(f"{row['h_mm']:>5} {row['classification']:<11} {dec:<20} {cells[0]:<24} {cells[1]:<24}{mark}")
    print(f"\n{len(times)} simulations, median {statistics.median(times):.3f} s, total {sum(times):.1f} s")
    return 0
