"""`insertctl/ImpedanceInsertion-v0`: the collaborative paper's autonomous phase (Sec. V-C) as a
gymnasium environment, built from a recipe (default: the collaborative Table I's).

`reset` places the trial's start as the eval stage does (the hole off by the trial's offset,
the reference orientation tilted by its grid point, or by `options["tilt_deg"]`) and runs the
spiral search; then each step is one control period (`kind.params.control_hz`, 100 Hz): the
action is the corrective angular velocity ω̂ of the reference orientation (rad/s, world frame,
bounded by `max_angular_speed_rad_s` in each axis and in norm), the arm keeps its gentle push
and the x-y where the search left the held point (`held_mm`). The observation is the wrist's contact wrench φ
(Fx, Fy, Fz in N, Tx, Ty, Tz in N·m, base frame, about the flange, as the sensor reads it), and
with `observe_axis_error=True` the true rotation vector from the peg's axis to the hole's
(rad; off by default: the paper's controller does not see it).

Reward, from the scene's one `evaluate()`: the depth gained this step as a share of the full
depth, +1 on insertion, −1 on collapse (the peg `collapse_deg` off the hole's axis).
Terminated on insertion or collapse; truncated after the trial's time (`trial_s`), and at once
where the search did not find the hole (`info["found"]`) or the state blew up
(`info["invalid"]`). `info` carries the true axis error, the tilt, the depth and the outcome.

The eval stage's episodes and this environment's share one start (`CollaborativeWorker.start`)
and one control period (`control_step`, `verdict`): a scheme of the paper played through the
environment (`scheme_policy`) on trial k meets the eval stage's trial k.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium
import numpy as np
from gymnasium import spaces

from insertctl.envs.recipe import env_recipe, trial_of
from insertctl.episodes.collaborative import (
    CollaborativeWorker,
    axis_error,
    control_step,
    held_xy,
    peg_axis,
    prepare,
    verdict,
)
from insertctl.episodes.task import EpisodeTask
from insertctl.recipe.loader import Loaded
from insertctl.scene.camera import rgb_frame
from insertctl.scene.scene import InvalidEpisode


class ImpedanceInsertionEnv(gymnasium.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        recipe: str | Path | Loaded | None = None,
        variant: str | None = None,
        object_name: str | None = None,
        overrides: tuple[str, ...] | list[str] = (),
        observe_axis_error: bool = False,
        render_mode: str | None = None,
    ) -> None:
        self.loaded, r, self.objects = env_recipe(
            "ImpedanceInsertion-v0", "collaborative", recipe, "recipes/collaborative/table_i.yaml",
            variant, overrides, object_name, render_mode, missing_variant="error",
        )  # fmt: skip
        self.recipe = r
        self.worker = CollaborativeWorker(r, self.loaded.objects, [], {})
        self.p, self.rates = self.worker.p, self.worker.rates
        self.observe_axis_error = observe_axis_error
        self.render_mode = render_mode
        limit = float(self.p.max_angular_speed_rad_s)
        self.action_space = spaces.Box(-limit, limit, shape=(3,), dtype=np.float32)
        size = 9 if observe_axis_error else 6
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float32)
        self.max_steps = int(round(self.p.trial_s / self.rates.control_dt))
        self._obs = np.zeros(size, dtype=np.float32)  # filled in place each step
        self.scene = None

    # ---- gymnasium API ---------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """options: `object_name` (default: drawn among the env's objects), `trial` (the eval
        stage's trial whose start this is: its hole offset, grid tilt and sensor noise;
        default: drawn from the environment's generator), `tilt_deg` ((about x, about y) of
        the reference orientation, in place of the trial's grid point), `controller_index`
        (the eval stage's controller whose trial this replays: the episode's own generator,
        `run_rng`, a stochastic scheme's draws, is that controller's; default 0)."""
        super().reset(seed=seed)
        options, name, index, trial = trial_of(
            self, options, {"object_name", "trial", "tilt_deg", "controller_index"}
        )
        controller = int(options.get("controller_index", 0))
        self.task = EpisodeTask("eval", trial, name, index, trial, controller)
        self.scene, self.orn, offset, tilt, self.run_rng = self.worker.start(
            self.task, options.get("tilt_deg")
        )
        self.steps, self.outcome, self.reason = 0, "", ""
        self.start = {"object_name": name, "trial": trial, "start_tilt_deg": tilt.tolist(),
                      "hole_offset_mm": (offset * 1e3).tolist()}  # fmt: skip
        try:
            found = prepare(self.scene, self.orn, self.p, self.rates)
        except InvalidEpisode as exc:
            found, self.outcome, self.reason = False, "invalid", str(exc)
        if not found and not self.outcome:
            self.outcome = "not_found"
        self.ref_xy = held_xy(self.scene, self.p)
        self.depth = self.scene.depth()
        self.phi = self.scene.wrench()
        return self._observe(), self._info()

    def step(self, action):
        if self.scene is None:
            raise RuntimeError("step() before reset()")
        if self.outcome:  # ended (or never begun: the search failed): nothing moves
            return self._observe(), 0.0, False, True, self._info()
        omega = np.asarray(action, dtype=np.float64).reshape(3)
        limit = float(self.p.max_angular_speed_rad_s)
        omega = np.clip(omega, -limit, limit)
        try:
            self.orn, _ = control_step(self.scene, self.orn, omega, self.ref_xy, self.p, self.rates)
            self.steps += 1
            ended = verdict(self.scene, self.p)
        except InvalidEpisode as exc:
            self.outcome, self.reason = "invalid", str(exc)
            return self._observe(), 0.0, False, True, self._info()
        depth = self.scene.depth()
        reward = (depth - self.depth) / (self.p.full_depth_mm * 1e-3)
        self.depth = depth
        self.phi = self.scene.wrench()
        if ended:
            self.outcome = ended
            reward += 1.0 if ended == "inserted" else -1.0
        truncated = not ended and self.steps >= self.max_steps
        if truncated:
            self.outcome = "timeout"
        return self._observe(), float(reward), bool(ended), truncated, self._info()

    def _observe(self) -> np.ndarray:
        self.error = axis_error(peg_axis(self.scene))  # the truth, read once per step
        obs = self._obs
        obs[:6] = self.phi
        if self.observe_axis_error:
            obs[6:] = self.error
        return obs.copy()

    def _info(self) -> dict:
        return {
            **self.start,
            "axis_error_rad": self.error,
            "tilt_deg": math.degrees(math.sqrt(float(self.error @ self.error))),
            "depth_mm": float(self.depth * 1e3),
            "found": bool(self.scene.found),
            "inserted": self.outcome == "inserted",
            "collapsed": self.outcome == "collapsed",
            "invalid": self.outcome == "invalid",
            "outcome": self.outcome,
            "reason": self.reason,
            "time_s": self.steps * self.rates.control_dt,
        }

    def render(self):
        if self.render_mode != "rgb_array" or self.scene is None:
            return None
        tip = self.scene.tip()
        return rgb_frame(self.scene.client, [tip[0], tip[1], tip[2]], distance=0.35)

    def close(self) -> None:
        self.worker.close()


def scheme_policy(env: ImpedanceInsertionEnv, scheme):
    """A scheme of the paper (a built collaborative controller: A–E, or the axis oracle) as a
    policy of the environment: obs → ω̂, drawing from the episode's own generator as the eval
    stage's trial does, and reading the truth from `info` only where the scheme reads it."""

    def act(obs, info) -> np.ndarray:
        truth = info["axis_error_rad"] if getattr(scheme, "reads_truth", False) else None
        return scheme(np.asarray(obs[:6], dtype=np.float64), env.run_rng, truth)

    return act
