"""One glance-loop episode (compliant-hand paper III): its steps and its seeded run."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np

from insertctl.episodes.task import EpisodeTask
from insertctl.recipe.schema import UncertaintyConfig
from insertctl.scene.scene import InvalidEpisode
from insertctl.units import deg_to_rad, m_to_mm, mm_to_m, rad_to_deg


def sample_error(rng: np.random.Generator, u: UncertaintyConfig) -> np.ndarray:
    """(x, y, yaw, roll, pitch) in m and rad, each uniform in its recipe range."""
    half = np.array(
        [mm_to_m(u.x_range_mm), mm_to_m(u.y_range_mm), deg_to_rad(u.yaw_deg)]
        + [deg_to_rad(u.roll_pitch_deg)] * 2
    )
    return rng.uniform(-1.0, 1.0, size=5) * half


def planar_error(err6: np.ndarray) -> tuple[float, float, float]:
    """(x_mm, y_mm, yaw_deg) from the scene's (x, y, z, roll, pitch, yaw)."""
    return m_to_mm(err6[0]), m_to_mm(err6[1]), rad_to_deg(err6[5])


class GlanceEpisode:
    """One glance-loop episode as steps (compliant-hand paper III, IV-A): `begin` resets the
    scene at the drawn error and takes the first glance; each `advance` lifts the object,
    moves the wrist by the action and glances again. The insertion classifier, where one is
    given, decides when the episode ends; ground truth is kept beside it. Both the eval stage
    and `insertctl/GlanceInsertion-v0` drive episodes through this.
    """

    def __init__(self, scene, glance_primitive, recipe, classifier=None) -> None:
        self.scene, self.primitive, self.recipe = scene, glance_primitive, recipe
        self.classifier = classifier

    def begin(self, object_name: str, error0: np.ndarray, rng: np.random.Generator, hole=None):
        self.n_glances = 0
        self.outcome, self.reason = "", ""
        self.false_positives = self.false_negatives = 0
        self.scene.reset(object_name, error0, rng, hole=hole)  # a grasp that failed: invalid
        return self._glance()

    def _glance(self):
        """Glance; set the flags. The outcome is decided here unless the episode goes on."""
        scene = self.scene
        self.before = planar_error(scene.error())
        glance = self.primitive.run(scene)
        self.n_glances += 1
        self.glance = glance
        self.inserted = glance.inserted  # ground truth
        self.predicted = (
            self.classifier.inserted(glance) if self.classifier is not None else self.inserted
        )
        if self.predicted and not self.inserted:
            self.false_positives += 1
        if self.inserted and not self.predicted:
            self.false_negatives += 1
        if self._lost():
            return glance
        if self.predicted:
            self.outcome = "success" if self.inserted else "false_positive"
        elif self.n_glances >= self.recipe.episode.max_glances:
            self.outcome = "failed"
        return glance

    def _lost(self) -> bool:
        """A lost object ends the episode as invalid with its reason (the tables count it),
        found after a glance or after the move between glances, drifted or not."""
        dropped = self.scene.dropped()
        if dropped:
            self.outcome, self.reason = "invalid", dropped
        return bool(dropped)

    @property
    def done(self) -> bool:
        return bool(self.outcome)

    def advance(self, action: np.ndarray, aim=None):
        """Lift, move by the action (m, m, rad, hole frame), glance; None when the object was
        lost on the way (invalid) or the move drifted out of bounds (the episode ends there).
        `aim(scene)`, where given, replaces the action once the object hangs free above the
        surface (data collection aiming at an error)."""
        scene = self.scene
        self.move = action  # the move made, logged beside the glance it follows
        pos, yaw = scene.flange()
        hover = scene.hover_height()
        scene.move_to([pos[0], pos[1], hover], yaw)
        if aim is not None:
            action = self.move = aim(scene)
        scene.move_to([pos[0] + action[0], pos[1] + action[1], hover], yaw + action[2])
        if self._lost():
            return None
        if scene.evaluate()["drifted"]:
            self.outcome = "drifted"
            return None
        return self._glance()


