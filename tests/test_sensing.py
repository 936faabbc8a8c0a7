"""Wrist F/T sensor: static reading, frame, noise and bias; exploding states are caught."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from insertctl.recipe.loader import resolve
from insertctl.recipe.schema import Recipe
from insertctl.scene.scene import InsertionScene, InvalidEpisode
from insertctl.units import GRAVITY


def make_scene(obj: str = "cylinder", **sensor) -> InsertionScene:
    recipe = Recipe.model_validate(
        {
            "name": "s",
            "scene": {"objects": [obj], "ft_sensor": sensor},
            "controller": {"name": "random"},
        }
    )
    return InsertionScene(recipe, resolve(recipe, Path(".")))


@pytest.mark.parametrize("obj", ["cylinder", "steel_peg", "tactile_peg_l"])
@pytest.mark.parametrize("yaw", [0.0, 0.4])
def test_static_reading_equals_hand_plus_object_weight(obj, yaw):
    with make_scene(obj) as scene:
        scene.reset(obj, np.array([0.0, 0.0, yaw, 0.0, 0.0]), np.random.default_rng(0))
        samples = np.array([scene.tick() for _ in range(100)])[50:]
        weight = GRAVITY * (scene.hand.mass + scene.geom.mass)
        mean = samples.mean(axis=0)
    assert mean[2] == pytest.approx(weight, rel=0.01)
    assert np.abs(mean[:2]).max() < 0.01 * weight
    assert np.abs(mean[3:]).max() < 1e-3


def test_contact_lowers_fz_by_the_pressing_force():
    with make_scene("cuboid") as scene:
        scene.reset(
            "cuboid", np.array([0.02, 0.0, 0.0, 0.0, 0.0]), np.random.default_rng(0)
        )  # on the rim
        pos, yaw = scene.flange()
        free = np.mean([scene.tick() for _ in range(20)], axis=0)
        scene.command([pos[0], pos[1], pos[2] - 0.02], yaw, 9.0)
        pressed = np.mean([scene.tick() for _ in range(100)][50:], axis=0)
    assert free[2] - pressed[2] == pytest.approx(9.0, rel=0.02)


def test_torque_is_about_the_flange_in_the_sensor_frame():
    """A tilted grasp puts the object's weight off-axis: the reading's torque is r x F."""
    with make_scene("steel_peg") as scene:
        roll = 0.2
        scene.reset("steel_peg", np.array([0.0, 0.0, 0.0, roll, 0.0]), np.random.default_rng(0))
        mean = np.mean([scene.tick() for _ in range(100)][50:], axis=0)
        com_offset_y = -np.sin(roll) * scene.geom.height / 2  # object COM beside the axis
        expected_tx = -(scene.geom.mass * GRAVITY) * com_offset_y  # arm's torque on the hand
    assert mean[3] == pytest.approx(expected_tx, rel=0.05)


def test_noise_and_bias_are_applied_from_the_episode_generator():
    with make_scene("cylinder", force_noise_n=0.2, force_bias_n=(1.0, 0.0, 0.0)) as scene:
        scene.reset("cylinder", np.zeros(5), np.random.default_rng(3))
        a = np.array([scene.tick() for _ in range(200)])
        scene.reset("cylinder", np.zeros(5), np.random.default_rng(3))
        b = np.array([scene.tick() for _ in range(200)])
    assert np.array_equal(a, b)
    assert a[:, 0].mean() == pytest.approx(1.0, abs=0.05)
    assert a[:, 1].std() == pytest.approx(0.2, rel=0.2)


def test_exploding_state_raises_invalid_episode():
    recipe = Recipe.model_validate(
        {
            "name": "s",
            "scene": {"objects": ["cuboid"]},
            "physics": {"max_speed_m_s": 1e-4},
            "controller": {"name": "random"},
        }
    )
    with InsertionScene(recipe, resolve(recipe, Path("."))) as scene:
        scene.reset("cuboid", np.zeros(5), np.random.default_rng(0))
        pos, yaw = scene.flange()
        scene.command([pos[0], pos[1], pos[2] - 0.05], yaw, 50.0)
        with pytest.raises(InvalidEpisode, match="past physics.max_speed_m_s"):
            for _ in range(50):
                scene.tick()


def test_arms_bundled_with_pybullet_load_by_name():
    from insertctl.scene.client import BulletClient
    from insertctl.scene.robot import ARM_URDFS, load_arm

    with BulletClient() as client:
        for name in ARM_URDFS:
            body = load_arm(client, name)
            assert client.getNumJoints(body) >= 7
