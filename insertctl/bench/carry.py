"""Does the parallel gripper hold its peg through the turn and the carry? And at what cost?

The tactile Table II trial (pivot, grasp at the vision estimate, the Tilted push, the wrist's
turn and its carry over the hole, the descent) played by the pose oracle, which corrects by
the true in-hand pose: where it fails, execution fails, not estimation. For each
`physics.solver_iterations` of `--iterations`, each place the pose is read (`--read-at`:
`grasp`, once after the grasp as the paper's methods do; `hover`, again over the hole just
before the descent), each peg and each setting at the tightest clearance, `--trials` seeded
trials (the eval stage's seeds: trial k of a peg is the table's trial k), and per cell:

- `inserted`: the oracle's completions (the table's ceiling);
- `carry_turn_deg`, `carry_shift_mm`: how far the peg turned (dθ) and slid (dx) in the hand
  between the read after the grasp and the hover over the hole, median and largest;
- `wall_s_per_trial`: the trial's wall time in one process (the price of the iterations).

The recipes' `physics.solver_iterations` is chosen from it: the fewest iterations at which the
carry leaves the peg where it was read (a turn well under the capture tilt) and the oracle
inserts. Jobs (a peg, a setting and an iteration count) run in `--workers` processes.

    python -m insertctl.bench.carry [--iterations 300 600 1000] [--read-at grasp hover] [--trials 6]
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from insertctl.bench.harness import bench_main, run_jobs

RECIPE = "recipes/tactile/table_ii.yaml"
VARIANTS = ("vertical_0.5", "tilted_0.5")


@dataclass(frozen=True)
class Job:
    iterations: int
    read_at: str
    variant: str
    obj: str
    trials: int


def _run(job: Job) -> dict:
    from insertctl.controller.params import PoseOracleParams
    from insertctl.controller.tactile import PoseOracle
    from insertctl.episodes.tactile_insertion import TactileInsertionWorker
    from insertctl.episodes.task import EpisodeTask
    from insertctl.recipe.loader import load_variant

    loaded = load_variant(RECIPE, job.variant, [f"physics.solver_iterations={job.iterations}"])
    index = list(loaded.objects).index(job.obj)
    worker = TactileInsertionWorker(loaded.recipe, loaded.objects, [], {})
    worker.built = [("oracle", PoseOracle(PoseOracleParams(read_at=job.read_at)))]
    wins, turns, shifts, lost = 0, [], [], 0
    t0 = time.perf_counter()
    try:
        for k in range(job.trials):
            record, _ = worker.trial(EpisodeTask("eval", k, job.obj, index, k, 0))
            wins += bool(record["success"])
            lost += bool(record["invalid"])
            if "hover_dtheta_deg" in record:
                turns.append(abs(record["hover_dtheta_deg"] - record["in_hand_dtheta_deg"]))
                shifts.append(abs(record["hover_dx_mm"] - record["in_hand_dx_mm"]))
    finally:
        worker.close()
    wall = time.perf_counter() - t0

    def spread(x: list[float]) -> dict:
        if not x:
            return {"median": None, "max": None}
        return {"median": round(float(np.median(x)), 3), "max": round(float(np.max(x)), 3)}

    return {
        "inserted": wins,
        "trials": job.trials,
        "lost": lost,
        "carry_turn_deg": spread(turns),
        "carry_shift_mm": spread(shifts),
        "wall_s_per_trial": round(wall / job.trials, 3),
    }


def measure(iterations: list[int], read_at: list[str], trials: int, workers: int) -> dict[str, Any]:
    from insertctl.recipe.loader import load_recipe

    pegs = load_recipe(RECIPE).recipe.scene.objects
    todo = [Job(i, r, v, o, trials) for i in iterations for r in read_at for v in VARIANTS for o in pegs]  # fmt: skip
    done = run_jobs(_run, todo, workers)
    out: dict[str, Any] = {"recipe": RECIPE, "trials_per_cell": trials, "workers": workers,
                           "iterations": {}}  # "<iterations> <read_at>" -> cells and totals  # fmt: skip
    for job, res in zip(todo, done, strict=True):
        entry = out["iterations"].setdefault(f"{job.iterations} {job.read_at}", {"cells": {}})
        entry["cells"][f"{job.variant}:{job.obj}"] = res
    for entry in out["iterations"].values():
        cells = list(entry["cells"].values())
        entry["inserted"] = sum(c["inserted"] for c in cells)
        entry["trials"] = sum(c["trials"] for c in cells)
        entry["worst_cell_inserted"] = min(c["inserted"] for c in cells)
        entry["carry_turn_max_deg"] = max((c["carry_turn_deg"]["max"] or 0.0) for c in cells)
        entry["wall_s_per_trial"] = round(float(np.mean([c["wall_s_per_trial"] for c in cells])), 3)
    return out


def _options(ap) -> None:
    ap.add_argument("--iterations", type=int, nargs="+", default=[300, 600, 1000])
    ap.add_argument("--read-at", nargs="+", default=["grasp", "hover"], choices=["grasp", "hover"])
    ap.add_argument("--trials", type=int, default=6, help="seeded trials per peg and setting")
    ap.add_argument("--workers", type=int, default=2)


def _summary(res: dict) -> list[str]:
    return [
        f"{it}: oracle {e['inserted']}/{e['trials']} (worst cell "
        f"{e['worst_cell_inserted']}/{res['trials_per_cell']}), carry turn up to "
        f"{e['carry_turn_max_deg']:.2f} deg, {e['wall_s_per_trial']:.2f} s per trial"
        for it, e in res["iterations"].items()
    ]


main = bench_main(
    "insertctl.bench.carry",
    __doc__,
    _options,
    lambda args: measure(args.iterations, args.read_at, args.trials, args.workers),
    _summary,
    at_least_one=("trials", "workers"),
)

if __name__ == "__main__":
    raise SystemExit(main())
