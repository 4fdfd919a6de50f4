"""`trenchnav bench ui`: the dashboard's responsiveness, measured on a live server (no browser needed).

1. Edit to both paths redrawn: paint a free cell through `AppState.apply_tool` (what a click does) and wait until
   the dashboard has re-planned with traditional and improved A* and redrawn both paths and the table, on
   map2 (target < 100 ms) and on a 256x256 MovingAI map (target < 500 ms). The time includes the draft
   autosave, the debounce, the grid recolouring, both searches and the scene updates.
2. Playback: both fused runs on map2 played at 1x for `--seconds` (60 by default) by the 30 fps playback
   thread; counts frames that started more than one period late and the median frame cost.
3. `--sizes N ...` instead: site-sized random maps (issue 13 targets 1024², 2048² and 4096²: load <= 3 s, edit
   -> both paths redrawn <= 300 ms at 2048², server memory reported; a size above the loaders' limit,
   `InputLimits.max_cells`, is measured with the limit raised in the benchmark's process, and says so). Per size `--repeats` fresh processes with the
   map field cache (`planners.map_cache`) on and as many with it off, interleaved: the load (until the
   loaded map's paths are drawn and the client has received its last frame of the load), the edits (median
   over every edit of every process: `--size-edits` random free cells, how many of them left the traditional
   A*'s search unchanged so that it was reused, `planners.search_memo`, and as many cells of the traditional
   A*'s path, which both planners must search again), the bytes one websocket client receives and the process's peak RSS, and the
   off/on ratios measured in the same run; and, before and after the runs, whether the machine had a free
   core (`free_core_ratio`: an edit's planners run on threads, which gains only then) and its load average.
"""

from __future__ import annotations

import argparse
import json
import socket
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from app.paths import MAPS_DIR, MOVINGAI_DIR
from planners.limits import LIMITS

NAME = "ui"
HELP = "Dashboard latency: edit-to-paths-redrawn on map2 and a 256x256 map; 60 s of 30 fps playback."

BOSTON = MOVINGAI_DIR / "Boston_0_256.map"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--edits", type=int, default=30, help="edits per map (default 30)")
    p.add_argument("--seconds", type=float, default=60.0, help="playback duration in seconds (default 60)")
    p.add_argument("--big-map", type=Path, default=BOSTON, help="the 256x256 map (default Boston_0_256)")
    p.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        metavar="N",
        help="instead: load an NxN random map (0.05 m/cell) into a running dashboard per size, each in its own "
        "process; report load time, bytes sent to one websocket client, peak RSS and edit -> both paths "
        "redrawn, with the map field cache on and off (e.g. --sizes 1024 2048)",
    )
    p.add_argument("--repeats", type=int, default=3, help="with --sizes: processes per size and cache mode")
    p.add_argument("--size-edits", type=int, default=3, help="with --sizes: edits per process (default 3)")
    p.add_argument(
        "--no-compare-cache",
        dest="compare_cache",
        action="store_false",
        help="with --sizes: only the field cache on (default: on and off side by side)",
    )
    p.add_argument("--json", action="store_true")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def edit_latency(gm, edits: int, seed: int = 0) -> list[float]:
    from app.dashboard.server import create_dashboard
    from app.dashboard.state import Tool
    from planners.grid import Cell

    drafts = tempfile.TemporaryDirectory(prefix="trenchnav-bench-")  # autosave is part of an edit
    server, dash = create_dashboard(gm, port=_free_port(), drafts_dir=Path(drafts.name))
    try:
        drawn = threading.Event()
        target = {"v": -1}

        def on_drawn(version: int) -> None:
            if version >= target["v"]:
                drawn.set()

        dash.on_paths_drawn(on_drawn)
        dash.worker.wait_idle(120)  # the first plan (JIT compile) is not an edit
        rng = np.random.default_rng(seed)
        st = dash.state
        free = np.argwhere(st.gm.cells == Cell.FREE)
        out = []
        for k in range(edits + 2):
            y, x = free[rng.integers(len(free))]
            if (x, y) in (st.gm.start, st.gm.goal):
                continue
            drawn.clear()
            t0 = time.perf_counter()
            res = st.apply_tool(Tool.OBSTACLE, (int(x), int(y)))
            target["v"] = st.version
            if not res.changed:
                continue
            if not drawn.wait(30):
                raise RuntimeError("the dashboard did not redraw within 30 s")
            if k >= 2:  # two warm-up edits
                out.append((time.perf_counter() - t0) * 1e3)
            st.undo()  # keep the map as it was (its own redraw is awaited, not timed)
            drawn.clear()
            target["v"] = st.version
            drawn.wait(30)
        return out
    finally:
        dash.close()
        server.stop()
        drafts.cleanup()


