"""`insertctl/TactileInsertion-v0`: the tactile paper's insertion after the grasp (Sec. V-C) as a
gymnasium environment, built from a recipe (default: the tactile Table II's, Vertical, 1 mm).

`reset` plays the trial's start as the eval stage does: the peg lying on the table is pivoted
upright by the CITO plan, grasped at the trial's vision estimate and, in the Tilted setting,
pushed in the grasp. The observation is then the two pads' tactile images (2 × h × w × 3
uint8, at the recipe's stored resolution) and the wrist's wrench (Fx, Fy, Fz in N, Tx, Ty, Tz
in N·m, sensor frame; zero before the descent). Each step's action is the in-hand pose the
wrist corrects for, (dx mm, dz mm, dθ deg), bounded by the pose data's ranges, and a descent
step in [0, 1] (the share of `insert_speed_mm_s` the wrist goes down at). The first step
carries the peg over the hole as the belief says (the wrist's turn, the carry, down to the
hover) and starts the descent; each later step is `control_s` of descent under the force
limit, the wrist's reference turned and shifted where the belief changes.

Reward, from the rig's one `evaluate()`: the depth gained this step as a share of
`full_depth_mm`, +1 on insertion. Terminated on insertion; truncated after the descent's time
(`trial_s`), and at once where the pivot or the grasp failed (`info["outcome"]`).

The eval stage's trials and this environment share the start (`TactileInsertionWorker.start`,
`grasped`) and the descent (`InsertionRig.carry`, `Descent`): a method of the paper played
through the environment (`method_policy`: Vis, Vis + Tac, the pose oracle) on trial k ends
as the stage's trial k did.
"""

from __future__ import annotations

from pathlib import Path

import gymnasium
import numpy as np
from gymnasium import spaces

from insertctl.envs.recipe import env_recipe, trial_of
from insertctl.episodes.tactile_insertion import TactileInsertionWorker
from insertctl.episodes.tactile_pose import pose_params
from insertctl.episodes.task import EpisodeTask
from insertctl.recipe.loader import Loaded
from insertctl.scene.camera import pads_beside, rgb_frame
from insertctl.scene.insertion_rig import Descent
from insertctl.scene.scene import InvalidEpisode


class TactileInsertionEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        recipe: str | Path | Loaded | None = None,
        variant: str | None = "vertical_1.0",
        object_name: str | None = None,
        overrides: tuple[str, ...] | list[str] = (),
        control_s: float = 0.05,
        render_mode: str | None = None,
    ) -> None:
        self.loaded, r, self.objects = env_recipe(
            "TactileInsertion-v0", "tactile_insertion", recipe, "recipes/tactile/table_ii.yaml",
            variant, overrides, object_name, render_mode,
        )  # fmt: skip
        self.recipe = r
        if not control_s > 0:
            raise ValueError(f"control_s: {control_s} must be > 0")
        self.worker = TactileInsertionWorker(r, self.loaded.objects, [], {})
        self.p = r.kind.params
        self.per_step = max(1, int(round(control_s / r.physics.timestep_s)))
        self.render_mode = render_mode
        data = pose_params(r)
        bound = np.array([data.dx_range_mm, data.dz_range_mm, data.dtheta_range_deg], np.float32)
        self.action_space = spaces.Box(
            np.append(-bound, 0.0).astype(np.float32), np.append(bound, 1.0).astype(np.float32)
        )
        k = data.store_downsample
        sensor = r.scene.tactile.params
        shape = (2, sensor.height_px // k, sensor.width_px // k, 3)
        self.observation_space = spaces.Dict({
            "tactile": spaces.Box(0, 255, shape=shape, dtype=np.uint8),
            "wrench": spaces.Box(-np.inf, np.inf, shape=(6,), dtype=np.float32),
        })  # fmt: skip
        self.rig = None

    # ---- gymnasium API ---------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """options: `object_name` (the peg; default: drawn among the env's), `trial` (the eval
        stage's trial whose start this is: its vision errors, push and noise; default: drawn
        from the environment's generator)."""
        super().reset(seed=seed)
        options, name, index, trial = trial_of(self, options, {"object_name", "trial"})
        self.name = name
        task = EpisodeTask("eval", trial, name, index, trial, 0)
        self.rig, (vision, _), push_deg, push_sign, self.noise = self.worker.start(task)
        self.image_rng = np.random.default_rng(self.np_random.integers(2**63))  # later images
        self.descent, self.belief, self.depth = None, None, 0.0
        self.outcome, self.reason = "", ""
        self.record = {"object_name": name, "trial": trial}
        try:
            self.record |= self.worker.grasped(self.rig, vision, push_deg, push_sign)
        except InvalidEpisode as exc:
            self.outcome, self.reason = "invalid", str(exc)
        if not self.outcome and "failure" in self.record:
            self.outcome = self.record["failure"]
        self.wrench = np.zeros(6, dtype=np.float32)
        # the first images from the trial's own noise, as the table's Vis + Tac reads them
        return self._observe(self.noise), self._info()

    def step(self, action):
        if self.rig is None:
            raise RuntimeError("step() before reset()")
        if self.outcome:  # ended, or never begun (the pivot or the grasp failed)
            return self._observe(None), 0.0, False, True, self._info()
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(4), self.action_space.low,
                    self.action_space.high)  # fmt: skip
        belief, fraction = tuple(float(x) for x in a[:3]), float(a[3])
        rig = self.rig
        try:
            if self.descent is None:  # the carry over the hole, then the descent begins
                self.record |= rig.carry(belief)
                self.descent, self.belief = Descent(rig, self.noise), belief
            elif belief != self.belief:
                self.descent.aim(*rig.hover_for(belief))
                self.belief = belief
            self.descent.advance(self.per_step, fraction)
        except InvalidEpisode as exc:
            self.outcome, self.reason = "invalid", str(exc)
            return self._observe(None), 0.0, False, True, self._info()
        d = self.descent
        if d.last_wrench is not None:
            self.wrench = np.asarray(d.last_wrench, dtype=np.float32)
        reward = (d.depth_m - self.depth) / (self.p.full_depth_mm * 1e-3)
        self.depth = d.depth_m
        if d.inserted:
            self.outcome, reward = "inserted", reward + 1.0
        elif d.done:
            self.outcome = "timeout"
        return self._observe(self.image_rng), float(reward), d.inserted, not d.inserted and d.done, self._info()  # fmt: skip

    def _observe(self, rng) -> dict:
        if rng is None or self.outcome in ("pivot", "grasp", "invalid"):
            images = np.zeros(self.observation_space["tactile"].shape, dtype=np.uint8)
        else:
            images = self.worker.images(self.rig, self.name, rng)[0]
        return {"tactile": images, "wrench": self.wrench.copy()}

    def _info(self) -> dict:
        true = self.worker.in_hand(self.rig)
        d = self.descent
        return {
            **self.record,
            "in_hand": np.array(true, dtype=np.float64),  # the true (dx mm, dz mm, dθ deg)
            "depth_mm": float(self.depth * 1e3),
            "time_s": d.time_s if d is not None else 0.0,
            "inserted": self.outcome == "inserted",
            "outcome": self.outcome,
            "reason": self.reason,
        }

    def render(self):
        if self.render_mode != "rgb_array" or self.rig is None:
            return None
        peg = self.rig.peg_state().centre
        scene = rgb_frame(self.rig.c, list(peg), distance=0.3)
        return pads_beside(scene, self.worker.images(self.rig, self.name, None)[0])  # noiseless

    def close(self) -> None:
        self.worker.close()


def method_policy(env: TactileInsertionEnv, method):
    """A method of Table II (a built tactile controller: Vis, Vis + Tac reading at the grasp,
    the noiseless pose oracle) as a policy of the environment: its estimate from the first
    observation (the pads' images, or the truth for the oracle) held, full descent speed."""
    state = {}

    def act(obs, info) -> np.ndarray:
        if env.descent is None:  # the episode's first step: read the pose once, there
            est = method.read(info["in_hand"], lambda: obs["tactile"][None], env.noise)
            state["belief"] = np.asarray(est, dtype=np.float64)
        return np.append(state["belief"], 1.0)

    return act
