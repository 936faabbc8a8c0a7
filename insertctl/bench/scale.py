"""Episodes per second on each backend, with 1 and 2 workers (local) or nodes (Ray), against a
same-run calibration of what 2 processes give on this machine.

The same eval tasks (the quickstart's, 4 glances at most) run through `LocalBackend` with 1
and 2 workers and through `RayBackend` on a loopback cluster of 1 and then 2 single-CPU nodes
(`LoopbackCluster`), each configuration in turn, three times (interleaved; each keeps its best).
Throughput is steady state: the clock starts when each worker has returned its first episode
(workers started, scenes built) and stops at the last one. All four give the same records
(checked: `same_records`).

- `efficiency_vs_calibration`: a backend's 2-over-1 speed-up divided by the pure-Python
  calibration's 2-process speed-up, measured in the same run.
- `ray_overhead_ms_per_episode`: wall time per episode on Ray with 1 node minus that of the
  local backend with 1 worker (in this process), in steady state: scheduling, the task and
  record round trip through Ray's object store.

    python -m insertctl.bench.scale --out results/bench/scale.json
"""

from __future__ import annotations

import math
import statistics
import time
from pathlib import Path
from typing import Any

from insertctl.bench.calibration import calibration_speedup
from insertctl.bench.harness import bench_main
from insertctl.episodes.task import EpisodeTask
from insertctl.recipe.loader import load_recipe
from insertctl.runner.backend import Backend
from insertctl.runner.backends import make_backend
from insertctl.runner.ray_cluster import LoopbackCluster
from insertctl.runner.worker import WorkerSpec
from insertctl.stages import stage_tasks


def eval_work(recipe_path: Path, episodes_per_object: int) -> tuple[WorkerSpec, list[EpisodeTask]]:
    """The eval stage's own tasks and worker spec for the recipe, with a fixed gain (no model
    needed) and at most 4 glances an episode."""

    loaded = load_recipe(
        recipe_path,
        [
            "controller.params.kp_source=recipe",
            "episode.max_glances=4",
            f"eval.episodes_per_object={episodes_per_object}",
        ],
    )
    tasks, controllers = stage_tasks(loaded, "eval")
    return WorkerSpec.of(loaded, controllers, {}), tasks


def steady_rate(backend: Backend, spec: WorkerSpec, tasks: list[EpisodeTask], workers: int):
    """(episodes/s after every worker's first episode, records by episode id)."""
    stamps, records = [], {}
    for task, record, _ in backend.run(spec, tasks):
        stamps.append(time.perf_counter())
        records[task.episode_id] = record
    timed = stamps[workers - 1 :]
    rate = (len(timed) - 1) / (timed[-1] - timed[0])
    return rate, [records[k] for k in sorted(records)]


def measure(recipe_path: Path, episodes_per_object: int, rounds: int) -> dict[str, Any]:
    spec, tasks = eval_work(recipe_path, episodes_per_object)
    best: dict[str, float] = {}
    records: dict[str, list] = {}
    calibrations = []

    def keep(name: str, rate: float, recs: list) -> None:
        best[name] = max(best.get(name, 0.0), rate)
        records[name] = recs

    for _ in range(rounds):
        for workers in (1, 2):
            backend = make_backend("local", workers)
            keep(f"local_{workers}_workers", *steady_rate(backend, spec, tasks, workers))
        with LoopbackCluster() as cluster:
            cluster.head()
            for nodes in (1, 2):
                if nodes == 2:
                    cluster.add_node()
                backend = make_backend("ray", nodes, 0, cluster.address)
                try:
                    keep(f"ray_{nodes}_nodes", *steady_rate(backend, spec, tasks, nodes))
                finally:
                    backend.close()
        calibrations.append(calibration_speedup(rounds=1))
    calib = statistics.median(calibrations)  # one noisy round can exceed 2x on its own
    out: dict[str, Any] = {
        "episodes": len(tasks),
        "episodes_per_s": {k: round(v, 2) for k, v in best.items()},
        "calibration_speedup_2_processes": round(calib, 2),
        "same_records": all(r == records["local_1_workers"] for r in records.values()),
    }
    for name, one, two in (
        ("local", "local_1_workers", "local_2_workers"),
        ("ray", "ray_1_nodes", "ray_2_nodes"),
    ):
        speedup = best[two] / best[one]
        out[name] = {
            "speedup_2_over_1": round(speedup, 2),
            "efficiency_vs_calibration": round(speedup / calib, 2),
        }
    out["ray_overhead_ms_per_episode"] = round(
        1000 * (1 / best["ray_1_nodes"] - 1 / best["local_1_workers"]), 1
    )
    return out


def _options(ap) -> None:
    ap.add_argument("--recipe", type=Path, default=Path("recipes/quickstart.yaml"))
    ap.add_argument("--episodes-per-object", type=int, default=8)
    ap.add_argument("--rounds", type=int, default=3)


def _summary(res: dict):
    rates = res["episodes_per_s"]
    yield (
        f"episodes/s: local {rates['local_1_workers']} (1 worker), {rates['local_2_workers']} (2); "
        f"Ray {rates['ray_1_nodes']} (1 node), {rates['ray_2_nodes']} (2)"
    )
    yield (
        f"2 over 1: local {res['local']['speedup_2_over_1']}x, Ray {res['ray']['speedup_2_over_1']}x; "
        f"pure-Python calibration {res['calibration_speedup_2_processes']}x "
        f"(efficiency local {res['local']['efficiency_vs_calibration']}, Ray {res['ray']['efficiency_vs_calibration']})"
    )
    yield f"Ray overhead {res['ray_overhead_ms_per_episode']} ms/episode; same records: {res['same_records']}"


main = bench_main(
    "insertctl.bench.scale",
    __doc__,
    _options,
    lambda args: measure(args.recipe, args.episodes_per_object, args.rounds),
    _summary,
    ok=lambda res: (
        res["same_records"] and all(math.isfinite(v) for v in res["episodes_per_s"].values())
    ),
    at_least_one=("episodes_per_object", "rounds"),
)

if __name__ == "__main__":
    raise SystemExit(main())
