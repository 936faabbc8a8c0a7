"""`insertctl/GlanceInsertion-v0`: the compliant-hand paper's insertion task (Sec. III-G) as a
gymnasium environment, built from a recipe.

One step is one haptic glance: the action (dx, dy, dtheta) in [-1, 1]^3, scaled to the
recipe's step bounds (the SL controller's `max_step_mm` and `max_yaw_step_deg`), moves the
wrist between glances; the observation is the encoded glance (K × 6) and the previous action,
flat (or a Dict with `dict_observation=True`). Reward, eq. (3): r_t = -|e_t| + r_i, with |e_t|
the planar error's norm in mm and degrees after the step and r_i = lambda on insertion (the
recipe's `episode.insertion_reward`; the `insertion_reward` keyword overrides it).
Terminated when the episode's judge (the classifier where `models` holds one, else ground
truth) says inserted; truncated after the recipe's glances or past its drift bounds, or when
the object leaves the hand. `info` carries the true error and tilt, and the
classifier's and ground truth's insertion flags (`classified` False where no classifier was
given: its flag is then the ground truth's); `info` also carries the glance's
push-down force (N, sensor frame) and wrist yaw (rad), Direct Force Control's input; the
whole last glance (raw trace) is `env.episode.glance`.

The eval stage drives its episodes through the same `GlanceEpisode`, so an external agent
and the tables see the same episodes for the same seeds.
"""

from __future__ import annotations

import math
from pathlib import Path

import gymnasium
import numpy as np
from gymnasium import spaces

from insertctl import parts
from insertctl.controller.params import ActionBounds, SLParams
from insertctl.controller.sl import InsertionClassifier
from insertctl.episodes.glance_episode import GlanceEpisode, planar_error, sample_error
from insertctl.glance.base import Glance
from insertctl.recipe.loader import load_recipe, load_variant, typed
from insertctl.rundir import read_models
from insertctl.scene.scene import InsertionScene, InvalidEpisode
from insertctl.units import deg_to_rad, m_to_mm, mm_to_m, rad_to_deg

DEFAULT_RECIPE = (
    Path(__file__).resolve().parents[2] / "recipes" / "compliant_hand" / "table_ii.yaml"
)


