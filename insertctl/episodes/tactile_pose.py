"""The `tactile_pose` kind: in-hand pose data and estimation of the tactile paper (Sec. V-B).

An episode is a batch of grasps of one peg, each at a random SE(2) displacement (dx, dz, dθ)
from the centred grasp: the rig squeezes the peg and holds it under gravity, the pads report
its pose, and the two GelSight images are made from that contact (`insertctl.scene.tactile`).
The labels are the physics-reported displacement, not the commanded one (both are kept).

- collect: the image pairs, stored as uint8 arrays (the sensor's image averaged over
  `store_downsample`² pixel blocks) with their labels: `data/collect/pairs.parquet`.
- eval: the same grasps on the eval objects with another seed stream; the controller is a
  pose estimator (`tactile_estimate`), whose estimate per pair is stored beside the truth.

The displacements and the images depend only on (seed, stage, object, trial), so every
estimator of an eval stage sees the same images.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl import parts
from insertctl.episodes.kind import EpisodeKind, build_controllers
from insertctl.recipe.loader import typed
from insertctl.scene.tactile import downsample

PAIR_COLUMNS = [
    "episode_id",
    "pair",
    "object_name",
    "dx_mm",
    "dz_mm",
    "dtheta_deg",
    "cmd_dx_mm",
    "cmd_dz_mm",
    "cmd_dtheta_deg",
    "force_0_n",
    "force_1_n",
]
IMAGE_COLUMNS = ["image_h", "image_w", "images"]
ESTIMATE_COLUMNS = ["controller", "est_dx_mm", "est_dz_mm", "est_dtheta_deg"]


def pose_params(recipe):
    """The displaced grasps' parameters: the kind's own, or its `data` (tactile_insertion)."""
    params = recipe.kind.params
    return getattr(params, "data", params)


class PairImager:
    """Both pads' stored images of an object from the pads' views: the recipe's sensor, each
    object's face, averaged over `store_downsample`² blocks. No physics of its own."""

    def __init__(self, recipe, objects) -> None:
        # pybullet: not imported at validation
        from insertctl.scene.tactile import Face

        sensor = recipe.scene.tactile
        self.sensor = parts.TACTILE_SENSORS.get(sensor.name).load()(sensor.params)
        self.faces = {name: Face.of(spec) for name, spec in objects.items()}
        self.k = pose_params(recipe).store_downsample

    def pair(self, name: str, views, rng: np.random.Generator | None) -> list[np.ndarray]:
        """[pad 0's image, pad 1's image], each (h, w, 3) uint8 at the stored resolution."""
        # pybullet: not imported at validation
        from insertctl.scene.tactile import pad_images

        images = pad_images(self.sensor, self.faces[name], views, rng)
        return [downsample(im, self.k) for im in images]


class TactilePoseWorker:
    def __init__(self, recipe, objects, controllers, models) -> None:
        # pybullet: not imported at validation
        from insertctl.scene.client import BulletClient
        from insertctl.scene.grasp_rig import GraspRig

        self.recipe = typed(recipe)
        self.p = pose_params(recipe)
        self.client = BulletClient()
        self.rig = GraspRig(recipe, objects, self.client)
        self.imager = PairImager(recipe, objects)
        self.controllers = build_controllers(controllers, models)

    def pairs(self, task, rng: np.random.Generator):
        """(labels per pair, images (N, 2, h, w, 3) uint8) of one episode's grasps."""
        p = self.p
        half = np.array([p.dx_range_mm, p.dz_range_mm, p.dtheta_range_deg])
        commands = rng.uniform(-1.0, 1.0, size=(p.pairs_per_episode, 3)) * half
        noise = np.random.default_rng(rng.integers(2**63))
        labels, images = [], []
        for cmd in commands:
            views = self.rig.grasp(task.object_name, *cmd, p)
            images.append(self.imager.pair(task.object_name, views, noise))
            v0 = views[0]
            labels.append((v0.u_mm, v0.v_mm, math.degrees(v0.theta_rad), *cmd,
                           v0.normal_force_n, views[1].normal_force_n))  # fmt: skip
        return np.array(labels), np.array(images, dtype=np.uint8)

    def run(self, task) -> tuple[dict, list[dict]]:
        init_rng, _ = task.rngs(self.recipe.seed)  # images independent of the estimator
        labels, images = self.pairs(task, init_rng)
        name, estimator = self.controllers[task.controller_index]
        base = [
            {"episode_id": task.episode_id, "pair": i, "object_name": task.object_name,
             **dict(zip(PAIR_COLUMNS[3:], map(float, row), strict=True))}
            for i, row in enumerate(labels)
        ]  # fmt: skip
        record = task.record(name) | {
            "pairs": len(labels),
            "invalid": False,
            "invalid_reason": "",
            "sim_time_s": self.rig.sim_time_s(len(labels), self.p),
        }
        if task.stage == "collect":
            _, _, h, w, _ = images.shape
            for row, pair in zip(base, images, strict=True):
                row |= {"image_h": h, "image_w": w, "images": pair.tobytes()}
            return record, base
        estimate = estimator.estimate(images)
        errors = np.abs(estimate - labels[:, :3])
        record |= {f"mae_{c}": float(e) for c, e in zip(("dx_mm", "dz_mm", "dtheta_deg"),
                                                         errors.mean(axis=0), strict=True)}  # fmt: skip
        for row, est in zip(base, estimate, strict=True):
            row |= {
                "controller": name,
                **dict(zip(ESTIMATE_COLUMNS[1:], map(float, est), strict=True)),
            }
        return record, base

    def close(self) -> None:
        self.client.close()


class TactilePose(EpisodeKind):
    name = "tactile_pose"
    replayable = True  # `insertctl show`, through the kind's own trial
    # the gripper's palm is fixed: no robot carries it
    unused = ("uncertainty", "episode", "glance", "scene.robot")
    rows = "pairs"
    columns = PAIR_COLUMNS + IMAGE_COLUMNS
    row_order = ("episode_id", "pair")
    shapes = ("box",)

    def columns_for(self, stage: str) -> list[str]:
        return PAIR_COLUMNS + (IMAGE_COLUMNS if stage == "collect" else ESTIMATE_COLUMNS)

    worker_class = TactilePoseWorker
    report_target = "insertctl.report.tactile:pose_report"
    default_table = "tactile_pose"

    def problems(self, recipe, objects) -> list[str]:
        out = super().problems(recipe, objects)
        # the loader has checked the capabilities: a tactile_image sensor (its image size in
        # width_px, height_px) and a parallel_jaw hand (its widest peg in stroke_mm)
        sensor = recipe.scene.tactile
        k = pose_params(recipe).store_downsample
        where = "kind.params.data" if hasattr(recipe.kind.params, "data") else "kind.params"
        for side in ("width_px", "height_px"):
            if getattr(sensor.params, side) % k:
                out.append(
                    f"{where}.store_downsample: {k} does not divide scene.tactile.params.{side} ({getattr(sensor.params, side)})"
                )
        for i, (name, spec) in enumerate(objects.items()):
            if (
                spec.shape.type == "box"
                and spec.shape.width_mm >= recipe.scene.hand.params.stroke_mm
            ):
                out.append(
                    f"scene.objects.{i}: {name!r} ({spec.shape.width_mm:g} mm) does not fit the gripper's stroke"
                )
        return out


TACTILE_POSE = TactilePose()
