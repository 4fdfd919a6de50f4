"""`trenchnav bench table2`: rebuild the paper's Table II (traditional vs improved A*), on our maps.

For each map: nodes expanded, path length, turns and total turn degrees of traditional A* (the paper's
baseline: Euclidean heuristic, diagonal steps allowed past vertices) and of the improved A* (all four
mechanisms), with the percentage reductions; the paper's own figures beside ours for map1. Then the mean over
100 seeded random maps (25 connected maps at each of 4 densities), and an ablation with each mechanism off on its own.
Metric definitions: `planners.metrics`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from app.paths import MAPS_DIR
from planners.grid import random_map
from planners.registry import make_planner

NAME = "table2"
HELP = "Rebuild Table II (traditional vs improved A*) on the bundled maps and 100 random maps, with ablation."

#: The paper's Table II (20 x 20 map): traditional, improved.
PAPER = {"expanded": (202, 84), "length": (30.3848, 28.5241), "turns": (4, 2), "turn_deg": (180.0, 81.0578)}
ROWS = (
    ("expanded", "nodes expanded"),
    ("length", "length (grid units)"),
    ("turns", "turns"),
    ("turn_deg", "turn degrees"),
)
BASELINE = ("astar", {})
IMPROVED = ("improved", {})
ABLATIONS = ("adaptive", "weighting", "repulsion", "smoothing")
DENSITIES = (0.10, 0.20, 0.30, 0.35)
RANDOM_SIZE = 30
SEEDS = 25


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--maps", nargs="*", help="map files (default: every bundled map)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--seeds", type=int, default=SEEDS, help=f"random maps per density (default {SEEDS})")


def reduction(a: float | None, b: float | None) -> float | None:
    if a is None or b is None or a == 0:
        return None
    return 100.0 * (a - b) / a


def _metrics(name: str, sets: dict, gm) -> dict | None:
    r = make_planner(name, sets).plan(gm)
    return r.metrics if r.found else None


def random_suite(seeds: int):
    """`seeds` connected random maps per density: seeds 0, 1, 2, ... with maps whose start and goal are not
    connected (no planner can find a path) skipped, so the means are over exactly 4 x `seeds` maps."""
    # the stricter rule: then both planners can find a path
    probe = make_planner("dijkstra", {"corner": "nocut"})
    for d in DENSITIES:
        found, s = 0, 0
        while found < seeds:
            gm = random_map(RANDOM_SIZE, RANDOM_SIZE, d, seed=s)
            s += 1
            if probe.plan(gm).found:
                found += 1
                yield d, gm


def run(args: argparse.Namespace) -> int:
    from planners.io import load_map

    paths = [Path(p) for p in args.maps] if args.maps else sorted(MAPS_DIR.glob("*.yaml"))
    out: dict = {"maps": [], "random": {}, "ablation": {}}
    for p in paths:
        gm = load_map(p)
        a = _metrics(*BASELINE, gm)
        b = _metrics(*IMPROVED, gm)
        row = {"map": p.stem, "astar": a, "improved": b}
        if p.stem == "map1":
            row["paper"] = {
                k: {"astar": v[0], "improved": v[1], "reduction": reduction(*v)} for k, v in PAPER.items()
            }
        out["maps"].append(row)
    # random maps: per-map metrics for both (only maps where both find a path)
    per = {"astar": [], "improved": []}
    abl: dict[str, list] = {m: [] for m in ABLATIONS}
    per_density: dict[float, dict] = {}
    for d, gm in random_suite(args.seeds):
        a = _metrics(*BASELINE, gm)
        b = _metrics(*IMPROVED, gm)
        if a is None or b is None:
            continue
        per["astar"].append(a)
        per["improved"].append(b)
        per_density.setdefault(d, {"astar": [], "improved": []})
        per_density[d]["astar"].append(a)
        per_density[d]["improved"].append(b)
        for m in ABLATIONS:
            abl[m].append(_metrics("improved", {m: False}, gm))

    def mean(rows, k):
        vals = [r[k] for r in rows if r is not None and r[k] is not None]
        return float(np.mean(vals)) if vals else None

    out["random"] = {
        "n": len(per["astar"]),
        "size": RANDOM_SIZE,
        "densities": list(DENSITIES),
        "astar": {k: mean(per["astar"], k) for k, _ in ROWS},
        "improved": {k: mean(per["improved"], k) for k, _ in ROWS},
        "by_density": {
            str(d): {
                "n": len(v["astar"]),
                "astar": {k: mean(v["astar"], k) for k, _ in ROWS},
                "improved": {k: mean(v["improved"], k) for k, _ in ROWS},
            }
            for d, v in per_density.items()
        },
    }
    out["ablation"] = {"all on": out["random"]["improved"]}
    for m in ABLATIONS:
        out["ablation"][f"{m} off"] = {k: mean(abl[m], k) for k, _ in ROWS}
    if args.json:
        print(json.dumps(out))
        return 0
    _print(out)
    return 0


def _f(v) -> str:
    if v is None:
        return "-"
    return f"{v:.4f}" if isinstance(v, float) and not float(v).is_integer() else f"{v:g}"


def _pct(v) -> str:
    return "-" if v is None else f"{v:.1f}%"


def _print(out: dict) -> None:
    print("Table II: traditional A* (Euclidean, diagonal past vertices allowed) vs improved A*")
    print("(nodes = nodes expanded; length in grid units; definitions in planners/metrics.py)\n")
    for row in out["maps"]:
        a, b = row["astar"], row["improved"]
        print(f"{row['map']}")
        hdr = f"  {'':<22}{'A*':>10}{'improved':>11}{'reduction':>11}"
        if "paper" in row:
            hdr += f"   | paper:{'A*':>9}{'improved':>10}{'reduction':>11}"
        print(hdr)
        for k, label in ROWS:
            av = a[k] if a else None
            bv = b[k] if b else None
            line = f"  {label:<22}{_f(av):>10}{_f(bv):>11}{_pct(reduction(av, bv)):>11}"
            if "paper" in row:
                pp = row["paper"][k]
                line += f"   |      {_f(pp['astar']):>9}{_f(pp['improved']):>10}{_pct(pp['reduction']):>11}"
            print(line)
        print()
    r = out["random"]
    print(f"Mean over {r['n']} random {r['size']}x{r['size']} maps (densities {r['densities']}, both found):")
    print(f"  {'':<22}{'A*':>10}{'improved':>11}{'reduction':>11}")
    for k, label in ROWS:
        print(
            f"  {label:<22}{_f(r['astar'][k]):>10}{_f(r['improved'][k]):>11}"
            f"{_pct(reduction(r['astar'][k], r['improved'][k])):>11}"
        )
    print("\n  by density (nodes / length):")
    for d, v in r["by_density"].items():
        print(
            f"    {d:>5}: n={v['n']:>3}  A* {_f(v['astar']['expanded'])} / {_f(v['astar']['length'])}   "
            f"improved {_f(v['improved']['expanded'])} / {_f(v['improved']['length'])}"
        )
    print("\nAblation (improved A* with one mechanism off, same random maps):")
    print(f"  {'':<16}" + "".join(f"{label:>22}" for _, label in ROWS))
    for name, vals in out["ablation"].items():
        print(f"  {name:<16}" + "".join(f"{_f(vals[k]):>22}" for k, _ in ROWS))
