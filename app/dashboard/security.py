"""Who may talk to the dashboard: the Host, the Origin and a per-start token, checked on every HTTP request and
websocket handshake of viser's server (what Jupyter does; viser itself accepts any Host and any Origin).

- **Host.** Only the server's own names are accepted: 127.0.0.1, localhost and ::1, the ``--host`` given, the
  address the request arrived on, and (for a 0.0.0.0 / :: bind) this machine's host names, each with the
  server's port. Anything else (``evil.example:PORT``, a DNS-rebinding name) gets 403 and a one-line text.
- **Origin.** A websocket upgrade is accepted only from the dashboard's own page: the Origin's host:port must
  be the request's Host. A request without Origin (not a browser) is accepted only with a valid token.
- **Token.** With a token (``trenchnav serve`` makes one per start with `secrets.token_urlsafe`), every
  request must carry it, as ``?token=…`` in the URL printed at start or as the cookie
  ``trenchnav-token-PORT`` (HttpOnly, SameSite=Strict) that the first such response sets, so that reloads,
  the page's assets and its websocket (same origin, the browser sends the cookie) work. Without it: 403 and
  no state (the websocket handshake is refused before any message is sent).
- **Framing.** Every HTTP response carries ``Content-Security-Policy: frame-ancestors 'none'`` and
  ``X-Frame-Options: DENY`` (and ``Referrer-Policy: no-referrer``, so the token in the URL is never sent on).

The hook. viser 1.1.1's websocket server (`viser.infra._infra.WebsockServer._background_worker`) calls
``websockets.asyncio.server.serve(ws_handler, host, port, process_request=viser_http_server, ...)`` in its
own thread while `viser.ViserServer(...)` is being constructed. `start_viser_server` replaces that one
function for the duration of the constructor (under a lock) by `_hooked_serve`, which wraps viser's
``process_request`` with `AccessPolicy.check` and adds a ``process_response`` that sets the headers; every
other argument is passed through unchanged, and a serve call whose handler is not viser's is not touched.
This depends on viser's internals, so pyproject.toml pins ``viser==1.1.1`` and `start_viser_server` refuses
to start (a clear RuntimeError) on another version or when the hook was not called.
"""

from __future__ import annotations

import contextlib
import hmac
import io
import ipaddress
import socket
import threading
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import parse_qs, urlsplit

#: The viser version whose internals the hook was written against (pinned in pyproject.toml).
VISER_VERSION = "1.1.1"
#: The qualified name of viser's websocket handler function that the hook recognises.
VISER_WS_HANDLER = "WebsockServer._background_worker.<locals>.ws_handler"

LOOPBACK_NAMES = ("127.0.0.1", "localhost", "::1")
WILDCARD_HOSTS = ("0.0.0.0", "::", "")
COOKIE_PREFIX = "trenchnav-token-"
TOKEN_PARAM = "token"
#: Headers on every HTTP response (the websocket's 101 and every refusal included).
SECURITY_HEADERS = {
    "Content-Security-Policy": "frame-ancestors 'none'",
    "X-Frame-Options": "DENY",
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
}


