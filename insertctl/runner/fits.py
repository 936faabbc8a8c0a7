"""The train stage's model fits that play no episodes: independent of one another, so with
more than one worker each runs in a process of its own, and the recipe's order is kept.

A fit sets its own torch threads (its params' `threads`), so where it runs changes its wall
time, not its weights (tests/test_compliant_hand_tables.py). Fits that share the cores wait
for one another passively (`OMP_WAIT_POLICY`, unless set already): torch's OpenMP threads
otherwise spin while the fit beside them holds the cores, and two 2-thread fits side by side
on 2 cores each took 3.5x as long as alone, where with passive waits they took 1.4x.
"""

from __future__ import annotations

import os
from pathlib import Path

REMEDY = "run `collect --resume` to rebuild it"


def fit_one(name: str, params, data: Path) -> dict:
    """Model `name` (insertctl.parts.MODELS) fitted on the collected rows at `data`."""
    from insertctl import parts
    from insertctl.rundir import read_table

    return parts.MODELS.get(name).load()(read_table(data, REMEDY), params)


def _start_process() -> None:
    import signal

    from insertctl.runner.worker import exit_with_parent

    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # read when torch is first imported
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the stage stops the pool on Ctrl-C
    exit_with_parent()


def fit_all(jobs: list[tuple[str, object]], data: Path, workers: int) -> list[dict]:
    """Each (model name, params) of `jobs` fitted, on up to `workers` processes; the models
    in the order of `jobs`. The first fit to fail stops the others and raises its error."""
    n = min(workers, len(jobs))
    if n <= 1:
        return [fit_one(name, params, data) for name, params in jobs]
    import queue
    from multiprocessing import get_context

    ended: queue.SimpleQueue = queue.SimpleQueue()  # None per fit that ended well, else its error
    pool = get_context("spawn").Pool(n, initializer=_start_process)
    try:
        pending = [
            pool.apply_async(
                fit_one, job_args, callback=lambda _: ended.put(None), error_callback=ended.put
            )
            for job_args in ((name, params, data) for name, params in jobs)
        ]
        for _ in pending:
            error = ended.get()
            if error is not None:
                raise error
        pool.close()
        return [p.get() for p in pending]
    finally:
        pool.terminate()
        pool.join()
