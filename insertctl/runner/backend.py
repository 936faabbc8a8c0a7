"""Backends run `EpisodeTask`s and yield results as they finish (in any order; the stage
orders them by episode id)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Protocol

from insertctl.episodes.episode import EpisodeTask
from insertctl.runner.worker import Worker, WorkerSpec, init_process, run_in_process


class Backend(Protocol):
    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]) -> Iterator[tuple[EpisodeTask, dict, list[dict]]]: ...


class InlineBackend:
    """In this process: one worker, no pickling (used for --workers 1 and tests)."""

    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]):
        worker = Worker(spec)
        try:
            for task in tasks:
                record, glances = worker.run(task)
                yield task, record, glances
        finally:
            worker.close()


class ProcessBackend:
    """Local worker processes, `spawn` start method, one pybullet client each."""

    def __init__(self, workers: int) -> None:
        self.workers = workers

    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]):
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor, as_completed

        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(max_workers=self.workers, mp_context=ctx, initializer=init_process, initargs=(spec,)) as pool:
            futures = [pool.submit(run_in_process, t) for t in tasks]
            try:
                for fut in as_completed(futures):
                    yield fut.result()
            except BaseException:
                for f in futures:
                    f.cancel()
                raise


def make_backend(workers: int) -> Backend:
    return InlineBackend() if workers <= 1 else ProcessBackend(workers)
