"""Does the compliant hand hold its object? The hold rate over seeded episodes of 15 glances.

The episodes are the collect stage's of recipes/compliant_hand/table_iii.yaml (the `resample`
policy: every glance at a fresh error, a fifth of them inside the hole, the object staying in
the hand throughout): `--episodes-per-object` per training object, seeded by their trial
numbers, so any two runs with the same settings play the same episodes, whatever the worker
count. An episode is held when no glance of its 15 ended it as invalid; the lost ones are
split by cause: `dropped` (25 mm down or sideways in the grasp), `exploded` (the object past
`physics.max_speed_m_s`, a blown-up state) and `nan`.

`--set` takes recipe overrides as `insertctl run --set` does, so settings can be compared on
the same episodes, e.g.

    python -m insertctl.bench.hold --set scene.hand.params.link_mass_g=30

Reported: `held_%` with its Wilson 95 % interval, per object and pooled; the lost episodes by
cause; simulated seconds per wall second per worker (`realtime_factor_per_worker`).

    python -m insertctl.bench.hold --out results/bench/hold.json
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from pathlib import Path

from insertctl.atomic import write_json
from insertctl.recipe.loader import load_recipe
from insertctl.report.stats import wilson
from insertctl.runner.backend import make_backend
from insertctl.runner.worker import WorkerSpec

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_iii.yaml"
TARGET = 0.99  # compliant-hand issue: the grasp holds in at least 99 % of seeded episodes


def cause(record: dict) -> str | None:
    """None for a held episode, else why it was lost."""
    if not record["invalid"]:
        return None
    reason = str(record.get("invalid_reason", ""))
    if reason.startswith("dropped"):
        return "dropped"
    if reason.startswith("object speed"):
        return "exploded"
    return "nan" if "NaN" in reason else "other"


def rate(lost: int, n: int) -> dict:
    lo, hi = wilson(n - lost, n)
    return {
        "episodes": n,
        "held_%": round(100.0 * (n - lost) / n, 1),
        "held_lo_%": round(100.0 * lo, 1),
        "held_hi_%": round(100.0 * hi, 1),
    }


def measure(episodes_per_object: int, workers: int, overrides: list[str]) -> dict:
    from insertctl.stages import stage_tasks

    loaded = load_recipe(
        RECIPE,
        [
            f"collect.episodes_per_object={episodes_per_object}",
            "collect.test_episodes_per_object=0",
            "collect.test_objects=[]",
            *overrides,
        ],
    )
    tasks, controllers = stage_tasks(loaded, "collect")
    spec = WorkerSpec.of(loaded, controllers, {})
    start = time.perf_counter()
    records = [record for _, record, _ in make_backend("local", workers).run(spec, tasks)]
    wall = time.perf_counter() - start
    records.sort(key=lambda r: r["episode_id"])
    lost = [(r["object_name"], c) for r in records if (c := cause(r))]
    causes = Counter(c for _, c in lost)
    episodes = Counter(r["object_name"] for r in records)  # in episode order: by object
    per_object = {name: rate(sum(o == name for o, _ in lost), n) for name, n in episodes.items()}
    pooled = rate(len(lost), len(records))
    sim = sum(r["sim_time_s"] for r in records)
    return {
        "recipe": str(RECIPE.relative_to(RECIPE.parents[2])),
        "overrides": overrides,
        "glances_per_episode": loaded.recipe.episode.max_glances,
        **pooled,
        "lost": {k: causes.get(k, 0) for k in ("dropped", "exploded", "nan", "other")},
        "per_object": per_object,
        "workers": workers,
        "wall_s": round(wall, 1),
        "realtime_factor_per_worker": round(sim / wall / workers, 1),
        "targets": {"held_%": f">= {100 * TARGET:g}"},
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m insertctl.bench.hold", description=__doc__.splitlines()[0]
    )
    ap.add_argument("--out", type=Path, default=Path("results/bench/hold.json"))
    ap.add_argument("--episodes-per-object", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", dest="overrides", action="append", default=[])
    args = ap.parse_args(argv)
    result = measure(args.episodes_per_object, args.workers, args.overrides)
    write_json(args.out, result)
    print(result)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
