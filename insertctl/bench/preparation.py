"""Does the collaborative preparation leave the peg where an orientation correction can insert
it, and does the simulated teacher complete its demonstrations?

For each pair of the collaborative tables (the steel pair with Table I's recipe, the wooden
pair with Table II's) and each held point of `--held` (`kind.params.held_mm`: the point whose
x-y the arm keeps after the search, in mm up the peg's axis from its tip; `flange` for the
flange), the kind's own episodes with the recipe's seeds, so that trial k is the table's:

- `oracle`: the axis oracle (`axis_oracle`, the reference turned towards the hole axis from the
  peg's true pose) on the eval stage's starts (the table's, or its first `--trials`): the
  ceiling of the table;
- `teacher`: the teacher on the collect stage's first `--attempts` starts: its completed
  demonstrations;
- per cell the searches that found the hole and the false finds (found, with no part of the
  peg's end face in the hole: `insertctl.episodes.collaborative.end_face_in_hole`).

The recipes' `held_mm` is chosen from it: the held point whose oracle inserts most over both
pairs. Jobs (a pair, a held point and a policy) run in `--workers` processes.

    python -m insertctl.bench.preparation [--held 0 25 50 flange] [--trials N] [--attempts 50]
        [--set kind.params.spiral.confirm_mm=0.3]
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from insertctl.bench.harness import bench_main, run_jobs

PAIRS = {
    "steel_peg": "recipes/collaborative/table_i.yaml",
    "wooden_peg": "recipes/collaborative/table_ii.yaml",
}


@dataclass(frozen=True)
class Job:
    obj: str
    held: str  # mm up the axis, or "flange"
    policy: str  # "oracle" or "teacher"
    n: int  # 0: the recipe's eval trials
    sets: tuple[str, ...] = ()  # recipe overrides (--set), after the held point


def _run(job: Job) -> dict:
    from insertctl.episodes.task import EpisodeTask
    from insertctl.recipe.loader import load_recipe
    from insertctl.runner.worker import Worker, WorkerSpec

    held = "null" if job.held == "flange" else job.held
    loaded = load_recipe(PAIRS[job.obj], [f"kind.params.held_mm={held}", *job.sets])
    r = loaded.recipe
    if job.policy == "oracle":
        stage, spec = "eval", next(b for b in r.eval.baselines if b.name == "axis_oracle")
    else:
        stage, spec = "collect", r.collect.policy
    index = list(r.scene.objects).index(job.obj)
    n = job.n or r.eval.episodes_per_object
    worker = Worker(WorkerSpec.of(loaded, [spec], {}))
    wins = found = false = lost = 0
    outcomes = []
    try:
        for k in range(n):
            rec, _ = worker.run(EpisodeTask(stage, k, job.obj, index, k, 0))
            wins += bool(rec["success"])
            found += bool(rec["found"])
            false += bool(rec["false_find"])
            lost += bool(rec["invalid"])
            outcomes.append("1" if rec["success"] else "0")
    finally:
        worker.close()
    return {
        "inserted": wins,
        "trials": n,
        "found": found,
        "false_finds": false,
        "invalid": lost,
        "per_trial": "".join(outcomes),
    }


def measure(
    held: list[str], trials: int, attempts: int, workers: int, sets: tuple[str, ...] = ()
) -> dict[str, Any]:
    todo = [Job(o, h, "oracle", trials, sets) for h in held for o in PAIRS]
    todo += [Job(o, h, "teacher", attempts, sets) for h in held for o in PAIRS]
    done = run_jobs(_run, todo, workers)
    out: dict[str, Any] = {"recipes": PAIRS, "sets": list(sets), "trials": trials,
                           "attempts": attempts, "workers": workers, "held": {}}  # fmt: skip
    for job, res in zip(todo, done, strict=True):
        entry = out["held"].setdefault(job.held, {"oracle": {}, "teacher": {}})
        entry[job.policy][job.obj] = res
    for entry in out["held"].values():
        entry["oracle_inserted"] = sum(c["inserted"] for c in entry["oracle"].values())
        entry["oracle_trials"] = sum(c["trials"] for c in entry["oracle"].values())
    return out


def _options(ap) -> None:
    ap.add_argument("--held", nargs="+", default=["0", "25", "50", "75", "flange"],
                    help="held points: mm up the peg's axis from its tip, or flange")  # fmt: skip
    ap.add_argument("--trials", type=int, default=0,
                    help="oracle trials per pair (0: the table's eval trials)")  # fmt: skip
    ap.add_argument("--attempts", type=int, default=50, help="teacher attempts per pair")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="a recipe override for both pairs (as insertctl's --set), repeatable")  # fmt: skip


def _summary(res: dict) -> list[str]:
    lines = []
    for held, e in res["held"].items():
        cells = [
            f"{what} {o}: {c['inserted']}/{c['trials']} ({c['false_finds']} false finds)"
            for what in ("oracle", "teacher")
            for o, c in e[what].items()
        ]
        lines.append(f"held {held}: " + "; ".join(cells))
    return lines


def _check(args) -> None:
    for h in args.held:
        if h != "flange":
            float(h)  # a number of mm, or flange


main = bench_main(
    "insertctl.bench.preparation",
    __doc__,
    _options,
    lambda args: (
        _check(args),
        measure(args.held, args.trials, args.attempts, args.workers, tuple(args.sets)),
    )[1],
    _summary,
    at_least_one=("attempts", "workers"),
)

if __name__ == "__main__":
    raise SystemExit(main())
