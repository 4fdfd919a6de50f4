"""`trenchnav bench coldstart`: how long a user waits for the first result, with numba's cache warm and cold.

Every run is a fresh process (`sys.executable -m app.cli ...`); "cold" runs get an empty `NUMBA_CACHE_DIR`
(numba honours it), so nothing is read from, or written to, the real cache; "warm" runs use the real cache
after one `trenchnav warmup`. Medians over `--runs` runs (default 3).

(a) `trenchnav plan maps/map1.yaml`, whole-process wall time, warm (target <= 1.5 s).
(b) the same, cold.
(c) the dashboard (`trenchnav serve` in a subprocess): a plain websocket client (viser's wire protocol, no
    browser: the times are when the server has *sent* the scene, not when a browser has rendered it)
    connects as soon as the server prints its URL; "map visible" = the client has received the map's grid
    mesh (target <= 2 s, cold), "first paths" = it has received both the traditional and the improved A*
    final paths (target <= 1 s, warm). "server up" is the process start to the URL line.
(d) the warm-up jobs' times on a cold cache (`trenchnav warmup --json`), longest first.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import socket
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

NAME = "coldstart"
HELP = "Time to the first plan and the dashboard's first view, with numba's cache warm and cold."

ROOT = Path(__file__).resolve().parents[2]
MAP1 = ROOT / "maps" / "map1.yaml"
TARGETS = {"plan_warm": 1.5, "dash_map_cold": 2.0, "dash_paths_warm": 1.0}
PATH_NODES = ("/paths/astar/final", "/paths/improved/final")
GRID_NODE = "/map/grid"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--runs", type=int, default=3, help="runs per measurement (default 3); medians are shown")
    p.add_argument("--json", action="store_true")


def _cli(*args: str) -> list[str]:
    return [sys.executable, "-m", "app.cli", *args]


def _env(cache: str | None) -> dict[str, str]:
    env = dict(os.environ)
    env.pop("NUMBA_CACHE_DIR", None)
    if cache is not None:
        env["NUMBA_CACHE_DIR"] = cache
    return env


def _wall(cmd: list[str], env: dict[str, str]) -> float:
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=900)
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd[2:])} failed: {r.stderr.strip().splitlines()[-1:]}")
    return dt


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _decode(frame: bytes) -> list[dict]:
    """One viser websocket frame -> its messages (see viser.infra._infra._message_producer)."""
    import msgspec
    import zstandard

    n_inner = int.from_bytes(frame[0:8], "little")
    n_comp = int.from_bytes(frame[8:16], "little")
    inner = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + n_comp], max_output_size=n_inner)
    return list(msgspec.msgpack.decode(inner).get("messages", ()))


def dashboard_once(cache: str | None, timeout: float = 300.0) -> dict[str, float]:
    """Start `trenchnav serve` in a subprocess, connect a websocket client when it is up, and time it."""
    import viser
    from websockets.sync.client import connect

    port = _free_port()
    drafts = tempfile.TemporaryDirectory(prefix="trenchnav-coldstart-drafts-")
    t_start = time.perf_counter()
    proc = subprocess.Popen(
        _cli(
            "serve",
            "--port",
            str(port),
            "--drafts",
            drafts.name,
            "--workspace",
            drafts.name,
            "--map",
            str(MAP1),
        ),
        cwd=ROOT,
        env=_env(cache),
        stdout=subprocess.PIPE,
        stderr=subprocess.DEVNULL,
        text=True,
    )
    try:
        assert proc.stdout is not None
        for line in proc.stdout:  # the URL line is printed once the dashboard is built
            if "TrenchNav dashboard:" in line:
                break
        else:
            raise RuntimeError("trenchnav serve exited before printing its URL")
        t_up = time.perf_counter()
        # Connect as the printed URL's page does: its token, and the dashboard's own Origin.
        token = re.search(r"[?&]token=([\w-]+)", line)
        query = f"/?token={token[1]}" if token else "/"
        seen: dict[str, float] = {}
        with connect(
            f"ws://127.0.0.1:{port}{query}",
            origin=f"http://127.0.0.1:{port}",  # type: ignore[arg-type]
            subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
            max_size=None,
        ) as ws:
            t_conn = time.perf_counter()
            end = t_conn + timeout
            while not all(n in seen for n in (GRID_NODE, *PATH_NODES)):
                left = end - time.perf_counter()
                if left <= 0:
                    raise RuntimeError(f"no first paths within {timeout:.0f} s (seen: {sorted(seen)})")
                frame = ws.recv(timeout=left)
                now = time.perf_counter()
                if isinstance(frame, str):
                    continue
                for m in _decode(frame):
                    name = m.get("name")
                    if isinstance(name, str) and name not in seen:
                        seen[name] = now
        return {
            "server_up_s": t_up - t_start,
            "map_s": seen[GRID_NODE] - t_conn,
            "paths_s": max(seen[n] for n in PATH_NODES) - t_conn,
        }
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
        drafts.cleanup()


def _median(xs: list[float]) -> float:
    return float(statistics.median(xs))


def run(args: argparse.Namespace) -> int:
    n = max(1, int(args.runs))
    plan_cmd = _cli("plan", str(MAP1))
    warm_env = _env(None)
    _wall(_cli("warmup"), warm_env)  # make the real cache warm (quick when it already is)
    out: dict = {"runs": n}

    out["plan_warm"] = [_wall(plan_cmd, warm_env) for _ in range(n)]
    cold = []
    for _ in range(n):
        with tempfile.TemporaryDirectory(prefix="trenchnav-numba-") as d:
            cold.append(_wall(plan_cmd, _env(d)))
    out["plan_cold"] = cold

    out["dash_warm"] = [dashboard_once(None) for _ in range(n)]
    dash_cold = []
    for _ in range(n):
        with tempfile.TemporaryDirectory(prefix="trenchnav-numba-") as d:
            dash_cold.append(dashboard_once(d))
    out["dash_cold"] = dash_cold

    with tempfile.TemporaryDirectory(prefix="trenchnav-numba-") as d:
        r = subprocess.run(
            _cli("warmup", "--json"), cwd=ROOT, env=_env(d), capture_output=True, text=True, timeout=900
        )
    if r.returncode != 0:
        raise RuntimeError(f"warmup --json failed: {r.stderr.strip()[-300:]}")
    wj = json.loads(r.stdout)
    out["jobs_cold"] = sorted(wj["jobs"], key=lambda j: -j["seconds"])
    out["warmup_cold_summary"] = wj["summary"]

    def med(key: str, field: str) -> float:
        return _median([x[field] for x in out[key]])

    rows = [
        ("(a) plan map1, warm cache: process wall", _median(out["plan_warm"]), TARGETS["plan_warm"]),
        ("(b) plan map1, cold cache: process wall", _median(out["plan_cold"]), None),
        ("(c) dashboard warm: server up (process start to URL)", med("dash_warm", "server_up_s"), None),
        ("(c) dashboard warm: connect to map sent", med("dash_warm", "map_s"), None),
        (
            "(c) dashboard warm: connect to first paths sent",
            med("dash_warm", "paths_s"),
            TARGETS["dash_paths_warm"],
        ),
        ("(c) dashboard cold: server up (process start to URL)", med("dash_cold", "server_up_s"), None),
        ("(c) dashboard cold: connect to map sent", med("dash_cold", "map_s"), TARGETS["dash_map_cold"]),
        ("(c) dashboard cold: connect to first paths sent", med("dash_cold", "paths_s"), None),
    ]
    out["table"] = [
        {"what": w, "median_s": round(v, 3), "target_s": t, "met": None if t is None else v <= t}
        for w, v, t in rows
    ]
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"Cold start (medians over {n} run(s); websocket client, no browser)")
    print(f"{'measurement':<56} {'median':>9} {'target':>8}  met")
    for w, v, t in rows:
        tt = f"<= {t:g} s" if t is not None else ""
        met = "" if t is None else ("yes" if v <= t else "NO")
        print(f"{w:<56} {v:7.2f} s {tt:>8}  {met}")
    print()
    print(f"(d) warm-up jobs on a cold cache, longest first ({out['warmup_cold_summary']}):")
    for j in out["jobs_cold"]:
        fv = " (first view)" if j["first_view"] else ""
        print(f"  {j['name']:<11} {j['seconds']:6.2f} s  {j['compiled']:2d} kernel(s) compiled{fv}")
    return 0
