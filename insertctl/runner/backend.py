"""Backends run `EpisodeTask`s on long-lived workers and yield results as they finish (in any
order; the stage orders them by episode id).

Every backend is a pool of worker slots behind one scheduler (`schedule`): a slot runs one
episode at a time, so the scheduler always knows which episode a lost worker was running. An
episode's numbers depend only on its task and the recipe (the world is rebuilt at each reset),
so re-running it in a fresh worker gives the same record, and a result is yielded once.

- `LocalBackend`: local `spawn` processes, one pybullet client each, or this process for one.
- `RayBackend` (insertctl.runner.ray_backend): Ray actors on a cluster or a local instance.
"""

from __future__ import annotations

import os
import signal
import sys
from collections import Counter, deque
from collections.abc import Iterator
from typing import Any, Protocol

from insertctl.episodes.task import EpisodeTask
from insertctl.errors import RunFailure
from insertctl.runner.worker import Worker, WorkerSpec, serve, serve_one

Result = tuple[EpisodeTask, dict, list[dict]]
# what a slot reports: ("done", Result) | ("error", (message, traceback)) |
# ("start_failed", (message, traceback)) | ("lost", message)
Event = tuple[Any, str, Any]

RESUME_HINT = "finished episodes are kept, use --resume"


class Pool(Protocol):
    """Worker slots of one stage. `wait` blocks until at least one busy slot reports."""

    lost_retries: int  # re-runs allowed after a lost worker even with --retries 0

    def start(self, n: int) -> list[Any]: ...
    def submit(self, slot: Any, task: EpisodeTask) -> None: ...
    def wait(self, busy: list[Any]) -> list[Event]: ...
    def replace(self, slot: Any) -> Any | None: ...
    def close(self, abort: bool = False) -> None: ...


class Backend(Protocol):
    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]) -> Iterator[Result]: ...
    def describe(self) -> dict: ...
    def close(self) -> None: ...


def episode_name(task: EpisodeTask) -> str:
    return f"{task.stage} episode {task.episode_id} ({task.object_name})"


def schedule(pool: Pool, workers: int, tasks: list[EpisodeTask], retries: int) -> Iterator[Result]:
    """Hand tasks to idle slots; on a failed or lost episode, re-run it in a fresh worker while
    its budget lasts (``retries`` for errors, at least ``pool.lost_retries`` for lost workers),
    else fail naming the episode."""
    pending = deque(tasks)
    tries: Counter[int] = Counter()
    busy: dict[Any, EpisodeTask] = {}
    finished = False
    try:
        idle = pool.start(min(workers, len(tasks)))
        while pending or busy:
            if not idle and not busy:
                raise RunFailure(f"no worker is left to run on; {RESUME_HINT}")
            while idle and pending:
                slot, task = idle.pop(), pending.popleft()
                pool.submit(slot, task)
                busy[slot] = task
            # finished episodes first: a failure in the same batch must not drop them
            events = sorted(pool.wait(list(busy)), key=lambda e: e[1] != "done")
            for slot, kind, payload in events:
                task = busy.pop(slot)
                if kind == "done":
                    idle.append(slot)
                    yield payload
                    continue
                if kind == "start_failed":
                    raise RunFailure(f"worker could not start: {payload[0]}", detail=payload[1])
                message, detail = payload if kind == "error" else (payload, None)
                tries[task.episode_id] += 1
                budget = retries if kind == "error" else max(retries, pool.lost_retries)
                if tries[task.episode_id] > budget:
                    hint = f" (after {budget} re-runs)" if budget else ""
                    raise RunFailure(
                        f"{episode_name(task)}: {message}{hint}; {RESUME_HINT}", detail=detail
                    )
                print(
                    f"{episode_name(task)}: {message}; re-running it in a fresh worker "
                    f"({tries[task.episode_id]} of {budget})",
                    file=sys.stderr,
                )
                pending.appendleft(task)
                fresh = pool.replace(slot)
                if fresh is not None:  # None: no room for another worker (Ray: no free CPU)
                    idle.append(fresh)
        finished = True
    finally:
        pool.close(abort=not finished)


