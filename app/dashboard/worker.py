"""`LatestWorker`: a debounced background thread that computes only the latest request.

`submit(key, request)` replaces any request still waiting; the worker waits until no new request has arrived
for the debounce interval, computes, and delivers the result only if no newer request was submitted meanwhile
(a stale result is dropped, never drawn). The dashboard's key is the `AppState.version` the request was made
from (or a request counter).
"""

from __future__ import annotations

import sys
import threading
import time
import traceback
from collections.abc import Callable
from typing import Generic, TypeVar

Req = TypeVar("Req")
Res = TypeVar("Res")


class LatestWorker(Generic[Req, Res]):
    """A single background thread that computes only the latest request (see module docstring)."""

    def __init__(
        self,
        compute: Callable[[Req], Res],
        deliver: Callable[[int, Res], None],
        *,
        debounce_s: float = 0.025,
        name: str = "worker",
    ):
        self._compute, self._deliver, self.debounce_s = compute, deliver, debounce_s
        self._cond = threading.Condition()
        self._pending: tuple[int, Req] | None = None
        self._latest_key: int | None = None
        self._last_submit = 0.0
        self._busy = False
        self._stop = False
        self.dropped = 0  # results computed but dropped as stale
        self.delivered = 0
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, key: int, request: Req) -> None:
        with self._cond:
            self._pending = (key, request)
            self._latest_key = key
            self._last_submit = time.monotonic()
            self._cond.notify_all()

    def is_stale(self, key: int) -> bool:
        with self._cond:
            return self._latest_key is not None and key != self._latest_key

    def _run(self) -> None:
        while True:
            with self._cond:
                while self._pending is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                # Debounce: wait until no request has arrived for debounce_s.
                while not self._stop:
                    quiet = time.monotonic() - self._last_submit
                    if quiet >= self.debounce_s:
                        break
                    self._cond.wait(self.debounce_s - quiet)
                if self._stop:
                    return
                key, req = self._pending  # type: ignore[misc]
                self._pending = None
                self._busy = True
            try:
                res = self._compute(req)
            except Exception:  # a bug in compute must not kill the worker
                traceback.print_exc(file=sys.stderr)
                with self._cond:
                    self._busy = False
                    self._cond.notify_all()
                continue
            with self._cond:
                stale = key != self._latest_key
                if stale:
                    self.dropped += 1
            if not stale:
                try:
                    self._deliver(key, res)
                except Exception:
                    traceback.print_exc(file=sys.stderr)
                with self._cond:
                    self.delivered += 1
            with self._cond:
                self._busy = False
                self._cond.notify_all()

    def wait_idle(self, timeout: float = 30.0) -> bool:
        """Block until nothing is pending or running (tests and benchmarks)."""
        end = time.monotonic() + timeout
        with self._cond:
            while self._pending is not None or self._busy:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._cond.wait(left)
        return True

    def stop(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify_all()
        self._thread.join(timeout=5)
