"""The train stage's model fits that play no episodes: independent of one another, so with
more than one worker each runs in a process of its own (at most `workers` at once), and the
models come back in the recipe's order.

A fit sets its own torch threads (its params' `threads`), so where it runs changes its wall
time, not its weights (tests/test_compliant_hand_tables.py). Fits that share the cores wait
for one another passively (`OMP_WAIT_POLICY`, unless set already): torch's OpenMP threads
otherwise spin while the fit beside them holds the cores, and two 2-thread fits side by side
on 2 cores each took 3.5x as long as alone, where with passive waits they took 1.4x.

The first fit to fail stops the others; its error is raised here as it was raised there. A fit
whose process ends without an answer (killed, out of memory, a crash in native code) fails
the stage, naming the model.
"""

from __future__ import annotations

import os
from pathlib import Path

from insertctl import parts
from insertctl.errors import RunFailure
from insertctl.rundir import COLLECT_REMEDY, read_table
from insertctl.runner.worker import exit_with_parent


def fit_one(name: str, params, data: Path) -> dict:
    """Model `name` (insertctl.parts.MODELS) fitted on the collected rows at `data`."""

    return parts.MODELS.get(name).load()(read_table(data, COLLECT_REMEDY), params)


def _fit_in_process(name: str, params, data: Path, conn, parent: int) -> None:
    os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # before anything imports torch
    import signal
    import traceback

    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the stage stops its fits on Ctrl-C
    exit_with_parent(parent)
    try:
        answer = ("done", fit_one(name, params, data), "")
    except Exception as exc:
        answer = ("error", exc, traceback.format_exc())
    try:
        conn.send(answer)
    except Exception as exc:  # an error that does not pickle: its text
        conn.send(("error", RunFailure(f"{type(exc).__name__}: {exc}"), answer[2]))


def fit_all(jobs: list[tuple[str, str, object]], data: Path, workers: int) -> list[dict]:
    """Each (label, model name, params) of `jobs` fitted on the rows at `data`, on up to
    `workers` processes; the models in the order of `jobs`."""
    n = min(workers, len(jobs))
    if n <= 1:
        return [fit_one(name, params, data) for _, name, params in jobs]
    import multiprocessing as mp
    from multiprocessing.connection import wait

    spawn = mp.get_context("spawn")
    models: list[dict | None] = [None] * len(jobs)
    waiting, running = list(range(len(jobs))), {}  # job index -> (process, its answer's end)
    try:
        while waiting or running:
            while waiting and len(running) < n:
                i = waiting.pop(0)
                answers, send = spawn.Pipe(duplex=False)
                args = (*jobs[i][1:], data, send, os.getpid())
                proc = spawn.Process(target=_fit_in_process, args=args, daemon=True)
                proc.start()
                send.close()
                running[i] = (proc, answers)
            wait([a for _, a in running.values()] + [p.sentinel for p, _ in running.values()])
            for i, (proc, answers) in list(running.items()):
                if answers.poll():
                    try:
                        status, value, where = answers.recv()
                    except EOFError:
                        status = "died"
                else:
                    if proc.is_alive():
                        continue
                    status = "died"
                del running[i]
                proc.join()
                if status == "died":
                    raise RunFailure(
                        f"train.models: the fit of {jobs[i][0]} ended without an answer"
                        f" (its process's exit code {proc.exitcode})"
                    )
                if status == "error":
                    value.add_note(f"in the fit's process:\n{where}")
                    raise value
                models[i] = value
        return models  # type: ignore[return-value]
    finally:
        for proc, _ in running.values():
            proc.terminate()
        for proc, _ in running.values():
            proc.join()