class GlanceInsertionEnv(gymnasium.Env):
    metadata = {"render_modes": []}

    def __init__(
        self,
        recipe: str | Path | None = None,
        variant: str | None = "finger_perturbations",
        object_name: str | None = None,
        overrides: tuple[str, ...] | list[str] = (),
        models: dict | str | Path | None = None,
        insertion_reward: float | None = None,
        dict_observation: bool = False,
    ) -> None:
        if recipe is None:  # the finger-perturbation recipe of Table II, from the checkout
            recipe = DEFAULT_RECIPE
            if not recipe.is_file():
                raise FileNotFoundError(
                    f"GlanceInsertion-v0's default recipe is the repository's "
                    f"recipes/compliant_hand/table_ii.yaml, not found at {recipe} (an "
                    "installed copy of the package carries no recipes): pass recipe=<path>"
                )
        if variant is not None and variant not in load_recipe(recipe).recipe.variants:
            variant = None  # a recipe without that variant: the recipe itself
        self.loaded = load_variant(recipe, variant, list(overrides))
        r = self.recipe = typed(self.loaded.recipe)
        objects = r.eval_objects()
        self.object_name = object_name
        if object_name is not None and object_name not in self.loaded.objects:
            raise ValueError(
                f"object_name: {object_name!r} is not among the recipe's scene.objects"
            )
        self.objects = [object_name] if object_name else objects
        if isinstance(models, (str, Path)):
            models = read_models(Path(models), ["insertion_classifier"])
        clf = (models or {}).get("insertion_classifier")
        self.classifier = InsertionClassifier(clf) if clf else None
        self.scene = InsertionScene(r, {n: self.loaded.objects[n] for n in self.objects})
        self.primitive = parts.GLANCES.get(r.glance.name).load()(r.glance.params)
        self.episode = GlanceEpisode(self.scene, self.primitive, r, self.classifier)
        self.insertion_reward = float(
            r.episode.insertion_reward if insertion_reward is None else insertion_reward
        )
        self.dict_observation = dict_observation
        self._spaces(r)

    @classmethod
    def around(cls, scene, primitive, recipe, classifier=None, objects=None):
        """The environment around an existing scene and primitive (a worker that builds them
        once); its episodes are the stage's. `objects`: those `reset` draws among (default:
        the scene's)."""
        env = cls.__new__(cls)
        env.recipe, env.scene, env.primitive, env.classifier = recipe, scene, primitive, classifier
        env.objects = list(objects if objects is not None else scene.geometry)
        env.episode = GlanceEpisode(scene, primitive, recipe, classifier)
        env.insertion_reward = float(recipe.episode.insertion_reward)
        env.dict_observation = False
        env._spaces(recipe)
        return env

    def _spaces(self, recipe) -> None:
        params = recipe.controller.params
        bounds = params if isinstance(params, ActionBounds) else SLParams()
        self.step_m = mm_to_m(bounds.max_step_mm)
        self.step_rad = deg_to_rad(bounds.max_yaw_step_deg)
        k = recipe.glance.params.n_bins
        glance_space = spaces.Box(-np.inf, np.inf, shape=(k, 6), dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(3,), dtype=np.float32)
        if self.dict_observation:
            self.observation_space = spaces.Dict(
                {"glance": glance_space, "previous_action": self.action_space}
            )
        else:
            self.observation_space = spaces.Box(
                -np.inf, np.inf, shape=(k * 6 + 3,), dtype=np.float32
            )
        self._previous = np.zeros(3, dtype=np.float32)

    # ---- gymnasium API ---------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """options: `object_name` (default: drawn among the env's objects), `hole` (the
        object whose hole it goes into; default: its own), `error` (x_m, y_m, yaw_rad,
        roll_rad, pitch_rad; default: drawn from the recipe's uncertainty), `run_seed` (the
        seed of the episode's own draws, sensor noise and the grasp; default: drawn from the
        environment's generator)."""
        super().reset(seed=seed)
        options = options or {}
        rng = self.np_random
        name = options.get("object_name") or self.objects[int(rng.integers(len(self.objects)))]
        error = options.get("error")
        error = (
            np.asarray(error, float)
            if error is not None
            else sample_error(rng, self.recipe.uncertainty)
        )
        run_seed = options.get("run_seed")
        if run_seed is None:
            run_seed = int(rng.integers(2**63))
        hole = options.get("hole")
        return self._safe_begin(
            name, error, np.random.default_rng(run_seed), hole=None if hole == name else hole
        )

    def begin(self, name: str, error: np.ndarray, run_rng, hole: str | None = None):
        """Reset at a given error with a given generator (the stage's seeded episodes), in the
        object's own hole or another object's (`hole`)."""
        self._previous = np.zeros(3, dtype=np.float32)
        glance = self.episode.begin(name, error, run_rng, hole=hole)
        return self._observe(glance), self._info(glance)

    def _safe_begin(self, name: str, error: np.ndarray, run_rng, hole: str | None = None):
        """`begin` for agents: a first glance whose state exploded is the episode's end,
        reported in `info` (the next step is truncated), not an exception."""
        try:
            return self.begin(name, error, run_rng, hole=hole)
        except InvalidEpisode as exc:
            ep = self.episode
            ep.outcome, ep.reason = "invalid", str(exc)
            k = self.recipe.glance.params.n_bins
            ep.glance = Glance(
                np.zeros((0, 6)), np.zeros(0), np.zeros((k, 6)), np.zeros(2), 0.0, False, 0.0
            )
            ep.inserted = ep.predicted = False
            return self._observe(ep.glance), self._info(ep.glance)

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        metric = np.array([a[0] * self.step_m, a[1] * self.step_m, a[2] * self.step_rad])
        return self.step_metric(metric, previous=a)

    def step_metric(
        self, action_m: np.ndarray, raise_invalid: bool = False, previous=None, aim=None
    ):
        """A step with the action in metres and radians (hole frame), unscaled: the eval
        stage's controllers act this way (and let an invalid state end the episode). The
        observation's previous action is the action scaled into [-1, 1]."""
        if previous is None:
            bounds = np.array([self.step_m, self.step_m, self.step_rad])
            previous = np.clip(np.asarray(action_m, dtype=np.float64) / bounds, -1.0, 1.0)
        self._previous = np.asarray(previous, dtype=np.float32)
        ep = self.episode
        if ep.done:  # stepping an ended episode: nothing moves
            glance = ep.glance
            return self._observe(glance), 0.0, False, True, self._info(glance)
        try:
            glance = ep.advance(action_m, aim)
        except InvalidEpisode as exc:
            if raise_invalid:
                raise
            ep.outcome, ep.reason = "invalid", str(exc)
            glance = None
        if glance is None:  # drifted or invalid: no new glance
            glance = ep.glance
        return (
            self._observe(glance),
            self.reward(),
            ep.outcome in ("success", "false_positive"),
            ep.outcome in ("failed", "drifted", "invalid"),
            self._info(glance),
        )

    def reward(self) -> float:
        """Eq. (3): -|e_t| (mm and degrees) + lambda on insertion."""
        x, y, yaw = self.episode.before if self.episode.outcome != "drifted" else self._now()
        r = -math.sqrt(x * x + y * y + yaw * yaw)
        return r + (self.insertion_reward if self.episode.outcome == "success" else 0.0)

    def _now(self):
        return planar_error(self.scene.error())

    def _observe(self, glance):
        enc = np.asarray(glance.encoded, dtype=np.float32)
        if self.dict_observation:
            return {"glance": enc, "previous_action": self._previous.copy()}
        return np.concatenate([enc.ravel(), self._previous]).astype(np.float32)

    def _info(self, glance) -> dict:
        ep = self.episode
        return {
            "error": np.array(
                [m_to_mm(glance.error[0]), m_to_mm(glance.error[1]), rad_to_deg(glance.error[2])]
            ),
            "tilt_deg": np.array([rad_to_deg(glance.tilt[0]), rad_to_deg(glance.tilt[1])]),
            "inserted": bool(ep.inserted),
            "classifier_inserted": bool(ep.predicted),
            # False: no classifier was given (`models`), and classifier_inserted is the truth
            "classified": self.classifier is not None,
            "outcome": ep.outcome,
            "reason": ep.reason,
            "n_glances": ep.n_glances,
            # what the wrist sensor and joints read at the glance: Direct Force Control's input
            "pushdown_force_n": np.array(glance.pushdown_force_xy, dtype=np.float64),
            "flange_yaw_rad": float(glance.flange_yaw),
        }

    def close(self) -> None:
        self.scene.close()
