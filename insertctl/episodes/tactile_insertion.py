"""The `tactile_insertion` kind: the tactile paper's Table II (Sec. V-C).

- collect: the in-hand pose data of `tactile_pose` (`kind.params.data`), for the pose model.
  Its fingerprint reads only the data's settings, so variants that differ in the setting or
  the hole's clearance collect and train once.
- eval: one trial per episode. The peg lies on the table; the finger pivots it upright along
  the CITO plan; the gripper grasps it at a pose from a vision estimate (the peg's true pose
  plus Gaussian position and angle errors, AprilTag-like); in the Tilted setting a push turns
  it in the grasp; then the method (the controller):
  - `vis`: inserts as if the peg sat where vision and the grasp put it (centred, as aligned);
  - `vis_tac`: estimates the in-hand pose from both pads' images with the regression model
    and corrects the wrist;
  - `regrasp`: places the peg on the table, grasps it again, then corrects as `vis_tac`;
  - `pose_oracle` (not in the paper): corrects by the true in-hand pose.
  A method with `read_at: hover` reads the pose again over the hole, just before the descent,
  and the wrist corrects once more: the carry may have turned the peg in the hand.
  The peg is carried over the hole and pushed down under force control; success is the
  peg's bottom `full_depth_mm` deep within `trial_s`.

The trial's draws (vision errors, push) depend only on (seed, object, trial): every method
meets the same errors.
"""

from __future__ import annotations

import math

import numpy as np

from insertctl.episodes.kind import build_controllers
from insertctl.episodes.tactile_pose import PairImager, TactilePose, TactilePoseWorker
from insertctl.recipe.loader import typed

TRIAL_COLUMNS = [  # one row per pose a trial reads: after the grasp (insert), at the hover
    "episode_id",
    "pair",
    "object_name",
    "controller",
    "phase",
    "true_dx_mm",
    "true_dz_mm",
    "true_dtheta_deg",
    "est_dx_mm",
    "est_dz_mm",
    "est_dtheta_deg",
]


def vision_error(rng: np.random.Generator, params) -> np.ndarray:
    """The AprilTag-like estimate's error: position (x, y, z in m) and tilt (rad), Gaussian."""
    out = np.empty(4)
    out[:3] = rng.normal(0.0, params.vision_pos_std_mm * 1e-3, size=3)
    out[3] = rng.normal(0.0, math.radians(params.vision_angle_std_deg))
    return out


