"""Speed of the tactile pipeline (recipes/tactile/table_i.yaml, 320 × 240 images).

* ``images_per_s``: image pairs per second on one core, the whole data pipeline of the
  tactile_pose kind (grasp in pybullet, the pads' views, both images, their stored blocks), as
  collect runs it (target >= 30).
* ``ratio_vs_raw``: the image pipeline alone (depth raster, gel smoothing, shading, noise,
  stored blocks) of insertctl against a bare numpy/scipy script doing the same with no
  insertctl code, on the same grasps' views: raw's time over insertctl's (target >= 0.8). The
  two must agree pixel for pixel without noise (`max_abs_diff`).
* ``infer_ms``: the regression estimator of the recipe's size on one pair (batch 1) and per
  pair in a batch of 50, one thread (the weights are untrained: the cost does not depend on
  them).
* ``pivot_solve_s``: the pivot plan of peg M, solved from scratch (where a planner is present).

Rounds are interleaved and each side's best kept.

    python -m insertctl.bench.tactile --out results/bench/tactile.json
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from insertctl.bench.harness import bench_main
from insertctl.episodes.tactile_pose import TactilePoseWorker
from insertctl.episodes.task import EpisodeTask
from insertctl.model.pose_vit import ARCH, PoseEstimator, build_network
from insertctl.objects.library import PACKAGE_OBJECTS, load_library
from insertctl.planner.pivot import PivotParams, plan_pivot
from insertctl.recipe.loader import load_recipe, typed

RECIPE = Path("recipes/tactile/table_i.yaml")


def raw_grid(sp) -> dict:
    """What a bare script computes once: the pixel centres (mm) and the lights."""
    w_px, h_px = sp["width_px"], sp["height_px"]
    col_mm, row_mm = sp["pad_width_mm"] / w_px, sp["pad_height_mm"] / h_px
    u = ((np.arange(w_px) + 0.5) * col_mm - sp["pad_width_mm"] / 2).astype(np.float32)
    v = ((np.arange(h_px) + 0.5) * row_mm - sp["pad_height_mm"] / 2).astype(np.float32)
    uu, vv = np.meshgrid(u, v)
    el = math.radians(sp["light_elevation_deg"])
    lights = [(math.cos(el) * math.cos(a), math.cos(el) * math.sin(a), math.sin(el))
              for a in np.radians([90.0, 210.0, 330.0])]  # fmt: skip
    return {"uu": uu, "vv": vv, "lights": lights, "col_mm": col_mm, "row_mm": row_mm,
            "background": sp["background"].astype(np.float32)}  # fmt: skip


def raw_pair(views, face, sp, k: int, noise, grid: dict) -> np.ndarray:
    """Both pads' stored images with numpy and scipy only: the same raster, gel and shading
    as `insertctl.scene.tactile`, written out (face = (width, height, groove width, groove
    depth) mm; sp = the sensor's parameters as plain numbers; grid from `raw_grid`)."""
    from scipy.ndimage import gaussian_filter

    w_px, h_px = sp["width_px"], sp["height_px"]
    uu, vv, lights = grid["uu"], grid["vv"], grid["lights"]
    col_mm, row_mm = grid["col_mm"], grid["row_mm"]
    width, height, gw, gd = face
    out = []
    for u0, v0, theta, force in views:
        c, s = math.cos(theta), math.sin(theta)
        x, y = c * (uu - u0) + s * (vv - v0), -s * (uu - u0) + c * (vv - v0)
        px = 0.5 * (col_mm + row_mm)
        ax, ay = np.abs(x), np.abs(y)
        on = np.clip(0.5 - np.maximum(ax - width / 2, ay - height / 2) / px, 0, 1)
        groove = np.clip(0.5 - (np.minimum(ax, ay) - gw / 2) / px, 0, 1) if gw > 0 else 0.0
        press = min(sp["max_indent_mm"], max(0.0, force) * sp["indent_mm_per_n"])
        press = min(press, sp["gel_thickness_mm"])
        d = on * (press - groove * (press - max(0.0, press - gd)))
        img = grid["background"].copy()
        if d.any():
            d = d.astype(np.float32)
            sm = gaussian_filter(d, (sp["blur_mm"] / row_mm, sp["blur_mm"] / col_mm),
                                 mode="nearest", truncate=3.0)  # fmt: skip
            m = d > 0.5 * d.max()
            sm[m] = np.maximum(sm[m], d[m])
            gy, gx = np.gradient(sm, row_mm, col_mm)
            inv = 1.0 / np.sqrt(gx * gx + gy * gy + 1.0)
            for ch, (lx, ly, lz) in enumerate(lights):
                img[..., ch] += np.float32(sp["shading_gain"]) * (
                    (np.float32(lz) - np.float32(lx) * gx - np.float32(ly) * gy) * inv
                    - np.float32(lz)
                )
        if noise is not None and sp["noise_std"] > 0:
            img += np.float32(sp["noise_std"]) * noise.standard_normal(img.shape, dtype=np.float32)
        img = np.clip(np.rint(img), 0, 255).astype(np.uint8)
        blocks = img.reshape(h_px // k, k, w_px // k, k, 3).mean(axis=(1, 3), dtype=np.float32)
        out.append(np.rint(blocks).astype(np.uint8))
    return np.array(out)


def _grasps(worker, n: int, seed: int = 0):
    """n grasps' views of peg M at the recipe's random displacements."""
    rng = np.random.default_rng(seed)
    p = worker.p
    half = np.array([p.dx_range_mm, p.dz_range_mm, p.dtheta_range_deg])
    return [
        worker.rig.grasp("tactile_peg_m", *cmd, p) for cmd in rng.uniform(-1, 1, size=(n, 3)) * half
    ]


def images_and_ratio(recipe_path: Path, pairs: int, rounds: int) -> dict[str, Any]:
    loaded = load_recipe(recipe_path, overrides=[f"kind.params.pairs_per_episode={pairs}"])
    recipe = typed(loaded.recipe)
    worker = TactilePoseWorker(recipe, loaded.objects, [recipe.collect.policy], {})
    try:
        task = EpisodeTask("collect", 0, "tactile_peg_m", 1, 0, 0)
        views = _grasps(worker, pairs)
        plain = [[(v.u_mm, v.v_mm, v.theta_rad, v.normal_force_n) for v in pair] for pair in views]
        face = worker.imager.faces["tactile_peg_m"]
        face_t = (face.width, face.height, face.groove_width, face.groove_depth)
        sensor = worker.imager.sensor
        sp = sensor.p.model_dump() | {"background": sensor.background}
        k = worker.p.store_downsample
        # the two pipelines agree without noise
        a = np.array(worker.imager.pair("tactile_peg_m", views[0], None))
        grid = raw_grid(sp)
        diff = int(np.abs(a.astype(int) - raw_pair(plain[0], face_t, sp, k, None, grid)).max())
        best = {"pipeline": math.inf, "raw": math.inf, "images": math.inf}
        for r in range(rounds):
            order = ("pipeline", "raw", "images") if r % 2 == 0 else ("images", "raw", "pipeline")
            for side in order:
                noise = np.random.default_rng(r)
                t = time.perf_counter()
                if side == "pipeline":
                    for pair in views:
                        worker.imager.pair("tactile_peg_m", pair, noise)
                elif side == "raw":
                    for pair in plain:
                        raw_pair(pair, face_t, sp, k, noise, grid)
                else:
                    worker.pairs(task, np.random.default_rng(r))
                best[side] = min(best[side], time.perf_counter() - t)
    finally:
        worker.close()
    p = sensor.p
    return {
        "recipe": str(recipe_path),
        "image_px": [p.width_px, p.height_px],
        "stored_px": [p.width_px // k, p.height_px // k],
        "pairs": pairs,
        "rounds": rounds,
        "images_per_s": round(pairs / best["images"], 2),
        "image_pipeline_pairs_per_s": round(pairs / best["pipeline"], 2),
        "raw_pairs_per_s": round(pairs / best["raw"], 2),
        "ratio_vs_raw": round(best["raw"] / best["pipeline"], 3),
        "max_abs_diff": diff,
    }


def infer_ms(recipe_path: Path, rounds: int) -> dict[str, float]:
    import torch

    recipe = typed(load_recipe(recipe_path).recipe)
    params = next(m.params for m in recipe.train.models if m.params.head == "regression")
    k = recipe.kind.params.store_downsample
    sp = recipe.scene.tactile.params
    h, w = sp.height_px // k, sp.width_px // k
    arch = {a: getattr(params, a) for a in ARCH}
    torch.manual_seed(0)
    net = build_network(arch, h, w)
    arrays = {f"w.{n}": t.detach().numpy() for n, t in net.state_dict().items()}
    arrays |= {"x_mean": np.zeros(6, np.float32), "x_std": np.ones(6, np.float32),
               "y_mean": np.zeros(3, np.float32), "y_std": np.ones(3, np.float32)}  # fmt: skip
    est = PoseEstimator({"arch": arch, "image_hw": [h, w], "arrays": arrays}, threads=1)
    images = np.random.default_rng(0).integers(0, 256, (50, 2, h, w, 3), dtype=np.uint8)
    est.estimate(images[:1])
    one, batch = math.inf, math.inf
    for _ in range(rounds):
        t = time.perf_counter()
        for i in range(10):
            est.estimate(images[i : i + 1])
        one = min(one, (time.perf_counter() - t) / 10)
        t = time.perf_counter()
        est.estimate(images)
        batch = min(batch, (time.perf_counter() - t) / 50)
    return {"infer_ms": round(one * 1e3, 3), "infer_ms_per_pair_batch_50": round(batch * 1e3, 3)}


def pivot_solve_s() -> dict[str, float]:
    spec = load_library(PACKAGE_OBJECTS)["tactile_peg_m"]
    t = time.perf_counter()
    plan = plan_pivot(spec, PivotParams())
    return {"pivot_solve_s": round(time.perf_counter() - t, 3), "pivot_solved": plan.solved}


def _options(ap) -> None:
    ap.add_argument("--recipe", type=Path, default=RECIPE)
    ap.add_argument("--pairs", type=int, default=40)
    ap.add_argument("--rounds", type=int, default=3)


def _measure(args) -> dict[str, Any]:
    res = images_and_ratio(args.recipe, args.pairs, args.rounds)
    return res | infer_ms(args.recipe, args.rounds) | pivot_solve_s()


def _summary(res: dict):
    yield (
        f"tactile: {res['images_per_s']} image pairs/s per worker at {res['image_px'][0]} x {res['image_px'][1]} "
        f"(target >= 30), image pipeline ratio_vs_raw {res['ratio_vs_raw']} (target >= 0.8, max diff {res['max_abs_diff']}), "
        f"inference {res['infer_ms']} ms per pair, pivot plan {res['pivot_solve_s']} s"
    )


main = bench_main(
    "insertctl.bench.tactile",
    __doc__,
    _options,
    _measure,
    _summary,
    ok=lambda res: res["max_abs_diff"] <= 1 and math.isfinite(res["ratio_vs_raw"]),
    at_least_one=("rounds", "pairs"),
)

if __name__ == "__main__":
    raise SystemExit(main())
