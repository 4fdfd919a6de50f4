"""A pool of forked worker processes with a per-call budget, for benches that must be able to stop a run.

`run_pool(tasks, fn, ...)` runs ``fn(task)`` for every task in one of ``jobs`` forked workers (each a
`Worker`: a process that serves calls over a pipe). A call that runs past its timeout is stopped (the
process is killed; the next call forks a fresh one) and reported as ``None``; an exception in ``fn``
becomes ``{"error": "Type: message"}``; a worker that dies becomes ``{"error": "the worker process died
..."}``. The workers fork, so ``fn`` and what it reads need no pickling (the tasks and results do).
"""

from __future__ import annotations

import multiprocessing as mp
import threading
from collections.abc import Callable, Sequence
from typing import Any

Result = dict[str, Any]


def _serve(conn: Any, fn: Callable[[Any], Result]) -> None:
    while True:
        try:
            task = conn.recv()
        except EOFError:
            return
        if task is None:
            return
        try:
            res = fn(task)
        except Exception as e:
            res = {"error": f"{type(e).__name__}: {e}"}
        conn.send(res)


class Worker:
    """One forked worker process; `run` returns None when the task ran past its timeout (then the process
    is killed and the next task forks a fresh one)."""

    def __init__(self, fn: Callable[[Any], Result], ctx: Any = None):
        self.fn = fn
        self.ctx = mp.get_context("fork") if ctx is None else ctx
        self.proc: Any = None
        self.conn: Any = None

    def _start(self) -> None:
        parent, child = self.ctx.Pipe()
        self.proc = self.ctx.Process(target=_serve, args=(child, self.fn), daemon=True)
        self.proc.start()
        child.close()
        self.conn = parent

    def _kill(self) -> None:
        if self.proc is not None:
            self.proc.kill()
            self.proc.join()
            self.conn.close()
        self.proc = self.conn = None

    def run(self, task: Any, timeout: float) -> Result | None:
        if self.proc is None or not self.proc.is_alive():
            self._start()
        self.conn.send(task)
        if self.conn.poll(timeout):
            try:
                return self.conn.recv()
            except EOFError:
                self.proc.join(timeout=5)  # the exit code is known once the process is reaped
                code = self.proc.exitcode
                self._kill()
                return {"error": f"the worker process died (exit code {code})"}
        self._kill()
        return None

    def close(self) -> None:
        if self.proc is not None:
            try:
                self.conn.send(None)
                self.proc.join(timeout=5)
            except (OSError, BrokenPipeError):
                pass
            if self.proc.is_alive():
                self.proc.kill()
                self.proc.join()
            self.conn.close()
        self.proc = self.conn = None


def run_pool(
    tasks: Sequence[Any],
    fn: Callable[[Any], Result],
    jobs: int,
    timeout: Callable[[Any], float],
    skip: Callable[[Any], Result | None] = lambda task: None,
    done: Callable[[Any, Result | None], Result] | None = None,
) -> list[Result | None]:
    """Run ``fn(task)`` for every task, in order, in ``jobs`` forked workers; one result per task.

    ``timeout(task)``: seconds the call may take. ``skip(task)``, asked when a task's turn comes: a result
    to store instead of running it, or None to run it. ``done(task, res)`` (res None: stopped at the
    timeout) returns the result to store. `skip` and `done` run under one lock, in the main process, so
    they may share state (e.g. which planners went over their budget). A task never reached stays None.
    """
    results: list[Result | None] = [None] * len(tasks)
    lock = threading.Lock()
    pending = iter(enumerate(tasks))
    ctx = mp.get_context("fork")

    def take() -> tuple[int, Any] | None:
        with lock:
            for i, t in pending:
                r = skip(t)
                if r is not None:
                    results[i] = r
                    continue
                return i, t
            return None

    def work() -> None:
        worker = Worker(fn, ctx)
        try:
            while (item := take()) is not None:
                i, t = item
                res = worker.run(t, timeout(t))
                with lock:
                    results[i] = res if done is None else done(t, res)
        finally:
            worker.close()

    threads = [threading.Thread(target=work, daemon=True) for _ in range(max(1, jobs))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    return results
