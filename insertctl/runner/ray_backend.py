"""The Ray backend: the same `EpisodeTask`s as the local one, on Ray actors.

Each actor is a long-lived worker like a local process: one pybullet client and the built scene
(`Worker`), one episode at a time. What a worker needs travels through Ray: the `WorkerSpec`
(recipe, resolved objects, the eval stage's models) is put in the object store once per stage,
and when joining a cluster the package itself goes with `runtime_env` (py_modules), so nodes
need the dependencies but neither insertctl's files nor a shared disk. Only the driver writes
the run folder.

A lost actor or node costs the episodes it was running: they are re-run on another actor
(`LOST_RETRIES` times at least, or --retries); a result is yielded once, so nothing counts
twice. With no node left to run on, the stage fails and --resume continues.
"""

from __future__ import annotations

import logging
import os
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from insertctl.episodes.task import EpisodeTask
from insertctl.errors import RunFailure
from insertctl.runner.backend import RESUME_HINT, Event, Result, schedule
from insertctl.runner.worker import Worker, WorkerSpec, serve_one

LOST_RETRIES = 3
NODE_CHECK_S = 2.0  # while no episode finishes, how often to check that nodes are left


def _actor_class():
    import ray

    @ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)
    class EpisodeActor:
        """A worker slot: builds once, answers each task like a local worker process."""

        def __init__(self, spec: WorkerSpec) -> None:
            self.worker, self.start_error = Worker.build(spec)

        def run(self, task: EpisodeTask):
            return serve_one(self.worker, self.start_error, task)

        def node(self) -> str:
            return ray.get_runtime_context().get_node_id()

    return EpisodeActor


class _Slot:
    def __init__(self, actor) -> None:
        self.actor = actor
        self.ref = None


def alive_cpus() -> tuple[int, float]:
    """(nodes alive, their CPUs)."""
    import ray

    nodes = [n for n in ray.nodes() if n.get("Alive")]
    # whole CPUs per node: an actor takes one, and 1.5 + 1.5 CPUs hold two actors, not three
    return len(nodes), float(sum(int(n.get("Resources", {}).get("CPU", 0.0)) for n in nodes))


class _RayPool:
    lost_retries = LOST_RETRIES

    def __init__(self, spec: WorkerSpec) -> None:
        import ray

        self.ray = ray
        self.cls = _actor_class()
        self.spec_ref = ray.put(spec)
        self.slots: list[_Slot] = []

    def _new(self) -> _Slot:
        slot = _Slot(self.cls.remote(self.spec_ref))
        self.slots.append(slot)
        return slot

    def start(self, n: int) -> list[Any]:
        # an actor holds its CPU while it lives: more actors than CPUs would wait for ever
        return [self._new() for _ in range(max(1, min(n, int(alive_cpus()[1]))))]

    def submit(self, slot: _Slot, task: EpisodeTask) -> None:
        slot.ref = slot.actor.run.remote(task)

    def wait(self, busy: list[_Slot]) -> list[Event]:
        ray = self.ray
        by_ref = {s.ref: s for s in busy}
        while True:
            ready, _ = ray.wait(list(by_ref), num_returns=1, timeout=NODE_CHECK_S)
            if ready:
                break
            if alive_cpus()[1] == 0:
                raise RunFailure(f"no Ray node with CPUs is left to run on; {RESUME_HINT}")
        events = []
        for ref in ready:
            slot = by_ref[ref]
            try:
                events.append((slot, *ray.get(ref)))
            except ray.exceptions.RayError as exc:  # the actor or its node is gone
                first = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
                events.append((slot, "lost", f"Ray actor lost ({type(exc).__name__}: {first})"))
        return events

    def replace(self, slot: _Slot) -> _Slot | None:
        """A fresh actor where a CPU is free for it; None where the cluster shrank (the
        stage goes on with fewer actors)."""
        self.ray.kill(slot.actor, no_restart=True)
        self.slots.remove(slot)
        cpus = alive_cpus()[1]
        if cpus == 0:
            raise RunFailure(f"no Ray node with CPUs is left to run on; {RESUME_HINT}")
        return self._new() if len(self.slots) < int(cpus) else None

    def close(self, abort: bool = False) -> None:
        for slot in self.slots:
            try:
                self.ray.kill(slot.actor, no_restart=True)
            except Exception:
                pass
        self.slots = []


def _restore_sigterm(handler) -> None:
    """ray.init installs a SIGTERM handler of its own that exits with code 15; insertctl's
    (stop like Ctrl-C: finished episodes kept, exit 1) comes back."""
    if handler is not None and threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, handler)


class RayBackend:
    """Starts a local Ray instance (`address=None`) or joins a cluster (`host:port` or `auto`)
    once per command; every stage of the command reuses the connection."""

    def __init__(self, workers: int, retries: int, address: str | None) -> None:
        import ray

        self.ray = ray
        self.retries = retries
        self.address = address
        kwargs: dict[str, Any] = {
            "include_dashboard": False,
            "log_to_driver": False,
            "logging_level": logging.WARNING,
            "configure_logging": True,
        }
        if address is None:
            kwargs["num_cpus"] = workers or None
        else:  # the nodes get this very code, whatever they have installed of insertctl
            package = Path(__file__).resolve().parents[1]
            kwargs["runtime_env"] = {
                "py_modules": [str(package)],
                "excludes": ["__pycache__", "*.pyc"],
            }
        os.environ.setdefault("RAY_DEDUP_LOGS", "0")
        sigterm = signal.getsignal(signal.SIGTERM)
        try:
            # "local": a new instance even where `ray start` left a cluster on this machine
            ray.init(address=address or "local", **kwargs)
        except Exception as exc:
            raise RunFailure(
                f"--backend ray: could not {'start a local Ray instance' if address is None else f'join the Ray cluster at {address}'}: {type(exc).__name__}: {exc}"
            ) from exc
        _restore_sigterm(sigterm)
        nodes, cpus = alive_cpus()
        self.workers = workers or max(1, int(cpus))

    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]) -> Iterator[Result]:
        return schedule(_RayPool(spec), self.workers, tasks, self.retries)

    def describe(self) -> dict:
        nodes, cpus = alive_cpus()
        return {
            "name": "ray",
            "address": self.address or "local instance",
            "nodes": nodes,
            "cpus": cpus,
            "workers": self.workers,
        }

    def close(self) -> None:
        deadline = time.time() + 10
        while self.ray.is_initialized() and time.time() < deadline:
            self.ray.shutdown()
