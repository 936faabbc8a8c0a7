"""One insertion episode, and the task description that seeds it."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from insertctl.recipe.schema import UncertaintyConfig
from insertctl.scene.scene import InvalidEpisode
from insertctl.units import deg_to_rad, m_to_mm, mm_to_m, rad_to_deg

STAGE_CODES = {"collect": 1, "eval": 2, "show": 3}


@dataclass(frozen=True)
class EpisodeTask:
    """The unit of work: one whole episode. Its numbers depend only on these fields + the recipe."""

    stage: str
    episode_id: int  # unique within the stage; results are ordered by it
    object_name: str
    object_index: int
    trial: int  # index of the episode for this object; same trial → same initial error
    controller_index: int  # into the stage's controller list

    @property
    def key(self) -> str:
        return f"{self.episode_id:06d}"

    def record(self, controller: str) -> dict:
        """The fields every episode record starts with: which episode this was."""
        return {
            "stage": self.stage,
            "episode_id": self.episode_id,
            "object_name": self.object_name,
            "object_index": self.object_index,
            "trial": self.trial,
            "controller_index": self.controller_index,
            "controller": controller,
        }

    def rngs(self, seed: int) -> tuple[np.random.Generator, np.random.Generator]:
        """(initial-error generator, run generator). The initial error does not depend on the
        controller, so controllers are compared on the same starts."""
        base = [seed, STAGE_CODES[self.stage], self.object_index, self.trial]
        init = np.random.default_rng(np.random.SeedSequence(base))
        run = np.random.default_rng(np.random.SeedSequence([*base, self.controller_index + 1]))
        return init, run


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


def run_episode(
    scene, task: EpisodeTask, glance_primitive, controller, recipe
) -> tuple[dict, list[dict]]:
    init_rng, run_rng = task.rngs(recipe.seed)
    error0 = sample_error(init_rng, recipe.uncertainty)
    scene.reset(task.object_name, error0, run_rng)
    ep = recipe.episode
    glances: list[dict] = []
    outcome, reason = "failed", ""
    try:
        for g in range(ep.max_glances):
            before = planar_error(scene.error())
            glance = glance_primitive.run(scene)
            result = scene.evaluate()
            glances.append(_glance_row(task, g, before, glance, result["success"]))
            if result["success"]:
                outcome = "success"
                break
            pos, yaw = scene.flange()
            action = controller.act(glance, run_rng)
            glances[-1].update(
                action_dx_mm=m_to_mm(action[0]),
                action_dy_mm=m_to_mm(action[1]),
                action_dyaw_deg=rad_to_deg(action[2]),
            )
            hover = scene.hover_height()
            scene.move_to([pos[0], pos[1], hover], yaw)
            scene.move_to([pos[0] + action[0], pos[1] + action[1], hover], yaw + action[2])
            if scene.evaluate()["drifted"]:
                outcome = "drifted"
                break
    except InvalidEpisode as exc:
        outcome, reason = "invalid", str(exc)
    final = planar_error(scene.error()) if outcome != "invalid" else (float("nan"),) * 3
    record = {
        **asdict(task),
        "controller": "",  # filled by the stage
        "outcome": outcome,
        "success": outcome == "success",
        "invalid": outcome == "invalid",
        "invalid_reason": reason,
        "n_glances": len(glances),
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


def _glance_row(task: EpisodeTask, index: int, before, glance, inserted: bool) -> dict:
    """Errors are the object's pose in the hole frame (object minus hole), before the glance."""
    return {
        "episode_id": task.episode_id,
        "object_name": task.object_name,
        "glance": index,
        "err_x_mm": before[0],
        "err_y_mm": before[1],
        "err_yaw_deg": before[2],
        "contact": glance.contact,
        "inserted": inserted,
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
