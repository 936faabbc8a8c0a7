"""The one bench harness: interleaved rounds with the best round kept, and the shared `main()`.

Why interleaved: on a small shared machine the CPU's speed drifts by tens of percent between
minutes, so a ratio of two figures taken in separate runs measures the machine as much as the
code. Each round runs every side once, the order rotated round by round so that no side always
runs warm, and each side's fastest round is kept: noise hits all sides alike.

Every bench module is `main = bench_main(...)` on top of this: the same `--out`, the same
checks of its counts, the provenance stamp (`insertctl.bench.provenance`), one atomic write
and one printed summary.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from insertctl.atomic import write_json
from insertctl.bench.provenance import stamp


@dataclass
class Best:
    """A side's fastest round: its wall time and the work it did (steps, simulated seconds,
    glances: whatever the side counts), and the largest difference of any round's end state
    from the reference (the replay check)."""

    wall: float = math.inf
    work: float = 0.0
    max_diff: float = 0.0

    @property
    def rate(self) -> float:
        """Work per wall second of the best round."""
        return self.work / self.wall


# one timed run of a side: (wall s, work, end state to compare or None)
Run = Callable[[], tuple[float, float, Sequence[float] | None]]


def interleaved(
    sides: Mapping[str, Run],
    rounds: int,
    reference: Sequence[float] | None = None,
    repetitions: int = 1,
) -> dict[str, Best]:
    """`rounds` rounds of `repetitions` repetitions, each repetition running every side once
    in an order rotated round by round; each side's best round (its repetitions summed), and
    its largest end-state difference from `reference` over every run."""
    names = list(sides)
    best = {name: Best() for name in names}
    for r in range(rounds):
        k = r % len(names)
        order = names[k:] + names[:k]
        wall = dict.fromkeys(names, 0.0)
        work = dict.fromkeys(names, 0.0)
        for _ in range(repetitions):
            for name in order:
                w, n, end = sides[name]()
                wall[name] += w
                work[name] += n
                if reference is not None and end is not None:
                    best[name].max_diff = max(
                        best[name].max_diff,
                        *(abs(a - e) for a, e in zip(end, reference, strict=True)),
                    )
        for name in names:
            if wall[name] < best[name].wall:
                best[name].wall, best[name].work = wall[name], work[name]
    return best


def slowest(figures: Mapping[str, float]) -> tuple[str, float]:
    """(object, figure) of the lowest figure, object → figure (a headline is the slowest
    object's: a table runs at its objects' mix, and the slowest bounds it)."""
    name = min(figures, key=figures.__getitem__)
    return name, figures[name]


def bench_main(
    module: str,
    doc: str | None,
    options: Callable[[argparse.ArgumentParser], None],
    measure: Callable[[argparse.Namespace], dict[str, Any]],
    summary: Callable[[dict[str, Any]], Iterable[str]],
    ok: Callable[[dict[str, Any]], bool] = lambda res: True,
    at_least_one: Sequence[str] = (),
) -> Callable[[list[str] | None], int]:
    """`main(argv) -> exit code` of a bench: `--out` (default results/bench/<name>.json) and
    the bench's own `options`; the counts in `at_least_one` checked; `measure(args)` timed,
    stamped and written; `summary(res)` printed line by line; exit 1 unless `ok(res)`."""
    name = module.rsplit(".", 1)[1]

    def main(argv: list[str] | None = None) -> int:
        ap = argparse.ArgumentParser(
            prog=f"python -m {module}", description=(doc or "").splitlines()[0] if doc else None
        )
        ap.add_argument("--out", type=Path, default=Path(f"results/bench/{name}.json"))
        options(ap)
        args = ap.parse_args(argv)
        low = [f"--{a.replace('_', '-')}" for a in at_least_one if getattr(args, a) < 1]
        if low:
            ap.error(f"{', '.join(low)} must be >= 1")
        t0 = time.perf_counter()
        res = measure(args)
        stamp(res, t0, argv, module)
        write_json(args.out, res)
        for line in summary(res):
            print(line)
        print(f"wrote {args.out} in {res['bench_wall_s']:.0f} s")
        return 0 if ok(res) else 1

    return main


def run_jobs(run: Callable[[Any], Any], jobs: Sequence[Any], workers: int) -> list[Any]:
    """`run(job)` for every job, in `workers` processes (in this one for 1), in the jobs'
    order: each job seeds itself, so the results do not depend on the worker count."""
    if workers > 1:
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(workers) as pool:
            return list(pool.map(run, jobs))
    return [run(j) for j in jobs]
