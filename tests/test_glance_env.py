"""`insertctl/GlanceInsertion-v0`: registration, the gymnasium checker, spaces, reward eq. (3)
and the same episodes as the eval stage."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from insertctl.envs import ENV_ID
from insertctl.errors import InvalidInput

FAST = (
    "collect.episodes_per_object=1",
    "episode.max_glances=3",
    "glance.params.finger_period_s=0.2",
    "glance.params.pushdown_hold_s=0.1",
)


@pytest.fixture(scope="module")
def env():
    env = gymnasium.make("insertctl.envs:" + ENV_ID, object_name="cuboid", overrides=FAST).unwrapped
    yield env
    env.close()


def test_registered_and_passes_the_checker():
    """gymnasium's checker (with the drift bound widened: its first step is a random action
    of up to 15 mm from a start up to 15 mm off, which the paper's 25 mm bound may rightly
    truncate, and the checker takes any truncation after one step for a broken env)."""
    assert ENV_ID in gymnasium.registry
    env = gymnasium.make(
        "insertctl.envs:" + ENV_ID,
        object_name="cuboid",
        overrides=(*FAST, "episode.max_drift_mm=60"),
    ).unwrapped
    try:
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_observation_is_one_glance_and_the_previous_action(env):
    obs, info = env.reset(seed=3)
    k = env.recipe.glance.params.n_bins
    assert obs.shape == (k * 6 + 3,) and env.observation_space.contains(obs)
    assert np.all(obs[-3:] == 0)
    assert set(info) >= {"error", "tilt_deg", "inserted", "classifier_inserted"}
    # no models given: no classifier, and info says its flag is the ground truth's
    assert info["classified"] is False and info["classifier_inserted"] == info["inserted"]
    action = np.array([0.2, -0.1, 0.05], dtype=np.float32)
    obs, reward, terminated, truncated, info = env.step(action)
    assert np.allclose(obs[-3:], action)
    # eq. (3): -|e| (mm, deg) + lambda on insertion; the error is the one before this glance
    e = env.episode.before
    expected = -float(np.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2))
    assert reward == pytest.approx(
        expected + (env.insertion_reward if info["inserted"] and terminated else 0.0)
    )


def test_same_seed_same_episode(env):
    a = [env.reset(seed=11)[0]] + [env.step(np.full(3, 0.3, np.float32))[0] for _ in range(2)]
    b = [env.reset(seed=11)[0]] + [env.step(np.full(3, 0.3, np.float32))[0] for _ in range(2)]
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x, y)


def test_dict_observation():
    env = gymnasium.make(
        "insertctl.envs:" + ENV_ID, object_name="cylinder", overrides=FAST, dict_observation=True
    ).unwrapped
    try:
        obs, _ = env.reset(seed=0)
        assert set(obs) == {"glance", "previous_action"}
        assert env.observation_space.contains(obs)
    finally:
        env.close()


def test_truncated_after_the_recipes_glances_when_nothing_inserts(env):
    """Standing still 18 mm off the hole: the recipe's 3 glances (the first is the reset's),
    then truncated, not terminated."""
    env.reset(seed=5, options={"error": [0.014, 0.012, 0.0, 0.0, 0.0]})
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated) and steps < 10:
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        steps += 1
    n = env.recipe.episode.max_glances
    assert (steps, info["n_glances"], terminated, truncated) == (n - 1, n, False, True)
    assert info["outcome"] == "failed"


@pytest.mark.parametrize(
    ("action", "error"),
    [
        ((1.0, 1.0, 0.0), (0.010, 0.010, 0.0)),  # 25 mm each way: 35 mm off, past 25 mm
        ((0.0, 0.0, 1.0), (0.0, 0.0, 0.38)),  # 21.8 deg + 12 deg: past 25 deg
    ],
)
def test_a_step_that_drifts_past_the_recipes_bounds_truncates_without_a_glance(env, action, error):
    env.reset(seed=6, options={"error": [*error, 0.0, 0.0]})
    before = env.episode.n_glances
    _, reward, terminated, truncated, info = env.step(np.asarray(action, dtype=np.float32))
    assert (terminated, truncated, info["outcome"]) == (False, True, "drifted")
    assert env.episode.n_glances == before  # the move ended it: no glance taken
    assert reward < -25.0  # eq. (3) on the drifted pose


def test_lambda_is_the_recipes(env):
    """Eq. (3)'s lambda comes from `episode.insertion_reward`, for the environment and for
    the stage's episodes (`around`); the keyword overrides it."""
    from insertctl.envs.glance_insertion import GlanceInsertionEnv

    assert env.insertion_reward == env.recipe.episode.insertion_reward == 50.0
    seven = env.recipe.model_copy(
        update={"episode": env.recipe.episode.model_copy(update={"insertion_reward": 7.0})}
    )
    assert GlanceInsertionEnv.around(env.scene, env.primitive, seven).insertion_reward == 7.0
    other = gymnasium.make(
        "insertctl.envs:" + ENV_ID,
        object_name="cuboid",
        overrides=(*FAST, "episode.insertion_reward=7"),
    ).unwrapped
    try:
        assert other.insertion_reward == 7.0
    finally:
        other.close()
    with pytest.raises(InvalidInput, match="episode.insertion_reward"):
        gymnasium.make("insertctl.envs:" + ENV_ID, overrides=(*FAST, "episode.insertion_reward=0"))


def test_lambda_at_its_default_leaves_earlier_runs_fingerprints_as_they_were():
    """`episode.insertion_reward` came after Table II was run: at its default the collect
    stage's fingerprint is still the committed run's (so `--resume` goes on), and another
    value changes it."""
    import json
    from pathlib import Path

    from insertctl.recipe.loader import load_variant
    from insertctl.stages import Context

    run = Path("results/compliant_hand_table_ii/finger_perturbations/manifest.json")
    committed = json.loads(run.read_text())["stages"]["collect"]["fingerprint"]

    def collect(*overrides):
        loaded = load_variant(
            "recipes/compliant_hand/table_ii.yaml", "finger_perturbations", list(overrides)
        )
        return Context(loaded, Path("unused"), 1, False, True).fingerprint("collect")

    assert collect() == collect("episode.insertion_reward=50") == committed
    assert collect("episode.insertion_reward=7") != committed


def test_the_default_environment_passes_the_checker():
    """`gymnasium.make(ENV_ID)` as a user gets it, nothing overridden: Table II's
    finger-perturbation recipe, its 15 full-length glances and the paper's 25 mm bound (the
    checker's seeded first action keeps this start inside it)."""
    env = gymnasium.make("insertctl.envs:" + ENV_ID).unwrapped
    try:
        assert (env.recipe.episode.max_glances, env.recipe.glance.name) == (
            15,
            "finger_perturbations",
        )
        assert env.recipe.episode.max_drift_mm == 25.0
        check_env(env, skip_render_check=True)
    finally:
        env.close()


def test_without_its_default_recipe_on_disk_the_env_says_to_pass_one(monkeypatch, tmp_path):
    """An installed copy of the package has no recipes/: the default recipe is looked up
    when the environment is made, and a missing one is a clear error, not a loader trace."""
    from insertctl.envs import glance_insertion

    monkeypatch.setattr(glance_insertion, "DEFAULT_RECIPE", tmp_path / "table_ii.yaml")
    with pytest.raises(FileNotFoundError, match="pass recipe=<path>"):
        glance_insertion.GlanceInsertionEnv()