def playback(gm, seconds: float) -> dict[str, float]:
    from app.dashboard.playback_view import FPS
    from app.dashboard.server import create_dashboard

    server, dash = create_dashboard(gm, port=_free_port())
    try:
        pb = dash.playback
        pb.run()
        end = time.monotonic() + 120
        while not pb.episodes and time.monotonic() < end:
            time.sleep(0.05)
        if not pb.episodes:
            raise RuntimeError("the fused simulations did not finish")
        with pb._lock:
            pb.clock.pause()
            pb.clock.seek(0.0)
            pb.clock.speed = 1.0
            pb.clock.duration = max(pb.clock.duration, seconds)
            pb.frame_times_ms.clear()
            pb.late_frames = 0
            pb.clock.play()
        time.sleep(seconds)
        with pb._lock:
            pb.clock.pause()
            frames = list(pb.frame_times_ms)
            late = pb.late_frames
        return {
            "seconds": seconds,
            "frames": len(frames),
            "expected_frames": seconds * FPS,
            "late_frames": late,
            "median_frame_ms": float(np.median(frames)) if frames else float("nan"),
            "p99_frame_ms": float(np.percentile(frames, 99)) if frames else float("nan"),
            "budget_ms": 1000.0 / FPS,
        }
    finally:
        dash.close()
        server.stop()


