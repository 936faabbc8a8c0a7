"""Backends run `EpisodeTask`s and yield results as they finish (in any order; the stage
orders them by episode id)."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Protocol

from insertctl.episodes.episode import EpisodeTask
from insertctl.errors import RunFailure
from insertctl.runner.worker import (
    Worker,
    WorkerSpec,
    WorkerStartFailed,
    init_process,
    run_in_process,
)


def _failure(task: EpisodeTask, exc: BaseException) -> RunFailure:
    return RunFailure(
        f"{task.stage} episode {task.episode_id} ({task.object_name}): {type(exc).__name__}: {exc}"
    )


class Backend(Protocol):
    def run(
        self, spec: WorkerSpec, tasks: list[EpisodeTask]
    ) -> Iterator[tuple[EpisodeTask, dict, list[dict]]]: ...


class InlineBackend:
    """In this process: one worker, no pickling (used for --workers 1 and tests)."""

    def run(self, spec: WorkerSpec, tasks: list[EpisodeTask]):
        try:
            worker = Worker(spec)
        except Exception as exc:
            raise RunFailure(f"worker could not start: {type(exc).__name__}: {exc}") from exc
        try:
            for task in tasks:
                try:
                    record, glances = worker.run(task)
                except Exception as exc:
                    raise _failure(task, exc) from exc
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
        from concurrent.futures.process import BrokenProcessPool

        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(
            max_workers=self.workers, mp_context=ctx, initializer=init_process, initargs=(spec,)
        ) as pool:
            futures = {pool.submit(run_in_process, t): t for t in tasks}
            try:
                for fut in as_completed(futures):
                    try:
                        result = fut.result()
                    except WorkerStartFailed as exc:
                        raise RunFailure(f"worker could not start: {exc}") from exc
                    except BrokenProcessPool as exc:
                        raise RunFailure(
                            f"a worker process died ({exc}); finished episodes are kept, use --resume"
                        ) from exc
                    except Exception as exc:
                        raise _failure(futures[fut], exc) from exc
                    yield result
            except BaseException:
                # stop what has not started; the pool waits for the running episodes
                for f in futures:
                    f.cancel()
                raise


def make_backend(workers: int) -> Backend:
    return InlineBackend() if workers <= 1 else ProcessBackend(workers)
