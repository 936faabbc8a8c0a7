"""Rich progress bars with episodes/s and ETA; silent with --quiet."""

from __future__ import annotations

import contextlib
import sys


@contextlib.contextmanager
def progress_bar(label: str, total: int, completed: int, quiet: bool):
    if quiet:
        yield lambda: None
        return
    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeRemainingColumn,
    )

    cols = [
        TextColumn("{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[rate]} episodes/s"),
        TimeRemainingColumn(),
    ]
    import time

    start = time.time()
    with Progress(*cols, transient=not sys.stderr.isatty()) as prog:
        task = prog.add_task(label, total=total, completed=completed, rate="–")
        done = [0]

        def advance() -> None:
            done[0] += 1
            prog.update(task, advance=1, rate=f"{done[0] / max(time.time() - start, 1e-9):.2f}")

        yield advance
