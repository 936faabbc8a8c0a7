"""`insertctl/GlanceInsertion-v0`: registration, the gymnasium checker, spaces, reward eq. (3)
and the same episodes as the eval stage."""

from __future__ import annotations

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from insertctl.envs import ENV_ID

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
    action = np.array([0.2, -0.1, 0.05], dtype=np.float32)
    obs, reward, terminated, truncated, info = env.step(action)
    assert np.allclose(obs[-3:], action)
    # eq. (3): -|e| (mm, deg) + lambda on insertion; the error is the one before this glance
    e = env.episode.before
    expected = -float(np.sqrt(e[0] ** 2 + e[1] ** 2 + e[2] ** 2))
    assert reward == pytest.approx(
        expected + (env.insertion_reward if info["inserted"] and terminated else 0.0)
    )


def test_truncated_after_the_recipes_glances(env):
    env.reset(seed=5, options={"error": [0.014, 0.012, 0.0, 0.0, 0.0]})
    done, steps = False, 0
    while not done:
        _, _, terminated, truncated, info = env.step(np.zeros(3, dtype=np.float32))
        done, steps = terminated or truncated, steps + 1
    assert steps <= env.recipe.episode.max_glances
    assert truncated or terminated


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
