"""Does the compliant hand hold its object? The hold rate over seeded episodes of 15 glances.

The episodes are the collect stage's of recipes/compliant_hand/table_iii.yaml (the `resample`
policy: every glance at a fresh error, a fifth of them inside the hole, the object staying in
the hand throughout): `--episodes-per-object` per training object, seeded by their trial
numbers, so any two runs with the same settings play the same episodes, whatever the worker
count. The episodes' drift bounds are lifted, so that every episode runs all its 15 glances
(where the collect stage ends one as drifted, the bench goes on and counts it). An episode is
held when no glance of its 15 ended it as invalid; the lost ones are split by cause:
`dropped` (25 mm down or sideways in the grasp), `exploded` (the object past
`physics.max_speed_m_s`, a blown-up state) and `nan`.

`--set` takes recipe overrides as `insertctl run --set` does, so settings can be compared on
the same episodes, e.g.

    python -m insertctl.bench.hold --set scene.hand.params.link_mass_g=30

Reported: `held_%` with its Wilson 95 % interval, per object and pooled; the lost episodes by
cause; the in-grasp tilt under the push-down at every glance (median and 90th percentile of
sqrt(roll^2 + pitch^2) against the grasp's initial tilt) and the held episodes in which it
passed `TIPPED_DEG` (`tipped`: a hand that keeps an object it has turned on its side is not
holding it as the tables need) and those in which a glance began past the recipe's drift
bounds (`drifted`: 25 mm or 25° from the hole, which a turn in the grasp brings about; the
collect stage would have ended them there); the grasp's posture per object (finger joint
angles after the grasp, and which rest on a joint limit, where the finger has no compliance
left);
simulated seconds per wall second per worker (`realtime_factor_per_worker`).

    python -m insertctl.bench.hold --out results/bench/hold.json
"""

from __future__ import annotations

import math
import time
from collections import Counter
from pathlib import Path

import numpy as np

from insertctl.bench.harness import bench_main
from insertctl.recipe.loader import load_recipe, standalone
from insertctl.runner.backends import make_backend
from insertctl.runner.worker import WorkerSpec
from insertctl.scene.model_o import FINGER_NAMES
from insertctl.scene.scene import InsertionScene
from insertctl.stages import stage_tasks
from insertctl.stats import wilson

RECIPE = Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_iii.yaml"
TARGET = 0.99  # compliant-hand issue: the grasp holds in at least 99 % of seeded episodes
TIPPED_DEG = 20.0  # an in-grasp tilt past this counts a held episode as tipped
LIMIT_DEG = 1.0  # a finger joint this close to a limit rests on it
DRIFT = ("max_drift_mm", "max_drift_deg")  # lifted to UNBOUNDED: every episode runs 15 glances
UNBOUNDED = 1e6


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


def past_bounds(rows: list[dict], episode) -> bool:
    """Whether any glance began with the object past the episode's drift bounds (the pose the
    collect stage checks after each move, before the glance)."""
    return any(
        math.hypot(g["err_x_mm"], g["err_y_mm"]) > episode.max_drift_mm
        or abs(g["err_yaw_deg"]) > episode.max_drift_deg
        for g in rows
    )


def rate(lost: int, n: int) -> dict:
    lo, hi = wilson(n - lost, n)
    return {
        "episodes": n,
        "held_%": round(100.0 * (n - lost) / n, 1),
        "held_lo_%": round(100.0 * lo, 1),
        "held_hi_%": round(100.0 * hi, 1),
    }


def tilt_stats(records: list[dict], glances: dict[int, list[dict]]) -> dict:
    """In-grasp tilt over every glance of `records` (episode_id -> its glance rows), on the
    surface or in the hole, lost episodes' too; `tipped` counts held episodes only. (The
    report's `in_grasp_tilt` keeps the glances that met the surface.)"""
    tilts, tipped = [], 0
    for r in records:
        ep = [
            float(
                np.hypot(
                    g["grasp_roll_deg"] - r["init_roll_deg"],
                    g["grasp_pitch_deg"] - r["init_pitch_deg"],
                )
            )
            for g in glances.get(r["episode_id"], [])
        ]
        tilts += ep
        tipped += bool(ep) and not r["invalid"] and max(ep) > TIPPED_DEG
    if not tilts:
        return {"tilt_median_deg": None, "tilt_p90_deg": None, "tipped": tipped}
    return {
        "tilt_median_deg": round(float(np.median(tilts)), 2),
        "tilt_p90_deg": round(float(np.percentile(tilts, 90)), 2),
        "tipped": tipped,
    }


