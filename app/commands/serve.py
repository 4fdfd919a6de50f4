"""`trenchnav serve`: the browser dashboard (also what `trenchnav` alone runs)."""

from __future__ import annotations

import argparse
import errno
import secrets
import socket
import sys
import time
from pathlib import Path

from planners.grid import MapError, empty_map
from planners.param_route import apply_overrides, split_assignments
from planners.params import parse_assignments

NAME = "serve"
HELP = "Start the browser dashboard (viser) on the bundled default map and print its URL."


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
        "--workspace",
        type=Path,
        default=None,
        help="the one folder the page's 'Save as' writes into, created if missing "
        "(default $XDG_DATA_HOME/trenchnav or ~/.local/share/trenchnav)",
    )
    p.add_argument(
        "--set",
        dest="sets",
        action="append",
        metavar="KEY=VALUE",
        help="dashboard setting (history_steps, upload_limit_kb, debounce_ms, ...)",
    )
    p.add_argument(
        "--no-token",
        action="store_true",
        help="do not ask for the per-start access token (only with a loopback --host)",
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
    from app.paths import MAPS_DIR

    p = MAPS_DIR / "map1.yaml"
    return p if p.exists() else None


def run(args: argparse.Namespace) -> int:
    from app.dashboard.security import dashboard_url, is_loopback
    from app.dashboard.server import create_dashboard
    from app.dashboard.state import (
        DashboardConfig,
        default_drafts_dir,
        default_workspace_dir,
        prepare_workspace,
    )
    from app.dashboard.text import clip_name
    from app.errors import UserError
    from planners import io

    if args.no_token and not is_loopback(args.host):
        raise UserError(
            f"--no-token: allowed only with a loopback --host (127.0.0.1, localhost, ::1), not {args.host}"
        )
    groups = {"dashboard": DashboardConfig}
    config = apply_overrides(groups, split_assignments(parse_assignments(args.sets), groups, "dashboard"))[
        "dashboard"
    ]
    path = args.map or default_map_path()
    if path is not None:
        gm = io.load_map(path)
    else:
        gm = empty_map(20, 20, start=(1, 1), goal=(18, 18), name="empty")
    if not is_loopback(args.host):
        print(
            f"trenchnav serve: warning: binding {args.host}: anyone who can reach this address and has the "
            "URL with its token can edit the map and the files it saves; the connection is not encrypted "
            "(plain http), so use this on a trusted network only",
            file=sys.stderr,
        )
    try:
        workspace = prepare_workspace(args.workspace or default_workspace_dir())
    except OSError as e:
        raise UserError(
            f"--workspace: cannot use {args.workspace or default_workspace_dir()} as the workspace folder: "
            f"{e.strerror or e}"
        ) from None
    token = None if args.no_token else secrets.token_urlsafe(32)
    check_port_free(args.host, args.port)
    # The dashboard prepares the numba kernels itself (planners.warmup.Preparation): the map shows at once.
    server, dash = create_dashboard(
        gm,
        host=args.host,
        port=args.port,
        config=config,
        drafts_dir=args.drafts or default_drafts_dir(),
        source_path=Path(path) if path else None,
        workspace=workspace,
        token=token,
    )
    if args.port and server.get_port() != args.port:  # lost a race for the port
        server.stop()
        raise UserError(
            f"--port: port {args.port} on {args.host} is already in use; pick another with --port"
        )
    print(
        f"TrenchNav dashboard: {dashboard_url(args.host, server.get_port(), token)}  "
        f"(map: {clip_name(gm.name)}; Ctrl+C to stop)",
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