class TactileInsertionWorker:
    def __init__(self, recipe, objects, controllers, models) -> None:
        self.recipe = typed(recipe)
        self.objects = objects
        self.controller_comps, self.models = controllers, models
        self.pose: TactilePoseWorker | None = None  # the collect stage's displaced grasps
        self.imager: PairImager | None = None  # the eval stage's pad images
        self.rigs: dict = {}
        self.built = None

    def _pose_worker(self) -> TactilePoseWorker:
        if self.pose is None:
            self.pose = TactilePoseWorker(
                self.recipe, self.objects, self.controller_comps, self.models
            )
        return self.pose

    def _rig(self, name: str):
        from insertctl.planner.pivot import plan_pivot  # casadi and pybullet: not at validation

        # pybullet: not imported at validation
        from insertctl.scene.client import BulletClient
        from insertctl.scene.insertion_rig import (
            # pybullet: not imported at validation
            InsertionRig,
        )

        if name not in self.rigs:
            client = BulletClient()
            spec = self.objects[name]
            plan = plan_pivot(spec, self.recipe.kind.params.pivot)
            self.rigs[name] = (client, InsertionRig(self.recipe, spec, client, plan))
        return self.rigs[name][1]

    def run(self, task) -> tuple[dict, list[dict]]:
        if task.stage == "collect":
            return self._pose_worker().run(task)
        return self.trial(task)

    def images(self, rig, name: str, rng) -> np.ndarray:
        """Both pads' stored images of the peg as it sits now: (1, 2, h, w, 3) uint8."""
        if self.imager is None:
            self.imager = PairImager(self.recipe, self.objects)
        pair = self.imager.pair(name, rig.gripper.pad_views(rig.peg), rng)
        return np.array([pair], dtype=np.uint8)

    def trial(self, task) -> tuple[dict, list[dict]]:
        # pybullet: not imported at validation
        from insertctl.scene.scene import InvalidEpisode

        if self.built is None:
            self.built = build_controllers(self.controller_comps, self.models)
        name, method = self.built[task.controller_index]
        p = self.recipe.kind.params
        rig, (vision, regrasp_vision), push_deg, push_sign, noise = self.start(task)
        record = task.record(name) | {"setting": p.setting, "method": getattr(method, "method", name),
                                      "clearance_mm": float(self.recipe.scene.hole.clearance_for(self.objects[task.object_name]))}  # fmt: skip
        rows, reason, outcome = [], "", {}
        try:
            outcome = self._play(
                rig, task, method, (vision, regrasp_vision), push_deg, push_sign, noise, rows, name
            )
        except InvalidEpisode as exc:
            reason = str(exc)
        record |= {
            "success": bool(outcome.get("inserted", False)) and not reason,
            "invalid": bool(reason),
            "invalid_reason": reason,
            "sim_time_s": round(rig.time_s, 4),
        } | {k: v for k, v in outcome.items() if k != "inserted"}
        return record, rows

    def start(self, task):
        """The trial's world and draws, which depend on (seed, object, trial) alone, so that
        every method meets the same errors: (rig reset, (vision error, the regrasp's), push in
        deg, its sign, the trial's noise generator: images and the F/T sensor)."""
        p = self.recipe.kind.params
        rig = self._rig(task.object_name)
        rig.reset()
        init_rng, _ = task.rngs(self.recipe.seed)
        vision, regrasp_vision = vision_error(init_rng, p), vision_error(init_rng, p)
        push_deg = init_rng.uniform(*p.push_deg)
        push_sign = 1.0 if init_rng.random() < 0.5 else -1.0
        noise = np.random.default_rng(init_rng.integers(2**63))
        return rig, (vision, regrasp_vision), push_deg, push_sign, noise

    def grasped(self, rig, vision, push_deg, push_sign) -> dict:
        """Pivot the lying peg upright, grasp it at the vision estimate and (Tilted) push it in
        the grasp. The record's fields so far; `failure` set where the trial ends here."""
        run = rig.pivot.run(rig.plan, rig.dt, restore=False)
        rig.time_s += len(run.t_s) * rig.dt
        rig.c.resetBasePositionAndOrientation(rig.pivot.finger, [0.35, 0.25, 0.01], [0, 0, 0, 1])
        out = {"pivot_tilt_deg": round(run.final_tilt_deg, 3), "pivot_upright": run.upright}
        if not run.upright:
            return out | {"inserted": False, "failure": "pivot"}
        peg = rig.peg_state()
        rig.grasp_at(peg.centre + vision[:3], peg.tilt + vision[3])
        true = self.in_hand(rig)
        out |= {"grasp_dx_mm": true[0], "grasp_dz_mm": true[1], "grasp_dtheta_deg": true[2],
                "grasp_tilt_out_deg": rig.tilt_out_of_pads_deg()}  # fmt: skip
        if not self._held(rig):  # e.g. the first finger's touch tipped the standing peg over
            return out | {"inserted": False, "failure": "grasp"}
        if self.recipe.kind.params.setting == "tilted":
            out["push_deg"] = round(rig.push(push_deg, push_sign), 3)
        return out

    def _play(self, rig, task, method, visions, push_deg, push_sign, noise, rows, name) -> dict:
        vision, regrasp_vision = visions
        out = self.grasped(rig, vision, push_deg, push_sign)
        if "failure" in out:
            return out
        if method.regrasp:  # place it, look again, grasp it again
            rig.place()
            peg = rig.peg_state()
            if abs(math.degrees(peg.tilt)) > 30:
                return out | {"inserted": False, "failure": "fell"}
            rig.grasp_at(peg.centre + regrasp_vision[:3], peg.tilt + regrasp_vision[3])
        true = self.in_hand(rig)
        if not self._held(rig):
            return out | {"inserted": False, "failure": "dropped"}
        estimate = self._read(rig, task, method, true, noise, rows, name, "insert")
        reread, again = None, {}
        if method.read_at == "hover" and (method.reads_truth or method.tactile):

            def reread():  # over the hole, just before the descent: read the pads again
                est = self._read(rig, task, method, self.in_hand(rig), noise, rows, name, "hover")
                again.update(zip(("hover_est_dx_mm", "hover_est_dz_mm", "hover_est_dtheta_deg"), map(float, est), strict=True))  # fmt: skip
                return tuple(float(x) for x in est)

        # the wrist turns the peg upright as it believes it sits in the hand
        inserted, depth, t, ft = rig.insert(tuple(float(x) for x in estimate), noise, reread)
        out |= {"in_hand_dx_mm": true[0], "in_hand_dz_mm": true[1], "in_hand_dtheta_deg": true[2],
                "est_dx_mm": float(estimate[0]), "est_dz_mm": float(estimate[1]),
                "est_dtheta_deg": float(estimate[2]), "depth_mm": round(depth, 3),
                "insert_time_s": round(t, 3), "failure": "" if inserted else "insertion"} | ft | again  # fmt: skip
        return out | {"inserted": inserted}

    def _read(self, rig, task, method, true, noise, rows, name, phase) -> np.ndarray:
        """The method's estimate of the in-hand pose as the peg sits now (the truth for the
        oracle, the pads' images through the model for a tactile method, centred for Vis),
        logged as one row of the trial's table."""
        estimate = method.read(true, lambda: self.images(rig, task.object_name, noise), noise)
        rows.append({"episode_id": task.episode_id, "pair": len(rows), "object_name": task.object_name, "controller": name,
                     "phase": phase, **dict(zip(TRIAL_COLUMNS[5:8], map(float, true), strict=True)),
                     **dict(zip(TRIAL_COLUMNS[8:], map(float, estimate), strict=True))})  # fmt: skip
        return estimate

    @staticmethod
    def _held(rig) -> bool:
        """Both pads press the peg, and it is between them (not hanging off an edge)."""
        views = rig.gripper.pad_views(rig.peg)
        return (
            all(v.normal_force_n > 1.0 for v in views)
            and abs(views[0].v_mm) < rig.gripper.p.pad_height_mm
        )

    @staticmethod
    def in_hand(rig) -> tuple[float, float, float]:
        """The peg's in-hand pose as pad 0 reports it (dx, dz mm, dθ deg about the closing
        axis, relative to the palm)."""
        v = rig.gripper.pad_views(rig.peg)[0]
        return round(v.u_mm, 4), round(v.v_mm, 4), round(math.degrees(v.theta_rad), 4)

    def close(self) -> None:
        if self.pose is not None:
            self.pose.close()
        for client, _ in self.rigs.values():
            client.close()
        self.rigs.clear()


class TactileInsertion(TactilePose):
    name = "tactile_insertion"
    unused = ("uncertainty", "episode", "glance")  # a floating wrist carries the gripper
    worker_class = TactileInsertionWorker
    report_target = "insertctl.report.tactile:insertion_report"
    default_table = "tactile_insertion"
    join_target = "insertctl.report.tactile:table_ii_join"

    def columns_for(self, stage: str) -> list[str]:
        return super().columns_for("collect") if stage == "collect" else TRIAL_COLUMNS

    def stage_sections(self, stage: str):
        if stage == "collect":  # the pose data reads neither the hole nor the setting
            return ("seed", "kind.name", "kind.params.data", "scene.robot", "scene.hand",
                    "scene.tactile", "scene.objects", "scene.objects_dir", "physics")  # fmt: skip
        return None


TACTILE_INSERTION = TactileInsertion()