JOINT_NAMES = [f"{f}_{j}" for f in FINGER_NAMES for j in ("proximal", "distal")]


def at_limit(q_deg, lo: float, hi: float) -> list[str]:
    """The finger joints (JOINT_NAMES order) within LIMIT_DEG of, or past, a limit."""
    return [n for n, v in zip(JOINT_NAMES, q_deg, strict=True) if min(v - lo, hi - v) < LIMIT_DEG]


def grasp_posture(loaded, objects: list[str]) -> dict:
    """Finger joint angles (deg; thumb, finger a, finger b, proximal then distal) once the
    hand has grasped each object in free space, and the joints resting on a limit."""

    out = {}
    with InsertionScene(loaded.recipe, loaded.objects) as scene:
        if not hasattr(scene.hand, "joint_angles"):
            return {}
        lo, hi = scene.hand.params.joint_limits_deg
        for name in objects:
            scene.reset(name, np.zeros(5), np.random.default_rng(0))
            q = np.degrees(scene.hand.joint_angles(scene.client))
            out[name] = {
                "joints_deg": [round(float(v), 1) for v in q],
                "at_limit": at_limit(q, lo, hi),
            }
    return out


def measure(episodes_per_object: int, workers: int, overrides: list[str]) -> dict:
    settings = [
        # its own episodes (Table III's glances are Table II's collection) on the training
        # objects, drawn as Table III's own collection drew them until code f1a9541
        *standalone(RECIPE),
        "collect.policy={name: resample, params: {inside_fraction: 0.2}}",
        f"collect.episodes_per_object={episodes_per_object}",
        "collect.test_episodes_per_object=0",
        "collect.test_objects=[]",
        *overrides,
    ]
    bounds = load_recipe(RECIPE, settings).recipe.episode  # where the collect stage stops
    loaded = load_recipe(RECIPE, [*settings, *(f"episode.{k}={UNBOUNDED}" for k in DRIFT)])
    tasks, controllers = stage_tasks(loaded, "collect")
    spec = WorkerSpec.of(loaded, controllers, {})
    start = time.perf_counter()
    records, glances = [], {}
    for _, record, rows in make_backend("local", workers).run(spec, tasks):
        records.append(record)
        glances[record["episode_id"]] = rows
    wall = time.perf_counter() - start
    records.sort(key=lambda r: r["episode_id"])
    lost = [(r["object_name"], c) for r in records if (c := cause(r))]
    causes = Counter(c for _, c in lost)
    episodes = Counter(r["object_name"] for r in records)  # in episode order: by object

    def drifted(rs) -> dict:  # a glance began past the recipe's drift bounds
        return {"drifted": sum(past_bounds(glances.get(r["episode_id"], []), bounds) for r in rs)}

    per_object = {}
    for name, n in episodes.items():
        mine = [r for r in records if r["object_name"] == name]
        lost_here = sum(o == name for o, _ in lost)
        per_object[name] = rate(lost_here, n) | tilt_stats(mine, glances) | drifted(mine)
    pooled = rate(len(lost), len(records)) | tilt_stats(records, glances) | drifted(records)
    sim = sum(r["sim_time_s"] for r in records)
    return {
        "recipe": str(RECIPE.relative_to(RECIPE.parents[2])),
        "overrides": overrides,
        "glances_per_episode": loaded.recipe.episode.max_glances,
        "drift_bounds": [bounds.max_drift_mm, bounds.max_drift_deg],  # counted, not stopped at
        # held episodes that ended before their last glance (none, with the bounds lifted)
        "short_episodes": sum(
            not r["invalid"] and len(glances[r["episode_id"]]) < loaded.recipe.episode.max_glances
            for r in records
        ),
        **pooled,
        "lost": {k: causes.get(k, 0) for k in ("dropped", "exploded", "nan", "other")},
        "per_object": per_object,
        "grasp_posture": grasp_posture(loaded, list(episodes)),
        "workers": workers,
        "wall_s": round(wall, 1),
        "realtime_factor_per_worker": round(sim / wall / workers, 1),
        "targets": {"held_%": f">= {100 * TARGET:g}", "tipped": "0"},
    }


def _options(ap) -> None:
    ap.add_argument("--episodes-per-object", type=int, default=20)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--set", dest="overrides", action="append", default=[])


main = bench_main(
    "insertctl.bench.hold",
    __doc__,
    _options,
    lambda args: measure(args.episodes_per_object, args.workers, args.overrides),
    lambda res: [str(res)],
    at_least_one=("episodes_per_object", "workers"),
)

if __name__ == "__main__":
    raise SystemExit(main())
