"""`trenchnav serve`: the browser dashboard (also what `trenchnav` alone runs)."""

from __future__ import annotations

import argparse
import errno
import socket
import sys
import time
from pathlib import Path

from planners.grid import MapError, empty_map
from planners.params import parse_assignments, with_overrides

NAME = "serve"
HELP = "Start the browser dashboard (viser) on the bundled default map and print its URL."

LOCAL_HOSTS = {"127.0.0.1", "localhost", "::1"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--map", type=Path, default=None, help="map file to open (default: maps/map1.yaml)")
    p.add_argument(
        "--host", default="127.0.0.1", help="address to bind (default 127.0.0.1: this machine only)"
    )
    p.add_argument("--port", type=int, default=8080, help="port (default 8080); a taken port is an error")
    p.add_argument(
        "--drafts",
        type=Path,
        default=None,
        help="directory of the autosaved draft (default $XDG_STATE_HOME/trenchnav)",
    )
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        metavar="KEY=VALUE",
        help="dashboard setting (history_steps, upload_limit_kb, debounce_ms, ...)",
    )


def check_port_free(host: str, port: int) -> None:
    """Raise UserError when host:port cannot be bound (viser would silently move to the next port)."""
    from app.errors import UserError

    if not (0 <= port <= 65535):
        raise UserError(f"--port: must be 0..65535, got {port}")
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    with socket.socket(family, socket.SOCK_STREAM) as s:
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            s.bind((host, port))
        except OSError as e:
            if e.errno == errno.EADDRINUSE:
                raise UserError(
                    f"--port: port {port} on {host} is already in use; pick another with --port"
                ) from None
            raise UserError(f"--host/--port: cannot bind {host}:{port}: {e.strerror or e}") from None


def default_map_path() -> Path | None:
    from app.dashboard.state import MAPS_DIR

    p = MAPS_DIR / "map1.yaml"
    return p if p.exists() else None


def run(args: argparse.Namespace) -> int:
    from app.dashboard.server import create_dashboard
    from app.dashboard.state import DashboardConfig, default_drafts_dir
    from planners import io

    config = with_overrides(DashboardConfig(), parse_assignments(args.sets))
    path = args.map or default_map_path()
    if path is not None:
        gm = io.load_map(path)
    else:
        gm = empty_map(20, 20, start=(1, 1), goal=(18, 18), name="empty")
    if args.host not in LOCAL_HOSTS:
        print(
            f"trenchnav serve: warning: binding {args.host}: the dashboard has no authentication; anyone who "
            "can reach this address can edit the map and files it saves",
            file=sys.stderr,
        )
    check_port_free(args.host, args.port)
    # The dashboard prepares the numba kernels itself (planners.warmup.Preparation): the map shows at once.
    server, dash = create_dashboard(
        gm,
        host=args.host,
        port=args.port,
        config=config,
        drafts_dir=args.drafts or default_drafts_dir(),
        source_path=Path(path) if path else None,
    )
    if args.port and server.get_port() != args.port:  # lost a race for the port
        server.stop()
        from app.errors import UserError

        raise UserError(
            f"--port: port {args.port} on {args.host} is already in use; pick another with --port"
        )
    shown = "127.0.0.1" if args.host in ("0.0.0.0", "") else args.host
    print(
        f"TrenchNav dashboard: http://{shown}:{server.get_port()}  (map: {gm.name}; Ctrl+C to stop)",
        flush=True,
    )
    if dash.state.draft_pending is not None:
        print(
            f"A draft from an earlier session is available: {dash.state.draft_pending} "
            "(restore it from the Map tab)",
            flush=True,
        )
    try:
        while True:
            time.sleep(3600)
    except KeyboardInterrupt:
        pass
    finally:
        dash.close()
        server.stop()
    return 0


__all__ = ["MapError", "add_arguments", "run"]