# ------------------------------------------------------------------------------------------ addresses
def _ip(host: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(host.strip("[]").split("%", 1)[0])
    except ValueError:
        return None


def is_loopback(host: str) -> bool:
    """True for a name or address that only this machine can reach (127.0.0.0/8, ::1, localhost)."""
    if host.strip("[]").lower() in LOOPBACK_NAMES:
        return True
    ip = _ip(host)
    return ip is not None and ip.is_loopback


def url_host(host: str) -> str:
    """`host` as it goes into a URL: an IPv6 address in brackets (``[::1]``), anything else as is."""
    h = host.strip("[]")
    ip = _ip(h)
    return f"[{h}]" if ip is not None and ip.version == 6 else h


def dashboard_url(host: str, port: int, token: str | None = None) -> str:
    """The URL to open for a server bound to host:port (a wildcard bind is shown as its loopback address)."""
    shown = {"0.0.0.0": "127.0.0.1", "": "127.0.0.1", "::": "::1"}.get(host, host)
    query = f"?{TOKEN_PARAM}={token}" if token else ""
    return f"http://{url_host(shown)}:{port}/{query}"


def _norm_host(h: str) -> str:
    h = h.strip().strip("[]").lower().rstrip(".")
    ip = _ip(h)
    return str(ip) if ip is not None else h


def _split_hostport(value: str) -> tuple[str, int | None] | None:
    """('host', port) of a Host header or an Origin's netloc; None when it is not a plain host[:port]."""
    if not value or any(c in value for c in "@/\\?# \t") or value != value.strip():
        return None
    try:
        parts = urlsplit("//" + value)
        port = parts.port
    except ValueError:
        return None
    if parts.hostname is None:
        return None
    return _norm_host(parts.hostname), port


# ------------------------------------------------------------------------------------------ the policy
@dataclass(frozen=True)
class AccessPolicy:
    """What the server accepts. `allowed_hosts`: host names (normalised, no port) a Host header may name,
    besides the address the request arrived on; `token`: required on every request when not None;
    `enabled`: False turns every check and header off (nothing in TrenchNav does that)."""

    allowed_hosts: frozenset[str] = field(default_factory=lambda: frozenset(LOOPBACK_NAMES))
    token: str | None = None
    enabled: bool = True

    @classmethod
    def for_bind(cls, host: str, token: str | None = None, extra_hosts: Iterable[str] = ()) -> AccessPolicy:
        names = set(LOOPBACK_NAMES) | {_norm_host(h) for h in extra_hosts}
        if host in WILDCARD_HOSTS:
            for name in (socket.gethostname(), socket.getfqdn()):
                if name:
                    names.add(_norm_host(name))
        else:
            names.add(_norm_host(host))
        return cls(allowed_hosts=frozenset(names), token=token)

    # ------------------------------------------------------------------ request checks
    def cookie_name(self, port: int) -> str:
        return f"{COOKIE_PREFIX}{port}"

    def _token_ok(self, candidate: str | None) -> bool:
        return (
            self.token is not None
            and candidate is not None
            and hmac.compare_digest(candidate.encode("utf-8", "replace"), self.token.encode())
        )

    def query_token_ok(self, path: str) -> bool:
        """True when the request's URL carries the valid token (`?token=…`)."""
        query = path.partition("?")[2]
        return any(self._token_ok(v) for v in parse_qs(query).get(TOKEN_PARAM, []))

    def cookie_token_ok(self, cookie_headers: list[str], port: int) -> bool:
        name = self.cookie_name(port)
        for header in cookie_headers:
            for part in header.split(";"):
                k, sep, v = part.strip().partition("=")
                if sep and k == name and self._token_ok(v.strip().strip('"')):
                    return True
        return False

    def check(self, path: str, headers: Any, local_address: tuple | None) -> str | None:
        """None when the request may go on, else the one-line reason it is refused (sent with 403).

        `headers` has websockets' ``get_all``; `local_address` is the socket's own (address, port, ...)."""
        if not self.enabled:
            return None
        local_ip = _norm_host(str(local_address[0])) if local_address else ""
        local_port = int(local_address[1]) if local_address else None
        hosts = headers.get_all("Host")
        if len(hosts) != 1:
            return "a request needs exactly one Host header"
        hp = _split_hostport(hosts[0])
        if hp is None:
            return f"Host {hosts[0][:100]!r} is not a host name"
        name, port = hp
        if (port if port is not None else 80) != local_port or (
            name not in self.allowed_hosts and name != local_ip
        ):
            return f"Host {hosts[0][:100]!r} is not this dashboard's address"
        token_ok = self.token is not None and (
            self.query_token_ok(path) or self.cookie_token_ok(headers.get_all("Cookie"), local_port or 0)
        )
        upgrade = any(v.lower() == "websocket" for v in headers.get_all("Upgrade"))
        if upgrade:
            origins = headers.get_all("Origin")
            if not origins:
                if not token_ok:
                    return "a websocket without Origin needs the token"
            elif len(origins) != 1 or not _same_origin(origins[0], hosts[0]):
                return f"Origin {origins[0][:100]!r} is not this dashboard's page"
        if self.token is not None and not token_ok:
            return "open the URL that `trenchnav serve` printed (it carries ?token=…)"
        return None


def _same_origin(origin: str, host: str) -> bool:
    try:
        o = urlsplit(origin)
    except ValueError:
        return False
    if o.scheme not in ("http", "https") or o.path or o.query or o.fragment:
        return False
    a, b = _split_hostport(o.netloc), _split_hostport(host)
    if a is None or b is None:
        return False
    default = 443 if o.scheme == "https" else 80
    return a[0] == b[0] and (a[1] or default) == (b[1] or default)


# ------------------------------------------------------------------------------------------ the hook
def _wrap_process_request(policy: AccessPolicy, inner: Callable[..., Any] | None) -> Callable[..., Any]:
    def process_request(connection: Any, request: Any) -> Any:
        reason = policy.check(request.path, request.headers, connection.local_address)
        if reason is not None:
            return connection.respond(403, f"403 Forbidden: {reason}\n")
        return inner(connection, request) if inner is not None else None

    return process_request


def _wrap_process_response(policy: AccessPolicy, inner: Callable[..., Any] | None) -> Callable[..., Any]:
    def process_response(connection: Any, request: Any, response: Any) -> Any:
        if inner is not None:
            replaced = inner(connection, request, response)
            if replaced is not None:
                response = replaced
        if not policy.enabled:
            return response
        for k, v in SECURITY_HEADERS.items():
            if k in response.headers:
                del response.headers[k]
            response.headers[k] = v
        if policy.token is not None and response.status_code < 400 and policy.query_token_ok(request.path):
            port = connection.local_address[1]
            response.headers["Set-Cookie"] = (
                f"{policy.cookie_name(port)}={policy.token}; Path=/; HttpOnly; SameSite=Strict"
            )
        return response

    return process_response


_HOOK_LOCK = threading.Lock()


class ViserVersionError(RuntimeError):
    pass


def check_viser_version() -> None:
    """Raise unless the installed viser is the one the hook was written against."""
    import viser

    if viser.__version__ != VISER_VERSION:
        raise ViserVersionError(
            f"app/dashboard/security.py hooks into viser {VISER_VERSION}'s server internals, but viser "
            f"{viser.__version__} is installed: install viser=={VISER_VERSION} (pinned in pyproject.toml) or "
            "re-check the hook against the new version"
        )


def start_viser_server(policy: AccessPolicy, **kwargs: Any) -> Any:
    """`viser.ViserServer(**kwargs)` with `policy` enforced on its HTTP and websocket requests."""
    import viser
    import websockets.asyncio.server as wss

    check_viser_version()
    hooked: list[tuple[Any, Any]] = []
    with _HOOK_LOCK:
        original = wss.serve

        def _hooked_serve(handler: Any, *args: Any, **kw: Any) -> Any:
            if getattr(handler, "__qualname__", "") == VISER_WS_HANDLER:
                kw["process_request"] = _wrap_process_request(policy, kw.get("process_request"))
                kw["process_response"] = _wrap_process_response(policy, kw.get("process_response"))
                hooked.append((kw["process_request"], kw["process_response"]))
            return original(handler, *args, **kw)

        wss.serve = _hooked_serve  # type: ignore[assignment]
        try:
            # viser prints a banner with its own URL, which has no token (and shows ::1 without brackets):
            # not shown; the caller prints the URL to open (`dashboard_url`).
            with contextlib.redirect_stdout(io.StringIO()):
                server = viser.ViserServer(**kwargs)
        finally:
            wss.serve = original  # type: ignore[assignment]
    if not hooked:
        server.stop()
        raise RuntimeError(
            f"the dashboard's access checks were not installed: viser {viser.__version__} did not start its "
            "server through websockets.asyncio.server.serve (see app/dashboard/security.py)"
        )
    return server


__all__ = [
    "SECURITY_HEADERS",
    "VISER_VERSION",
    "AccessPolicy",
    "ViserVersionError",
    "check_viser_version",
    "dashboard_url",
    "is_loopback",
    "start_viser_server",
    "url_host",
]