def large_map(n: int, cache: bool = True, edits: int = 3, redraw_timeout: float = 600.0) -> dict[str, float]:
    """One size, in this process (see `--sizes`): load an n x n random map (density 0.2, 0.05 m/cell) into a
    running dashboard with one websocket client, then `edits` edits (paint a free cell, wait until both paths
    are redrawn; undo, wait again, untimed). `cache` False turns the map-derived field cache
    (`planners.map_cache`) off, for the before/after ratio."""
    import resource

    import planners.grid as grid
    from app.dashboard.server import create_dashboard
    from app.dashboard.state import Tool
    from app.dashboard.wsclient import ViserWsClient
    from planners.grid import Cell, empty_map, random_map
    from planners.map_cache import CACHE

    CACHE.on = cache
    above_limit = n * n > grid.MAX_CELLS
    if above_limit:  # a map the loaders refuse (`InputLimits.max_cells`): measured with the limit raised here
        grid.MAX_CELLS = n * n
    drafts = tempfile.TemporaryDirectory(prefix="trenchnav-bench-")  # autosave is part of an edit
    server, dash = create_dashboard(
        empty_map(20, 20, start=(0, 0), goal=(19, 19)), port=_free_port(), drafts_dir=Path(drafts.name)
    )
    client = ViserWsClient(server.get_port())
    try:
        end = time.monotonic() + 30
        while not server.get_clients() and time.monotonic() < end:
            time.sleep(0.05)
        dash.worker.wait_idle(120)  # the first plan (kernels loading) is not the load
        client.quiet(0.5)
        gm = random_map(n, n, 0.2, 1, resolution=0.05)
        drawn = threading.Event()
        target = {"v": 0}
        dash.on_paths_drawn(lambda v: drawn.set() if v >= target["v"] else None)
        b0 = client.bytes_received
        t0 = time.perf_counter()
        drawn.clear()
        assert dash.state.load_map(gm).ok
        target["v"] = dash.state.version
        load_server = time.perf_counter() - t0
        if not drawn.wait(redraw_timeout):
            raise RuntimeError("the loaded map's paths were not drawn")
        load_paths = time.perf_counter() - t0
        client.quiet(1.0, timeout=600)
        load_bytes = client.bytes_received - b0
        # until the load's last frame arrived; `quiet` looks once a second, so its end minus the quiet second
        # (the figure before 25 Dec 2026, kept as load_poll_s) overstates the load by up to a second
        load_s = client.last_frame_at - t0
        load_poll_s = time.perf_counter() - t0 - 1.0
        rng = np.random.default_rng(n)
        free = np.argwhere(dash.state.gm.cells == Cell.FREE)
        # two kinds of edit: a random free cell (most are far from where the traditional A* searched, and
        # its search is reused, `planners.search_memo`), and a free cell on the traditional A*'s path (the
        # edit an operator makes to block a route: both planners search again)
        times: dict[str, list[float]] = {"random": [], "path": []}
        sent: list[float] = []
        reused: list[bool] = []

        def one_edit(x: int, y: int, kind: str) -> None:
            b1 = client.bytes_received
            drawn.clear()
            t1 = time.perf_counter()
            res = dash.state.apply_tool(Tool.OBSTACLE, (x, y))
            target["v"] = dash.state.version
            if not res.changed:
                return
            times[kind].append(time.perf_counter() - t1 if drawn.wait(redraw_timeout) else float("nan"))
            out = dash.planning.outcome
            base = out.results.get("astar") if out is not None else None
            if kind == "random":
                reused.append(bool(base is not None and base.metrics.get("search_reused")))
            client.quiet(0.3)
            sent.append(client.bytes_received - b1)
            drawn.clear()
            dash.state.undo()
            target["v"] = dash.state.version
            drawn.wait(redraw_timeout)

        for _ in range(edits):
            y, x = (int(v) for v in free[rng.integers(len(free))])
            one_edit(x, y, "random")
        for _ in range(edits):
            out = dash.planning.outcome
            base = out.results.get("astar") if out is not None else None
            if base is None or not base.found or len(base.raw_path) < 3:
                break
            cells = base.raw_path[1:-1]
            x, y = (int(v) for v in cells[rng.integers(len(cells))])
            one_edit(x, y, "path")
        client.quiet(0.3)
        return {
            "size": n,
            "cells": n * n,
            "cache": cache,
            "textured": bool(dash.textured),
            "above_limit": above_limit,
            "load_server_s": load_server,
            "load_s": max(load_s, load_paths),
            "load_poll_s": max(load_poll_s, load_paths),
            "load_paths_s": load_paths,
            "load_bytes": load_bytes,
            "edit_bytes": float(np.median(sent)) if sent else float("nan"),
            "edit_to_redraw_s": float(np.median(times["random"])) if times["random"] else float("nan"),
            "edit_times_s": times["random"],
            "path_edit_times_s": times["path"],
            "random_edits_reused": reused,
            "cache_counts": CACHE.counts(),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        }
    finally:
        client.close()
        dash.close()
        server.stop()
        drafts.cleanup()


def _median(xs: list[float]) -> float:
    return float(np.median(xs)) if xs else float("nan")


