"""Probes of the clearance felt in simulation (used by the tests and `insertctl objects --probe`).

Each probe builds the recipe's scene for one object, places it by a known error and pushes
with the wrist, reading ground truth only.
"""

from __future__ import annotations

import numpy as np

from insertctl.scene.scene import InsertionScene

PUSH_DOWN_N = 6.0
PUSH_SIDE_N = 0.5


def _settle(scene: InsertionScene, pos, yaw: float, force: float, seconds: float) -> None:
    scene.command(pos, yaw, force)
    for _ in range(max(1, round(seconds / scene.sample_dt))):
        scene.tick()


def press_at(
    scene: InsertionScene, name: str, dx: float, dy: float = 0.0, seconds: float = 1.0
) -> float:
    """Place the object `dx, dy` (m) off the hole centre, press down; return its bottom height (m)."""
    scene.reset(name, np.array([dx, dy, 0.0, 0.0, 0.0]), np.random.default_rng(0))
    pos, yaw = scene.flange()
    depth = scene.recipe.scene.hole.thickness_mm * 1e-3 * 0.5
    _settle(scene, [pos[0], pos[1], pos[2] - scene.hover_z - depth], yaw, PUSH_DOWN_N, seconds)
    return float(scene.error()[2])


def sideways_travel(scene: InsertionScene, name: str, axis: int = 0, seconds: float = 0.6) -> float:
    """Insert the object centred, then push it against the hole wall one way, then the other.
    Returns the free travel of the object between the two walls along `axis` (m)."""
    bottom = press_at(scene, name, 0.0, 0.0, seconds=1.0)
    if bottom > -0.005:
        raise AssertionError(
            f"{name}: centred object did not enter the hole (bottom at {bottom * 1e3:.2f} mm)"
        )
    pos, yaw = scene.flange()
    ends = []
    for sign in (1.0, -1.0):
        target = list(pos)
        target[axis] += sign * 0.01  # far beyond the wall: the force limit decides the push
        _settle(scene, target, yaw, PUSH_SIDE_N, seconds)
        ends.append(float(scene.error()[axis]))
        _settle(scene, pos, yaw, PUSH_SIDE_N, 0.2)
    return ends[0] - ends[1]
