"""`trenchnav bench yards`: fused navigation on a seeded suite of yards and no-way cases (issue 13).

The suite:

- **way** maps, where a flood fill with the fused navigation's keep-out (`keep_out_m`: preset ``robot``, the
  default, the footprint's inscribed radius + the clearance, 0.47 m; preset ``paper`` the DWA's safe distance,
  0.65 m; and the map's edge) shows that a way exists (`planners.yards.way_exists`): the seeded yards of
  `planners.yards.yard_map` (30 m, 0.25 m/cell, 1 m crates, two walking workers) for ``--yards`` seeds, and
  `maps/yard_clutter.yaml` (the yard of seed 3). Per map and DWA, ``--seeds`` episodes (the seed draws the
  workers' phases): the success rate, the collisions, the minimum clearance over the runs to the crates and
  to the workers (of the exact footprint with the robot preset), the reasons and the median simulated time
  to goal; with ``--plain`` the same on the plain grid (no inflation), side by side.
- **no-way** maps, where no way exists for the robot: `maps/no_way_gap.yaml` (0.9 m gap), with the paper
  preset also `maps/trench_narrow.yaml` (1.0 m at the brackets), and the generated yards that fail the flood
  fill. Every episode must end ``no_path``; the wall time to it (`Episode.wall_s`, each worker warmed up
  first) is reported as the median and the maximum (target: < 1 s every time) with the narrowest passage
  named.

Episodes run in ``--jobs`` worker processes, each warmed up with one no-way episode before its first job.
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

from app.jsonsafe import json_safe
from app.paths import MAPS_DIR

NAME = "yards"
HELP = "Fused navigation on seeded yards (success, collisions) and no-way cases (time to no_path)."

LOCALS = ("dwa", "improved-dwa")
#: the no-way maps per preset: trench_narrow (a 1.0 m lane at the brackets) is no way only for the paper's
#: point robot keeping 0.65 m; the real footprint (0.74 m wide, 0.10 m clearance) drives it (bench trench)
NO_WAY_FILES = {"robot": ("no_way_gap",), "paper": ("no_way_gap", "trench_narrow")}


def keep_out_m(preset: str) -> float:
    """Metres from the robot's centre that the preset keeps from every obstacle: the flood fill's disc
    (paper: the DWA's safe_distance; robot: the footprint's inscribed radius + the DWA's clearance)."""
    from planners.dwa.config import DWAConfig
    from planners.footprint import robot_footprint

    c = DWAConfig()
    return c.safe_distance if preset == "paper" else robot_footprint().inscribed_radius + c.clearance


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--seeds", type=int, default=20, help="episode seeds per map and DWA (default 20)")
    p.add_argument("--yards", type=int, default=9, help="generated yard seeds tried, 0..N-1 (default 9)")
    p.add_argument("--plain", action="store_true", help="also run the way maps on the plain grid")
    p.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    p.add_argument(
        "--preset", choices=("robot", "paper"), default="robot", help="the DWA's preset (default robot)"
    )


def _maps(n_yards: int, preset: str) -> tuple[list[tuple[str, Any]], list[tuple[str, Any]]]:
    from planners.io import load_map
    from planners.yards import BUNDLED_SEED, way_exists, yard_map

    way: list[tuple[str, Any]] = []
    no_way: list[tuple[str, Any]] = []
    for s in range(n_yards):
        if s == BUNDLED_SEED:
            continue  # maps/yard_clutter.yaml, below
        gm = yard_map(s)
        (way if way_exists(gm, keep_out_m(preset)) else no_way).append((gm.name, gm))
    gm = load_map(MAPS_DIR / "yard_clutter.yaml")
    way.append((gm.name, gm))
    for name in NO_WAY_FILES[preset]:
        gm = load_map(MAPS_DIR / f"{name}.yaml")
        no_way.append((gm.name, gm))
    return way, no_way


_WARM = False


def _episode(job: tuple[str, Any, str, int, bool, str]) -> dict[str, Any]:
    global _WARM
    from planners.dwa import simulate

    name, gm, local, seed, inflate, preset = job
    if not _WARM:  # this process's first episode: kernels and imports, off the clock of the measured one
        simulate(gm, local=local, seed=seed, inflate=inflate, config={"timeout": 0.5, "preset": preset})
        _WARM = True
    for d in gm.dynamic:
        d.phase = None  # drawn from the seed
    ep = simulate(gm, local=local, seed=seed, inflate=inflate, config={"preset": preset})
    return {
        "map": name,
        "local": local,
        "seed": seed,
        "inflate": inflate,
        "success": ep.success,
        "reason": ep.reason,
        "collisions": ep.collisions,
        "time_s": ep.time_s,
        "wall_s": ep.wall_s,
        "min_clearance_static": ep.min_clearance_static,
        "min_clearance_dynamic": ep.min_clearance_dynamic,
        "passage": ep.passage.to_json() if ep.passage is not None else None,
    }


def _run(jobs: list, n_jobs: int) -> list[dict[str, Any]]:
    if n_jobs <= 1:
        return [_episode(j) for j in jobs]
    with ProcessPoolExecutor(n_jobs) as ex:
        return list(ex.map(_episode, jobs, chunksize=1))


def _stats(rows: list[dict[str, Any]], expect: str = "goal") -> dict[str, Any]:
    """One map and DWA's summary; ``failures`` lists each episode that did not end `expect` (its seed, reason,
    simulated end time and clearance to the workers), so that it can be replayed (`planners.dwa.simulate`
    with that seed, or the dashboard's step inspector)."""
    reasons: dict[str, int] = {}
    for r in rows:
        reasons[r["reason"]] = reasons.get(r["reason"], 0) + 1
    ok = [r["time_s"] for r in rows if r["success"]]
    walls = [r["wall_s"] for r in rows]

    def low(key: str) -> float:
        vals = [r[key] for r in rows if r[key] is not None and math.isfinite(r[key])]
        return min(vals) if vals else math.inf

    return {
        "n": len(rows),
        "success_rate": sum(r["success"] for r in rows) / len(rows) if rows else math.nan,
        "no_path_rate": reasons.get("no_path", 0) / len(rows) if rows else math.nan,
        "collisions": sum(r["collisions"] for r in rows),
        "reasons": reasons,
        "time_median_s": statistics.median(ok) if ok else math.nan,
        "min_clearance_static_m": low("min_clearance_static"),
        "min_clearance_dynamic_m": low("min_clearance_dynamic"),
        "wall_median_s": statistics.median(walls) if walls else math.nan,
        "wall_max_s": max(walls) if walls else math.nan,
        "passage": next((r["passage"] for r in rows if r["passage"]), None),
        "failures": [
            {
                "seed": r["seed"],
                "reason": r["reason"],
                "t_s": r["time_s"],
                "min_clearance_dynamic_m": r["min_clearance_dynamic"],
            }
            for r in rows
            if r["reason"] != expect
        ],
    }


def _f(x: float, nd: int = 2) -> str:
    return "-" if not (isinstance(x, int | float) and math.isfinite(x)) else f"{x:.{nd}f}"


def run(args: argparse.Namespace) -> int:
    if args.seeds < 1 or args.yards < 0:
        from app.cli import UserError

        raise UserError("--seeds must be >= 1 and --yards >= 0")
    t0 = time.perf_counter()
    way, no_way = _maps(args.yards, args.preset)
    variants = [True, False] if args.plain else [True]
    jobs = [
        (n, gm, loc, s, inf, args.preset)
        for n, gm in way
        for inf in variants
        for loc in LOCALS
        for s in range(args.seeds)
    ]
    jobs += [
        (n, gm, loc, s, True, args.preset) for n, gm in no_way for loc in LOCALS for s in range(args.seeds)
    ]
    rows = _run(jobs, args.jobs)
    out: dict[str, Any] = {
        "seeds": args.seeds,
        "preset": args.preset,
        "keep_out_m": keep_out_m(args.preset),
        "way": {},
        "no_way": {},
    }
    for n, _ in way:
        out["way"][n] = {
            f"{loc}{'' if inf else ' (plain)'}": _stats(
                [r for r in rows if r["map"] == n and r["local"] == loc and r["inflate"] == inf]
            )
            for inf in variants
            for loc in LOCALS
        }
    for n, _ in no_way:
        out["no_way"][n] = {
            loc: _stats([r for r in rows if r["map"] == n and r["local"] == loc], "no_path") for loc in LOCALS
        }
    out["wall_s"] = time.perf_counter() - t0
    if args.json:
        json.dump(json_safe(out), sys.stdout)
        sys.stdout.write("\n")
        return 0
    print(
        f"bench yards: {args.seeds} seeds per map and DWA; preset {out['preset']}, keep-out {out['keep_out_m']:.2f} m"
    )
    print(
        "\nMaps with a way (flood fill with the keep-out): success, collisions, the minimum clearance over the"
        "\nruns (m; robot preset: of the exact footprint) to the crates and to the workers, median time to goal"
    )
    print(
        f"{'map':<14}{'variant':<22}{'success':>9}{'coll.':>7}{'clr static':>12}{'clr moving':>12}"
        f"{'t goal s':>10}  reasons"
    )
    for n, per in out["way"].items():
        for v, s in per.items():
            reasons = ", ".join(f"{k} {c}" for k, c in sorted(s["reasons"].items()))
            print(
                f"{n:<14}{v:<22}{s['success_rate'] * 100:>8.0f}%{s['collisions']:>7}"
                f"{_f(s['min_clearance_static_m'], 3):>12}{_f(s['min_clearance_dynamic_m'], 3):>12}"
                f"{_f(s['time_median_s'], 1):>10}  {reasons}"
            )
            if s["failures"]:
                failed = ", ".join(f"{f['seed']} {f['reason']} at {f['t_s']:.1f} s" for f in s["failures"])
                print(f"{'':<14}{'':<22}  seeds: {failed}")
    print("\nMaps without a way: no_path rate, wall time to it (median / max, warm workers), the passage")
    print(f"{'map':<14}{'local':<14}{'no_path':>9}{'median s':>10}{'max s':>8}  narrowest passage")
    for n, per in out["no_way"].items():
        for loc, s in per.items():
            p = s["passage"]
            where = (
                f"({p['x_m']:.2f}, {p['y_m']:.2f}) m, {p['width_m']:.2f} m wide, needs {p['needed_m']:.2f} m"
                if p
                else "-"
            )
            print(
                f"{n:<14}{loc:<14}{s['no_path_rate'] * 100:>8.0f}%{_f(s['wall_median_s'], 3):>10}"
                f"{_f(s['wall_max_s'], 3):>8}  {where}"
            )
    print(f"\n({out['wall_s']:.0f} s wall)")
    return 0