def run_episode(
    scene, task: EpisodeTask, glance_primitive, controller, recipe, classifier=None
) -> tuple[dict, list[dict]]:
    """One seeded episode of the stage: `GlanceEpisode.begin`, then a step per glance with the
    controller's action in metres and radians, as `insertctl/GlanceInsertion-v0` steps the
    same `GlanceEpisode` (an invalid state ends the episode here)."""
    init_rng, run_rng = task.rngs(recipe.seed)
    error0 = sample_error(init_rng, recipe.uncertainty)
    episode = GlanceEpisode(scene, glance_primitive, recipe, classifier)
    goes_on = controller.continues_after_insertion
    glances: list[dict] = []
    split = (
        "test"
        if task.stage == "collect" and task.trial >= recipe.collect.episodes_per_object
        else "train"
    )
    try:
        episode.begin(task.object_name, error0, run_rng)
        controller.begin()  # a controller with a memory (a_{t-1}) starts afresh
        glance = episode.glance
        while True:
            glances.append(_glance_row(task, episode, split))
            if goes_on and episode.outcome in ("success", "false_positive"):
                episode.outcome = "" if episode.n_glances < recipe.episode.max_glances else "failed"
            if episode.done:
                break
            action = controller.act(glance, run_rng)
            try:
                episode.advance(action, aim=controller.aim)
            finally:  # the move made: the action, or the aim that replaced it once lifted
                move = episode.move
                glances[-1].update(
                    action_dx_mm=m_to_mm(move[0]),
                    action_dy_mm=m_to_mm(move[1]),
                    action_dyaw_deg=rad_to_deg(move[2]),
                )
            if episode.outcome == "drifted":
                break
            glance = episode.glance
    except InvalidEpisode as exc:
        episode.outcome, episode.reason = "invalid", str(exc)
    outcome = episode.outcome
    final = planar_error(scene.error()) if outcome != "invalid" else (float("nan"),) * 3
    record = {
        **asdict(task),
        "controller": "",  # filled by the stage
        "outcome": outcome,
        "success": outcome == "success",
        "invalid": outcome == "invalid",
        "invalid_reason": episode.reason,
        "n_glances": len(glances),
        "false_positives": episode.false_positives,
        "false_negatives": episode.false_negatives,
        "init_x_mm": m_to_mm(error0[0]),
        "init_y_mm": m_to_mm(error0[1]),
        "init_yaw_deg": rad_to_deg(error0[2]),
        "init_roll_deg": rad_to_deg(error0[3]),
        "init_pitch_deg": rad_to_deg(error0[4]),
        "final_x_mm": final[0],
        "final_y_mm": final[1],
        "final_yaw_deg": final[2],
        "sim_time_s": scene.time_s,
    }
    return record, glances


def _glance_row(task: EpisodeTask, episode: GlanceEpisode, split: str) -> dict:
    """Errors are the object's pose in the hole frame (object minus hole), before the glance;
    the in-grasp pose is the object's in the palm frame under the push-down, and
    explore_tilt_deg how far the exploration then turned it in the grasp (at most)."""
    glance, before = episode.glance, episode.before
    ig = glance.in_grasp
    return {
        "episode_id": task.episode_id,
        "object_name": task.object_name,
        "glance": episode.n_glances - 1,
        "split": split,
        "err_x_mm": before[0],
        "err_y_mm": before[1],
        "err_yaw_deg": before[2],
        "tilt_roll_deg": rad_to_deg(glance.tilt[0]),
        "tilt_pitch_deg": rad_to_deg(glance.tilt[1]),
        "grasp_x_mm": m_to_mm(ig[0]),
        "grasp_y_mm": m_to_mm(ig[1]),
        "grasp_z_mm": m_to_mm(ig[2]),
        "grasp_roll_deg": rad_to_deg(ig[3]),
        "grasp_pitch_deg": rad_to_deg(ig[4]),
        "grasp_yaw_deg": rad_to_deg(ig[5]),
        "explore_tilt_deg": rad_to_deg(glance.explore_tilt),
        "contact": glance.contact,
        "inserted": episode.inserted,
        "predicted_inserted": episode.predicted,
        # the action taken after this glance (none after the glance that inserted)
        "action_dx_mm": float("nan"),
        "action_dy_mm": float("nan"),
        "action_dyaw_deg": float("nan"),
        "flange_yaw_rad": glance.flange_yaw,
        "f_x_n": float(glance.pushdown_force_xy[0]),
        "f_y_n": float(glance.pushdown_force_xy[1]),
        "obs": glance.encoded.ravel().tolist(),
        "obs_bins": int(glance.encoded.shape[0]),
        "samples": glance.samples.ravel().tolist(),
        "phases": glance.phases.tolist(),
    }
