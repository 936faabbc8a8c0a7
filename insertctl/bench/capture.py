"""Capture regions: how far off may an insertion start, and still go in?

One insertion attempt per start, from a grid of known errors, with the physics, parts and
settings of the shipped recipes, for each object (or pair) and clearance:

* ``glance_loop`` (the compliant-hand Table III recipe, each setting of the hand study, and the
  quickstart): the object held at
  a planar offset of 0 … 5 mm from its hole (yaw and tilt 0), one glance of the recipe's
  primitive from there; inserted or not (ground truth: `GlanceEpisode.begin`, as every
  episode starts). The offset's direction turns by 360°/attempts from one attempt to the next.
* ``collaborative`` (Tables I and II): the peg's tip settled above the board at an offset of
  0 … 5 mm from the hole's centre, its reference tilted by 0 … 10° about a horizontal axis of
  the attempt's seeded draw, in place of the spiral search (`settle_over`); then the kind's own
  push with no correction (scheme A) for the recipe's trial time (`descend`).
* ``tactile_insertion`` (Table II, Vertical, each clearance): the kind's own trial (pivot,
  grasp at the vision estimate, insertion), the wrist corrected by the true in-hand pose off by
  a known error: dx of 0 … 5 mm (the peg lands that far beside the hole) with dθ 0, and dθ of
  1 … 10° (the peg arrives tilted) with dx 0, the sign alternating from attempt to attempt.

Per cell the success rate over `--attempts` seeded attempts; per object the capture radius, the
largest offset (at tilt 0) from which at least half the attempts went in, every smaller offset
too, and for the tilt kinds the capture tilt at offset 0 likewise (null where even the perfect
start fails half the time: execution, not the error, caps such an object).
Jobs (an object of a recipe) run in `--workers` processes; every attempt is seeded by its own
indices, so the figures do not depend on the worker count. Writes capture.json and a figure.

    python -m insertctl.bench.capture [--only glance_loop|collaborative|tactile_insertion]
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from insertctl.bench.harness import bench_main, run_jobs
from insertctl.controller.tactile import InsertionMethod

OFFSETS_MM = (0.0, 0.25, 0.5, 1.0, 2.0, 3.0, 5.0)
TILTS_DEG = (0.0, 1.0, 2.0, 5.0, 10.0)
CAPTURED = 0.5  # the share of attempts that makes an offset captured

GLANCE_RECIPES = (
    "recipes/compliant_hand/table_iii.yaml",
    "recipes/compliant_hand/hand_study.yaml",  # each setting (variant): its hand and primitive
    "recipes/quickstart.yaml",
)
COLLABORATIVE_RECIPES = (
    "recipes/collaborative/table_i.yaml",
    "recipes/collaborative/table_ii.yaml",
)
TACTILE_RECIPE = "recipes/tactile/table_ii.yaml"
TACTILE_VARIANTS = ("vertical_0.5", "vertical_1.0", "vertical_2.0")


@dataclass(frozen=True)
class Job:
    kind: str
    recipe: str
    variant: str | None
    obj: str
    attempts: int


def _seed(*indices: float) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence([int(round(i * 1000)) for i in indices]))


# ---- one attempt per kind -------------------------------------------------------------------
def _glance_loop(job: Job) -> dict:
    from insertctl import parts
    from insertctl.episodes.glance_episode import GlanceEpisode
    from insertctl.recipe.loader import load_variant, typed
    from insertctl.scene.scene import InsertionScene, InvalidEpisode

    loaded = load_variant(job.recipe, job.variant)
    recipe = typed(loaded.recipe)
    primitive = parts.GLANCES.get(recipe.glance.name).load()(recipe.glance.params)
    index = list(loaded.objects).index(job.obj)
    cells = []
    with InsertionScene(recipe, loaded.objects) as scene:
        for i, offset in enumerate(OFFSETS_MM):
            wins = lost = 0
            for k in range(job.attempts):
                angle = 2 * math.pi * k / job.attempts
                error = np.array(
                    [offset * 1e-3 * math.cos(angle), offset * 1e-3 * math.sin(angle), 0, 0, 0]
                )
                episode = GlanceEpisode(scene, primitive, recipe)
                try:
                    glance = episode.begin(job.obj, error, _seed(recipe.seed, index, i, k))
                except InvalidEpisode:
                    lost += 1
                    continue
                wins += bool(glance.inserted)
            cells.append(_cell(offset, 0.0, wins, job.attempts, lost))
    return {"cells": cells}


def _collaborative(job: Job) -> dict:
    from insertctl.controller.orientation import no_correction
    from insertctl.episodes.collaborative import (
        CollaborativeWorker,
        descend,
        perturbed_by,
        settle_over,
    )
    from insertctl.recipe.loader import load_recipe, typed
    from insertctl.scene.scene import InvalidEpisode

    loaded = load_recipe(job.recipe)
    recipe = typed(loaded.recipe)
    worker = CollaborativeWorker(recipe, loaded.objects, [], {})
    p, rates = worker.p, worker.rates
    scheme = no_correction(None, {})
    scene, state = worker.scene_for(job.obj)
    cells = []
    try:
        for i, offset in enumerate(OFFSETS_MM):
            for j, tilt in enumerate(TILTS_DEG):
                wins = lost = 0
                for k in range(job.attempts):
                    rng = _seed(recipe.seed, i, j, k)
                    scene.reset(state)  # the hole back at the start's x-y too
                    scene.sensor_rng = np.random.default_rng(rng.integers(2**63))
                    angle = 2 * math.pi * k / job.attempts
                    axis = rng.uniform(0, 2 * math.pi)
                    t = math.radians(tilt)
                    orn = perturbed_by(scene, t * math.cos(axis), t * math.sin(axis))
                    xy = scene.hole_xy + offset * 1e-3 * np.array(
                        [math.cos(angle), math.sin(angle)]
                    )
                    try:
                        settle_over(scene, orn, xy, p, rates)
                        wins += descend(scene, scheme, orn, rng, p, rates).inserted
                    except InvalidEpisode:
                        lost += 1
                cells.append(_cell(offset, tilt, wins, job.attempts, lost))
    finally:
        worker.close()
    return {
        "cells": cells,
        "clearance_mm": recipe.scene.hole.clearance_for(loaded.objects[job.obj]),
    }


class _Offset(InsertionMethod):
    """The true in-hand pose, off by a known (dx mm, 0, dθ deg): a tactile estimate that far
    wrong (`TactileInsertionWorker` reads it as it reads the pose oracle)."""

    reads_truth = True

    def __init__(self, dx_mm: float, dtheta_deg: float) -> None:
        super().__init__("capture")
        self.error = np.array([dx_mm, 0.0, dtheta_deg])

    def from_truth(self, true, rng) -> np.ndarray:
        return np.asarray(true, dtype=float) + self.error


def _tactile(job: Job) -> dict:
    from insertctl.episodes.tactile_insertion import TactileInsertionWorker
    from insertctl.episodes.task import EpisodeTask
    from insertctl.recipe.loader import load_variant

    loaded = load_variant(job.recipe, job.variant)
    recipe = loaded.recipe
    index = list(loaded.objects).index(job.obj)
    worker = TactileInsertionWorker(recipe, loaded.objects, [], {})
    starts = [(d, 0.0) for d in OFFSETS_MM] + [(0.0, t) for t in TILTS_DEG[1:]]
    cells, episode = [], 0
    try:
        for offset, tilt in starts:
            wins = lost = 0
            for k in range(job.attempts):
                sign = 1.0 if k % 2 == 0 else -1.0
                worker.built = [("capture", _Offset(sign * offset, sign * tilt))]
                task = EpisodeTask("eval", episode, job.obj, index, k, 0)
                episode += 1
                record, _ = worker.trial(task)
                lost += bool(record["invalid"])
                wins += bool(record["success"])
            cells.append(_cell(offset, tilt, wins, job.attempts, lost))
    finally:
        worker.close()
    return {"cells": cells, "clearance_mm": recipe.scene.hole.clearance_mm}


RUN = {"glance_loop": _glance_loop, "collaborative": _collaborative, "tactile_insertion": _tactile}


def _run(job: Job) -> dict:
    return RUN[job.kind](job)


# ---- figures ------------------------------------------------------------------------------
def _cell(offset: float, tilt: float, wins: int, attempts: int, lost: int) -> dict:
    return {
        "offset_mm": offset,
        "tilt_deg": tilt,
        "inserted": wins,
        "attempts": attempts,
        "lost": lost,
        "rate": round(wins / attempts, 3),
    }


def capture_radius(cells: list[dict], along: str = "offset_mm") -> float | None:
    """The largest offset (or tilt) at which at least half the attempts went in, every smaller
    one too, the other coordinate at 0; None where the start at 0 fails that."""
    other = "tilt_deg" if along == "offset_mm" else "offset_mm"
    line = sorted((c for c in cells if c[other] == 0), key=lambda c: c[along])
    radius = None
    for c in line:
        if c["rate"] < CAPTURED:
            break
        radius = c[along]
    return radius


def jobs(kinds: list[str], attempts: int) -> list[Job]:
    from insertctl.recipe.loader import load_recipe, load_variant

    out = []
    if "glance_loop" in kinds:
        for path in GLANCE_RECIPES:
            for variant in list(load_recipe(path).recipe.variants) or [None]:
                loaded = load_variant(path, variant)
                names = loaded.recipe.eval.objects or list(loaded.objects)
                out += [Job("glance_loop", path, variant, o, attempts) for o in names]
    if "collaborative" in kinds:
        for path in COLLABORATIVE_RECIPES:
            recipe = load_recipe(path).recipe
            objects = recipe.eval.objects or recipe.scene.objects
            out += [Job("collaborative", path, None, o, attempts) for o in objects]
    if "tactile_insertion" in kinds:
        objects = load_recipe(TACTILE_RECIPE).recipe.scene.objects
        out += [
            Job("tactile_insertion", TACTILE_RECIPE, v, o, attempts)
            for v in TACTILE_VARIANTS
            for o in objects
        ]
    return out


def measure(kinds: list[str], attempts: int, workers: int, figure: Path | None) -> dict[str, Any]:
    todo = jobs(kinds, attempts)
    done = run_jobs(_run, todo, workers)
    out: dict[str, Any] = {
        "offsets_mm": list(OFFSETS_MM),
        "tilts_deg": list(TILTS_DEG),
        "attempts_per_cell": attempts,
        "captured_share": CAPTURED,
        "workers": workers,
        "kinds": {},
    }
    for job, result in zip(todo, done, strict=True):
        path = Path(job.recipe)
        setting = path.stem if path.parent.name == "recipes" else f"{path.parent.name}/{path.stem}"
        if job.variant is not None:
            setting += f"/{job.variant}"
        entry = {
            "recipe": job.recipe,
            "variant": job.variant,
            "object": job.obj,
            **{k: v for k, v in result.items() if k != "cells"},
            "capture_radius_mm": capture_radius(result["cells"]),
            "cells": result["cells"],
        }
        if job.kind != "glance_loop":
            entry["capture_tilt_deg"] = capture_radius(result["cells"], "tilt_deg")
        out["kinds"].setdefault(job.kind, {})[f"{setting}:{job.obj}"] = entry
    if figure is not None:
        _figure(out, figure)
    return out


def _lines(kind: str, entries: dict) -> dict[str, tuple[list, list, str]]:
    """label -> (offsets, success %, line style) at tilt 0: the glance settings averaged over
    their objects, each collaborative pair, each tactile peg and clearance."""
    groups: dict[str, list[dict]] = {}
    for name, entry in entries.items():
        setting, obj = name.rsplit(":", 1)
        key = (
            setting.split("/", 1)[-1]
            if kind == "glance_loop"
            else f"{setting.rsplit('/', 1)[-1]} {obj}"
        )
        groups.setdefault(key, []).append(entry)
    out = {}
    for key, group in groups.items():
        offsets = sorted({c["offset_mm"] for c in group[0]["cells"] if c["tilt_deg"] == 0})
        rates = [
            100
            * float(
                np.mean(
                    [
                        c["rate"]
                        for e in group
                        for c in e["cells"]
                        if c["tilt_deg"] == 0 and c["offset_mm"] == o
                    ]
                )
            )
            for o in offsets
        ]
        style = "--" if "hand_study" in key else "-"
        out[key + (f" (mean of {len(group)} objects)" if len(group) > 1 else "")] = (
            offsets,
            rates,
            style,
        )
    return out


def _figure(res: dict, path: Path) -> None:
    """Success against the offset at tilt 0, one panel per kind."""
    from insertctl.report.plotting import plt, save

    kinds = list(res["kinds"])
    fig, axes = plt().subplots(1, len(kinds), figsize=(5.6 * len(kinds), 4.6), squeeze=False)
    for ax, kind in zip(axes[0], kinds, strict=True):
        for label, (x, y, style) in _lines(kind, res["kinds"][kind]).items():
            ax.plot(x, y, style, marker="o", ms=3, label=label)
        ax.axhline(100 * CAPTURED, color="grey", lw=0.8, ls=":")
        ax.set(title=kind, xlabel="offset at the attempt (mm), tilt 0", ylabel="inserted (%)")
        ax.set_ylim(-3, 103)
        ax.legend(fontsize=6, loc="upper right")
    save(fig, path)


def replot(json_path: Path, figure: Path) -> None:
    """The figure again from a capture.json (no attempt re-run)."""
    import json

    _figure(json.loads(Path(json_path).read_text()), figure)


def _options(ap) -> None:
    ap.add_argument("--only", choices=sorted(RUN), action="append")
    ap.add_argument("--attempts", type=int, default=6, help="seeded attempts per cell")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--figure", type=Path, default=Path("results/bench/capture.png"))


def _summary(res: dict) -> list[str]:
    lines = []
    for kind, entries in res["kinds"].items():
        for name, e in entries.items():
            tilt = f", tilt {e['capture_tilt_deg']} deg" if "capture_tilt_deg" in e else ""
            lines.append(f"{kind} {name}: capture radius {e['capture_radius_mm']} mm{tilt}")
    return lines


main = bench_main(
    "insertctl.bench.capture",
    __doc__,
    _options,
    lambda args: measure(args.only or list(RUN), args.attempts, args.workers, args.figure),
    _summary,
    at_least_one=("attempts", "workers"),
)

if __name__ == "__main__":
    raise SystemExit(main())