# ---- in this process ---------------------------------------------------------------------
class _InlinePool:
    """One slot in this process; `wait` runs the submitted episode."""

    lost_retries = 0

    def __init__(self, spec: WorkerSpec) -> None:
        self.spec = spec
        self.worker: Worker | None = None
        self.start_error: tuple[str, str] | None = None
        self.task: EpisodeTask | None = None

    def _build(self) -> None:
        self.close()
        self.worker, self.start_error = Worker.build(self.spec)

    def start(self, n: int) -> list[Any]:
        self._build()
        return [0]

    def submit(self, slot: Any, task: EpisodeTask) -> None:
        self.task = task

    def wait(self, busy: list[Any]) -> list[Event]:
        return [(0, *serve_one(self.worker, self.start_error, self.task))]

    def replace(self, slot: Any) -> Any:
        self._build()
        return 0

    def close(self, abort: bool = False) -> None:
        if self.worker is not None:
            self.worker.close()
            self.worker = None


# ---- local processes ---------------------------------------------------------------------
class _Proc:
    def __init__(self, process, conn) -> None:
        self.process = process
        self.conn = conn


def _death(process) -> str:
    import signal

    process.join(timeout=2)
    code = process.exitcode
    if code is not None and code < 0:
        try:
            return f"worker process killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"worker process killed by signal {-code}"
    return f"worker process died (exit code {code})"


class _ProcessPool:
    lost_retries = 0

    def __init__(self, spec: WorkerSpec) -> None:
        import multiprocessing as mp

        self.ctx = mp.get_context("spawn")
        self.spec = spec
        self.procs: list[_Proc] = []

    def _spawn(self) -> _Proc:
        parent, child = self.ctx.Pipe()
        process = self.ctx.Process(
            target=serve, args=(child, self.spec), daemon=True, name="insertctl-worker"
        )
        # the child inherits SIG_IGN, so a Ctrl-C while it starts up prints no traceback there;
        # the parent's handler is back before anything can be interrupted here
        previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if _main_thread() else None
        try:
            process.start()
        finally:
            if previous is not None:
                signal.signal(signal.SIGINT, previous)
        child.close()
        proc = _Proc(process, parent)
        self.procs.append(proc)
        return proc

    def start(self, n: int) -> list[Any]:
        return [self._spawn() for _ in range(n)]

    def submit(self, slot: _Proc, task: EpisodeTask) -> None:
        try:
            slot.conn.send(task)
        except OSError:
            pass  # the worker is gone: `wait` sees its sentinel and reports it lost

    def wait(self, busy: list[_Proc]) -> list[Event]:
        from multiprocessing.connection import wait

        ready = set(wait([s.conn for s in busy] + [s.process.sentinel for s in busy]))
        events = []
        for s in busy:
            if s.conn not in ready and s.process.sentinel not in ready:
                continue
            try:
                if s.conn.poll():  # a message sent just before the process ended still counts
                    events.append((s, *s.conn.recv()))
                    continue
            except (EOFError, OSError):
                pass
            if s.process.sentinel in ready or not s.process.is_alive():
                events.append((s, "lost", _death(s.process)))
        return events

    def replace(self, slot: _Proc) -> _Proc:
        self._end([slot])
        self.procs.remove(slot)
        return self._spawn()

    def close(self, abort: bool = False) -> None:
        self._end(self.procs, abort)
        self.procs = []

    @staticmethod
    def _end(procs: list[_Proc], abort: bool = False) -> None:
        """Ask workers to leave, with one shared deadline, then kill what is left; on an abort
        (Ctrl-C, a failed episode) kill them at once: what they run would not be written."""
        import time

        for proc in procs:
            if abort:
                proc.process.kill()
            else:
                try:
                    proc.conn.send(None)
                except OSError:
                    pass
        deadline = time.monotonic() + 2.0
        for proc in procs:
            proc.process.join(max(0.0, deadline - time.monotonic()))
            if proc.process.is_alive():
                proc.process.kill()
                proc.process.join(5.0)
            proc.conn.close()


class LocalBackend:
    """This machine: worker processes (`spawn`, one pybullet client each), or this process
    itself when one worker is enough and no retries are asked for (no pickling; what tests
    patch reaches it). With --retries a single worker is a process too, so that even a crash
    of Bullet's native code costs one episode, run again, and not the command."""

    def __init__(self, workers: int, retries: int = 0) -> None:
        self.workers = workers
        self.retries = retries

    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]) -> Iterator[Result]:
        n = max(1, min(self.workers, len(tasks)))
        pool = _InlinePool(spec) if n == 1 and not self.retries else _ProcessPool(spec)
        return schedule(pool, n, tasks, self.retries)

    def describe(self) -> dict:
        return {"name": "local", "workers": self.workers, "cpus": local_cpus()}

    def close(self) -> None:
        pass


def local_cpus() -> int:
    """Cores this process may run on (a container's limit, not the host's count)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _main_thread() -> bool:
    import threading

    return threading.current_thread() is threading.main_thread()
