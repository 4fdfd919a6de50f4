"""Small helpers the server-level tests share: a free loopback port, a bounded wait, and the events viser
delivers to the dashboard's handlers (a client, a click, a drag), as plain stand-ins."""

from __future__ import annotations

import socket
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


def free_port() -> int:
    """A TCP port on 127.0.0.1 that nothing listens on now (the dashboard refuses a taken port)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(pred: Callable[[], object], timeout: float = 60.0, what: str = "condition") -> None:
    """Poll `pred` every 20 ms until it is true; fail naming `what` after `timeout` seconds."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return
        time.sleep(0.02)
    raise AssertionError(f"timed out waiting for {what}")


@dataclass
class FakeCamera:
    position: tuple[float, float, float]


@dataclass
class FakeClient:
    """A viser client as the handlers use it: its camera, its id, and the notifications it was sent."""

    camera: FakeCamera | None = None
    notes: list[str] = field(default_factory=list)
    client_id: int = 0

    def add_notification(self, title: str, body: str, **_: Any) -> None:
        self.notes.append(body)


@dataclass
class Click:
    """A scene click: a ray, and the batched-mesh instance (None, as viser may send it)."""

    ray_origin: tuple[float, float, float]
    ray_direction: tuple[float, float, float]
    instance_index: int | None
    client: Any


@dataclass
class Drag:
    phase: str
    start_position: tuple[float, float, float]
    end_position: tuple[float, float, float]
    instance_index: int | None
    client: Any