def _one(n: int, cache: bool, edits: int) -> dict | None:
    import subprocess
    import sys

    code = (
        "import json; from app.benches.ui import large_map; "
        f"print('ROW', json.dumps(large_map({int(n)}, cache={cache!r}, edits={int(edits)})))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=False)
    line = next((ln for ln in out.stdout.splitlines() if ln.startswith("ROW ")), None)
    if line is None:
        print(f"{n}x{n} (cache {'on' if cache else 'off'}): failed: {out.stderr.strip().splitlines()[-1:]}")
        return None
    return json.loads(line[4:])


def free_core_ratio(n: int = 1024, repeats: int = 3) -> float:
    """How long two traditional A* searches on an n x n random map take on two threads at once, over one
    alone (medians): about 1 with a free core, 2 or more when the machine's cores are busy. The planners of
    an edit run on threads (`app.dashboard.planning.run_planners`), which gains only with a free core, so
    the table says which case it was measured in."""
    import statistics

    from planners.grid import Cell, random_map
    from planners.search_kernel import run_search

    gm = random_map(n, n, 0.2, 1)
    blocked = gm.cells == Cell.OBSTACLE

    def search() -> None:
        run_search(blocked, gm.start, gm.goal, heuristic="euclidean", corner_nocut=False)

    search()
    one, two = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        search()
        one.append(time.perf_counter() - t0)
        threads = [threading.Thread(target=search) for _ in range(2)]
        t0 = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        two.append(time.perf_counter() - t0)
    return statistics.median(two) / statistics.median(one)


def _sizes(args: argparse.Namespace) -> int:
    """Per size, `--repeats` fresh processes with the field cache on and as many with it off, interleaved;
    medians over the processes (load) and over every edit (edit -> redraw)."""
    import os

    cores = free_core_ratio()
    summary = []
    for n in args.sizes:
        runs: dict[bool, list[dict]] = {True: [], False: []}
        for _ in range(args.repeats):
            for cache in (True, False) if args.compare_cache else (True,):
                r = _one(n, cache, args.size_edits)
                if r is not None:
                    runs[cache].append(r)
        row: dict = {"size": n}
        for cache, rs in runs.items():
            if not rs:
                continue
            tag = "on" if cache else "off"
            row[f"cache_{tag}"] = {
                "runs": len(rs),
                "textured": rs[0]["textured"],
                "above_limit": bool(rs[0].get("above_limit", False)),
                "load_s": float(np.median([r["load_s"] for r in rs])),
                "load_poll_s": float(np.median([r.get("load_poll_s", r["load_s"]) for r in rs])),
                "load_mb": float(np.median([r["load_bytes"] for r in rs])) / 1e6,
                "edit_s": float(np.median([t for r in rs for t in r["edit_times_s"]])),
                "edits": sum(len(r["edit_times_s"]) for r in rs),
                "path_edit_s": _median([t for r in rs for t in r.get("path_edit_times_s", [])]),
                "path_edits": sum(len(r.get("path_edit_times_s", [])) for r in rs),
                "reused": sum(sum(r.get("random_edits_reused", [])) for r in rs),
                "edit_kb": float(np.median([r["edit_bytes"] for r in rs])) / 1e3,
                "peak_rss_mib": float(max(r["peak_rss_mib"] for r in rs)),
                "cache_counts": rs[-1]["cache_counts"],
            }
        summary.append(row)
    cores_after = free_core_ratio()
    load = os.getloadavg()[0]
    if args.json:
        print(json.dumps({"sizes": summary, "two_searches_over_one": [cores, cores_after]}, indent=2))
        return 0
    print(
        f"Load average {load:.2f} on {os.cpu_count()} CPUs; two A* searches on two threads take "
        f"{cores:.2f}x / "
        f"{cores_after:.2f}x one (before / after the runs; ~1: a free core, >= 2: none, so the planners' "
        "threads cannot gain)"
    )
    print(
        "Large random maps (density 0.2, 0.05 m/cell) loaded into a running dashboard, one websocket client; "
        f"medians of {args.repeats} processes (load) and of all their edits (edit -> both paths redrawn)"
    )
    print(
        f"{'size':>11}{'cache':>6}{'drawn as':>9}{'load s':>8}{'poll s':>8}{'sent MB':>9}{'peak RSS MiB':>14}"
        f"{'edit->redraw s':>16}{'edits':>7}{'reused':>8}{'on path s':>11}{'edits':>7}{'edit sent kB':>14}"
    )
    above = []
    for row in summary:
        for tag in ("on", "off"):
            r = row.get(f"cache_{tag}")
            if r is None:
                continue
            if r["above_limit"] and row["size"] not in above:
                above.append(row["size"])
            print(
                f"{row['size']:>5}x{row['size']:<5}{tag:>6}{'tiles' if r['textured'] else 'mesh':>9}"
                f"{r['load_s']:>8.2f}{r['load_poll_s']:>8.2f}{r['load_mb']:>9.1f}"
                f"{r['peak_rss_mib']:>14.0f}{r['edit_s']:>16.3f}"
                f"{r['edits']:>7}{r['reused']:>8}{r['path_edit_s']:>11.3f}{r['path_edits']:>7}{r['edit_kb']:>14.0f}"
            )
    print(
        "(load s: until the client received the load's last frame; poll s: the figure before 25 Dec 2026, "
        "the end of a once-a-second quiet check minus a second, up to 1 s more; edit->redraw: a random free "
        "cell painted, of which `reused` left the traditional A*'s search unchanged (planners.search_memo); "
        "on path: a cell of the traditional A*'s path painted, both planners search again)"
    )
    if above:
        sizes = ", ".join(f"{n}x{n}" for n in above)
        print(
            f"({sizes}: above the loaders' limit of {LIMITS.max_cells} cells, `InputLimits.max_cells`; "
            "measured with the limit raised in the benchmark's process)"
        )
    print()
    print(f"{'size':>11}{'edit: off/on':>14}{'load: off/on':>14}{'edit target s':>15}{'load target s':>15}")
    for row in summary:
        on, off = row.get("cache_on"), row.get("cache_off")
        if on is None:
            continue
        ratio_e = f"{off['edit_s'] / on['edit_s']:.2f}" if off else "-"
        ratio_l = f"{off['load_s'] / on['load_s']:.2f}" if off else "-"
        target = "0.30" if row["size"] == 2048 else "-"
        print(f"{row['size']:>5}x{row['size']:<5}{ratio_e:>14}{ratio_l:>14}{target:>15}{3.0:>15.1f}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.sizes:
        return _sizes(args)
    from planners import io

    rows = []
    for label, path, target in (
        ("map2", MAPS_DIR / "map2.yaml", 100.0),
        (args.big_map.stem, args.big_map, 500.0),
    ):
        gm = io.load_map(path)
        lat = edit_latency(gm, args.edits)
        med = float(np.median(lat))
        rows.append(
            {
                "map": label,
                "size": f"{gm.width}x{gm.height}",
                "edits": len(lat),
                "median_ms": med,
                "p90_ms": float(np.percentile(lat, 90)),
                "target_ms": target,
                "median/target": med / target,
            }
        )
    pb = playback(io.load_map(MAPS_DIR / "map2.yaml"), args.seconds)
    if args.json:
        print(json.dumps({"edit_to_redraw": rows, "playback": pb}, indent=2))
        return 0
    print("Edit -> both paths redrawn (paint one cell; includes the debounce)")
    print(f"{'map':<16}{'size':>9}{'edits':>7}{'median ms':>11}{'p90 ms':>9}{'target':>8}{'med/target':>12}")
    for r in rows:
        print(
            f"{r['map']:<16}{r['size']:>9}{r['edits']:>7}{r['median_ms']:>11.1f}{r['p90_ms']:>9.1f}"
            f"{r['target_ms']:>8.0f}{r['median/target']:>12.2f}"
        )
    print()
    print(f"Playback of both fused runs on map2 at 1x, {pb['seconds']:.0f} s at 30 fps")
    print(
        f"  frames drawn {pb['frames']} of {pb['expected_frames']:.0f} expected; late frames {pb['late_frames']}"
    )
    print(
        f"  frame cost median {pb['median_frame_ms']:.2f} ms, p99 {pb['p99_frame_ms']:.2f} ms "
        f"(budget {pb['budget_ms']:.1f} ms; median/budget {pb['median_frame_ms'] / pb['budget_ms']:.2f})"
    )
    return 0
